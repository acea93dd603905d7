//! Irradiance gradients from a stratified cosine hemisphere (Ward & Heckbert 1992, with
//! Křivánek et al. 2005's correction of the azimuthal term for cosine-weighted cells).
//!
//! The hemisphere (local frame, normal +z) has M elevation × N azimuth cells of equal
//! projected solid angle π/(MN): cell (j, k) spans sin²θ ∈ [j/M, (j+1)/M] and
//! φ ∈ [2πk/N, 2π(k+1)/N]. Each cell holds the radiance L_jk its ray brought and the
//! distance r_jk to what it hit (∞ on a miss). The radiance is taken constant over a
//! cell (Ward & Heckbert's model), and both gradients are derivatives of
//! E = Σ L_jk · π/(MN) under that model (for translation, with Ward & Heckbert's
//! assumption on how fast each cell boundary moves):
//!
//! * **Rotation** (tilting the normal by α about a tangent axis a moves the cosine
//!   weight, not the cells): ∇_r E = Σ_jk L_jk ∫_cell sinθ v(φ) dω, with
//!   v(φ) = (−sin φ, cos φ, 0). Per cell that is (∫ sin²θ dθ)·(∫ v dφ), evaluated exactly;
//!   the form π/(MN) Σ tanθ_jk v_k L_jk (Ward & Heckbert; Mitsuba) estimates the same
//!   integral from each cell's one sample, with a 1/cos θ that grows at the horizon.
//! * **Translation** (moving the point moves what each cell boundary sees, at an angular
//!   speed 1/r of the nearer of the two cells it separates):
//!   * between cells (j−1, k) and (j, k), at sin²θ_j = j/M:
//!     (∫ u dφ) · sinθ_j cos²θ_j · (L_jk − L_{j−1,k}) / min(r_jk, r_{j−1,k}),
//!     u(φ) = (cos φ, sin φ, 0), j = 1 … M−1 (Mitsuba starts at j = 2, which looks like
//!     an off-by-one: research notes §5.1);
//!   * between cells (j, k−1) and (j, k), at φ_k = 2πk/N:
//!     v(φ_k) · (sinθ_{j+1} − sinθ_j) · (L_jk − L_{j,k−1}) / min(r_jk, r_{j,k−1}).
//!     The factor ∫ cosθ dθ = sinθ_{j+1} − sinθ_j over the cell's elevation range is
//!     what Křivánek et al. approximate by cosθ_j (cosθ_j− − cosθ_j+)/sinθ_j; Ward &
//!     Heckbert's original lacks the cosine.
//!
//! Both are returned in the local frame (z component 0), one vector per colour channel.
//! The unit tests check them against closed forms: a sky L = 1 + ω_x (∇_r E = 2π/3 ŷ,
//! within 1% with 24 × 72 cells) and a ceiling whose radiance ramps along x
//! (∇_t E = π c x̂, within 3% with 16 × 48 and with 32 × 96 cells).

use glam::Vec3;

use crate::Color;

/// The radiances and hit distances of a stratified cosine hemisphere, cell (j, k) at
/// index j·n + k.
#[derive(Clone, Copy, Debug)]
pub struct Cells<'a> {
    pub m: usize,
    pub n: usize,
    pub radiance: &'a [Color],
    pub distance: &'a [f32],
}

/// Elevation boundaries: sin θ_j and θ_j for sin²θ_j = j/M, j = 0 … M.
fn elevation_bounds(m: usize) -> Vec<(f32, f32)> {
    (0..=m)
        .map(|j| {
            let s = (j as f32 / m as f32).sqrt().min(1.0);
            (s, s.asin())
        })
        .collect()
}

#[inline]
fn add(grad: &mut [Vec3; 3], dir: Vec3, amount: Color) {
    for c in 0..3 {
        grad[c] += dir * amount[c];
    }
}

/// ∇_r E in the local frame, per channel.
pub fn rotational(cells: &Cells<'_>) -> [Vec3; 3] {
    let (m, n) = (cells.m, cells.n);
    let theta = elevation_bounds(m);
    let dphi = std::f32::consts::TAU / n as f32;
    let mut grad = [Vec3::ZERO; 3];
    for k in 0..n {
        let (a, b) = (k as f32 * dphi, (k + 1) as f32 * dphi);
        let v = Vec3::new(b.cos() - a.cos(), b.sin() - a.sin(), 0.0);
        for j in 0..m {
            let (ta, tb) = (theta[j].1, theta[j + 1].1);
            let sin2 = 0.5 * (tb - ta) - 0.25 * ((2.0 * tb).sin() - (2.0 * ta).sin());
            add(&mut grad, v * sin2, cells.radiance[j * n + k]);
        }
    }
    grad
}

