//! Rough plastic: a diffuse base under a rough dielectric coating (Mitsuba 3
//! `roughplastic`). The coating reflects by microfacets, f_s = F(wo·h) D G / (4 cos θo cos θi);
//! the base is seen through it,
//! f_d = ρ' T(cos θo) T(cos θi) / (π η²), with T(μ) the rough interface's directional
//! transmittance and ρ' = ρ / (1 − R_int) (or ρ / (1 − ρ R_int) with `nonlinear`), R_int
//! its internal hemispherical reflectance. As in Mitsuba, T is tabulated at 64 cosines
//! (linearly interpolated) and R_int = 2 mean(R(μ) μ) over the same cosines, both computed
//! by 2-D Gauss–Legendre quadrature over visible-normal samples (32² nodes for η > 1, 128²
//! otherwise), so the numbers match Mitsuba's. Lobes are chosen with probabilities
//! ∝ (1 − T(cos θo)) w and T(cos θo)(1 − w), w = s̄ / (d̄ + s̄). One-sided; isotropic only
//! (as Mitsuba).
//!
//! | parameter | default | meaning |
//! |---|---|---|
//! | `distribution` | `beckmann` | `beckmann` or `ggx` |
//! | `alpha` | 0.1 | roughness of the coating (a number) |
//! | `sample_visible` | true | sample visible normals |
//! | `diffuse_reflectance` | 0.5 | ρ (texturable) |
//! | `specular_reflectance` | 1 | factor on the coating's reflection (texturable) |
//! | `int_ior`, `ext_ior` | `polypropylene` (1.49), `air` | IORs |
//! | `nonlinear` | false | as for `plastic` |
//!
//! Scene snippet:
//! `<bsdf type="roughplastic"><string name="distribution" value="ggx"/><float name="alpha" value="0.1"/><rgb name="diffuse_reflectance" value="0.5"/></bsdf>`

use std::f32::consts::FRAC_1_PI;
use std::sync::Arc;

use glam::{Vec2, Vec3};
use rayon::prelude::*;

use super::fresnel::{fresnel_dielectric, reflect_about, refract_about};
use super::microfacet::{gauss_legendre, Microfacet, MicrofacetKind};
use super::plastic::{sampling_weight, Coating};
use super::BsdfSample;
use crate::sampling::warp::{cosine_hemisphere_pdf, square_to_cosine_hemisphere};
use crate::Color;

/// Cosines at which the coating's transmittance is tabulated (Mitsuba's
/// `MI_ROUGH_TRANSMITTANCE_RES`).
pub const TRANSMITTANCE_RES: usize = 64;

/// The per-material constants of a rough coating: shared by every shading point.
#[derive(Clone, Debug, PartialEq)]
pub struct RoughCoating {
    pub distribution: Microfacet,
    pub coating: Coating,
    /// T(μ) at μ = max(10⁻⁶, i / 63).
    pub external_transmittance: [f32; TRANSMITTANCE_RES],
}

impl RoughCoating {
    /// Tabulates the coating (a few ms for GGX, more for Beckmann; cache by parameters).
    pub fn new(
        kind: MicrofacetKind,
        alpha: f32,
        sample_visible: bool,
        eta: f32,
        nonlinear: bool,
        diffuse_mean: f32,
        specular_mean: f32,
    ) -> Self {
        // The tables always use visible-normal sampling, as Mitsuba's do.
        let table_distr = Microfacet::new(kind, alpha, alpha, true);
        let mus: Vec<f32> =
            (0..TRANSMITTANCE_RES).map(|i| (i as f32 / (TRANSMITTANCE_RES - 1) as f32).max(1e-6)).collect();
        let rows: Vec<(f32, f32)> = mus
            .par_iter()
            .map(|&mu| {
                let wi = Vec3::new((1.0 - mu * mu).max(0.0).sqrt(), 0.0, mu);
                let (t, _) = interface_albedo(&table_distr, wi, eta);
                let (_, r) = interface_albedo(&table_distr, wi, 1.0 / eta);
                (t, r * mu)
            })
            .collect();
        let mut external_transmittance = [0.0; TRANSMITTANCE_RES];
        for (k, (t, _)) in rows.iter().enumerate() {
            external_transmittance[k] = *t;
        }
        let internal_reflectance =
            2.0 * rows.iter().map(|r| r.1 as f64).sum::<f64>() as f32 / rows.len() as f32;
        RoughCoating {
            distribution: Microfacet::new(kind, alpha, alpha, sample_visible),
            coating: Coating {
                eta,
                inv_eta_2: 1.0 / (eta * eta),
                internal_reflectance,
                nonlinear,
                specular_sampling_weight: sampling_weight(diffuse_mean, specular_mean),
            },
            external_transmittance,
        }
    }

