//! Light sources (a closed set) and the light sampler that picks one in proportion to its
//! emitted power, which next-event estimation and (later) photon emission share.

pub mod area;

use glam::{Vec2, Vec3};

pub use area::AreaLight;

use crate::geometry::Geometry;
use crate::math::luminance;
use crate::sampling::Distribution1D;
use crate::Color;

#[derive(Clone, Debug)]
pub enum Light {
    Area(AreaLight),
}

/// A point sampled on a light, as seen from a reference point.
#[derive(Clone, Copy, Debug)]
pub struct LightSample {
    pub p: Vec3,
    /// Unit geometric normal at `p` (zero for lights without a surface).
    pub n: Vec3,
    /// Radiance arriving from `p` toward the reference point (before visibility).
    pub le: Color,
    /// Density in solid angle at the reference point, including the selection probability.
    pub pdf: f32,
    /// Unit direction from the reference point toward `p`.
    pub wi: Vec3,
    pub distance: f32,
}

impl Light {
    /// Total emitted power (W, per channel), the weight for light selection.
    pub fn power(&self, geometry: &Geometry) -> Color {
        match self {
            Light::Area(l) => l.power(geometry),
        }
    }
}

/// All lights of a scene with a power-proportional selection distribution.
#[derive(Clone, Debug, Default)]
pub struct LightSet {
    pub lights: Vec<Light>,
    selection: Distribution1D,
}

impl LightSet {
    pub fn new(lights: Vec<Light>, geometry: &Geometry) -> Self {
        let weights: Vec<f32> = lights.iter().map(|l| luminance(l.power(geometry)).max(0.0)).collect();
        LightSet { selection: Distribution1D::new(&weights), lights }
    }

    pub fn is_empty(&self) -> bool {
        self.selection.is_empty()
    }

    pub fn selection_pmf(&self, light: usize) -> f32 {
        self.selection.pmf(light)
    }

    /// Picks a light by power and samples a point on it as seen from `p`.
    pub fn sample(&self, geometry: &Geometry, p: Vec3, u_select: f32, u: Vec2) -> Option<LightSample> {
        let (index, pmf, _) = self.selection.sample(u_select)?;
        let mut s = match &self.lights[index] {
            Light::Area(l) => l.sample(geometry, p, u)?,
        };
        s.pdf *= pmf;
        (s.pdf > 0.0).then_some(s)
    }

    /// Solid-angle density with which `sample` would produce the point `p_light` (normal
    /// `n_light`) on light `light` from `p`.
    pub fn pdf(&self, geometry: &Geometry, light: usize, p: Vec3, p_light: Vec3, n_light: Vec3) -> f32 {
        let pmf = self.selection.pmf(light);
        if pmf == 0.0 {
            return 0.0;
        }
        match &self.lights[light] {
            Light::Area(l) => pmf * l.pdf(geometry, p, p_light, n_light),
        }
    }
}
