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
pub mod sphere;
pub mod spot;
pub mod sunsky;
pub mod sunsky_model;

use glam::{Vec2, Vec3};

pub use area::AreaLight;
pub use constant::ConstantLight;
pub use directional::DirectionalLight;
pub use envmap::EnvmapLight;
pub use point::PointLight;
pub use sphere::SphereLight;
pub use spot::SpotLight;
pub use sunsky::{SunSkyLight, SunSkyParams};

use crate::geometry::Geometry;
use crate::math::luminance;
use crate::sampling::Distribution1D;
use crate::Color;

#[derive(Clone, Debug)]
pub enum Light {
    Area(AreaLight),
    /// An emitting sphere shape, sampled by its cone (its triangles are traced).
    Sphere(SphereLight),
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
            Light::Sphere(l) => l.power(),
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

/// Share of light selection spread evenly over emitters (the rest follows power).
pub const UNIFORM_EMITTER_SHARE: f64 = 0.5;

/// All lights of a scene with their selection distribution (by power, mixed with a
/// uniform choice of emitter; see `with_emitters`).
#[derive(Clone, Debug, Default)]
pub struct LightSet {
    pub lights: Vec<Light>,
    /// Indices of lights an escaping ray can see (constant, envmap).
    pub environment: Vec<usize>,
    selection: Distribution1D,
    scene_radius: f32,
}

impl LightSet {
    /// Every light is its own emitter (see `with_emitters`).
    pub fn new(lights: Vec<Light>, geometry: &Geometry) -> Self {
        let emitters = (0..lights.len() as u32).collect();
        Self::with_emitters(lights, emitters, geometry)
    }

    /// `emitter_of[i]` names the emitter light `i` belongs to (all triangles of one
    /// emitting shape share one). Selection is a defensive mixture: with probability
    /// 1 − `UNIFORM_EMITTER_SHARE` in proportion to power, otherwise a uniformly chosen
    /// emitter and, within it, its lights in proportion to power. Pure power selection
    /// starves weak lights close to the shading point (Veach's MIS scene: one distant
    /// light has 200x the power of four near ones); the mixture bounds that loss at 2x for
    /// the power-dominated case while every emitter keeps a fair share.
    pub fn with_emitters(lights: Vec<Light>, emitter_of: Vec<u32>, geometry: &Geometry) -> Self {
        assert_eq!(lights.len(), emitter_of.len(), "one emitter id per light");
        let (lo, hi) = geometry.bounds();
        let scene_radius = if lo.is_finite() && hi.is_finite() { 0.5 * (hi - lo).length() } else { 1.0 };
        let power: Vec<f64> =
            lights.iter().map(|l| luminance(l.power(geometry, scene_radius)).max(0.0) as f64).collect();
        let total: f64 = power.iter().sum();
        let emitters = emitter_of.iter().copied().max().map_or(0, |m| m as usize + 1);
        let mut emitter_power = vec![0.0f64; emitters];
        for (i, &e) in emitter_of.iter().enumerate() {
            emitter_power[e as usize] += power[i];
        }
        let lit_emitters = emitter_power.iter().filter(|&&p| p > 0.0).count().max(1) as f64;
        let weights: Vec<f32> = if total > 0.0 {
            power
                .iter()
                .zip(&emitter_of)
                .map(|(&p, &e)| {
                    let within =
                        if emitter_power[e as usize] > 0.0 { p / emitter_power[e as usize] } else { 0.0 };
                    ((1.0 - UNIFORM_EMITTER_SHARE) * p / total
                        + UNIFORM_EMITTER_SHARE * within / lit_emitters) as f32
                })
                .collect()
        } else {
            vec![0.0; lights.len()]
        };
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

    /// Picks a light with the selection distribution: (index, probability). Photon
    /// emission uses it.
    pub fn select(&self, u: f32) -> Option<(usize, f32)> {
        self.selection.sample(u).map(|(index, pmf, _)| (index, pmf))
    }

    pub fn scene_radius(&self) -> f32 {
        self.scene_radius
    }

    /// Picks a light by power and samples it as seen from `p`.
    pub fn sample(&self, geometry: &Geometry, p: Vec3, u_select: f32, u: Vec2) -> Option<LightSample> {
        let (index, pmf, _) = self.selection.sample(u_select)?;
        let mut s = match &self.lights[index] {
            Light::Area(l) => l.sample(geometry, p, u)?,
            Light::Sphere(l) => l.sample(p, u)?,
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
            Light::Sphere(l) if pmf > 0.0 => pmf * l.pdf(p),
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weak_emitters_keep_a_fair_share_of_samples() {
        // Two point lights (two emitters), one 200x stronger.
        let lights = vec![
            Light::Point(PointLight { position: Vec3::ZERO, intensity: Color::splat(200.0) }),
            Light::Point(PointLight { position: Vec3::X, intensity: Color::splat(1.0) }),
        ];
        let set = LightSet::new(lights, &Geometry::default());
        let (strong, weak) = (set.selection_pmf(0), set.selection_pmf(1));
        assert!((strong + weak - 1.0).abs() < 1e-6);
        let expected_weak = (1.0 - UNIFORM_EMITTER_SHARE) / 201.0 + UNIFORM_EMITTER_SHARE / 2.0;
        assert!((weak as f64 - expected_weak).abs() < 1e-6, "{weak}");
    }

    #[test]
    fn lights_of_one_emitter_split_its_share_by_power() {
        let lights = vec![
            Light::Point(PointLight { position: Vec3::ZERO, intensity: Color::splat(3.0) }),
            Light::Point(PointLight { position: Vec3::X, intensity: Color::splat(1.0) }),
        ];
        let set = LightSet::with_emitters(lights, vec![0, 0], &Geometry::default());
        assert!((set.selection_pmf(0) - 0.75).abs() < 1e-6);
    }
}