/// ∇_t E in the local frame, per channel.
pub fn translational(cells: &Cells<'_>) -> [Vec3; 3] {
    let (m, n) = (cells.m, cells.n);
    let theta = elevation_bounds(m);
    let dphi = std::f32::consts::TAU / n as f32;
    let at = |j: usize, k: usize| j * n + k;
    let mut grad = [Vec3::ZERO; 3];
    for k in 0..n {
        let (a, b) = (k as f32 * dphi, (k + 1) as f32 * dphi);
        // ∫ u dφ over the cell's azimuth range.
        let u = Vec3::new(b.sin() - a.sin(), a.cos() - b.cos(), 0.0);
        for (j, &(s, _)) in theta.iter().enumerate().take(m).skip(1) {
            let cos2 = 1.0 - j as f32 / m as f32;
            let r = cells.distance[at(j, k)].min(cells.distance[at(j - 1, k)]);
            let dl = cells.radiance[at(j, k)] - cells.radiance[at(j - 1, k)];
            add(&mut grad, u * (s * cos2 / r), dl);
        }
        if n > 1 {
            let prev = (k + n - 1) % n;
            let v = Vec3::new(-a.sin(), a.cos(), 0.0);
            for j in 0..m {
                let r = cells.distance[at(j, k)].min(cells.distance[at(j, prev)]);
                let dl = cells.radiance[at(j, k)] - cells.radiance[at(j, prev)];
                add(&mut grad, v * ((theta[j + 1].0 - theta[j].0) / r), dl);
            }
        }
    }
    grad
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f32::consts::{PI, TAU};

    /// The local direction through the middle of cell (j, k).
    fn centre(m: usize, n: usize, j: usize, k: usize) -> Vec3 {
        let sin_t = ((j as f32 + 0.5) / m as f32).sqrt();
        let cos_t = (1.0 - sin_t * sin_t).sqrt();
        let phi = TAU * (k as f32 + 0.5) / n as f32;
        Vec3::new(sin_t * phi.cos(), sin_t * phi.sin(), cos_t)
    }

    fn fill(m: usize, n: usize, f: impl Fn(Vec3) -> (f32, f32)) -> (Vec<Color>, Vec<f32>) {
        let mut l = Vec::new();
        let mut r = Vec::new();
        for j in 0..m {
            for k in 0..n {
                let (li, ri) = f(centre(m, n, j, k));
                l.push(Color::splat(li));
                r.push(ri);
            }
        }
        (l, r)
    }

    #[test]
    fn rotational_gradient_of_a_linear_sky() {
        // L(ω) = 1 + ω_x: E(n) = π + (2π/3) n_x, so tilting z toward x about the axis y
        // raises E at the rate 2π/3: ∇_r E = (0, 2π/3, 0).
        let (m, n) = (24, 72);
        let (l, r) = fill(m, n, |w| (1.0 + w.x, f32::INFINITY));
        let g = rotational(&Cells { m, n, radiance: &l, distance: &r })[0];
        let expected = Vec3::new(0.0, 2.0 * PI / 3.0, 0.0);
        eprintln!("rotational gradient of 1 + ω_x: {g} (exact {expected})");
        assert!((g - expected).length() < 0.01 * expected.length(), "{g} vs {expected}");
        // A constant sky has none.
        let (l, r) = fill(m, n, |_| (1.0, 1.0));
        assert!(rotational(&Cells { m, n, radiance: &l, distance: &r })[0].length() < 1e-4);
    }

    #[test]
    fn translational_gradient_under_a_ceiling_with_a_radiance_ramp() {
        // A ceiling at height h whose radiance grows along x, L(q) = 1 + c q_x: under it
        // E(x) = π (1 + c x), so ∇_t E = (π c, 0, 0); every direction sees the ceiling at
        // r = h / cos θ. Both boundary sums contribute half (module docs).
        let (h, c) = (0.7f32, 0.4f32);
        for (m, n) in [(16, 48), (32, 96)] {
            let (l, r) = fill(m, n, |w| (1.0 + c * h * w.x / w.z, h / w.z));
            let g = translational(&Cells { m, n, radiance: &l, distance: &r })[0];
            let expected = Vec3::new(PI * c, 0.0, 0.0);
            eprintln!("translational gradient under the ramp, {m}x{n} cells: {g} (exact {expected})");
            assert!((g - expected).length() < 0.03 * expected.length(), "{m}x{n}: {g} vs {expected}");
        }
        // Constant radiance at any distances: no gradient.
        let (l, r) = fill(8, 24, |w| (2.0, 0.1 + w.x.abs()));
        assert!(translational(&Cells { m: 8, n: 24, radiance: &l, distance: &r })[0].length() < 1e-5);
    }
}
