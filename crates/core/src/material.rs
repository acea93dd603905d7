//! Materials: what a scene assigns to a surface, with parameters that may vary over it
//! (textures). `Material::at` resolves the textures at a surface point into the plain
//! `Bsdf` the integrators evaluate. Per-material constants that are costly to compute (a
//! rough coating's transmittance table) are computed once, when the material is made.
//!
//! `opacity` is Mitsuba's `mask`: the surface is present with probability α (the
//! luminance of the opacity texture, clamped to [0, 1]) and otherwise the ray passes
//! through; see `integrator::path`.

use std::sync::Arc;

use glam::{Vec2, Vec3};

use crate::bsdf::{
    Bsdf, Coating, Conductor, Dielectric, Diffuse, Microfacet, MicrofacetKind, Plastic, RoughCoating,
    RoughConductor, RoughDielectric, RoughPlastic, SurfaceBsdf, ThinDielectric,
};
use crate::texture::Texture;
use crate::Color;

/// A microfacet roughness whose α may be textured.
#[derive(Clone, Debug)]
pub struct Roughness {
    pub kind: MicrofacetKind,
    pub alpha_u: Texture,
    pub alpha_v: Texture,
    pub sample_visible: bool,
}

impl Roughness {
    #[inline]
    fn at(&self, uv: Vec2) -> Microfacet {
        Microfacet::new(self.kind, self.alpha_u.eval_1(uv), self.alpha_v.eval_1(uv), self.sample_visible)
    }
}

#[derive(Clone, Debug)]
pub enum MaterialModel {
    /// Lambertian; `reflectance` is the albedo (Mitsuba `diffuse`).
    Diffuse { reflectance: Texture },
    /// Smooth metal (Mitsuba `conductor`); `eta`, `k` relative to the outside.
    Conductor { specular_reflectance: Texture, eta: Vec3, k: Vec3 },
    /// Microfacet metal (Mitsuba `roughconductor`).
    RoughConductor { specular_reflectance: Texture, eta: Vec3, k: Vec3, roughness: Roughness },
    /// Smooth glass (Mitsuba `dielectric`); `eta` = int_ior / ext_ior.
    Dielectric { eta: f32, specular_reflectance: Texture, specular_transmittance: Texture },
    /// Thin sheet (Mitsuba `thindielectric`).
    ThinDielectric { eta: f32, specular_reflectance: Texture, specular_transmittance: Texture },
    /// Microfacet glass (Mitsuba `roughdielectric`).
    RoughDielectric {
        eta: f32,
        specular_reflectance: Texture,
        specular_transmittance: Texture,
        roughness: Roughness,
    },
    /// Smooth coated diffuse (Mitsuba `plastic`); make it with [`MaterialModel::plastic`].
    Plastic { diffuse_reflectance: Texture, specular_reflectance: Texture, coating: Coating },
    /// Rough coated diffuse (Mitsuba `roughplastic`); make it with [`MaterialModel::rough_plastic`].
    RoughPlastic { diffuse_reflectance: Texture, specular_reflectance: Texture, coating: Arc<RoughCoating> },
}

/// The scalar mean Mitsuba uses for sampling weights (mean of the channels).
fn scalar_mean(t: &Texture) -> f32 {
    let m = t.mean();
    (m.x + m.y + m.z) / 3.0
}

impl MaterialModel {
    /// Smooth plastic with its coating constants.
    pub fn plastic(
        diffuse_reflectance: Texture,
        specular_reflectance: Texture,
        eta: f32,
        nonlinear: bool,
    ) -> Self {
        let coating = Coating::smooth(
            eta,
            nonlinear,
            scalar_mean(&diffuse_reflectance),
            scalar_mean(&specular_reflectance),
        );
        MaterialModel::Plastic { diffuse_reflectance, specular_reflectance, coating }
    }

    /// Rough plastic; tabulates the coating (see `bsdf::rough_plastic`).
    pub fn rough_plastic(
        diffuse_reflectance: Texture,
        specular_reflectance: Texture,
        kind: MicrofacetKind,
        alpha: f32,
        sample_visible: bool,
        eta: f32,
        nonlinear: bool,
    ) -> Self {
        let coating = RoughCoating::new(
            kind,
            alpha,
            sample_visible,
            eta,
            nonlinear,
            scalar_mean(&diffuse_reflectance),
            scalar_mean(&specular_reflectance),
        );
        MaterialModel::RoughPlastic { diffuse_reflectance, specular_reflectance, coating: Arc::new(coating) }
    }

    /// Whether light passes to the other side (such materials cannot be `twosided`).
    pub fn transmits(&self) -> bool {
        matches!(
            self,
            MaterialModel::Dielectric { .. }
                | MaterialModel::ThinDielectric { .. }
                | MaterialModel::RoughDielectric { .. }
        )
    }
}

#[derive(Clone, Debug)]
pub struct Material {
    pub model: MaterialModel,
    /// Scatters on both sides (Mitsuba `twosided`); otherwise black from the back.
    pub two_sided: bool,
    /// Mitsuba `mask`: probability that the surface is there (luminance of the texture).
    pub opacity: Option<Texture>,
}

