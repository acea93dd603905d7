//! Microfacet normal distributions shared by the rough BSDFs: Beckmann and GGX
//! (Trowbridge–Reitz), isotropic or anisotropic (`alpha_u` along the shading frame's x,
//! `alpha_v` along y), with Smith's separable shadowing-masking G = G1(wo) G1(wi).
//!
//! Formulas follow Mitsuba 3 (`include/mitsuba/render/microfacet.h`) so that rough BSDFs
//! give Mitsuba's numbers:
//! - D: Walter et al. 2007, eq. 25 (Beckmann) and 33 (GGX), with the anisotropic forms.
//! - G1: GGX exact, 2 / (1 + √(1 + α² tan² θ)); Beckmann by Walter et al.'s rational
//!   approximation (eq. 27), as Mitsuba and pbrt-v3 use it.
//! - Sampling (`sample_visible = true`, the default): the distribution of *visible* normals
//!   D_wi(m) = G1(wi, m) max(0, wi·m) D(m) / cos θi. GGX uses Heitz 2018 ("Sampling the GGX
//!   distribution of visible normals", JCGT 7(4)); Beckmann uses the slope-space method of
//!   Heitz & d'Eon 2014 with Jakob's numerical inversion, exactly as Mitsuba does
//!   (stretch → sample the 1-D visible slope distribution → rotate and unstretch).
//! - `sample_visible = false`: the full distribution D(m) cos θm, sampled analytically.
//!
//! | parameter | default | meaning |
//! |---|---|---|
//! | `distribution` | `beckmann` | `beckmann` or `ggx` |
//! | `alpha` | 0.1 | roughness (Beckmann: RMS slope; GGX: its α); clamped to ≥ 10⁻⁴ as Mitsuba |
//! | `alpha_u`, `alpha_v` | — | anisotropic roughness instead of `alpha` |
//! | `sample_visible` | true | sample visible normals |
//!
//! Scene snippet: `<string name="distribution" value="ggx"/><float name="alpha" value="0.2"/>`
//!
//! The shading frame's tangent comes from the normal alone (`math::Frame::from_normal`), not
//! from dp/du, so anisotropic highlights are oriented consistently but not along the
//! surface's texture direction as in Mitsuba.

use std::f64::consts::PI as PI64;