    /// `base`'s tables with other per-material settings (the tables depend only on the
    /// distribution, α and η, so materials that share those can share the work).
    pub fn new_like(
        base: &RoughCoating,
        sample_visible: bool,
        nonlinear: bool,
        diffuse_mean: f32,
        specular_mean: f32,
    ) -> Self {
        let mut c = base.clone();
        c.distribution.sample_visible = sample_visible;
        c.coating.nonlinear = nonlinear;
        c.coating.specular_sampling_weight = sampling_weight(diffuse_mean, specular_mean);
        c
    }

    /// T(μ), linearly interpolated as Mitsuba's `lerp_gather`.
    #[inline]
    pub fn transmittance(&self, mu: f32) -> f32 {
        let x = mu.clamp(0.0, 1.0) * (TRANSMITTANCE_RES - 1) as f32;
        let i = (x as usize).min(TRANSMITTANCE_RES - 2);
        let (a, b) = (self.external_transmittance[i], self.external_transmittance[i + 1]);
        a + (b - a) * (x - i as f32)
    }
}

/// Directional transmittance and reflectance of a rough interface of relative IOR `eta`
/// seen from `wi` (Mitsuba's `eval_transmittance` / `eval_reflectance`).
fn interface_albedo(distr: &Microfacet, wi: Vec3, eta: f32) -> (f32, f32) {
    let res = if eta > 1.0 { 32 } else { 128 };
    let gl = gauss_legendre(res);
    let (mut t, mut r) = (0.0f64, 0.0f64);
    for &(x, wx) in &gl {
        for &(y, wy) in &gl {
            let u = Vec2::new((x * 0.5 + 0.5) as f32, (y * 0.5 + 0.5) as f32);
            let (m, _) = distr.sample(wi, u);
            let fr = fresnel_dielectric(wi.dot(m), eta);
            let w = wx * wy * 0.25;
            let wt = refract_about(wi, m, fr.cos_theta_t, fr.eta_ti);
            if wt.z * wi.z < 0.0 {
                t += (distr.smith_g1(wt, m) * (1.0 - fr.r)) as f64 * w;
            }
            let wr = reflect_about(wi, m);
            if wr.z > 0.0 && wi.z > 0.0 {
                r += (distr.smith_g1(wr, m) * fr.r) as f64 * w;
            }
        }
    }
    (t as f32, r as f32)
}

#[derive(Clone, Debug)]
pub struct RoughPlastic {
    pub diffuse_reflectance: Color,
    pub specular_reflectance: Color,
    pub coating: Arc<RoughCoating>,
}

impl RoughPlastic {
    #[inline]
    fn prob_specular(&self, t_o: f32) -> f32 {
        let w = self.coating.coating.specular_sampling_weight;
        let ps = (1.0 - t_o) * w;
        let pd = t_o * (1.0 - w);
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
        let rc = &*self.coating;
        let c = &rc.coating;
        let h = (wo + wi).normalize();
        let d = rc.distribution.d(h);
        let spec = if d > 0.0 {
            let fr = fresnel_dielectric(wo.dot(h), c.eta).r;
            let g = rc.distribution.g(wo, wi, h);
            self.specular_reflectance * (fr * d * g / (4.0 * wo.z * wi.z))
        } else {
            Color::ZERO
        };
        let t_o = rc.transmittance(wo.z);
        let t_i = rc.transmittance(wi.z);
        spec + c.base(self.diffuse_reflectance) * (FRAC_1_PI * c.inv_eta_2 * t_o * t_i)
    }

    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return 0.0;
        }
        let rc = &*self.coating;
        let ps = self.prob_specular(rc.transmittance(wo.z));
        let h = (wo + wi).normalize();
        let spec = if rc.distribution.sample_visible {
            rc.distribution.d(h) * rc.distribution.smith_g1(wo, h) / (4.0 * wo.z)
        } else {
            rc.distribution.pdf(wo, h) / (4.0 * wi.dot(h))
        };
        let p = ps * spec + (1.0 - ps) * cosine_hemisphere_pdf(wi.z);
        if p.is_finite() {
            p
        } else {
            0.0
        }
    }

    #[inline]
    pub fn sample(&self, wo: Vec3, u1: f32, u2: Vec2) -> Option<BsdfSample> {
        if wo.z <= 0.0 {
            return None;
        }
        let rc = &*self.coating;
        let ps = self.prob_specular(rc.transmittance(wo.z));
        let wi = if u1 < ps {
            let (m, pdf_m) = rc.distribution.sample(wo, u2);
            if pdf_m <= 0.0 {
                return None;
            }
            reflect_about(wo, m)
        } else {
            square_to_cosine_hemisphere(u2)
        };
        if wi.z <= 0.0 {
            return None;
        }
        let pdf = self.pdf(wo, wi);
        if pdf <= 0.0 {
            return None;
        }
        Some(BsdfSample { wi, f: self.eval(wo, wi), pdf, is_delta: false })
    }

    pub fn albedo(&self) -> Color {
        self.diffuse_reflectance
    }
}
