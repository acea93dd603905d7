//! Rough conductor: Cook–Torrance microfacet reflection, f = F(wo·h) D(h) G(wo, wi, h) /
//! (4 cos θo cos θi), with the conductor Fresnel term per RGB channel (Mitsuba 3
//! `roughconductor`; Walter et al. 2007). Sampled through the distribution's (visible)
//! normals and mirrored about them. One-sided, like Mitsuba.
//!
//! | parameter | default | meaning |
//! |---|---|---|
//! | `distribution` | `beckmann` | `beckmann` or `ggx` |
//! | `alpha` / `alpha_u`, `alpha_v` | 0.1 | roughness (texturable) |
//! | `sample_visible` | true | sample visible normals |
//! | `material`, `eta`, `k`, `ext_eta` | `none` | as for [`super::conductor`] |
//! | `specular_reflectance` | 1 | factor on the reflection (texturable) |
//!
//! Scene snippet:
//! `<bsdf type="roughconductor"><string name="material" value="Al"/><string name="distribution" value="ggx"/><float name="alpha" value="0.1"/></bsdf>`

use glam::{Vec2, Vec3};

use super::fresnel::{fresnel_conductor, reflect_about};
use super::microfacet::Microfacet;
use super::BsdfSample;
use crate::Color;

#[derive(Clone, Debug)]
pub struct RoughConductor {
    pub distribution: Microfacet,
    pub specular_reflectance: Color,
    pub eta: Vec3,
    pub k: Vec3,
}

impl RoughConductor {
    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Color {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return Color::ZERO;
        }
        let h = (wo + wi).normalize();
        let d = self.distribution.d(h);
        if d == 0.0 || !h.is_finite() {
            return Color::ZERO;
        }
        let g = self.distribution.g(wo, wi, h);
        let f = fresnel_conductor(wo.dot(h), self.eta, self.k);
        f * self.specular_reflectance * (d * g / (4.0 * wo.z * wi.z))
    }

    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return 0.0;
        }
        let h = (wo + wi).normalize();
        if !h.is_finite() || wo.dot(h) <= 0.0 || wi.dot(h) <= 0.0 {
            return 0.0;
        }
        if self.distribution.sample_visible {
            self.distribution.d(h) * self.distribution.smith_g1(wo, h) / (4.0 * wo.z)
        } else {
            self.distribution.pdf(wo, h) / (4.0 * wi.dot(h))
        }
    }

    #[inline]
    pub fn sample(&self, wo: Vec3, _u1: f32, u2: Vec2) -> Option<BsdfSample> {
        if wo.z <= 0.0 {
            return None;
        }
        let (m, pdf_m) = self.distribution.sample(wo, u2);
        if pdf_m <= 0.0 {
            return None;
        }
        let wi = reflect_about(wo, m);
        if wi.z <= 0.0 {
            return None;
        }
        let pdf = self.pdf(wo, wi);
        let f = self.eval(wo, wi);
        if pdf <= 0.0 || !pdf.is_finite() || f == Color::ZERO {
            return None;
        }
        Some(BsdfSample { wi, f, pdf, is_delta: false })
    }

    pub fn albedo(&self) -> Color {
        fresnel_conductor(1.0, self.eta, self.k) * self.specular_reflectance
    }
}
