//! Irradiance decomposition (O. Arikan, D. A. Forsyth, J. F. O'Brien, "Fast and Detailed
//! Approximate Global Illumination by Irradiance Decomposition", ACM TOG 24(3), SIGGRAPH
//! 2005), the method Parallax exists for; `../shared/docs/method.md` is the normative
//! description. Indirect diffuse irradiance at P is split at the threshold distance x:
//!
//! ```text
//! E_indirect = E_far + E_near,
//! E_far  = ∫ L_far cos θ dω                    (far field: far_field, sh)
//! E_near = Σ_t F(P, t) (B_t − π L_far(ω_t))     (near field: near_field, form_factor)
//! ```
//!
//! where L_far is the radiance of the first surface farther than x, cached sparsely as
//! 9 spherical-harmonic coefficients per channel, and the near sum runs over the scene's
//! triangles (split to the threshold's scale) within x, with a coarse radiosity B_t from
//! the photon map and no visibility test. Both read their radiances from the coarse
//! solution, the global photon map (`crate::photon_map`). The integrator that puts the
//! pieces together, with its parameters and defaults, is `integrator::decomp`.

mod combine;
mod counts;
mod estimator;
pub mod far_field;
pub mod form_factor;
pub mod gradient;
mod integrator;
pub mod io;
pub mod near_field;
mod params;
pub mod pixel_near;
mod preprocess;
pub mod sh;

pub use combine::{combine, near_overlap_scale, NearCombine};
pub use counts::DecompCounts;
pub use estimator::DecompTally;
pub use far_field::{FarField, FarRays, FarSample, FarSettings, FarStats};
pub use near_field::{NearField, NearStats, NearSum, NearTriangle};
pub use params::*;
pub use preprocess::shading_points;
pub use sh::Sh9;
