//! Rays, triangles and the scene's triangle geometry.

pub mod mesh;
pub mod ray;
pub mod triangle;

pub use mesh::{Geometry, SurfaceHit};
pub use ray::{Hit, Ray};
