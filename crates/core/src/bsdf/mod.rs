//! Surface scattering. BSDFs are a closed set (an enum, one `match` per method) evaluated in
//! the local shading frame of the surface, +z along the shading normal on the front side
//! (the winding order's side), as in Mitsuba: a BSDF sees from `wo.z < 0` that the ray
//! arrived from the back.
//!
//! Convention: `eval` returns f(wo, wi) without the cosine; `sample` returns the sampled
//! direction, f and its solid-angle pdf. Every parameter here is a plain value: textures
//! are resolved first (`material::Material::at`), and `SurfaceBsdf` adds sidedness: a
//! one-sided reflector (Mitsuba's default) is black seen from the back; a two-sided one
//! (`twosided`) mirrors both directions to the front before asking its BSDF. Dielectrics
//! (`Dielectric`, `ThinDielectric`, `RoughDielectric`) handle both sides themselves.
//!
//! | variant | Mitsuba plugin | file |
//! |---|---|---|
//! | `Diffuse` | `diffuse` | [`diffuse`] |
//! | `Conductor` | `conductor` | [`conductor`] |
//! | `RoughConductor` | `roughconductor` | [`rough_conductor`] |
//! | `Dielectric` | `dielectric` | [`dielectric`] |
//! | `ThinDielectric` | `thindielectric` | [`thin_dielectric`] |
//! | `RoughDielectric` | `roughdielectric` | [`rough_dielectric`] |
//! | `Plastic` | `plastic` | [`plastic`] |
//! | `RoughPlastic` | `roughplastic` | [`rough_plastic`] |
//!
//! Shared pieces: [`fresnel`] (dielectric and conductor Fresnel terms) and [`microfacet`]
//! (Beckmann and GGX distributions).

/// Rough conductors and dielectrics smoother than this are near-mirrors
/// ([`Bsdf::is_near_mirror`]): through a lobe of α = 0.001 one photon in the lobe weighs
/// about 10⁵ times the rest, so no photon estimate is read through them.
pub const NEAR_MIRROR_ALPHA: f32 = 0.1;

pub mod conductor;
pub mod dielectric;
pub mod diffuse;
pub mod fresnel;
pub mod microfacet;
pub mod plastic;
pub mod rough_conductor;
pub mod rough_dielectric;
pub mod rough_plastic;
pub mod thin_dielectric;

use glam::{Vec2, Vec3};

pub use conductor::Conductor;
pub use dielectric::Dielectric;
pub use diffuse::Diffuse;
pub use microfacet::{Microfacet, MicrofacetKind};
pub use plastic::{Coating, Plastic};
pub use rough_conductor::RoughConductor;
pub use rough_dielectric::RoughDielectric;
pub use rough_plastic::{RoughCoating, RoughPlastic};
pub use thin_dielectric::ThinDielectric;

use crate::Color;

#[derive(Clone, Debug)]
pub enum Bsdf {
    Diffuse(Diffuse),
    Conductor(Conductor),
    RoughConductor(RoughConductor),
    Dielectric(Dielectric),
    ThinDielectric(ThinDielectric),
    RoughDielectric(RoughDielectric),
    Plastic(Plastic),
    RoughPlastic(RoughPlastic),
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
    /// f(wo, wi) of the non-delta components, without the cosine.
    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Color {
        match self {
            Bsdf::Diffuse(b) => b.eval(wo, wi),
            Bsdf::Conductor(b) => b.eval(wo, wi),
            Bsdf::RoughConductor(b) => b.eval(wo, wi),
            Bsdf::Dielectric(_) | Bsdf::ThinDielectric(_) => Color::ZERO,
            Bsdf::RoughDielectric(b) => b.eval(wo, wi),
            Bsdf::Plastic(b) => b.eval(wo, wi),
            Bsdf::RoughPlastic(b) => b.eval(wo, wi),
        }
    }

