//! Parallax: a physically based global-illumination renderer.
//!
//! The core library never sees strings, XML or terminals: scenes arrive as plain data
//! (`scene::SceneBuilder`), progress leaves through `render::ProgressSink`.
//!
//! Layout: `math` and `sampling` at the bottom; `geometry` and `accel` for ray queries;
//! `bsdf`, `light`, `camera` for what a ray meets; `scene` binds them; `photon_map` is the
//! coarse solution the GI methods read; `render` drives tiles and waves and defines the
//! per-sample interface; `integrator` holds the methods, one folder each, and what they
//! share (`integrator::common`); `film` and `image` hold and write the result. Nothing
//! below `integrator` imports from it, and no method imports another.

// Only `accel::embree` may opt out (it binds a C library); everything else is safe Rust.
#![deny(unsafe_code)]
// `!(a < b)` is deliberate throughout: it rejects NaN together with out-of-range values.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod accel;
pub mod bsdf;
pub mod cache_file;
pub mod camera;
pub mod film;
pub mod filter;
pub mod geometry;
pub mod image;
pub mod integrator;
pub mod light;
pub mod material;
pub mod math;
pub mod photon_map;
pub mod render;
pub mod sampling;
pub mod scene;
pub mod texture;

pub use glam::{Mat3, Mat4, Vec2, Vec3};

/// Linear sRGB radiometric triple (radiance, irradiance or reflectance, by context).
pub type Color = glam::Vec3;
