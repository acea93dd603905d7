//! Smooth plastic: a diffuse base under a smooth dielectric coating (Mitsuba 3 `plastic`).
//! A Dirac specular reflection of weight F(cos θo) on top, and a diffuse lobe that crossed
//! the coating twice,
//! f_d = ρ' (1 − F(cos θo)) (1 − F(cos θi)) / (π η²), with ρ' = ρ / (1 − Fdr_int) or, for
//! `nonlinear`, ρ / (1 − ρ Fdr_int) (internal reflections at the coating, Fdr the diffuse
//! Fresnel reflectance seen from inside). Lobes are chosen with probabilities proportional
//! to F·w and (1 − F)(1 − w), w = s̄ / (d̄ + s̄) from the mean reflectances, as Mitsuba does.
//! One-sided.
//!
//! | parameter | default | meaning |
//! |---|---|---|
//! | `diffuse_reflectance` | 0.5 | ρ of the base (texturable) |
//! | `specular_reflectance` | 1 | factor on the coating's reflection (texturable) |
//! | `int_ior` | 1.49 (`polypropylene`) | coating IOR, number or name |
//! | `ext_ior` | 1.000277 (`air`) | outside IOR |
//! | `nonlinear` | false | account for internal scattering's colour shift (ρ / (1 − ρ Fdr)) |
//!
//! Scene snippet:
//! `<bsdf type="plastic"><rgb name="diffuse_reflectance" value="0.9, 0.3, 0.3"/><float name="int_ior" value="1.9"/></bsdf>`

use std::f32::consts::FRAC_1_PI;

use glam::{Vec2, Vec3};

use super::fresnel::{fresnel_dielectric, fresnel_diffuse_reflectance, reflect};
use super::BsdfSample;
use crate::sampling::warp::{cosine_hemisphere_pdf, square_to_cosine_hemisphere};
use crate::Color;

/// The per-material constants of a plastic coating.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coating {
    /// int_ior / ext_ior.
    pub eta: f32,
    pub inv_eta_2: f32,
    /// Internal (diffuse) reflectance of the coating: Fdr(1/η) for `plastic`, the rough
    /// interface's hemispherical average for `roughplastic`.
    pub internal_reflectance: f32,
    pub nonlinear: bool,
    /// w = s̄ / (d̄ + s̄).
    pub specular_sampling_weight: f32,
}

impl Coating {
    /// A smooth coating; `diffuse_mean`, `specular_mean` are the mean reflectances.
    pub fn smooth(eta: f32, nonlinear: bool, diffuse_mean: f32, specular_mean: f32) -> Self {
        Coating {
            eta,
            inv_eta_2: 1.0 / (eta * eta),
            internal_reflectance: fresnel_diffuse_reflectance(1.0 / eta),
            nonlinear,
            specular_sampling_weight: sampling_weight(diffuse_mean, specular_mean),
        }
    }

    /// ρ' = ρ / (1 − Fdr) or ρ / (1 − ρ Fdr).
    #[inline]
    pub fn base(&self, rho: Color) -> Color {
        let ri = self.internal_reflectance;
        if self.nonlinear {
            rho / (Color::ONE - rho * ri)
        } else {
            rho / (1.0 - ri)
        }
    }
}

pub(crate) fn sampling_weight(diffuse_mean: f32, specular_mean: f32) -> f32 {
    let w = specular_mean / (diffuse_mean + specular_mean);
    if w.is_finite() {
        w
    } else {
        0.5
    }
}

#[derive(Clone, Debug)]
pub struct Plastic {
    pub diffuse_reflectance: Color,
    pub specular_reflectance: Color,
    pub coating: Coating,
}

impl Plastic {
    /// Probability of sampling the specular lobe given F(cos θo).
    #[inline]
    fn prob_specular(&self, f_o: f32) -> f32 {
        let w = self.coating.specular_sampling_weight;
        let ps = f_o * w;
        let pd = (1.0 - f_o) * (1.0 - w);
        let p = ps / (ps + pd);
        if p.is_finite() {
            p
        } else {
            0.0
        }
    }

    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Color {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return Color::ZERO;
        }
        let c = &self.coating;
        let f_o = fresnel_dielectric(wo.z, c.eta).r;
        let f_i = fresnel_dielectric(wi.z, c.eta).r;
        c.base(self.diffuse_reflectance) * (FRAC_1_PI * c.inv_eta_2 * (1.0 - f_o) * (1.0 - f_i))
    }

    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return 0.0;
        }
        let f_o = fresnel_dielectric(wo.z, self.coating.eta).r;
        (1.0 - self.prob_specular(f_o)) * cosine_hemisphere_pdf(wi.z)
    }

    #[inline]
    pub fn sample(&self, wo: Vec3, u1: f32, u2: Vec2) -> Option<BsdfSample> {
        if wo.z <= 0.0 {
            return None;
        }
        let f_o = fresnel_dielectric(wo.z, self.coating.eta).r;
        let ps = self.prob_specular(f_o);
        if u1 < ps {
            let wi = reflect(wo);
            let f = self.specular_reflectance * (f_o / wi.z);
            return Some(BsdfSample { wi, f, pdf: ps, is_delta: true });
        }
        let wi = square_to_cosine_hemisphere(u2);
        let pdf = (1.0 - ps) * cosine_hemisphere_pdf(wi.z);
        if pdf <= 0.0 {
            return None;
        }
        Some(BsdfSample { wi, f: self.eval(wo, wi), pdf, is_delta: false })
    }

    pub fn albedo(&self) -> Color {
        self.diffuse_reflectance
    }
}