impl Material {
    /// Whether the material can scatter through a Dirac delta lobe (mirror, smooth glass,
    /// a smooth plastic coating): the only way caustic paths arise.
    pub fn has_delta_lobe(&self) -> bool {
        matches!(
            self.model,
            MaterialModel::Conductor { .. }
                | MaterialModel::Dielectric { .. }
                | MaterialModel::ThinDielectric { .. }
                | MaterialModel::Plastic { .. }
        )
    }

    pub fn new(model: MaterialModel, two_sided: bool) -> Self {
        Material { model, two_sided, opacity: None }
    }

    /// A one-sided Lambertian material of constant albedo.
    pub fn diffuse(reflectance: Color) -> Self {
        Material::new(MaterialModel::Diffuse { reflectance: Texture::Constant(reflectance) }, false)
    }

    /// Opacity α ∈ [0, 1] at `uv` (1 without a mask).
    #[inline]
    pub fn opacity_at(&self, uv: Vec2) -> f32 {
        match &self.opacity {
            None => 1.0,
            Some(t) => {
                let a = t.eval_1(uv);
                if a.is_nan() {
                    1.0
                } else {
                    a.clamp(0.0, 1.0)
                }
            }
        }
    }

    /// The BSDF at texture coordinates `uv`.
    #[inline]
    pub fn at(&self, uv: Vec2) -> SurfaceBsdf {
        let bsdf = match &self.model {
            MaterialModel::Diffuse { reflectance } => {
                Bsdf::Diffuse(Diffuse { reflectance: reflectance.eval(uv) })
            }
            MaterialModel::Conductor { specular_reflectance, eta, k } => Bsdf::Conductor(Conductor {
                specular_reflectance: specular_reflectance.eval(uv),
                eta: *eta,
                k: *k,
            }),
            MaterialModel::RoughConductor { specular_reflectance, eta, k, roughness } => {
                Bsdf::RoughConductor(RoughConductor {
                    distribution: roughness.at(uv),
                    specular_reflectance: specular_reflectance.eval(uv),
                    eta: *eta,
                    k: *k,
                })
            }
            MaterialModel::Dielectric { eta, specular_reflectance, specular_transmittance } => {
                Bsdf::Dielectric(Dielectric {
                    eta: *eta,
                    specular_reflectance: specular_reflectance.eval(uv),
                    specular_transmittance: specular_transmittance.eval(uv),
                })
            }
            MaterialModel::ThinDielectric { eta, specular_reflectance, specular_transmittance } => {
                Bsdf::ThinDielectric(ThinDielectric {
                    eta: *eta,
                    specular_reflectance: specular_reflectance.eval(uv),
                    specular_transmittance: specular_transmittance.eval(uv),
                })
            }
            MaterialModel::RoughDielectric {
                eta,
                specular_reflectance,
                specular_transmittance,
                roughness,
            } => Bsdf::RoughDielectric(RoughDielectric {
                distribution: roughness.at(uv),
                eta: *eta,
                specular_reflectance: specular_reflectance.eval(uv),
                specular_transmittance: specular_transmittance.eval(uv),
            }),
            MaterialModel::Plastic { diffuse_reflectance, specular_reflectance, coating } => {
                Bsdf::Plastic(Plastic {
                    diffuse_reflectance: diffuse_reflectance.eval(uv),
                    specular_reflectance: specular_reflectance.eval(uv),
                    coating: *coating,
                })
            }
            MaterialModel::RoughPlastic { diffuse_reflectance, specular_reflectance, coating } => {
                Bsdf::RoughPlastic(RoughPlastic {
                    diffuse_reflectance: diffuse_reflectance.eval(uv),
                    specular_reflectance: specular_reflectance.eval(uv),
                    coating: Arc::clone(coating),
                })
            }
        };
        // Transmissive BSDFs handle both sides themselves.
        SurfaceBsdf { bsdf, two_sided: self.two_sided && !self.model.transmits() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn textures_resolve_and_transmissive_materials_ignore_twosided() {
        let checks =
            Texture::Checkerboard { color0: Color::ZERO, color1: Color::ONE, to_uv: glam::Affine2::IDENTITY };
        let m = Material::new(MaterialModel::plastic(checks, Texture::Constant(Color::ONE), 1.5, true), true);
        let Bsdf::Plastic(p) = m.at(Vec2::new(0.75, 0.25)).bsdf else { panic!() };
        assert_eq!(p.diffuse_reflectance, Color::ONE);
        // Sampling weight from the means: s̄ / (d̄ + s̄) = 1 / 1.5.
        assert!((p.coating.specular_sampling_weight - 2.0 / 3.0).abs() < 1e-6);
        let glass = Material::new(
            MaterialModel::Dielectric {
                eta: 1.5,
                specular_reflectance: Texture::Constant(Color::ONE),
                specular_transmittance: Texture::Constant(Color::ONE),
            },
            true,
        );
        assert!(!glass.at(Vec2::ZERO).two_sided);
        let mut masked = Material::diffuse(Color::ONE);
        assert_eq!(masked.opacity_at(Vec2::ZERO), 1.0);
        masked.opacity = Some(Texture::Constant(Color::splat(1.7)));
        assert_eq!(masked.opacity_at(Vec2::ZERO), 1.0);
        masked.opacity = Some(Texture::Constant(Color::splat(0.25)));
        assert!((masked.opacity_at(Vec2::ZERO) - 0.25).abs() < 1e-6);
    }
}
