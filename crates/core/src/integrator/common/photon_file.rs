//! A photon map loaded from its file (`photon_map::io`) as a method's preprocess input,
//! and saved to one as its output.

use std::path::{Path, PathBuf};

use crate::cache_file::CacheFileError;
use crate::photon_map::caustic::{CausticMap, CausticSettings};
use crate::photon_map::io::{self as photon_io, PhotonFile};
use crate::photon_map::{PhotonMap, PhotonSettings};
use crate::render::PhaseReport;
use crate::scene::Scene;

/// Loads the maps in `path` for `scene` as the phase `photon_load`. The file's map is used
/// whatever the render asked for; settings that differ from `wanted` (the photon count
/// aside when `automatic_count`, since an automatic count decides it) get a warning.
pub fn load_photon_file<C>(
    path: &Path,
    scene: &Scene,
    wanted: &PhotonSettings,
    automatic_count: bool,
    report: &mut PhaseReport<C>,
) -> Result<PhotonFile, CacheFileError> {
    let file = report.timed("photon_load", || photon_io::load(path, scene))?;
    let made = &file.settings;
    let differ = (wanted.photons != made.photons && !automatic_count)
        || wanted.seed != made.seed
        || wanted.lookup != made.lookup
        || wanted.radius.to_bits() != made.radius.to_bits()
        || wanted.radiance_photons.to_bits() != made.radiance_photons.to_bits()
        || wanted.boundary_correction != made.boundary_correction;
    if differ {
        tracing::warn!(
            "{}: the map was built with {:?}; this render asked for {:?}; the file's map is used",
            path.display(),
            made,
            wanted
        );
    }
    if file.map.is_empty() {
        tracing::warn!(
            "{}: the photon map holds no photon; the render will have no indirect light",
            path.display()
        );
    }
    tracing::info!(
        "loaded photon map {} ({} photons{}), photon phase skipped",
        path.display(),
        file.map.len(),
        file.caustic.as_ref().map_or(String::new(), |(c, _)| format!(", {} caustic photons", c.len()))
    );
    Ok(file)
}

/// Saves the maps to `path` for `scene` as the phase `photon_save`; returns the path for the
/// render's report.
pub fn save_photon_file<C>(
    path: &Path,
    scene: &Scene,
    map: &PhotonMap,
    settings: &PhotonSettings,
    caustic: Option<(&CausticMap, &CausticSettings)>,
    report: &mut PhaseReport<C>,
) -> Result<PathBuf, CacheFileError> {
    report.timed("photon_save", || photon_io::save(path, scene, map, settings, caustic))?;
    tracing::info!("saved photon map {} ({} photons)", path.display(), map.len());
    Ok(path.to_path_buf())
}
