//! Light sources (a closed set) and the light sampler that picks one in proportion to its
//! emitted power, which next-event estimation and photon emission share.
//!
//! | light | kind | file |
//! |---|---|---|
//! | area | one emitting triangle, front side | `area.rs` |
//! | point, spot | delta position | `point.rs`, `spot.rs` |
//! | directional | delta direction, infinitely far | `directional.rs` |
//! | constant, envmap | infinitely far, seen by escaping rays | `constant.rs`, `envmap.rs` |
//! | sunsky | analytic sun and sky, infinitely far | `sunsky.rs`, `sunsky_model.rs` |

pub mod area;
pub mod constant;
pub mod directional;
pub mod envmap;
pub mod point;
pub mod spot;
pub mod sunsky;
pub mod sunsky_model;

use glam::{Vec2, Vec3};

pub use area::AreaLight;
pub use constant::ConstantLight;
pub use directional::DirectionalLight;
pub use envmap::EnvmapLight;
pub use point::PointLight;
pub use spot::SpotLight;
pub use sunsky::{SunSkyLight, SunSkyParams};

use crate::geometry::Geometry;
use crate::math::luminance;
use crate::sampling::Distribution1D;
use crate::Color;

#[derive(Clone, Debug)]
pub enum Light {
    Area(AreaLight),
    Point(PointLight),
    Spot(SpotLight),
    Directional(DirectionalLight),
    Constant(ConstantLight),
    Envmap(EnvmapLight),
    SunSky(SunSkyLight),
}

/// A point sampled on a light, as seen from a reference point.
#[derive(Clone, Copy, Debug)]
pub struct LightSample {
    /// Point on the light (unused for lights at infinity).
    pub p: Vec3,
    /// Unit geometric normal at `p` (zero for lights without a surface).
    pub n: Vec3,
    /// Radiance arriving from the light toward the reference point (before visibility);
    /// for delta lights, the incident irradiance on a surface facing the light.
    pub le: Color,
    /// Solid-angle density at the reference point including the selection probability;
    /// for delta lights, the selection probability alone.
    pub pdf: f32,
    /// Unit direction from the reference point toward the light.
    pub wi: Vec3,
    /// Distance to `p`; infinite for lights at infinity.
    pub distance: f32,
    pub is_delta: bool,
}

impl Light {
    /// Light at infinity, seen by rays that escape the scene.
    pub fn is_infinite(&self) -> bool {
        matches!(self, Light::Directional(_) | Light::Constant(_) | Light::Envmap(_) | Light::SunSky(_))
    }

    /// Total emitted power (W, per channel), the weight for light selection. Lights at
    /// infinity count the power crossing the scene's bounding sphere.
    pub fn power(&self, geometry: &Geometry, scene_radius: f32) -> Color {
        match self {
            Light::Area(l) => l.power(geometry),
            Light::Point(l) => l.power(),
            Light::Spot(l) => l.power(),
            Light::Directional(l) => l.power(scene_radius),
            Light::Constant(l) => l.power(scene_radius),
            Light::Envmap(l) => l.power(scene_radius),
            Light::SunSky(l) => l.power(scene_radius),
        }
    }

    /// Radiance seen along direction `w` by a ray that escaped (zero for finite lights and
    /// for delta directions, which no ray can hit).
    pub fn le_escaped(&self, w: Vec3) -> Color {
        match self {
            Light::Constant(l) => l.radiance,
            Light::Envmap(l) => l.le(w),
            Light::SunSky(l) => l.le(w),
            _ => Color::ZERO,
        }
    }
}

/// All lights of a scene with a power-proportional selection distribution.
#[derive(Clone, Debug, Default)]
pub struct LightSet {
    pub lights: Vec<Light>,
    /// Indices of lights an escaping ray can see (constant, envmap).
    pub environment: Vec<usize>,
    selection: Distribution1D,
    scene_radius: f32,
}

impl LightSet {
    pub fn new(lights: Vec<Light>, geometry: &Geometry) -> Self {
        let (lo, hi) = geometry.bounds();
        let scene_radius = if lo.is_finite() && hi.is_finite() { 0.5 * (hi - lo).length() } else { 1.0 };
        let weights: Vec<f32> =
            lights.iter().map(|l| luminance(l.power(geometry, scene_radius)).max(0.0)).collect();
        let environment = lights
            .iter()
            .enumerate()
            .filter(|(_, l)| matches!(l, Light::Constant(_) | Light::Envmap(_) | Light::SunSky(_)))
            .map(|(i, _)| i)
            .collect();
        LightSet { selection: Distribution1D::new(&weights), lights, environment, scene_radius }
    }

    pub fn is_empty(&self) -> bool {
        self.selection.is_empty()
    }

    pub fn selection_pmf(&self, light: usize) -> f32 {
        self.selection.pmf(light)
    }

    pub fn scene_radius(&self) -> f32 {
        self.scene_radius
    }

    /// Picks a light by power and samples it as seen from `p`.
    pub fn sample(&self, geometry: &Geometry, p: Vec3, u_select: f32, u: Vec2) -> Option<LightSample> {
        let (index, pmf, _) = self.selection.sample(u_select)?;
        let mut s = match &self.lights[index] {
            Light::Area(l) => l.sample(geometry, p, u)?,
            Light::Point(l) => l.sample(p)?,
            Light::Spot(l) => l.sample(p)?,
            Light::Directional(l) => l.sample()?,
            Light::Constant(l) => l.sample(u)?,
            Light::Envmap(l) => l.sample(u)?,
            Light::SunSky(l) => l.sample(u)?,
        };
        s.pdf *= pmf;
        (s.pdf > 0.0).then_some(s)
    }

    /// Solid-angle density with which `sample` would produce the point `p_light` (normal
    /// `n_light`) on area light `light` from `p`.
    pub fn pdf_area(&self, geometry: &Geometry, light: usize, p: Vec3, p_light: Vec3, n_light: Vec3) -> f32 {
        let pmf = self.selection.pmf(light);
        match &self.lights[light] {
            Light::Area(l) if pmf > 0.0 => pmf * l.pdf(geometry, p, p_light, n_light),
            _ => 0.0,
        }
    }

    /// Solid-angle density with which `sample` would produce direction `w` toward
    /// environment light `light`.
    pub fn pdf_environment(&self, light: usize, w: Vec3) -> f32 {
        let pmf = self.selection.pmf(light);
        match &self.lights[light] {
            Light::Constant(l) if pmf > 0.0 => pmf * l.pdf(),
            Light::Envmap(l) if pmf > 0.0 => pmf * l.pdf(w),
            Light::SunSky(l) if pmf > 0.0 => pmf * l.pdf(w),
            _ => 0.0,
        }
    }
}
