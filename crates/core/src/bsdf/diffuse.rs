//! Lambertian reflection, f = ρ/π, sampled by the cosine-weighted hemisphere.
//!
//! | parameter | default | meaning |
//! |---|---|---|
//! | `reflectance` | 0.5 | albedo ρ in linear sRGB, each channel in [0, 1] |
//!
//! Scene snippet: `<bsdf type="diffuse"><rgb name="reflectance" value="0.2, 0.3, 0.4"/></bsdf>`

use std::f32::consts::FRAC_1_PI;

use glam::{Vec2, Vec3};

use super::BsdfSample;
use crate::sampling::warp::{cosine_hemisphere_pdf, square_to_cosine_hemisphere};
use crate::Color;

#[derive(Clone, Debug)]
pub struct Diffuse {
    pub reflectance: Color,
}

impl Diffuse {
    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Color {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return Color::ZERO;
        }
        self.reflectance * FRAC_1_PI
    }

    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return 0.0;
        }
        cosine_hemisphere_pdf(wi.z)
    }

    #[inline]
    pub fn sample(&self, wo: Vec3, u: Vec2) -> Option<BsdfSample> {
        if wo.z <= 0.0 {
            return None;
        }
        let wi = square_to_cosine_hemisphere(u);
        let pdf = cosine_hemisphere_pdf(wi.z);
        if pdf <= 0.0 {
            return None;
        }
        Some(BsdfSample { wi, f: self.reflectance * FRAC_1_PI, pdf, is_delta: false })
    }
}
