//! Thin dielectric sheet (a window pane): the two interfaces of a thin slab, with all
//! internal reflections summed, R' = R + T²R/(1 − R²) = 2R/(1 + R); transmission passes
//! straight through without refraction (Mitsuba 3 `thindielectric`). Both lobes are Dirac
//! deltas; two-sided.
//!
//! | parameter | default | meaning |
//! |---|---|---|
//! | `int_ior` | 1.5046 (`bk7`) | IOR of the sheet, number or name |
//! | `ext_ior` | 1.000277 (`air`) | IOR around it |
//! | `specular_reflectance` | 1 | factor on reflection (texturable) |
//! | `specular_transmittance` | 1 | factor on transmission (texturable) |
//!
//! Scene snippet: `<bsdf type="thindielectric"><float name="int_ior" value="1.5"/></bsdf>`

use glam::{Vec2, Vec3};

use super::fresnel::{fresnel_dielectric, reflect};
use super::BsdfSample;
use crate::Color;

#[derive(Clone, Debug)]
pub struct ThinDielectric {
    pub eta: f32,
    pub specular_reflectance: Color,
    pub specular_transmittance: Color,
}

impl ThinDielectric {
    /// Reflectance of the slab seen at `cos_theta`.
    #[inline]
    pub fn reflectance(&self, cos_theta: f32) -> f32 {
        let r = fresnel_dielectric(cos_theta.abs(), self.eta).r;
        r * 2.0 / (1.0 + r)
    }

    #[inline]
    pub fn sample(&self, wo: Vec3, u1: f32, _u2: Vec2) -> Option<BsdfSample> {
        if wo.z == 0.0 {
            return None;
        }
        let r = self.reflectance(wo.z);
        let t = 1.0 - r;
        if (u1 <= r && r > 0.0) || t <= 0.0 {
            let wi = reflect(wo);
            Some(BsdfSample { wi, f: self.specular_reflectance * (r / wi.z.abs()), pdf: r, is_delta: true })
        } else {
            let wi = -wo;
            Some(BsdfSample { wi, f: self.specular_transmittance * (t / wi.z.abs()), pdf: t, is_delta: true })
        }
    }

    pub fn albedo(&self) -> Color {
        self.specular_transmittance
    }
}
