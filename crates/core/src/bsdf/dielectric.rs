//! Smooth dielectric interface (glass, water): Dirac reflection and refraction, chosen
//! with probability F and 1 − F by the dielectric Fresnel term (Mitsuba 3 `dielectric`).
//! Two-sided by nature: from the back (`wo.z` < 0) the ray is inside and sees 1/η.
//! Refracted radiance is scaled as in Mitsuba's radiance transport: by (η on the viewer's
//! side / η on the light's side)², so L/η² is conserved across the interface.
//!
//! | parameter | default | meaning |
//! |---|---|---|
//! | `int_ior` | 1.5046 (`bk7`) | interior IOR, a number or a name (`water`, `bk7`, `diamond`, ...) |
//! | `ext_ior` | 1.000277 (`air`) | exterior IOR |
//! | `specular_reflectance` | 1 | factor on reflection (texturable; not physical) |
//! | `specular_transmittance` | 1 | factor on transmission (texturable; not physical) |
//!
//! Scene snippet: `<bsdf type="dielectric"><string name="int_ior" value="water"/></bsdf>`

use glam::{Vec2, Vec3};

use super::fresnel::{fresnel_dielectric, reflect, refract};
use super::BsdfSample;
use crate::Color;

#[derive(Clone, Debug)]
pub struct Dielectric {
    /// int_ior / ext_ior.
    pub eta: f32,
    pub specular_reflectance: Color,
    pub specular_transmittance: Color,
}

impl Dielectric {
    #[inline]
    pub fn sample(&self, wo: Vec3, u1: f32, _u2: Vec2) -> Option<BsdfSample> {
        if wo.z == 0.0 {
            return None;
        }
        let fr = fresnel_dielectric(wo.z, self.eta);
        let reflect_chosen = (u1 <= fr.r && fr.r > 0.0) || fr.r >= 1.0;
        if reflect_chosen {
            let wi = reflect(wo);
            let f = self.specular_reflectance * (fr.r / wi.z.abs());
            Some(BsdfSample { wi, f, pdf: fr.r, is_delta: true })
        } else {
            let wi = refract(wo, fr.cos_theta_t, fr.eta_ti);
            let t = 1.0 - fr.r;
            if wi.z == 0.0 || t <= 0.0 {
                return None;
            }
            let f = self.specular_transmittance * (t * fr.eta_ti * fr.eta_ti / wi.z.abs());
            Some(BsdfSample { wi, f, pdf: t, is_delta: true })
        }
    }

    pub fn albedo(&self) -> Color {
        self.specular_transmittance
    }
}
