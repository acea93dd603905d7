//! Translational gradients of the far field's SH coefficients, so that a sample serves
//! the points around it with a first-order change instead of a constant: at P,
//! L_lm(P) ≈ L_lm(s) + ∇L_lm · (P − s). This is the radiance-caching extension of Ward and
//! Heckbert's irradiance gradients (G. Ward, P. Heckbert, "Irradiance Gradients", EGWR
//! 1992; T. Annen, J. Kautz, F. Durand, H.-P. Seidel, "Spherical Harmonic Gradients for
//! Mid-Range Illumination", EGSR 2004; J. Křivánek et al., "Radiance Caching for
//! Efficient Global Illumination Computation", TVCG 11(5), 2005), estimated from the rays
//! a sample is built from.
//!
//! **The patch model.** A ray from x along ω that hits a diffuse surface at distance t,
//! with geometric normal n_f on the side facing x and radiance L, stands for the patch
//! around its hit point h = x + tω, whose solid angle seen from x is A cos θ_h / t²
//! (cos θ_h = |ω · n_f|). As
//! x moves with h fixed, the patch's direction, distance and obliquity change, and
//! differentiating its term L Y_lm(ω) A cos θ_h / t² of the projection gives, per unit of
//! the solid angle the ray stands for,
//!
//! ```text
//! ∇_x [L Y_lm(ω) dω] = (L / t) · ( −∇_t Y_lm(ω) + Y_lm(ω) (3ω + n_f / |ω · n_f|) ) dω
//! ```
//!
//! (∇_t Y is the tangential gradient, [`super::sh::basis_gradient`]; the n_h term is the
//! change of obliquity, the 3ω term that of direction and distance). Summed over a closed
//! environment of uniform radiance these terms cancel, as they must: that is what the
//! tests check, with the gradient against finite differences of the exact projection.
//! The model knows nothing of occlusion changes (an edge sliding across a bright wall),
//! which Ward and Heckbert's cell-boundary form sees; the far field's rays are not on a
//! stratified grid of one point, so that form does not apply.
//!
//! **Grazing hits.** The obliquity term grows as 1/|ω · n_h| for a surface seen edge-on,
//! where the patch's solid angle is tiny but one ray stands for a fixed share; its Monte
//! Carlo variance is unbounded. |ω · n_f| is clamped at [`MIN_HIT_COS`]. Rays whose hit
//! is closer than the threshold on a surface the near field holds bring no gradient: under
//! `discard` the far field is a neutral extrapolation behind near geometry, and under
//! `keep` and `shared`, which keep the hit's radiance, its 1/t falloff is the near sums'
//! to handle (`far_field`'s `kept_near`). Under `skip` the hit beyond x brings its term,
//! though the model ignores that the cut at x moves with x. Escaping rays bring none (their
//! radiance is 0 here), nor do hits on delta, near-mirror or masked surfaces, through which
//! the coarse solution reads what lies beyond (`far_field`'s `patch_model_holds`); a hit
//! closer than x on a surface the near field does not hold (a black back face) counts at
//! distance x, so that no term exceeds 1/x.

use glam::Vec3;

use super::sh::{basis, basis_gradient, Sh9, SH_COEFFICIENTS};
use crate::Color;

/// The smallest |ω · n_h| the obliquity term divides by.
pub const MIN_HIT_COS: f32 = 0.1;

/// ∂L_lm/∂x, ∂L_lm/∂y and ∂L_lm/∂z of every coefficient, world axes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ShGradient {
    pub axes: [Sh9; 3],
}

impl ShGradient {
    pub const ZERO: ShGradient = ShGradient { axes: [Sh9::ZERO; 3] };

    /// Adds one ray's term of the patch model (module docs): direction `d` (unit), hit
    /// distance `t`, the hit's geometric normal `hit_normal` (either side), its radiance
    /// `value`, and the ray's weight, as [`Sh9::add_sample`] takes it.
    pub fn add_ray(&mut self, d: Vec3, t: f32, hit_normal: Vec3, value: Color, weight: f32) {
        if !(t > 0.0) {
            return;
        }
        let cos = d.dot(hit_normal);
        let obliquity = -hit_normal / cos.abs().max(MIN_HIT_COS) * cos.signum();
        // With n_h facing x (d · n_h < 0), −n_h / (d · n_h) = n_h / |d · n_h|; the sign of
        // the stored normal must not matter.
        let radial = 3.0 * d + obliquity;
        let y = basis(d);
        let grad = basis_gradient(d);
        let scale = weight / t;
        for k in 0..SH_COEFFICIENTS {
            let v = (radial * y[k] - grad[k]) * scale;
            for (axis, component) in self.axes.iter_mut().zip([v.x, v.y, v.z]) {
                axis.c[k] += value * component;
            }
        }
    }

    /// Every coefficient times `s`.
    pub fn scaled(&self, s: f32) -> ShGradient {
        ShGradient { axes: self.axes.map(|a| a.scaled(s)) }
    }

    /// `acc += (base + ∇ · offset) · weight`: a sample's coefficients carried to a point
    /// `offset` away.
    #[inline]
    pub fn add_extrapolated(&self, acc: &mut Sh9, base: &Sh9, offset: Vec3, weight: f32) {
        acc.add_scaled(base, weight);
        for (axis, o) in self.axes.iter().zip([offset.x, offset.y, offset.z]) {
            acc.add_scaled(axis, weight * o);
        }
    }

