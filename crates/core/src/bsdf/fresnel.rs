//! Fresnel equations and the reflection/refraction helpers every specular and microfacet
//! BSDF shares, written as Mitsuba 3 writes them (`include/mitsuba/render/fresnel.h`) so the
//! same inputs give the same numbers.
//!
//! | function | computes |
//! |---|---|
//! | [`fresnel_dielectric`] | unpolarised reflectance of a dielectric interface, with the refracted cosine and the relative IORs |
//! | [`fresnel_conductor`] | unpolarised reflectance of a conductor of complex IOR η + ik, per RGB channel |
//! | [`fresnel_diffuse_reflectance`] | hemispherically averaged dielectric reflectance Fdr (Egan–Hilgeman for η < 1, d'Eon–Irving otherwise) |
//!
//! The relative IOR is `eta = int_ior / ext_ior`; a direction with `cos θ ≥ 0` is outside.

use glam::Vec3;

/// The result of [`fresnel_dielectric`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DielectricFresnel {
    /// Reflectance F ∈ [0, 1] (1 under total internal reflection).
    pub r: f32,
    /// Cosine of the refracted direction, with the opposite sign of `cos_theta_i`.
    pub cos_theta_t: f32,
    /// Relative IOR of the transmitted side over the incident side (η when arriving from outside).
    pub eta_it: f32,
    /// Its reciprocal.
    pub eta_ti: f32,
}

/// Unpolarised Fresnel reflectance of a dielectric interface with relative IOR `eta` seen
/// from a direction with cosine `cos_theta_i` to the normal (negative: from inside).
#[inline]
pub fn fresnel_dielectric(cos_theta_i: f32, eta: f32) -> DielectricFresnel {
    let outside = cos_theta_i >= 0.0;
    let rcp_eta = 1.0 / eta;
    let (eta_it, eta_ti) = if outside { (eta, rcp_eta) } else { (rcp_eta, eta) };
    let cos_theta_t_sqr = 1.0 - (1.0 - cos_theta_i * cos_theta_i) * (eta_ti * eta_ti);
    let cos_i = cos_theta_i.abs();
    let cos_t = cos_theta_t_sqr.max(0.0).sqrt();
    let index_matched = eta == 1.0;
    let r = if index_matched {
        0.0
    } else if cos_i == 0.0 {
        1.0
    } else {
        let a_s = (cos_i - eta_it * cos_t) / (cos_i + eta_it * cos_t);
        let a_p = (cos_t - eta_it * cos_i) / (cos_t + eta_it * cos_i);
        0.5 * (a_s * a_s + a_p * a_p)
    };
    // Under total internal reflection cos_t is 0 and r is 1.
    let cos_theta_t = if cos_theta_i >= 0.0 { -cos_t } else { cos_t };
    DielectricFresnel { r, cos_theta_t, eta_it, eta_ti }
}

/// Unpolarised reflectance of a conductor with complex IOR `eta + i k` (per channel), for
/// `cos_theta_i` ≥ 0 (Mitsuba's `fresnel_conductor`).
#[inline]
pub fn fresnel_conductor(cos_theta_i: f32, eta: Vec3, k: Vec3) -> Vec3 {
    Vec3::new(
        fresnel_conductor_1(cos_theta_i, eta.x, k.x),
        fresnel_conductor_1(cos_theta_i, eta.y, k.y),
        fresnel_conductor_1(cos_theta_i, eta.z, k.z),
    )
}

#[inline]
fn fresnel_conductor_1(cos_theta_i: f32, eta: f32, k: f32) -> f32 {
    let cos2 = cos_theta_i * cos_theta_i;
    let sin2 = 1.0 - cos2;
    let sin4 = sin2 * sin2;
    let temp1 = eta * eta - k * k - sin2;
    let a2pb2 = (temp1 * temp1 + 4.0 * k * k * eta * eta).max(0.0).sqrt();
    let a = (0.5 * (a2pb2 + temp1)).max(0.0).sqrt();
    let term1 = a2pb2 + cos2;
    let term2 = 2.0 * cos_theta_i * a;
    let rs = (term1 - term2) / (term1 + term2);
    let term3 = a2pb2 * cos2 + sin4;
    let term4 = term2 * sin2;
    let rp = rs * (term3 - term4) / (term3 + term4);
    let r = 0.5 * (rs + rp);
    if r.is_finite() {
        r.clamp(0.0, 1.0)
    } else {
        1.0
    }
}

