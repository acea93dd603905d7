//! Surface scattering. BSDFs are a closed set (an enum, one `match` per method) evaluated in
//! the local shading frame of the surface, +z along the shading normal on the front side
//! (the winding order's side), as in Mitsuba: a BSDF sees from `wo.z < 0` that the ray
//! arrived from the back.
//!
//! Convention: `eval` returns f(wo, wi) without the cosine; `sample` returns the sampled
//! direction, f and its solid-angle pdf. Every parameter here is a plain value: textures
//! are resolved first (`material::Material::at`), and `SurfaceBsdf` adds sidedness: a
//! one-sided reflector (Mitsuba's default) is black seen from the back; a two-sided one
//! (`twosided`) mirrors both directions to the front before asking its BSDF.

pub mod diffuse;

use glam::{Vec2, Vec3};

pub use diffuse::Diffuse;

use crate::Color;

#[derive(Clone, Debug)]
pub enum Bsdf {
    Diffuse(Diffuse),
}

#[derive(Clone, Copy, Debug)]
pub struct BsdfSample {
    pub wi: Vec3,
    pub f: Color,
    pub pdf: f32,
    /// A Dirac delta lobe: `f` and `pdf` are both relative to the delta, and light sampling
    /// cannot reach this direction.
    pub is_delta: bool,
}

impl Bsdf {
    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Color {
        match self {
            Bsdf::Diffuse(b) => b.eval(wo, wi),
        }
    }

    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        match self {
            Bsdf::Diffuse(b) => b.pdf(wo, wi),
        }
    }

    #[inline]
    pub fn sample(&self, wo: Vec3, u: Vec2) -> Option<BsdfSample> {
        match self {
            Bsdf::Diffuse(b) => b.sample(wo, u),
        }
    }

    /// Directional-hemispherical reflectance estimate, used for the albedo AOV.
    pub fn albedo(&self) -> Color {
        match self {
            Bsdf::Diffuse(b) => b.reflectance,
        }
    }

    /// Whether the BSDF has a non-delta component that light sampling can serve.
    pub fn has_smooth_component(&self) -> bool {
        match self {
            Bsdf::Diffuse(_) => true,
        }
    }
}

/// The BSDF at one surface point, with the sides it scatters on.
#[derive(Clone, Debug)]
pub struct SurfaceBsdf {
    pub bsdf: Bsdf,
    pub two_sided: bool,
}

#[inline]
fn flip_z(v: Vec3) -> Vec3 {
    Vec3::new(v.x, v.y, -v.z)
}

impl SurfaceBsdf {
    /// Whether a query from `wo` must be mirrored to the front (Mitsuba's `twosided`).
    #[inline]
    fn mirrored(&self, wo: Vec3) -> bool {
        self.two_sided && wo.z < 0.0
    }

    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Color {
        if self.mirrored(wo) {
            self.bsdf.eval(flip_z(wo), flip_z(wi))
        } else {
            self.bsdf.eval(wo, wi)
        }
    }

    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        if self.mirrored(wo) {
            self.bsdf.pdf(flip_z(wo), flip_z(wi))
        } else {
            self.bsdf.pdf(wo, wi)
        }
    }

    #[inline]
    pub fn sample(&self, wo: Vec3, u: Vec2) -> Option<BsdfSample> {
        if self.mirrored(wo) {
            self.bsdf.sample(flip_z(wo), u).map(|s| BsdfSample { wi: flip_z(s.wi), ..s })
        } else {
            self.bsdf.sample(wo, u)
        }
    }
}
