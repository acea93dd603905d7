//! Integrators: an open set of whole-image methods behind `Integrator`, most of them a
//! per-sample `PixelEstimator` run by the shared tile loop in `render`.
//!
//! | name | method | file |
//! |---|---|---|
//! | `path` | unidirectional path tracing with NEE and MIS (the ground truth) | `path.rs` |
//! | `direct` | direct illumination only: `path` with `max_depth` = 2 | `path.rs` |
//! | `photon` | photon mapping with final gathering (YafaRay's method) | `photon.rs` |
//! | `decomp` | irradiance decomposition (Arikan et al. 2005), the method | `decomp.rs` |
//! | `irrcache` | Ward irradiance caching with gradients (the cache: `crate::irrcache`) | `irrcache.rs` |

pub mod cached_indirect;
pub mod decomp;
pub mod direct;
pub mod irrcache;
pub mod mask;
pub mod params;
pub mod path;
pub mod photon;
pub mod pixel_near;

pub use params::{ParamError, ParamValue, Params};

use crate::film::PixelSample;
use crate::geometry::Ray;
use crate::render::{Cancel, ProgressSink, RenderOutcome, RenderSettings};
use crate::sampling::Sampler;
use crate::scene::Scene;

/// Counts of traced rays (and of near-field sums, for `decomp`), kept per tile and
/// summed in tile order.
#[derive(Clone, Copy, Debug, Default)]
pub struct TraceCounters {
    pub rays: u64,
    pub shadow_rays: u64,
    /// Near-field sums evaluated, the pieces that passed every test, and the points their
    /// range queries examined.
    pub near_sums: u64,
    pub near_viable: u64,
    pub near_examined: u64,
    /// Samples that used their pixel's near sums instead (`decomp`'s `near_reuse`).
    pub near_reused: u64,
    /// Of those, samples that used their pixel's far-field SH too.
    pub far_reused: u64,
    /// Final-gather rays (`photon`), counted apart from the rays they are part of.
    pub gather_rays: u64,
    /// Nanoseconds spent in `decomp`'s per-sample estimate (far-field lookups and the near
    /// sums no pixel served), summed over threads: the decomposition's share of the render
    /// pass, which its phases do not show.
    pub decomposition_nanos: u64,
}

impl TraceCounters {
    pub fn merge(&mut self, other: &TraceCounters) {
        self.rays += other.rays;
        self.shadow_rays += other.shadow_rays;
        self.near_sums += other.near_sums;
        self.near_viable += other.near_viable;
        self.near_examined += other.near_examined;
        self.near_reused += other.near_reused;
        self.far_reused += other.far_reused;
        self.gather_rays += other.gather_rays;
        self.decomposition_nanos += other.decomposition_nanos;
    }
}

/// The `pixel` of a path that is not a camera sample (e.g. a gather path).
pub const NO_PIXEL: u64 = u64::MAX;

/// Radiance along one camera ray.
pub trait PixelEstimator: Sync {
    /// `pixel` is the film pixel the sample belongs to (y·width + x, as the sampler is
    /// keyed), for estimators that keep per-pixel state, or [`NO_PIXEL`].
    fn estimate(
        &self,
        scene: &Scene,
        pixel: u64,
        ray: Ray,
        sampler: &mut Sampler,
        counters: &mut TraceCounters,
    ) -> PixelSample;
}

/// A whole-image rendering method.
pub trait Integrator: Sync {
    fn name(&self) -> &'static str;
    fn render(
        &self,
        scene: &Scene,
        settings: &RenderSettings,
        progress: &dyn ProgressSink,
        cancel: &Cancel,
    ) -> RenderOutcome;
}

/// The integrators this build knows, by name.
pub const INTEGRATORS: &[&str] = &["path", "direct", "photon", "decomp", "irrcache"];

/// Builds an integrator by name; `params` must all be consumed (an unknown name is an
/// error, as is a value of the wrong type).
pub fn create(name: &str, params: &mut Params) -> Result<Box<dyn Integrator>, ParamError> {
    let integrator: Box<dyn Integrator> = match name {
        "path" => Box::new(path::PathIntegrator::from_params(params)?),
        "direct" => Box::new(path::PathIntegrator::direct_from_params(params)?),
        "photon" => Box::new(photon::PhotonIntegrator::from_params(params)?),
        "decomp" => Box::new(decomp::DecompIntegrator::from_params(params)?),
        "irrcache" => Box::new(irrcache::IrrCacheIntegrator::from_params(params)?),
        other => return Err(ParamError::UnknownIntegrator(other.to_string(), INTEGRATORS.join(", "))),
    };
    params.finish()?;
    Ok(integrator)
}