    /// ∇E(n) for a fixed normal `n`: the gradient of the irradiance the coefficients
    /// give, one colour per world axis.
    pub fn irradiance_gradient(&self, n: Vec3) -> [Color; 3] {
        self.axes.map(|a| a.cosine_convolved(n))
    }

    pub fn is_finite(&self) -> bool {
        self.axes.iter().all(Sh9::is_finite)
    }

    pub fn is_zero(&self) -> bool {
        *self == ShGradient::ZERO
    }
}

#[cfg(test)]
mod tests {
    use std::f32::consts::PI;

    use super::*;
    use crate::sampling::warp::square_to_uniform_sphere;

    /// Ray-cast projection and patch-model gradient at `x` inside the axis-aligned box
    /// [−1, 1]³ whose walls have radiance `radiance(wall_point)`, over `side`² stratified
    /// directions of the whole sphere.
    fn box_projection(x: Vec3, radiance: impl Fn(Vec3) -> f32, side: u32) -> (Sh9, ShGradient) {
        let mut sh = Sh9::ZERO;
        let mut gradient = ShGradient::ZERO;
        let weight = 4.0 * PI / (side * side) as f32;
        for i in 0..side {
            for j in 0..side {
                let u = glam::Vec2::new((i as f32 + 0.5) / side as f32, (j as f32 + 0.5) / side as f32);
                let d = square_to_uniform_sphere(u);
                // The wall the ray leaves through: the axis with the smallest exit distance.
                let mut t = f32::INFINITY;
                let mut normal = Vec3::ZERO;
                for a in 0..3 {
                    if d[a].abs() > 1e-9 {
                        let ta = (d[a].signum() - x[a]) / d[a];
                        if ta < t {
                            t = ta;
                            normal = Vec3::ZERO;
                            normal[a] = -d[a].signum();
                        }
                    }
                }
                let hit = x + d * t;
                let l = Color::splat(radiance(hit));
                sh.add_sample(d, l, weight);
                gradient.add_ray(d, t, normal, l, weight);
            }
        }
        (sh, gradient)
    }

    #[test]
    fn uniform_closed_box_has_no_gradient() {
        // Whatever the point, a closed box of uniform radiance sends L = 1 from everywhere:
        // the direction, distance and obliquity terms must cancel.
        for x in [Vec3::ZERO, Vec3::new(0.5, -0.3, 0.2), Vec3::new(-0.8, 0.7, 0.6)] {
            let (_, g) = box_projection(x, |_| 1.0, 400);
            for axis in &g.axes {
                for k in 0..SH_COEFFICIENTS {
                    assert!(axis.c[k].x.abs() < 0.05, "at {x}: coefficient {k} gradient {}", axis.c[k].x);
                }
            }
        }
    }

    #[test]
    fn gradient_matches_finite_differences_of_the_projection() {
        // Walls whose radiance varies across the box: the gradient at a point must match
        // central differences of the ray-cast projection. (The radiance is continuous:
        // a jump at a wall's edge would make the differences of a fixed direction pattern
        // count whole cells in or out; a surface quadrature outside the tests checked the
        // formula with one bright wall: `docs/decisions/far-gradients.md`.)
        let radiance = |h: Vec3| 2.0 + 0.8 * h.x + 0.5 * h.y - 0.3 * h.x * h.z;
        let x = Vec3::new(0.1, -0.2, 0.3);
        let h = 0.02;
        let (sh, g) = box_projection(x, radiance, 600);
        for axis in 0..3 {
            let mut e = Vec3::ZERO;
            e[axis] = h;
            let (plus, _) = box_projection(x + e, radiance, 600);
            let (minus, _) = box_projection(x - e, radiance, 600);
            for k in 0..SH_COEFFICIENTS {
                let numeric = (plus.c[k].x - minus.c[k].x) / (2.0 * h);
                let analytic = g.axes[axis].c[k].x;
                let scale = sh.c[0].x.abs();
                assert!(
                    (numeric - analytic).abs() < 0.04 * scale,
                    "axis {axis} coefficient {k}: numeric {numeric}, patch model {analytic}"
                );
            }
        }
    }

    #[test]
    fn extrapolation_is_linear_in_the_offset() {
        let mut g = ShGradient::ZERO;
        g.add_ray(Vec3::Z, 2.0, -Vec3::Z, Color::ONE, 1.0);
        let mut base = Sh9::ZERO;
        base.add_sample(Vec3::Z, Color::ONE, 1.0);
        let mut a = Sh9::ZERO;
        g.add_extrapolated(&mut a, &base, Vec3::new(0.0, 0.0, 0.1), 1.0);
        let mut b = Sh9::ZERO;
        g.add_extrapolated(&mut b, &base, Vec3::new(0.0, 0.0, 0.2), 1.0);
        // Moving toward a facing patch brightens it (its solid angle grows as 1/t²).
        assert!(a.c[0].x > base.c[0].x && b.c[0].x > a.c[0].x);
        let step1 = a.c[0].x - base.c[0].x;
        let step2 = b.c[0].x - a.c[0].x;
        assert!((step1 - step2).abs() < 1e-6);
    }
}
