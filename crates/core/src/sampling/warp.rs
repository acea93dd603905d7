//! Warps from the unit square to directions and points, each with its density. Local
//! directions have the normal along +z. Every warp is checked by a χ² test in the
//! integration tests (`tests/integration/chi2.rs`).

use std::f32::consts::{FRAC_1_PI, FRAC_PI_2, FRAC_PI_4, PI};

use glam::{Vec2, Vec3};

/// Shirley–Chiu concentric map of the square onto the unit disk (area-preserving).
#[inline]
pub fn square_to_disk_concentric(u: Vec2) -> Vec2 {
    let o = 2.0 * u - Vec2::ONE;
    if o.x == 0.0 && o.y == 0.0 {
        return Vec2::ZERO;
    }
    let (r, theta) = if o.x.abs() > o.y.abs() {
        (o.x, FRAC_PI_4 * (o.y / o.x))
    } else {
        (o.y, FRAC_PI_2 - FRAC_PI_4 * (o.x / o.y))
    };
    Vec2::new(r * theta.cos(), r * theta.sin())
}

/// Cosine-weighted hemisphere (Malley's method); pdf = cos θ / π.
#[inline]
pub fn square_to_cosine_hemisphere(u: Vec2) -> Vec3 {
    let d = square_to_disk_concentric(u);
    let z = (1.0 - d.length_squared()).max(0.0).sqrt();
    Vec3::new(d.x, d.y, z)
}

#[inline]
pub fn cosine_hemisphere_pdf(cos_theta: f32) -> f32 {
    cos_theta.max(0.0) * FRAC_1_PI
}

/// Uniform hemisphere; pdf = 1 / 2π.
#[inline]
pub fn square_to_uniform_hemisphere(u: Vec2) -> Vec3 {
    let z = u.x;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = 2.0 * PI * u.y;
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

pub const UNIFORM_HEMISPHERE_PDF: f32 = 0.5 * FRAC_1_PI;

/// The even mixture of the uniform and the cosine-weighted hemisphere, by one warp (so a
/// stratified pattern stays stratified): pdf = (1 + 2 cos θ) / 4π, cos θ = (√(1 + 8 u.x) − 1)/2
/// (inverting its marginal CDF (z + z²)/2). Its weights relative to uniform stay within
/// [2/3, 2], so every spherical-harmonic coefficient keeps a bounded estimator, while an
/// irradiance estimate under uniform radiance has relative standard deviation 0.31
/// instead of uniform sampling's 0.58.
#[inline]
pub fn square_to_mixed_cosine_hemisphere(u: Vec2) -> Vec3 {
    let z = (((1.0 + 8.0 * u.x).sqrt() - 1.0) * 0.5).clamp(0.0, 1.0);
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = 2.0 * PI * u.y;
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

/// The density of [`square_to_mixed_cosine_hemisphere`] (0 below the horizon).
#[inline]
pub fn mixed_cosine_hemisphere_pdf(cos_theta: f32) -> f32 {
    if cos_theta < 0.0 {
        0.0
    } else {
        (1.0 + 2.0 * cos_theta) * 0.25 * FRAC_1_PI
    }
}

/// Uniform sphere; pdf = 1 / 4π.
#[inline]
pub fn square_to_uniform_sphere(u: Vec2) -> Vec3 {
    let z = 1.0 - 2.0 * u.x;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = 2.0 * PI * u.y;
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

pub const UNIFORM_SPHERE_PDF: f32 = 0.25 * FRAC_1_PI;

/// Uniform barycentrics (b1, b2) on a triangle (Heitz 2019's low-distortion map, which
/// keeps stratification better than the square-root map).
#[inline]
pub fn square_to_triangle_barycentric(u: Vec2) -> Vec2 {
    let (mut b0, mut b1);
    if u.x < u.y {
        b0 = u.x / 2.0;
        b1 = u.y - b0;
    } else {
        b1 = u.y / 2.0;
        b0 = u.x - b1;
    }
    // Guard against rounding pushing the point off the triangle.
    b0 = b0.clamp(0.0, 1.0);
    b1 = b1.clamp(0.0, 1.0 - b0);
    Vec2::new(b0, b1)
}

/// Veach's power heuristic with β = 2, for a strategy with density `f` against one with `g`.
#[inline]
pub fn power_heuristic(f: f32, g: f32) -> f32 {
    let (f2, g2) = (f * f, g * g);
    if f2.is_infinite() {
        return 1.0;
    }
    if f2 + g2 == 0.0 {
        0.0
    } else {
        f2 / (f2 + g2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hemisphere_warps_stay_on_the_upper_unit_hemisphere() {
        for i in 0..64 {
            for j in 0..64 {
                let u = Vec2::new((i as f32 + 0.5) / 64.0, (j as f32 + 0.5) / 64.0);
                for w in [square_to_cosine_hemisphere(u), square_to_uniform_hemisphere(u)] {
                    assert!((w.length() - 1.0).abs() < 1e-4);
                    assert!(w.z >= 0.0);
                }
                let b = square_to_triangle_barycentric(u);
                assert!(b.x >= 0.0 && b.y >= 0.0 && b.x + b.y <= 1.0 + 1e-6);
            }
        }
    }

    #[test]
    fn power_heuristic_limits() {
        assert_eq!(power_heuristic(1.0, 0.0), 1.0);
        assert_eq!(power_heuristic(0.0, 1.0), 0.0);
        assert!((power_heuristic(1.0, 1.0) - 0.5).abs() < 1e-7);
        assert_eq!(power_heuristic(f32::INFINITY, 1.0), 1.0);
    }
}
