//! The files a method's preprocess reads and writes: the global photon map
//! (`photon_map::io`) and the method's own cache (`decomp`'s far field, `irrcache`'s
//! records). A loaded file replaces the phases that would build it; a built result is saved
//! when the preprocess ends, before the image. Every file is checked against the scene it
//! was made for (`cache_file`).

use std::path::PathBuf;

pub use crate::render::phases::{CacheEntries, CacheReport, PhotonMapReport, Source};

/// Where a render's photon map and cache come from and go; all optional.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct CacheFiles {
    pub load_photons: Option<PathBuf>,
    pub save_photons: Option<PathBuf>,
    pub load_cache: Option<PathBuf>,
    pub save_cache: Option<PathBuf>,
}

/// The methods that read a photon map file.
const PHOTON_FILE_METHODS: [&str; 3] = ["photon", "decomp", "irrcache"];
/// The methods that keep a cache file.
const CACHE_FILE_METHODS: [&str; 2] = ["decomp", "irrcache"];

impl CacheFiles {
    /// Whether `method` can use these files, and if not, why.
    pub fn check(&self, method: &str) -> Result<(), String> {
        let photons = self.load_photons.is_some() || self.save_photons.is_some();
        let cache = self.load_cache.is_some() || self.save_cache.is_some();
        if cache && !CACHE_FILE_METHODS.contains(&method) {
            return Err(format!(
                "saving or loading a cache needs the integrator decomp or irrcache (this render uses `{method}`)"
            ));
        }
        if photons && !PHOTON_FILE_METHODS.contains(&method) {
            return Err(format!(
                "saving or loading a photon map needs the integrator photon, decomp or irrcache (this render uses `{method}`)"
            ));
        }
        if self.load_cache.is_some() && self.save_cache.is_some() {
            return Err("a cache cannot be loaded and saved by one render".to_string());
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn files_a_method_cannot_use_are_refused() {
        let photons = CacheFiles { load_photons: Some("m.pxpm".into()), ..Default::default() };
        let cache = CacheFiles { save_cache: Some("c.pxfar".into()), ..Default::default() };
        assert!(photons.check("path").unwrap_err().contains("photon, decomp or irrcache"));
        assert!(cache.check("photon").unwrap_err().contains("decomp or irrcache"));
        for method in ["photon", "decomp", "irrcache"] {
            assert_eq!(photons.check(method), Ok(()), "{method}");
        }
        assert_eq!(cache.check("decomp"), Ok(()));
        let both = CacheFiles { load_cache: Some("c.pxfar".into()), ..cache };
        assert!(both.check("decomp").unwrap_err().contains("loaded and saved"));
        assert_eq!(CacheFiles::default().check("path"), Ok(()));
    }
}
