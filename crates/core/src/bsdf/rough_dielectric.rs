//! Rough dielectric interface: microfacet reflection and refraction (Walter et al. 2007,
//! eqs. 20–21) as Mitsuba 3's `roughdielectric` evaluates and samples them: a microfacet
//! normal from the (visible) distribution, then reflection or refraction about it chosen
//! by F(wo·m). Refraction carries Mitsuba's radiance scaling by 1/η², which cancels the η²
//! of Walter's eq. 21. Two-sided: from the back the ray is inside.
//! With `sample_visible = false` the roughness used for sampling is scaled by
//! 1.2 − 0.2 √|cos θo| (Walter's trick), as Mitsuba does.
//!
//! | parameter | default | meaning |
//! |---|---|---|
//! | `int_ior`, `ext_ior` | `bk7`, `air` | IORs, numbers or names |
//! | `distribution` | `beckmann` | `beckmann` or `ggx` |
//! | `alpha` / `alpha_u`, `alpha_v` | 0.1 | roughness (texturable) |
//! | `sample_visible` | true | sample visible normals |
//! | `specular_reflectance`, `specular_transmittance` | 1 | factors (texturable) |
//!
//! Scene snippet:
//! `<bsdf type="roughdielectric"><string name="distribution" value="ggx"/><float name="alpha" value="0.2"/></bsdf>`

use glam::{Vec2, Vec3};

use super::fresnel::{fresnel_dielectric, reflect_about, refract_about};
use super::microfacet::Microfacet;
use super::BsdfSample;
use crate::Color;

#[derive(Clone, Debug)]
pub struct RoughDielectric {
    pub distribution: Microfacet,
    /// int_ior / ext_ior.
    pub eta: f32,
    pub specular_reflectance: Color,
    pub specular_transmittance: Color,
}

impl RoughDielectric {
    /// The distribution used to sample from `wo` (Walter's roughness scaling without
    /// visible-normal sampling).
    #[inline]
    fn sampling_distribution(&self, cos_theta_o: f32) -> Microfacet {
        if self.distribution.sample_visible {
            self.distribution
        } else {
            self.distribution.scaled(1.2 - 0.2 * cos_theta_o.abs().sqrt())
        }
    }

    /// The generalised half vector of (wo, wi), on the macro-surface's upper side, and
    /// whether the pair is a reflection.
    #[inline]
    fn half_vector(&self, wo: Vec3, wi: Vec3) -> Option<(Vec3, bool, f32)> {
        let reflect = wo.z * wi.z > 0.0;
        let eta = if wo.z > 0.0 { self.eta } else { 1.0 / self.eta };
        let m = (wo + wi * if reflect { 1.0 } else { eta }).normalize();
        if !m.is_finite() {
            return None;
        }
        let m = if m.z < 0.0 { -m } else { m };
        Some((m, reflect, eta))
    }

    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Color {
        if wo.z == 0.0 || wi.z == 0.0 {
            return Color::ZERO;
        }
        let Some((m, reflect, eta)) = self.half_vector(wo, wi) else {
            return Color::ZERO;
        };
        let d = self.distribution.d(m);
        let g = self.distribution.g(wo, wi, m);
        if d == 0.0 || g == 0.0 {
            return Color::ZERO;
        }
        let fr = fresnel_dielectric(wo.dot(m), self.eta).r;
        let (cos_o, cos_i) = (wo.z.abs(), wi.z.abs());
        if reflect {
            self.specular_reflectance * (fr * d * g / (4.0 * cos_o * cos_i))
        } else {
            let (om, im) = (wo.dot(m), wi.dot(m));
            let denom = om + eta * im;
            let v = ((1.0 - fr) * d * g * om * im / (cos_o * cos_i * denom * denom)).abs();
            self.specular_transmittance * v
        }
    }

    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        if wo.z == 0.0 || wi.z == 0.0 {
            return 0.0;
        }
        let Some((m, reflect, eta)) = self.half_vector(wo, wi) else {
            return 0.0;
        };
        let (om, im) = (wo.dot(m), wi.dot(m));
        if om * wo.z <= 0.0 || im * wi.z <= 0.0 {
            return 0.0;
        }
        let dwh_dwi = if reflect {
            1.0 / (4.0 * im)
        } else {
            let denom = om + eta * im;
            eta * eta * im / (denom * denom)
        };
        let wo_up = if wo.z < 0.0 { -wo } else { wo };
        let prob = self.sampling_distribution(wo.z).pdf(wo_up, m);
        let fr = fresnel_dielectric(om, self.eta).r;
        let p = prob * if reflect { fr } else { 1.0 - fr } * dwh_dwi.abs();
        if p.is_finite() {
            p
        } else {
            0.0
        }
    }

    #[inline]
    pub fn sample(&self, wo: Vec3, u1: f32, u2: Vec2) -> Option<BsdfSample> {
        if wo.z == 0.0 {
            return None;
        }
        let wo_up = if wo.z < 0.0 { -wo } else { wo };
        let (m, pdf_m) = self.sampling_distribution(wo.z).sample(wo_up, u2);
        if pdf_m <= 0.0 {
            return None;
        }
        let fr = fresnel_dielectric(wo.dot(m), self.eta);
        let wi =
            if u1 <= fr.r { reflect_about(wo, m) } else { refract_about(wo, m, fr.cos_theta_t, fr.eta_ti) };
        if !wi.is_finite() || wi.z == 0.0 {
            return None;
        }
        // A reflection must stay on wo's side and a refraction cross; otherwise the sample
        // is void (Mitsuba gives it zero weight through G1).
        if (u1 <= fr.r) != (wo.z * wi.z > 0.0) {
            return None;
        }
        let pdf = self.pdf(wo, wi);
        let f = self.eval(wo, wi);
        if pdf <= 0.0 || f == Color::ZERO {
            return None;
        }
        Some(BsdfSample { wi, f, pdf, is_delta: false })
    }

    pub fn albedo(&self) -> Color {
        self.specular_transmittance
    }
}
