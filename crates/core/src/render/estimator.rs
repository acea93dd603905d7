//! The per-sample interface the tile loop drives.

use super::counters::{RayCounters, Tally};
use crate::film::PixelSample;
use crate::geometry::Ray;
use crate::sampling::Sampler;
use crate::scene::Scene;

/// The `pixel` of a path that is not a camera sample (e.g. a gather path).
pub const NO_PIXEL: u64 = u64::MAX;

/// Radiance along one camera ray.
pub trait PixelEstimator: Sync {
    /// What the estimator counts per tile beyond rays (`()` for nothing).
    type Tally: Tally;

    /// `pixel` is the film pixel the sample belongs to (y·width + x, as the sampler is
    /// keyed), for estimators that keep per-pixel state, or [`NO_PIXEL`].
    fn estimate(
        &self,
        scene: &Scene,
        pixel: u64,
        ray: Ray,
        sampler: &mut Sampler,
        counters: &mut RayCounters,
        tally: &mut Self::Tally,
    ) -> PixelSample;
}
