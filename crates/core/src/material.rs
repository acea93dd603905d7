//! Materials: what a scene assigns to a surface, with parameters that may vary over it
//! (textures). `Material::at` resolves the textures at a surface point into the plain
//! `Bsdf` the integrators evaluate.

use glam::Vec2;

use crate::bsdf::{Bsdf, Diffuse, SurfaceBsdf};
use crate::texture::Texture;
use crate::Color;

#[derive(Clone, Debug)]
pub enum MaterialModel {
    /// Lambertian; `reflectance` is the albedo (Mitsuba `diffuse`).
    Diffuse { reflectance: Texture },
}

#[derive(Clone, Debug)]
pub struct Material {
    pub model: MaterialModel,
    /// Scatters on both sides (Mitsuba `twosided`); otherwise black from the back.
    pub two_sided: bool,
}

impl Material {
    /// A one-sided Lambertian material of constant albedo.
    pub fn diffuse(reflectance: Color) -> Self {
        Material {
            model: MaterialModel::Diffuse { reflectance: Texture::Constant(reflectance) },
            two_sided: false,
        }
    }

    /// The BSDF at texture coordinates `uv`.
    #[inline]
    pub fn at(&self, uv: Vec2) -> SurfaceBsdf {
        let bsdf = match &self.model {
            MaterialModel::Diffuse { reflectance } => {
                Bsdf::Diffuse(Diffuse { reflectance: reflectance.eval(uv) })
            }
        };
        SurfaceBsdf { bsdf, two_sided: self.two_sided }
    }
}
