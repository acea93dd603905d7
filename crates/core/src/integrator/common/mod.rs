//! What the global-illumination methods share: the direct-light estimate, mask
//! pass-throughs, the first diffuse vertex of a camera path, camera paths whose indirect
//! light comes from a cache, the coarse solution read from the photon map, the photon map's
//! parameters, the path tracer's estimator and a pixel's footprint.
//! Methods import from here, never from one another.

pub mod cached_indirect;
pub mod coarse;
pub mod diffuse_vertex;
pub mod direct;
pub mod footprint;
pub mod mask;
pub mod path_estimator;
pub mod photon_file;
pub mod photon_params;

pub use cached_indirect::{visible_points_layer, CachedIndirectPaths, IndirectIrradiance};
pub use coarse::{CoarseRadiance, PhotonCoarse};
pub use diffuse_vertex::{first_diffuse_vertex, DiffuseVertex, OrientedPoint, MAX_DEPTH};
pub use footprint::PixelFootprint;
pub use path_estimator::{PathEstimator, PathSettings};
pub use photon_params::PhotonMapParams;
