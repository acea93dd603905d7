//! Integrators: an open set of whole-image methods behind `Integrator`, most of them a
//! per-sample `PixelEstimator` run by the shared tile loop in `render`.
//!
//! | name | method | module |
//! |---|---|---|
//! | `path` | unidirectional path tracing with NEE and MIS (the ground truth) | `path` |
//! | `direct` | direct illumination only: `path` with `max_depth` = 2 | `path` |
//! | `photon` | photon mapping with final gathering (YafaRay's method) | `photon` |
//! | `decomp` | irradiance decomposition (Arikan et al. 2005), the method | `decomp` |
//! | `irrcache` | Ward irradiance caching with gradients | `irrcache` |
//!
//! Each method's folder holds its parameters, preprocess, estimator and cache file; what
//! several share (direct light, the first diffuse vertex, cached-indirect camera paths,
//! the photon map as coarse solution, the path tracer's estimator) is `common`. The tile
//! loop and its interfaces are `crate::render`.

pub mod common;
pub mod decomp;
pub mod files;
pub mod irrcache;
pub mod method;
pub mod params;
pub mod path;
pub mod photon;

pub use files::CacheFiles;
pub use method::Integrator;
pub use params::{ParamError, ParamValue, Params};

/// The integrators this build knows, by name.
pub const INTEGRATORS: &[&str] = &["path", "direct", "photon", "decomp", "irrcache"];

/// Builds an integrator by name; `params` must all be consumed (an unknown name is an
/// error, as is a value of the wrong type).
pub fn create(name: &str, params: &mut Params) -> Result<Box<dyn Integrator>, ParamError> {
    create_with_files(name, params, &CacheFiles::default())
}

/// [`create`] for a render that loads or saves a photon map or a cache (`files`); files the
/// method cannot use are an error.
pub fn create_with_files(
    name: &str,
    params: &mut Params,
    files: &CacheFiles,
) -> Result<Box<dyn Integrator>, ParamError> {
    if INTEGRATORS.contains(&name) {
        files.check(name).map_err(ParamError::Files)?;
    }
    let files = files.clone();
    let integrator: Box<dyn Integrator> = match name {
        "path" => Box::new(path::PathIntegrator::from_params(params)?),
        "direct" => Box::new(path::PathIntegrator::direct_from_params(params)?),
        "photon" => {
            Box::new(photon::PhotonIntegrator { files, ..photon::PhotonIntegrator::from_params(params)? })
        }
        "decomp" => {
            Box::new(decomp::DecompIntegrator { files, ..decomp::DecompIntegrator::from_params(params)? })
        }
        "irrcache" => Box::new(irrcache::IrrCacheIntegrator {
            files,
            ..irrcache::IrrCacheIntegrator::from_params(params)?
        }),
        other => return Err(ParamError::UnknownIntegrator(other.to_string(), INTEGRATORS.join(", "))),
    };
    params.finish()?;
    Ok(integrator)
}
