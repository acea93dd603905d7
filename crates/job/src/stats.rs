//! What one render reports: its settings, the seconds of every phase, rays, the method's
//! counts and what became of its photon map and cache. `parallax render --stats` writes it
//! as JSON; the bench reads it as it is.

use std::collections::BTreeMap;
use std::path::PathBuf;

use parallax_core::render::{CacheEntries, CacheReport, PhotonMapReport, Source};
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunStats {
    pub scene: PathBuf,
    pub output: PathBuf,
    pub integrator: String,
    pub accel: String,
    pub threads: usize,
    pub resolution: [u32; 2],
    pub spp_requested: u32,
    /// Samples per pixel in the image (fewer than asked when stopped early).
    pub spp: u32,
    pub stopped_early: bool,
    pub seed: u64,
    pub component: String,
    pub triangles: u64,
    /// Seconds per phase: `load`, `accel_build`, the method's preprocess phases, `render`.
    pub seconds: BTreeMap<String, f64>,
    /// Wall time from the start of the load to the written image.
    pub total_seconds: f64,
    pub rays: RayStats,
    pub rays_per_second: f64,
    pub peak_memory_bytes: Option<u64>,
    pub photon_map: Option<PhotonMapStats>,
    pub cache: Option<CacheStats>,
    /// The method's own counts (photons stored, far-field samples, records, …).
    pub counts: BTreeMap<String, f64>,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RayStats {
    pub camera_and_bounce: u64,
    pub shadow: u64,
    pub total: u64,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FileSource {
    Built,
    Loaded,
}

impl From<Source> for FileSource {
    fn from(s: Source) -> Self {
        match s {
            Source::Built => FileSource::Built,
            Source::Loaded => FileSource::Loaded,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PhotonMapStats {
    pub source: FileSource,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<PathBuf>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub saved: Option<PathBuf>,
    pub photons: u64,
    pub radiance_photons: u64,
    pub caustic_photons: u64,
}

impl From<&PhotonMapReport> for PhotonMapStats {
    fn from(r: &PhotonMapReport) -> Self {
        PhotonMapStats {
            source: r.source.into(),
            file: r.file.clone(),
            saved: r.saved.clone(),
            photons: r.photons,
            radiance_photons: r.radiance_photons,
            caustic_photons: r.caustic_photons,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CacheStats {
    pub source: FileSource,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<PathBuf>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub saved: Option<PathBuf>,
    /// Irradiance records (`irrcache`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub records: Option<u64>,
    /// Far-field samples (`decomp`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub samples: Option<u64>,
}

impl From<&CacheReport> for CacheStats {
    fn from(r: &CacheReport) -> Self {
        let (records, samples) = match r.entries {
            CacheEntries::Records(n) => (Some(n), None),
            CacheEntries::Samples(n) => (None, Some(n)),
        };
        CacheStats { source: r.source.into(), file: r.file.clone(), saved: r.saved.clone(), records, samples }
    }
}

impl RunStats {
    /// Seconds of the method's preprocess: every phase but the load, the acceleration
    /// structure and the image's render pass.
    pub fn preprocess_seconds(&self) -> f64 {
        // A fold from +0.0: `Sum` of no f64 is -0.0, which prints as "-0.00".
        self.seconds
            .iter()
            .filter(|(k, _)| !["load", "accel_build", "render"].contains(&k.as_str()))
            .fold(0.0, |a, (_, v)| a + v)
    }

    /// Seconds of the render pass.
    pub fn render_seconds(&self) -> f64 {
        self.seconds.get("render").copied().unwrap_or(0.0)
    }
}
