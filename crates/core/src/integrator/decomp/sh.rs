//! Real spherical harmonics of order 2 (9 coefficients per colour channel) and the
//! Ramamoorthi–Hanrahan irradiance formula ("An Efficient Representation for Irradiance
//! Environment Maps", SIGGRAPH 2001, eq. 13): the far field's representation
//! (`method.md` §2).
//!
//! Basis, without the Condon–Shortley phase, in world axes, in the order
//! [Y00, Y1-1, Y10, Y11, Y2-2, Y2-1, Y20, Y21, Y22]:
//! Y00 = 0.282095; Y1-1 = 0.488603 y; Y10 = 0.488603 z; Y11 = 0.488603 x;
//! Y2-2 = 1.092548 xy; Y2-1 = 1.092548 yz; Y20 = 0.315392 (3z² − 1); Y21 = 1.092548 xz;
//! Y22 = 0.546274 (x² − y²).
//!
//! Irradiance for a unit normal n is E(n) = Σ Â_l L_lm Y_lm(n) with Â0 = π, Â1 = 2π/3,
//! Â2 = π/4 (the clamped-cosine kernel's coefficients); written out, this is R–H's
//! quadratic form with c1 … c5.

use std::f32::consts::PI;

use glam::Vec3;

use crate::Color;

/// Number of coefficients per channel.
pub const SH_COEFFICIENTS: usize = 9;

/// The basis's normalisation constants: Y00, band 1, the xy / yz / xz terms, Y20, Y22.
const K00: f32 = 0.282_095;
const K1: f32 = 0.488_603;
const K2_CROSS: f32 = 1.092_548;
const K20: f32 = 0.315_392;
const K22: f32 = 0.546_274;

/// The 9 basis functions at a unit direction.
#[inline]
pub fn basis(w: Vec3) -> [f32; SH_COEFFICIENTS] {
    let (x, y, z) = (w.x, w.y, w.z);
    [
        K00,
        K1 * y,
        K1 * z,
        K1 * x,
        K2_CROSS * x * y,
        K2_CROSS * y * z,
        K20 * (3.0 * z * z - 1.0),
        K2_CROSS * x * z,
        K22 * (x * x - y * y),
    ]
}

/// The tangential gradients of the 9 basis functions at a unit direction `w`: for each,
/// the gradient of its polynomial in R³ with the radial part removed, (I − w wᵀ) ∇Y, so
/// that Y(normalize(w + δ)) ≈ Y(w) + ∇_t Y · δ for a small δ.
pub fn basis_gradient(w: Vec3) -> [Vec3; SH_COEFFICIENTS] {
    let (x, y, z) = (w.x, w.y, w.z);
    let full = [
        Vec3::ZERO,
        Vec3::new(0.0, K1, 0.0),
        Vec3::new(0.0, 0.0, K1),
        Vec3::new(K1, 0.0, 0.0),
        Vec3::new(K2_CROSS * y, K2_CROSS * x, 0.0),
        Vec3::new(0.0, K2_CROSS * z, K2_CROSS * y),
        Vec3::new(0.0, 0.0, 6.0 * K20 * z),
        Vec3::new(K2_CROSS * z, 0.0, K2_CROSS * x),
        Vec3::new(2.0 * K22 * x, -2.0 * K22 * y, 0.0),
    ];
    full.map(|g| g - w * w.dot(g))
}

/// The clamped-cosine convolution factor Â_l of each coefficient.
const COSINE_LOBE: [f32; SH_COEFFICIENTS] =
    [PI, 2.0 * PI / 3.0, 2.0 * PI / 3.0, 2.0 * PI / 3.0, PI / 4.0, PI / 4.0, PI / 4.0, PI / 4.0, PI / 4.0];

/// A radiance function on the sphere: 9 RGB coefficients (27 numbers).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sh9 {
    pub c: [Color; SH_COEFFICIENTS],
}

impl Sh9 {
    pub const ZERO: Sh9 = Sh9 { c: [Color::ZERO; SH_COEFFICIENTS] };

