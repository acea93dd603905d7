//! The point-to-polygon form factor of the near field (`method.md` §3): from a
//! differential area at P with unit normal n to a polygon, by Lambert's contour formula
//! (Baum, Rushmeier & Winget 1989, eq. 3; Pixie's `CTriangleHash`):
//!
//! ```text
//! F = (1 / 2π) · |Σ_i θ_i · n · normalize(a_i × b_i)|,  a_i = v_i − P, b_i = v_{i+1} − P,
//! θ_i = atan2(|a_i × b_i|, a_i · b_i),
//! ```
//!
//! after clipping the polygon to the half-space above P's tangent plane (the formula
//! integrates cos θ_P over the polygon's solid angle and would count the part below the
//! horizon negatively). F is dimensionless: the fraction of a Lambertian receiver's
//! irradiance a uniformly bright polygon of radiance L delivers, E = π L F.

use std::f32::consts::PI;

use glam::Vec3;

/// Largest vertex count a triangle clipped by one plane can have.
pub const MAX_CLIPPED: usize = 4;

/// A small polygon on the stack.
#[derive(Clone, Copy, Debug, Default)]
pub struct Polygon {
    pub vertices: [Vec3; MAX_CLIPPED],
    pub len: usize,
}

impl Polygon {
    pub fn vertices(&self) -> &[Vec3] {
        &self.vertices[..self.len]
    }

    /// Mean of the vertices (a point inside a convex polygon).
    pub fn centre(&self) -> Vec3 {
        self.vertices().iter().copied().sum::<Vec3>() / self.len.max(1) as f32
    }

    fn push(&mut self, v: Vec3) {
        self.vertices[self.len] = v;
        self.len += 1;
    }
}

/// The part of triangle `v` on the side of the plane through `p` with normal `n` that
/// `n` points to (Sutherland–Hodgman against one plane); empty when nothing lies above.
pub fn clip_above(v: &[Vec3; 3], p: Vec3, n: Vec3) -> Polygon {
    let h = [(v[0] - p).dot(n), (v[1] - p).dot(n), (v[2] - p).dot(n)];
    let mut out = Polygon::default();
    if h.iter().all(|&x| x >= 0.0) {
        out.vertices[..3].copy_from_slice(v);
        out.len = 3;
        return out;
    }
    for i in 0..3 {
        let j = (i + 1) % 3;
        let (a, b, ha, hb) = (v[i], v[j], h[i], h[j]);
        if ha >= 0.0 {
            out.push(a);
        }
        if (ha >= 0.0) != (hb >= 0.0) {
            let t = ha / (ha - hb);
            out.push(a + (b - a) * t);
        }
    }
    // Fewer than 3 vertices: only an edge or a corner touches the plane.
    if out.len < 3 {
        out.len = 0;
    }
    out
}

/// Form factor from the differential area at `p` with unit normal `n` to a polygon that
/// lies entirely on or above its tangent plane (see [`clip_above`]).
pub fn polygon_form_factor(p: Vec3, n: Vec3, polygon: &[Vec3]) -> f32 {
    let k = polygon.len();
    if k < 3 {
        return 0.0;
    }
    let mut sum = 0.0f32;
    for i in 0..k {
        let a = polygon[i] - p;
        let b = polygon[(i + 1) % k] - p;
        let cross = a.cross(b);
        let sin_scaled = cross.length();
        // Zero: P lies on the edge's line (so in the polygon's plane, where F is 0) or the
        // edge is degenerate; the term vanishes either way.
        if !(sin_scaled > 0.0) {
            continue;
        }
        let theta = sin_scaled.atan2(a.dot(b));
        sum += theta * n.dot(cross) / sin_scaled;
    }
    (sum.abs() / (2.0 * PI)).min(1.0)
}

