//! Ward irradiance caching with gradients, the second baseline: indirect
//! irradiance is computed by hemisphere gathers at a sparse set of surface points
//! (records) and interpolated everywhere else.
//!
//! Sources (research notes §5): G. J. Ward, F. M. Rubinstein, R. D. Clear, "A Ray
//! Tracing Solution for Diffuse Interreflection", SIGGRAPH 1988 (records, the
//! split-sphere weight, the harmonic-mean radius, the "in front" test); G. J. Ward,
//! P. S. Heckbert, "Irradiance Gradients", Eurographics Rendering Workshop 1992
//! (rotational and translational gradients of a stratified hemisphere, first-order
//! extrapolation); J. Křivánek, K. Bouatouch, S. Pattanaik, J. Žára, "Making Radiance
//! and Irradiance Caching Practical: Adaptive Caching and Neighbor Clamping", EGSR 2006
//! (neighbour clamping, the gradient limit) and Křivánek et al., "Improved Radiance
//! Gradient Computation", SCCG 2005 (the cosine term of the azimuthal gradient);
//! E. Tabellion, A. Lamorlette, "An Approximate Global Illumination System for Computer
//! Generated Films", SIGGRAPH 2004 (the alternative weight, minimum-distance radius,
//! screen-space radius clamps). The implementations compared were Radiance, pbrt-v2's
//! `IrradianceCacheIntegrator` (octree, priming pass, pixel-spacing clamps) and Mitsuba
//! 0.6's `irrcache` (stratified gathers, T&L weight, neighbour clamping).
//!
//! One concept per file:
//!
//! | file | what |
//! |---|---|
//! | `record.rs` | a record and its extrapolation E_i + (n_i × n)·∇_r + (x − x_i)·∇_t |
//! | `hemisphere.rs` | the stratified cosine hemisphere gather that makes a record |
//! | `gradients.rs` | rotational and translational gradients from the gather's cells |
//! | `weight.rs` | Ward's and Tabellion–Lamorlette's weights, the "in front" test |
//! | `index.rs` | the records' octree |
//! | `cache.rs` | the frozen cache and its interpolation |
//! | `build.rs` | the deterministic first pass: candidate order, batches, radius rules |
//! | `io.rs` | save / load in the shared cache-file container |
//!
//! The integrator that uses it (camera paths, the first pass over the image, parameters
//! and output layers) is `integrator::irrcache`. Its parameters (the measurements behind the
//! defaults: `docs/decisions/irrcache-settings.md`):
//!
//! | parameter | default | meaning |
//! |---|---|---|
//! | `accuracy` | 0.5 | Ward's a: the largest error estimate at which a record is used (smaller: more records); `tabellion` uses κ = 0.25/a |
//! | `rays` | 512 | gather rays per record (M × N cells, M = round(sqrt(rays/π)); 512 gives 13 × 39 = 507) |
//! | `min_spacing` | 3 | smallest record radius, pixels (pixel footprint at the record) |
//! | `max_spacing` | 20 | largest record radius, pixels |
//! | `gradients` | true | extrapolate records by their gradients when interpolating (the translational one limited where min_spacing holds a radius above the gradient limit: `build`) |
//! | `weight` | `ward` | `ward` or `tabellion` |
//! | `gather` | `photon` | what a gather ray brings: `photon` (the photon map's radiance at its hit, as `decomp` reads it) or `path` (a path traced on, emission at the hit excluded) |
//!
//! The defaults follow Radiance and pbrt-v2 in spirit (Radiance's -aa 0.1–0.2, pbrt-v2's
//! 2.5–15 pixel spacings, Mitsuba 0.6's 588 rays and 3–20 pixel clamps).

pub mod build;
pub mod cache;
mod counts;
pub mod gradients;
pub mod hemisphere;
pub mod index;
mod integrator;
pub mod io;
pub mod record;
pub mod weight;

pub use build::{BuildStats, Candidate};
pub use cache::IrrCache;
pub use counts::IrrCacheCounts;
pub use hemisphere::{Gathered, HemisphereLayout};
pub use integrator::IrrCacheIntegrator;
pub use record::Record;
pub use weight::Weighting;

/// Which weight (error metric) decides where records serve.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WeightKind {
    /// Ward et al. 1988.
    Ward,
    /// Tabellion & Lamorlette 2004.
    Tabellion,
}

/// What the gather rays of a record bring back.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GatherKind {
    /// The photon map's outgoing radiance at the hit (the coarse solution `decomp` reads).
    Photon,
    /// A path traced from the hit (its emission excluded: that is direct light).
    Path,
}

/// The settings a cache was built with; they travel with it (a saved cache is
/// interpolated with its own weight and accuracy).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CacheSettings {
    pub weight: WeightKind,
    pub accuracy: f32,
    pub rays: u32,
    pub gather: GatherKind,
    /// Radius clamps, pixels.
    pub min_spacing: f32,
    pub max_spacing: f32,
    pub seed: u64,
}

/// Most gather rays per record.
pub const MAX_RAYS: u32 = 1 << 20;

impl CacheSettings {
    /// Why the settings cannot make a cache, if they cannot.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.accuracy > 0.0 && self.accuracy <= 10.0) {
            return Err(format!("accuracy {} must be in (0, 10]", self.accuracy));
        }
        if !(1..=MAX_RAYS).contains(&self.rays) {
            return Err(format!("rays {} must be between 1 and {MAX_RAYS}", self.rays));
        }
        if !(self.min_spacing > 0.0 && self.min_spacing.is_finite()) {
            return Err(format!("min_spacing {} must be positive", self.min_spacing));
        }
        if !(self.max_spacing >= self.min_spacing && self.max_spacing.is_finite()) {
            return Err(format!(
                "max_spacing {} must be finite and at least min_spacing {}",
                self.max_spacing, self.min_spacing
            ));
        }
        Ok(())
    }
}