    /// Adds `value · Y_lm(w) · weight` to every coefficient (one term of a projection).
    #[inline]
    pub fn add_sample(&mut self, w: Vec3, value: Color, weight: f32) {
        let y = basis(w);
        for (c, y) in self.c.iter_mut().zip(y) {
            *c += value * (y * weight);
        }
    }

    /// `self += other · weight`.
    #[inline]
    pub fn add_scaled(&mut self, other: &Sh9, weight: f32) {
        for (c, o) in self.c.iter_mut().zip(&other.c) {
            *c += *o * weight;
        }
    }

    /// Every coefficient times `s`.
    pub fn scaled(&self, s: f32) -> Sh9 {
        let mut out = *self;
        for c in &mut out.c {
            *c *= s;
        }
        out
    }

    /// Radiance toward the unit direction `w`: Σ L_lm Y_lm(w), clamped at 0 (order-2 SH
    /// ring below zero near sharp features).
    #[inline]
    pub fn radiance(&self, w: Vec3) -> Color {
        let y = basis(w);
        let mut sum = Color::ZERO;
        for (c, y) in self.c.iter().zip(y) {
            sum += *c * y;
        }
        sum.max(Color::ZERO)
    }

    /// Irradiance E(n) = ∫ L(ω) max(n·ω, 0) dω for the unit normal `n` (Ramamoorthi–
    /// Hanrahan), clamped at 0.
    #[inline]
    pub fn irradiance(&self, n: Vec3) -> Color {
        self.cosine_convolved(n).max(Color::ZERO)
    }

    /// Σ Â_l L_lm Y_lm(n) without the clamp: linear in the coefficients, so it also
    /// carries a gradient's coefficients to the gradient of E.
    #[inline]
    pub fn cosine_convolved(&self, n: Vec3) -> Color {
        let y = basis(n);
        let mut sum = Color::ZERO;
        for ((c, y), a) in self.c.iter().zip(y).zip(COSINE_LOBE) {
            sum += *c * (y * a);
        }
        sum
    }