/// Form factor from (p, n) to triangle `v`: clip, then the contour formula.
pub fn triangle_form_factor(p: Vec3, n: Vec3, v: &[Vec3; 3]) -> f32 {
    let clipped = clip_above(v, p, n);
    polygon_form_factor(p, n, clipped.vertices())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::Sampler;

    /// ∫_A max(cos θ_P, 0) |cos θ_t| / (π d²) dA by the midpoint rule on a 4^levels
    /// subdivision of the triangle.
    fn numerical(p: Vec3, n: Vec3, v: &[Vec3; 3], levels: u32) -> f64 {
        let nt = (v[1] - v[0]).cross(v[2] - v[0]).normalize();
        let mut tris = vec![*v];
        for _ in 0..levels {
            let mut next = Vec::with_capacity(tris.len() * 4);
            for t in &tris {
                let m01 = (t[0] + t[1]) * 0.5;
                let m12 = (t[1] + t[2]) * 0.5;
                let m20 = (t[2] + t[0]) * 0.5;
                next.extend([[t[0], m01, m20], [m01, t[1], m12], [m20, m12, t[2]], [m01, m12, m20]]);
            }
            tris = next;
        }
        let mut sum = 0.0f64;
        for t in &tris {
            let area = 0.5 * (t[1] - t[0]).cross(t[2] - t[0]).length() as f64;
            let x = (t[0] + t[1] + t[2]) / 3.0;
            let d = x - p;
            let d2 = d.length_squared() as f64;
            let w = d.normalize();
            let cos_p = (n.dot(w) as f64).max(0.0);
            let cos_t = (nt.dot(w) as f64).abs();
            sum += area * cos_p * cos_t / (std::f64::consts::PI * d2);
        }
        sum
    }

    #[test]
    fn matches_numerical_integration_in_random_configurations() {
        let mut straddling = 0;
        for i in 0..300 {
            let mut s = Sampler::for_domain(0xFF, i, 5);
            let mut point = || Vec3::new(s.next_1d(), s.next_1d(), s.next_1d()) * 2.0 - Vec3::ONE;
            let p = point() * 0.2;
            let n = point().normalize();
            let centre = point() * 1.5;
            let size = 0.05 + 0.6 * (i % 7) as f32 / 6.0;
            let v = [centre + point() * size, centre + point() * size, centre + point() * size];
            let area = 0.5 * (v[1] - v[0]).cross(v[2] - v[0]).length();
            // The midpoint rule needs P well away from the triangle's plane and corners.
            let nt = (v[1] - v[0]).cross(v[2] - v[0]).normalize();
            let plane_distance = (p - v[0]).dot(nt).abs();
            if area < 1e-3 || plane_distance < 0.1 * size.max(0.2) {
                continue;
            }
            let h: Vec<f32> = v.iter().map(|x| (*x - p).dot(n)).collect();
            if h.iter().any(|&x| x > 0.0) && h.iter().any(|&x| x < 0.0) {
                straddling += 1;
            }
            let exact = triangle_form_factor(p, n, &v) as f64;
            let reference = numerical(p, n, &v, 7);
            assert!(
                (exact - reference).abs() < 2e-3 * reference.max(0.01) + 1e-5,
                "case {i}: contour {exact} vs numerical {reference}"
            );
        }
        assert!(straddling > 30, "only {straddling} straddling cases were tested");
    }

    #[test]
    fn small_distant_triangle_is_the_point_to_point_kernel() {
        let p = Vec3::ZERO;
        let n = Vec3::Z;
        let c = Vec3::new(0.3, -0.2, 2.0);
        let nt = Vec3::new(0.1, 0.2, -1.0).normalize();
        let (t, b) = {
            let f = crate::math::Frame::from_normal(nt);
            (f.to_world(Vec3::X), f.to_world(Vec3::Y))
        };
        let e = 1e-3;
        let v = [c + t * e, c + b * e, c - (t + b) * e];
        let area = 0.5 * (v[1] - v[0]).cross(v[2] - v[0]).length();
        let d = c - p;
        let w = d.normalize();
        let expect = area * n.dot(w) * nt.dot(-w) / (PI * d.length_squared());
        let got = triangle_form_factor(p, n, &v);
        assert!((got - expect).abs() < 1e-3 * expect, "{got} vs {expect}");
    }

    #[test]
    fn huge_polygon_covering_the_hemisphere_gives_one() {
        let p = Vec3::new(0.1, 0.2, 0.0);
        let n = Vec3::Z;
        let s = 1e4;
        let quad =
            [Vec3::new(-s, -s, 1.0), Vec3::new(s, -s, 1.0), Vec3::new(s, s, 1.0), Vec3::new(-s, s, 1.0)];
        let f = polygon_form_factor(p, n, &quad);
        assert!((f - 1.0).abs() < 1e-3, "F = {f}");
        // Winding does not change the sign.
        let reversed = [quad[3], quad[2], quad[1], quad[0]];
        assert!((polygon_form_factor(p, n, &reversed) - f).abs() < 1e-6);
    }

    #[test]
    fn below_horizon_and_in_plane_give_zero() {
        let p = Vec3::ZERO;
        let n = Vec3::Z;
        let below = [Vec3::new(0.0, 0.0, -1.0), Vec3::new(1.0, 0.0, -1.0), Vec3::new(0.0, 1.0, -0.5)];
        assert_eq!(triangle_form_factor(p, n, &below), 0.0);
        let in_plane = [Vec3::new(1.0, 0.0, 0.0), Vec3::new(2.0, 0.0, 0.0), Vec3::new(1.0, 1.0, 0.0)];
        assert!(triangle_form_factor(p, n, &in_plane) < 1e-6);
        // A wall standing on P's edge: P lies in its plane, F = 0 (no NaN from θ = π).
        let wall = [Vec3::new(-1.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 0.0, 1.0)];
        let f = triangle_form_factor(p, n, &wall);
        assert!(f.is_finite() && f < 1e-6, "F = {f}");
    }

    #[test]
    fn clipping_keeps_the_part_above() {
        let p = Vec3::ZERO;
        let n = Vec3::Z;
        let v = [Vec3::new(0.0, 0.0, -1.0), Vec3::new(1.0, 0.0, 1.0), Vec3::new(0.0, 1.0, 1.0)];
        let c = clip_above(&v, p, n);
        assert_eq!(c.len, 4);
        assert!(c.vertices().iter().all(|x| x.z >= -1e-6));
    }
}