use glam::{Vec2, Vec3};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MicrofacetKind {
    Beckmann,
    Ggx,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Microfacet {
    pub kind: MicrofacetKind,
    pub alpha_u: f32,
    pub alpha_v: f32,
    pub sample_visible: bool,
}

impl Microfacet {
    /// A distribution with roughness clamped to at least 10⁻⁴ (Mitsuba's limit).
    pub fn new(kind: MicrofacetKind, alpha_u: f32, alpha_v: f32, sample_visible: bool) -> Self {
        let clamp = |a: f32| if a.is_finite() { a.max(1e-4) } else { 1e-4 };
        Microfacet { kind, alpha_u: clamp(alpha_u), alpha_v: clamp(alpha_v), sample_visible }
    }

    pub fn isotropic(kind: MicrofacetKind, alpha: f32) -> Self {
        Self::new(kind, alpha, alpha, true)
    }

    fn is_isotropic(&self) -> bool {
        self.alpha_u == self.alpha_v
    }

    /// Both roughnesses times `s` (Walter's trick for full-distribution sampling).
    pub fn scaled(&self, s: f32) -> Self {
        Microfacet { alpha_u: self.alpha_u * s, alpha_v: self.alpha_v * s, ..*self }
    }

    /// The normal distribution D(m) (per unit solid angle of m, projected: ∫ D cos θm = 1).
    #[inline]
    pub fn d(&self, m: Vec3) -> f32 {
        let (au, av) = (self.alpha_u, self.alpha_v);
        let cos2 = m.z * m.z;
        let result = match self.kind {
            MicrofacetKind::Beckmann => {
                let e = -((m.x / au).powi(2) + (m.y / av).powi(2)) / cos2;
                e.exp() / (std::f32::consts::PI * au * av * cos2 * cos2)
            }
            MicrofacetKind::Ggx => {
                let t = (m.x / au).powi(2) + (m.y / av).powi(2) + cos2;
                1.0 / (std::f32::consts::PI * au * av * t * t)
            }
        };
        if result * m.z > 1e-20 && result.is_finite() {
            result
        } else {
            0.0
        }
    }

    /// Smith's masking G1(v, m); zero when v sees the microfacet from behind.
    #[inline]
    pub fn smith_g1(&self, v: Vec3, m: Vec3) -> f32 {
        if v.dot(m) * v.z <= 0.0 {
            return 0.0;
        }
        let xy_alpha_2 = (self.alpha_u * v.x).powi(2) + (self.alpha_v * v.y).powi(2);
        if xy_alpha_2 == 0.0 {
            return 1.0;
        }
        let tan_theta_alpha_2 = xy_alpha_2 / (v.z * v.z);
        match self.kind {
            MicrofacetKind::Beckmann => {
                let a = 1.0 / tan_theta_alpha_2.sqrt();
                if a >= 1.6 {
                    1.0
                } else {
                    let a2 = a * a;
                    (3.535 * a + 2.181 * a2) / (1.0 + 2.276 * a + 2.577 * a2)
                }
            }
            MicrofacetKind::Ggx => 2.0 / (1.0 + (1.0 + tan_theta_alpha_2).sqrt()),
        }
    }

    #[inline]
    pub fn g(&self, wi: Vec3, wo: Vec3, m: Vec3) -> f32 {
        self.smith_g1(wi, m) * self.smith_g1(wo, m)
    }

    /// Density of `sample(wi, ·)` over microfacet normals m (`wi.z` > 0).
    #[inline]
    pub fn pdf(&self, wi: Vec3, m: Vec3) -> f32 {
        let d = self.d(m);
        if self.sample_visible {
            if wi.z <= 0.0 {
                return 0.0;
            }
            d * self.smith_g1(wi, m) * wi.dot(m).abs() / wi.z
        } else {
            d * m.z
        }
    }

    /// Samples a microfacet normal seen from `wi` (`wi.z` > 0); returns it with its pdf.
    pub fn sample(&self, wi: Vec3, u: Vec2) -> (Vec3, f32) {
        let m = if self.sample_visible {
            match self.kind {
                MicrofacetKind::Ggx => self.sample_visible_ggx(wi, u),
                MicrofacetKind::Beckmann => self.sample_visible_beckmann(wi, u),
            }
        } else {
            self.sample_full(u)
        };
        if !m.is_finite() {
            return (Vec3::Z, 0.0);
        }
        (m, self.pdf(wi, m))
    }

    /// Heitz 2018, listing 1.
    fn sample_visible_ggx(&self, wi: Vec3, u: Vec2) -> Vec3 {
        let (au, av) = (self.alpha_u, self.alpha_v);
        let vh = Vec3::new(au * wi.x, av * wi.y, wi.z).normalize();
        let lensq = vh.x * vh.x + vh.y * vh.y;
        let t1 = if lensq > 0.0 { Vec3::new(-vh.y, vh.x, 0.0) / lensq.sqrt() } else { Vec3::X };
        let t2 = vh.cross(t1);
        let r = u.x.sqrt();
        let phi = 2.0 * std::f32::consts::PI * u.y;
        let p1 = r * phi.cos();
        let mut p2 = r * phi.sin();
        let s = 0.5 * (1.0 + vh.z);
        p2 = (1.0 - s) * (1.0 - p1 * p1).max(0.0).sqrt() + s * p2;
        let nh = t1 * p1 + t2 * p2 + vh * (1.0 - p1 * p1 - p2 * p2).max(0.0).sqrt();
        Vec3::new(au * nh.x, av * nh.y, nh.z.max(0.0)).normalize()
    }

    /// Mitsuba's Beckmann visible-normal sampling (stretched slope space).
    fn sample_visible_beckmann(&self, wi: Vec3, u: Vec2) -> Vec3 {
        let (au, av) = (self.alpha_u, self.alpha_v);
        let wi_p = Vec3::new(au * wi.x, av * wi.y, wi.z).normalize();
        let sin_theta = (1.0 - wi_p.z * wi_p.z).max(0.0).sqrt();
        let (sin_phi, cos_phi) = if sin_theta <= 4.0 * f32::EPSILON {
            (0.0, 1.0)
        } else {
            ((wi_p.y / sin_theta).clamp(-1.0, 1.0), (wi_p.x / sin_theta).clamp(-1.0, 1.0))
        };
        let slope = beckmann_visible_slope(wi_p.z as f64, u);
        let sx = (cos_phi * slope.x - sin_phi * slope.y) * au;
        let sy = (sin_phi * slope.x + cos_phi * slope.y) * av;
        Vec3::new(-sx, -sy, 1.0).normalize()
    }

    /// D(m) cos θm, sampled by inversion (Mitsuba's non-visible branch).
    fn sample_full(&self, u: Vec2) -> Vec3 {
        let (au, av) = (self.alpha_u, self.alpha_v);
        let two_pi = 2.0 * std::f32::consts::PI;
        let (sin_phi, cos_phi, alpha_2) = if self.is_isotropic() {
            let (s, c) = (two_pi * u.y).sin_cos();
            (s, c, au * au)
        } else {
            let ratio = av / au;
            let tmp = ratio * (two_pi * u.y).tan();
            let mut cos_phi = 1.0 / (tmp * tmp + 1.0).sqrt();
            cos_phi = cos_phi.copysign((u.y - 0.5).abs() - 0.25);
            let sin_phi = cos_phi * tmp;
            (sin_phi, cos_phi, 1.0 / ((cos_phi / au).powi(2) + (sin_phi / av).powi(2)))
        };
        let cos_theta = match self.kind {
            MicrofacetKind::Beckmann => 1.0 / (1.0 - alpha_2 * (1.0 - u.x).ln()).sqrt(),
            MicrofacetKind::Ggx => {
                let tan2 = alpha_2 * u.x / (1.0 - u.x);
                1.0 / (1.0 + tan2).sqrt()
            }
        };
        let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
        Vec3::new(cos_phi * sin_theta, sin_phi * sin_theta, cos_theta)
    }
}

/// The visible-slope sample of the unit-roughness Beckmann distribution for a direction of
/// cosine `cos_theta_i` in the x–z plane (Mitsuba's `sample_visible_11`, Jakob's inversion).
fn beckmann_visible_slope(cos_theta_i: f64, u: Vec2) -> Vec2 {
    let inv_sqrt_pi = 1.0 / PI64.sqrt();
    let tan_theta_i = (1.0 - cos_theta_i * cos_theta_i).max(0.0).sqrt() / cos_theta_i;
    let cot_theta_i = 1.0 / tan_theta_i;
    let maxval = erf(cot_theta_i);
    let ux = (u.x as f64).clamp(1e-6, 1.0 - 1e-6);
    let uy = (u.y as f64).clamp(1e-6, 1.0 - 1e-6);
    let mut x = maxval - (maxval + 1.0) * erf((-ux.ln()).sqrt());
    let tail = if tan_theta_i > 0.0 { tan_theta_i * (-cot_theta_i * cot_theta_i).exp() } else { 0.0 };
    let target = ux * (1.0 + maxval + inv_sqrt_pi * tail);
    for _ in 0..3 {
        let slope = erfinv(x);
        let value = 1.0 + x + inv_sqrt_pi * tan_theta_i * (-slope * slope).exp() - target;
        let derivative = 1.0 - slope * tan_theta_i;
        x -= value / derivative;
    }
    Vec2::new(erfinv(x) as f32, erfinv(2.0 * uy - 1.0) as f32)
}

/// erf(x) from Numerical Recipes' Chebyshev fit of erfc (fractional error below 1.2e-7).
pub(crate) fn erf(x: f64) -> f64 {
    if x.is_nan() {
        return x;
    }
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.26551223
        + t * (1.00002368
            + t * (0.37409196
                + t * (0.09678418
                    + t * (-0.18628806
                        + t * (0.27886807
                            + t * (-1.13520398 + t * (1.48851587 + t * (-0.82215223 + t * 0.17087277))))))));
    let erfc = t * poly.exp();
    if x >= 0.0 {
        1.0 - erfc
    } else {
        erfc - 1.0
    }
}

/// erf⁻¹(x) for x ∈ (−1, 1): Giles' approximation polished by two Newton steps.
pub(crate) fn erfinv(x: f64) -> f64 {
    let x = x.clamp(-1.0 + 1e-15, 1.0 - 1e-15);
    let mut w = -((1.0 - x) * (1.0 + x)).ln();
    let mut p;
    if w < 5.0 {
        w -= 2.5;
        p = 2.81022636e-08;
        p = 3.43273939e-07 + p * w;
        p = -3.5233877e-06 + p * w;
        p = -4.39150654e-06 + p * w;
        p = 0.00021858087 + p * w;
        p = -0.00125372503 + p * w;
        p = -0.00417768164 + p * w;
        p = 0.246640727 + p * w;
        p = 1.50140941 + p * w;
    } else {
        w = w.sqrt() - 3.0;
        p = -0.000200214257;
        p = 0.000100950558 + p * w;
        p = 0.00134934322 + p * w;
        p = -0.00367342844 + p * w;
        p = 0.00573950773 + p * w;
        p = -0.0076224613 + p * w;
        p = 0.00943887047 + p * w;
        p = 1.00167406 + p * w;
        p = 2.83297682 + p * w;
    }
    let mut y = p * x;
    let two_over_sqrt_pi = 2.0 / PI64.sqrt();
    for _ in 0..2 {
        let err = erf(y) - x;
        y -= err / (two_over_sqrt_pi * (-y * y).exp());
    }
    y
}

/// Gauss–Legendre nodes and weights on [−1, 1] (Newton on Legendre polynomials, as
/// Numerical Recipes' `gauleg`).
pub(crate) fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let mut x = (PI64 * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut pp = 1.0;
        for _ in 0..100 {
            let (mut p1, mut p2) = (1.0, 0.0);
            for j in 1..=n {
                let p3 = p2;
                p2 = p1;
                p1 = ((2 * j - 1) as f64 * x * p2 - (j - 1) as f64 * p3) / j as f64;
            }
            pp = n as f64 * (x * p1 - p2) / (x * x - 1.0);
            let dx = p1 / pp;
            x -= dx;
            if dx.abs() < 1e-15 {
                break;
            }
        }
        out.push((x, 2.0 / ((1.0 - x * x) * pp * pp)));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dists() -> Vec<Microfacet> {
        let mut v = Vec::new();
        for kind in [MicrofacetKind::Beckmann, MicrofacetKind::Ggx] {
            for (au, av) in [(0.3, 0.3), (0.1, 0.4)] {
                for vis in [true, false] {
                    v.push(Microfacet::new(kind, au, av, vis));
                }
            }
        }
        v
    }

    /// ∫ f over the hemisphere by a midpoint rule in (cos θ, φ).
    fn hemisphere_integral(f: impl Fn(Vec3) -> f64) -> f64 {
        let (nt, np) = (800, 400);
        let mut s = 0.0;
        for i in 0..nt {
            // Denser near the pole where peaked distributions live: z = 1 − t².
            let t = (i as f64 + 0.5) / nt as f64;
            let z = 1.0 - t * t;
            let dz = 2.0 * t / nt as f64;
            let r = (1.0 - z * z).max(0.0).sqrt();
            for j in 0..np {
                let phi = 2.0 * PI64 * (j as f64 + 0.5) / np as f64;
                let w = Vec3::new((r * phi.cos()) as f32, (r * phi.sin()) as f32, z as f32);
                s += f(w) * dz * 2.0 * PI64 / np as f64;
            }
        }
        s
    }

    #[test]
    fn distributions_are_normalised() {
        let wi = Vec3::new(0.5, 0.2, 0.7).normalize();
        for d in dists() {
            let projected = hemisphere_integral(|m| (d.d(m) * m.z) as f64);
            assert!((projected - 1.0).abs() < 5e-3, "{d:?}: ∫D cos = {projected}");
            let pdf = hemisphere_integral(|m| d.pdf(wi, m) as f64);
            // Beckmann's G1 is an approximation: its visible normals integrate to ≈ 1.
            assert!((pdf - 1.0).abs() < 1e-2, "{d:?}: ∫pdf = {pdf}");
        }
    }

    #[test]
    fn special_functions() {
        for (x, want) in [(0.0, 0.0), (0.5, 0.5204998778), (1.0, 0.8427007929), (2.0, 0.9953222650)] {
            assert!((erf(x) - want).abs() < 2e-7, "erf({x})");
            assert!((erf(-x) + want).abs() < 2e-7);
        }
        for x in [-0.999, -0.5, 0.0, 0.3, 0.9, 0.99999] {
            assert!((erf(erfinv(x)) - x).abs() < 1e-9, "erfinv({x})");
        }
        let gl = gauss_legendre(5);
        let integral: f64 = gl.iter().map(|(x, w)| w * x.powi(8)).sum();
        assert!((integral - 2.0 / 9.0).abs() < 1e-12, "{integral}");
    }

    #[test]
    fn samples_are_finite_and_upper() {
        for d in dists() {
            for k in 0..200 {
                let u = Vec2::new((k as f32 + 0.5) / 200.0, ((k * 37) % 200) as f32 / 200.0);
                let wi = Vec3::new(0.9, -0.1, 0.05).normalize();
                let (m, pdf) = d.sample(wi, u);
                assert!(m.is_finite() && m.z >= 0.0 && pdf >= 0.0, "{d:?} {u} {m} {pdf}");
            }
        }
    }
}