    pub fn is_finite(&self) -> bool {
        self.c.iter().all(|c| c.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::warp::square_to_uniform_sphere;
    use crate::sampling::Sampler;

    /// Monte Carlo projection of `f` over the whole sphere with `n` stratified directions.
    fn project(f: impl Fn(Vec3) -> Color, n: u32) -> Sh9 {
        let side = (n as f32).sqrt() as u32;
        let mut sh = Sh9::ZERO;
        let mut s = Sampler::for_domain(9, 0, 1);
        let count = side * side;
        for i in 0..side {
            for j in 0..side {
                let u = glam::Vec2::new(
                    (i as f32 + s.next_1d()) / side as f32,
                    (j as f32 + s.next_1d()) / side as f32,
                );
                let w = square_to_uniform_sphere(u);
                sh.add_sample(w, f(w), 4.0 * PI / count as f32);
            }
        }
        sh
    }

    fn directions() -> Vec<Vec3> {
        let mut out = vec![Vec3::X, Vec3::Y, Vec3::Z, -Vec3::X, -Vec3::Y, -Vec3::Z];
        for i in 0..20 {
            let mut s = Sampler::for_domain(10, i, 3);
            out.push(square_to_uniform_sphere(s.next_2d()));
        }
        out
    }

    #[test]
    fn basis_gradient_matches_finite_differences() {
        // Along a tangent direction e, d/ds Y(normalize(w + s e)) at s = 0 is ∇_t Y · e.
        let h = 1e-3;
        for w in directions() {
            let frame = crate::math::Frame::from_normal(w);
            let grads = basis_gradient(w);
            for e in [frame.x, frame.y] {
                let plus = basis((w + e * h).normalize());
                let minus = basis((w - e * h).normalize());
                for k in 0..SH_COEFFICIENTS {
                    let numeric = (plus[k] - minus[k]) / (2.0 * h);
                    let analytic = grads[k].dot(e);
                    assert!((numeric - analytic).abs() < 2e-3, "w {w} k {k}: {numeric} vs {analytic}");
                }
                // The radial part is removed.
                for g in grads {
                    assert!(g.dot(w).abs() < 1e-5);
                }
            }
        }
    }

    #[test]
    fn constant_sky_gives_pi_everywhere() {
        // L = 1 has exactly L00 = √(4π) · 1, i.e. 1 / Y00.
        let mut sh = Sh9::ZERO;
        sh.c[0] = Color::splat(1.0 / 0.282_095);
        for n in directions() {
            let e = sh.irradiance(n);
            assert!((e - Color::splat(PI)).abs().max_element() < 1e-4, "E({n}) = {e}");
            assert!((sh.radiance(n) - Color::ONE).abs().max_element() < 1e-4);
        }
        // And a numerical projection of the constant reproduces it.
        let projected = project(|_| Color::ONE, 4096);
        for n in directions() {
            assert!((projected.irradiance(n).x - PI).abs() < 0.01 * PI, "projected E({n})");
        }
    }

    #[test]
    fn upper_hemisphere_sky() {
        // L = 1 for z > 0 projects to L00 = 2π·Y00, L10 = π·0.488603 and L20 = 0, whose
        // irradiance is exactly π, 0 and π/2 at +z, −z and the horizon.
        let sh = project(|w| if w.z > 0.0 { Color::ONE } else { Color::ZERO }, 65536);
        let up = sh.irradiance(Vec3::Z).x;
        let down = sh.irradiance(-Vec3::Z).x;
        let side = sh.irradiance(Vec3::X).x;
        assert!((up - PI).abs() < 0.005 * PI, "E(+z) = {up}");
        assert!(down.abs() < 0.005 * PI, "E(-z) = {down}");
        assert!((side - PI / 2.0).abs() < 0.01 * PI, "E(x) = {side}");
    }

    #[test]
    fn degree_two_polynomials_are_reproduced() {
        // Any polynomial of degree ≤ 2 on the sphere lies in the span of the 9 functions
        // (positive here, since `radiance` clamps at 0).
        let f = |w: Vec3| {
            Color::new(
                1.0 + 0.5 * w.x - 0.25 * w.y * w.z + 0.3 * w.z * w.z,
                2.0 - w.y + w.x * w.x - w.y * w.y,
                1.2 + 0.7 * w.x * w.z + 0.1 * w.z,
            )
        };
        let sh = project(f, 65536);
        for w in directions() {
            let expect = f(w);
            let got = sh.radiance(w);
            assert!((got - expect).abs().max_element() < 0.02, "f({w}): {got} vs {expect}");
        }
    }

    #[test]
    fn delta_lights_land_in_the_right_coefficients() {
        // A delta of unit power from +x, +y, +z: L_lm = Y_lm(ω). Only the matching band-1
        // coefficient of the axis is non-zero, with a positive sign, and the irradiance
        // facing the light is the cosine-lobe reconstruction of the delta.
        for (axis, index) in [(Vec3::X, 3), (Vec3::Y, 1), (Vec3::Z, 2)] {
            let mut sh = Sh9::ZERO;
            sh.add_sample(axis, Color::ONE, 1.0);
            for k in 1..4 {
                let expect = if k == index { 0.488_603 } else { 0.0 };
                assert!((sh.c[k].x - expect).abs() < 1e-6, "axis {axis}: coefficient {k} = {}", sh.c[k].x);
            }
            // The true irradiance is 1 facing the delta and 0 facing away; the order-2
            // truncation gives Σ_l Â_l (2l+1)/4π (±1)^l = 1/4 ± 1/2 + 5/16.
            let facing = sh.irradiance(axis).x;
            let away = sh.irradiance(-axis).x;
            assert!((facing - 1.0625).abs() < 1e-4, "axis {axis}: E facing = {facing}");
            assert!((away - 0.0625).abs() < 1e-4, "axis {axis}: E away = {away}");
        }
    }
}