/// Diffuse Fresnel reflectance Fdr(η): the fraction of uniformly diffuse light reflected by
/// the interface (Mitsuba's `fresnel_diffuse_reflectance`, same fits and coefficients).
pub fn fresnel_diffuse_reflectance(eta: f32) -> f32 {
    let inv = 1.0 / eta;
    if eta < 1.0 {
        // Egan and Hilgeman (1973).
        0.0636 * inv + (eta * (eta * -1.4399 + 0.7099) + 0.6681)
    } else {
        // d'Eon and Irving (2011).
        let c = [0.919317f32, -3.4793, 6.75335, -7.80989, 4.98554, -1.36881];
        c.iter().rev().fold(0.0, |acc, &ci| acc * inv + ci)
    }
}

/// Mirror reflection about +z.
#[inline]
pub fn reflect(w: Vec3) -> Vec3 {
    Vec3::new(-w.x, -w.y, w.z)
}

/// Mirror reflection about the unit normal `m`.
#[inline]
pub fn reflect_about(w: Vec3, m: Vec3) -> Vec3 {
    m * (2.0 * w.dot(m)) - w
}

/// Refraction through the +z interface (`cos_theta_t`, `eta_ti` from [`fresnel_dielectric`]).
#[inline]
pub fn refract(w: Vec3, cos_theta_t: f32, eta_ti: f32) -> Vec3 {
    Vec3::new(-eta_ti * w.x, -eta_ti * w.y, cos_theta_t)
}

/// Refraction through an interface of normal `m`.
#[inline]
pub fn refract_about(w: Vec3, m: Vec3, cos_theta_t: f32, eta_ti: f32) -> Vec3 {
    m * (w.dot(m) * eta_ti + cos_theta_t) - w * eta_ti
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dielectric_normal_incidence_and_total_internal_reflection() {
        let f = fresnel_dielectric(1.0, 1.5);
        assert!((f.r - 0.04).abs() < 1e-6, "{f:?}");
        assert!((f.cos_theta_t + 1.0).abs() < 1e-6);
        // From inside beyond the critical angle (sin > 1/1.5): everything is reflected.
        let f = fresnel_dielectric(-0.3, 1.5);
        assert_eq!(f.r, 1.0);
        // Refracted directions are unit vectors and obey Snell's law.
        let w = Vec3::new(0.6, 0.0, 0.8);
        let f = fresnel_dielectric(w.z, 1.5);
        let t = refract(w, f.cos_theta_t, f.eta_ti);
        assert!((t.length() - 1.0).abs() < 1e-5);
        assert!((0.6 - 1.5 * t.x.abs()).abs() < 1e-5);
        let t2 = refract_about(w, Vec3::Z, f.cos_theta_t, f.eta_ti);
        assert!((t - t2).length() < 1e-6);
    }

    #[test]
    fn conductor_limits() {
        // eta = 0, k = 1 (Mitsuba's "none") is a perfect mirror at every angle.
        for c in [1.0f32, 0.7, 0.2, 0.01] {
            let f = fresnel_conductor(c, Vec3::ZERO, Vec3::ONE);
            assert!((f - Vec3::ONE).abs().max_element() < 1e-5, "{c}: {f}");
        }
        // k = 0 reduces to the dielectric formula.
        let f = fresnel_conductor(0.6, Vec3::splat(1.5), Vec3::ZERO);
        assert!((f.x - fresnel_dielectric(0.6, 1.5).r).abs() < 1e-5);
        // Normal incidence: ((n−1)² + k²) / ((n+1)² + k²).
        let f = fresnel_conductor(1.0, Vec3::splat(0.2), Vec3::splat(3.9));
        let want = (0.64 + 3.9f32 * 3.9) / (1.44 + 3.9 * 3.9);
        assert!((f.x - want).abs() < 1e-5);
    }

    #[test]
    fn diffuse_reflectance_against_quadrature() {
        // Fdr = 2 ∫ F(cos) cos dcos.
        for eta in [1.33f32, 1.5, 2.0, 1.0 / 1.5] {
            let n = 20000;
            let mut s = 0.0f64;
            for i in 0..n {
                let c = (i as f32 + 0.5) / n as f32;
                s += (fresnel_dielectric(c, eta).r * c) as f64;
            }
            let fdr = 2.0 * s / n as f64;
            let fit = fresnel_diffuse_reflectance(eta) as f64;
            assert!((fit - fdr).abs() < 0.01, "eta {eta}: fit {fit} vs {fdr}");
        }
    }
}
