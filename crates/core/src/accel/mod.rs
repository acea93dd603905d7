//! Ray queries behind one interface, with interchangeable backends:
//!
//! | backend | what | when |
//! |---|---|---|
//! | `brute` | tests every triangle | the oracle in tests |
//! | `bvh` | pure-Rust 8-wide BVH, binned SAH, SIMD box tests (AVX2 when the CPU has it, else SSE2) and watertight triangle tests (`wide_bvh.rs`) | default without Embree |
//! | `obvhs` | pure-Rust compressed wide BVH (obvhs' CWBVH, PLOC build) | comparison, second pure-Rust oracle |
//! | `embree` | Intel Embree 3.13 through `embree.rs` (hand-written FFI, BVH quality MEDIUM, `RTC_SCENE_FLAG_ROBUST`) | default when `build.rs` finds libembree3 (`PARALLAX_NO_EMBREE=1` turns it off) |
//!
//! `parallax bench rays` (`crates/bench`) measures ray throughput of the real backends.
//!
//! An accelerator answers closest-hit and occlusion queries; the near field's range queries
//! are over its own pieces (`integrator::decomp::near_field`), not the scene's triangles.

pub mod brute;
pub mod bvh;
pub mod wide_bvh;
// The only module allowed `unsafe`: it binds the Embree C library.
#[cfg(parallax_embree)]
#[allow(unsafe_code)]
mod embree;

use crate::geometry::{Geometry, Hit, Ray};

pub trait Accelerator: Send + Sync {
    fn name(&self) -> &'static str;
    /// Closest hit with `ray.t_min < t < ray.t_max`.
    fn intersect(&self, ray: &Ray) -> Option<Hit>;
    /// Whether anything lies on the open segment `(t_min, t_max)`.
    fn occluded(&self, ray: &Ray) -> bool;
}

/// Which backend to build.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AccelKind {
    Brute,
    /// The pure-Rust 8-wide BVH of `wide_bvh.rs`.
    Bvh,
    Obvhs,
    Embree,
}

impl AccelKind {
    /// Every backend by its name, as `--accel` takes them.
    pub const NAMES: [(&'static str, AccelKind); 4] = [
        ("embree", AccelKind::Embree),
        ("bvh", AccelKind::Bvh),
        ("obvhs", AccelKind::Obvhs),
        ("brute", AccelKind::Brute),
    ];

    /// The fastest backend available in this build.
    pub fn best_available() -> Self {
        if embree_available() {
            AccelKind::Embree
        } else {
            AccelKind::Bvh
        }
    }
}

impl std::str::FromStr for AccelKind {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        Self::NAMES.iter().find(|(n, _)| *n == s).map(|(_, k)| *k).ok_or_else(|| {
            let names: Vec<&str> = Self::NAMES.iter().map(|(n, _)| *n).collect();
            format!("unknown backend '{s}' (one of: {})", names.join(", "))
        })
    }
}

/// Whether this binary was built with the Embree backend.
pub fn embree_available() -> bool {
    cfg!(parallax_embree)
}

#[derive(Debug, thiserror::Error)]
pub enum AccelError {
    #[error("the Embree backend is not available in this build (libembree3 was not found when it was compiled); use --accel bvh")]
    EmbreeUnavailable,
    #[error("Embree failed: {0}")]
    Embree(String),
}

pub fn build(kind: AccelKind, geometry: &Geometry) -> Result<Box<dyn Accelerator>, AccelError> {
    match kind {
        AccelKind::Brute => Ok(Box::new(brute::BruteForce::new(geometry))),
        AccelKind::Bvh => Ok(Box::new(wide_bvh::WideBvh::new(geometry))),
        AccelKind::Obvhs => Ok(Box::new(bvh::ObvhsBvh::new(geometry))),
        #[cfg(parallax_embree)]
        AccelKind::Embree => Ok(Box::new(embree::EmbreeAccel::new(geometry)?)),
        #[cfg(not(parallax_embree))]
        AccelKind::Embree => Err(AccelError::EmbreeUnavailable),
    }
}

/// Embree with its `RTC_SCENE_FLAG_ROBUST` setting flipped from the default (watertight),
/// for the ray bench's comparison of the two.
pub fn build_embree_other_robustness(geometry: &Geometry) -> Result<Box<dyn Accelerator>, AccelError> {
    #[cfg(parallax_embree)]
    {
        let mut options = embree::EmbreeOptions::default();
        options.robust = !options.robust;
        Ok(Box::new(embree::EmbreeAccel::with_options(geometry, options)?))
    }
    #[cfg(not(parallax_embree))]
    {
        let _ = geometry;
        Err(AccelError::EmbreeUnavailable)
    }
}