    /// Solid-angle density with which `sample` returns `wi` through its non-delta components.
    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        match self {
            Bsdf::Diffuse(b) => b.pdf(wo, wi),
            Bsdf::Conductor(b) => b.pdf(wo, wi),
            Bsdf::RoughConductor(b) => b.pdf(wo, wi),
            Bsdf::Dielectric(_) | Bsdf::ThinDielectric(_) => 0.0,
            Bsdf::RoughDielectric(b) => b.pdf(wo, wi),
            Bsdf::Plastic(b) => b.pdf(wo, wi),
            Bsdf::RoughPlastic(b) => b.pdf(wo, wi),
        }
    }

    /// Samples `wi`: `u1` chooses among lobes, `u2` the direction (Mitsuba's `sample1`,
    /// `sample2`).
    #[inline]
    pub fn sample(&self, wo: Vec3, u1: f32, u2: Vec2) -> Option<BsdfSample> {
        match self {
            Bsdf::Diffuse(b) => b.sample(wo, u2),
            Bsdf::Conductor(b) => b.sample(wo, u1, u2),
            Bsdf::RoughConductor(b) => b.sample(wo, u1, u2),
            Bsdf::Dielectric(b) => b.sample(wo, u1, u2),
            Bsdf::ThinDielectric(b) => b.sample(wo, u1, u2),
            Bsdf::RoughDielectric(b) => b.sample(wo, u1, u2),
            Bsdf::Plastic(b) => b.sample(wo, u1, u2),
            Bsdf::RoughPlastic(b) => b.sample(wo, u1, u2),
        }
    }

    /// Directional-hemispherical reflectance estimate, used for the albedo AOV.
    pub fn albedo(&self) -> Color {
        match self {
            Bsdf::Diffuse(b) => b.reflectance,
            Bsdf::Conductor(b) => b.albedo(),
            Bsdf::RoughConductor(b) => b.albedo(),
            Bsdf::Dielectric(b) => b.albedo(),
            Bsdf::ThinDielectric(b) => b.albedo(),
            Bsdf::RoughDielectric(b) => b.albedo(),
            Bsdf::Plastic(b) => b.albedo(),
            Bsdf::RoughPlastic(b) => b.albedo(),
        }
    }

    /// Whether the BSDF has a non-delta component that light sampling can serve.
    pub fn has_smooth_component(&self) -> bool {
        match self {
            Bsdf::Diffuse(_) | Bsdf::RoughConductor(_) | Bsdf::RoughDielectric(_) => true,
            Bsdf::Plastic(_) | Bsdf::RoughPlastic(_) => true,
            Bsdf::Conductor(_) | Bsdf::Dielectric(_) | Bsdf::ThinDielectric(_) => false,
        }
    }

    /// Whether the BSDF is a rough conductor or dielectric whose roughness is below
    /// `alpha` along either axis: a glossy lobe so narrow (f up to about 1/(π α²)) that an
    /// estimate summing f over a few photons is mostly fireflies.
    pub fn sharper_than(&self, alpha: f32) -> bool {
        match self {
            Bsdf::RoughConductor(b) => b.distribution.alpha_u.min(b.distribution.alpha_v) < alpha,
            Bsdf::RoughDielectric(b) => b.distribution.alpha_u.min(b.distribution.alpha_v) < alpha,
            _ => false,
        }
    }

    /// A near-mirror: [`Self::sharper_than`] `NEAR_MIRROR_ALPHA`. Gathers trace it like a
    /// delta surface and the near field leaves it out, as it does delta surfaces.
    pub fn is_near_mirror(&self) -> bool {
        self.sharper_than(NEAR_MIRROR_ALPHA)
    }

    /// Whether the BSDF transmits light to the other side (then `twosided` is refused).
    pub fn transmits(&self) -> bool {
        matches!(self, Bsdf::Dielectric(_) | Bsdf::ThinDielectric(_) | Bsdf::RoughDielectric(_))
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
    pub fn sample(&self, wo: Vec3, u1: f32, u2: Vec2) -> Option<BsdfSample> {
        if self.mirrored(wo) {
            self.bsdf.sample(flip_z(wo), u1, u2).map(|s| BsdfSample { wi: flip_z(s.wi), ..s })
        } else {
            self.bsdf.sample(wo, u1, u2)
        }
    }
}
