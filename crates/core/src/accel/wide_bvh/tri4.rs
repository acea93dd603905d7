//! Four triangles tested against one ray at once: the watertight test of Woop, Benthin and
//! Wald ("Watertight Ray/Triangle Intersection", JCGT 2(1), 2013), the same arithmetic as
//! [`RayShear::intersect`](crate::geometry::triangle::RayShear::intersect) done lane-wise
//! with `wide::f32x4`.
//!
//! Layout: a [`Tri4`] holds the vertices of up to four triangles in structure-of-arrays
//! form, `v[vertex][axis]` with one triangle per lane (160 bytes with the triangle ids).
//! Unused lanes have NaN vertices, which fail every comparison and so never hit.
//!
//! Exactness: every lane performs the scalar test's operations in the same order (Rust
//! does not contract `a * b + c` into an FMA), so the edge functions `u, v, w` are
//! bit-identical to the scalar test and shared edges are decided the same way as in the
//! brute-force oracle. When any edge function of a lane is exactly zero, that lane's edge
//! functions are recomputed in `f64`, as in the scalar test. `t` and the barycentrics are
//! computed as `x * (1 / det)`, again as in the scalar test.

use glam::Vec3;
use wide::{f32x4, CmpEq, CmpGt, CmpLt};

use crate::geometry::Ray;

/// Up to four triangles in SoA layout.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(32))]
pub(super) struct Tri4 {
    /// `v[vertex][axis]`, one triangle per lane.
    pub v: [[f32x4; 3]; 3],
    /// Global triangle index per lane, `u32::MAX` in unused lanes.
    pub prim: [u32; 4],
}

impl Tri4 {
    /// Packs up to four triangles; `tris` yields `(global index, vertices)`.
    pub fn pack(tris: impl Iterator<Item = (u32, [Vec3; 3])>) -> Self {
        let mut v = [[[f32::NAN; 4]; 3]; 3];
        let mut prim = [u32::MAX; 4];
        for (lane, (id, verts)) in tris.take(4).enumerate() {
            prim[lane] = id;
            for (vertex, p) in verts.iter().enumerate() {
                for axis in 0..3 {
                    v[vertex][axis][lane] = p[axis];
                }
            }
        }
        Tri4 { v: v.map(|vertex| vertex.map(f32x4::from)), prim }
    }
}

/// Per-ray constants of the watertight test, splatted across lanes: the axis permutation
/// that makes the largest direction component `z`, and the shear onto +z.
#[derive(Clone, Copy, Debug)]
pub(super) struct Shear4 {
    kx: usize,
    ky: usize,
    kz: usize,
    sx: f32x4,
    sy: f32x4,
    sz: f32x4,
    /// The origin's components in the order `kx, ky, kz`.
    o: [f32x4; 3],
}

impl Shear4 {
    #[inline(always)]
    pub fn new(ray: &Ray) -> Self {
        // Identical to `RayShear::new`.
        let d = ray.d;
        let a = d.abs();
        let kz = if a.x > a.y {
            if a.x > a.z {
                0
            } else {
                2
            }
        } else if a.y > a.z {
            1
        } else {
            2
        };
        let mut kx = (kz + 1) % 3;
        let mut ky = (kx + 1) % 3;
        if d[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        Shear4 {
            kx,
            ky,
            kz,
            sx: f32x4::splat(d[kx] / d[kz]),
            sy: f32x4::splat(d[ky] / d[kz]),
            sz: f32x4::splat(1.0 / d[kz]),
            o: [f32x4::splat(ray.o[kx]), f32x4::splat(ray.o[ky]), f32x4::splat(ray.o[kz])],
        }
    }

    /// The lane-wise test. Returns the bit mask of lanes with a hit in `(t_min, t_max)`,
    /// their `t`, the edge functions `v, w` and `1 / det` (for the barycentrics).
    #[inline(always)]
    fn test(&self, tri: &Tri4, t_min: f32, t_max: f32) -> (i32, f32x4, f32x4, f32x4, f32x4) {
        let (kx, ky, kz) = (self.kx, self.ky, self.kz);
        let [v0, v1, v2] = &tri.v;
        let [ox, oy, oz] = self.o;
        let (sx, sy) = (self.sx, self.sy);
        let (a_x, a_y, a_z) = (v0[kx] - ox, v0[ky] - oy, v0[kz] - oz);
        let (b_x, b_y, b_z) = (v1[kx] - ox, v1[ky] - oy, v1[kz] - oz);
        let (c_x, c_y, c_z) = (v2[kx] - ox, v2[ky] - oy, v2[kz] - oz);
        let ax = a_x - sx * a_z;
        let ay = a_y - sy * a_z;
        let bx = b_x - sx * b_z;
        let by = b_y - sy * b_z;
        let cx = c_x - sx * c_z;
        let cy = c_y - sy * c_z;
        let mut u = cx * by - cy * bx;
        let mut v = ax * cy - ay * cx;
        let mut w = bx * ay - by * ax;
        let zero = f32x4::ZERO;
        let on_edge = u.cmp_eq(zero) | v.cmp_eq(zero) | w.cmp_eq(zero);
        if on_edge.any() {
            (u, v, w) = edge_functions_f64(on_edge.move_mask(), [u, v, w], [ax, ay, bx, by, cx, cy]);
        }
        let negative = u.cmp_lt(zero) | v.cmp_lt(zero) | w.cmp_lt(zero);
        let positive = u.cmp_gt(zero) | v.cmp_gt(zero) | w.cmp_gt(zero);
        let det = u + v + w;
        // Same signs (or zeros) and a non-zero determinant. NaN lanes pass this and fail
        // the `t` comparison below.
        let inside = !(negative & positive).move_mask() & !det.cmp_eq(zero).move_mask() & 0xf;
        if inside == 0 {
            return (0, zero, zero, zero, zero);
        }
        let sz = self.sz;
        let az = sz * a_z;
        let bz = sz * b_z;
        let cz = sz * c_z;
        let t_scaled = u * az + v * bz + w * cz;
        let inv_det = f32x4::ONE / det;
        let t = t_scaled * inv_det;
        let in_range = t.cmp_gt(f32x4::splat(t_min)) & t.cmp_lt(f32x4::splat(t_max));
        (inside & in_range.move_mask(), t, v, w, inv_det)
    }

    /// The nearest hit among the four lanes: `(lane, t, b1, b2)`.
    #[inline(always)]
    pub fn closest(&self, tri: &Tri4, t_min: f32, t_max: f32) -> Option<(usize, f32, f32, f32)> {
        let (mut mask, t, v, w, inv_det) = self.test(tri, t_min, t_max);
        if mask == 0 {
            return None;
        }
        let t = t.to_array();
        let mut best = mask.trailing_zeros() as usize;
        mask &= mask - 1;
        while mask != 0 {
            let lane = mask.trailing_zeros() as usize;
            if t[lane] < t[best] {
                best = lane;
            }
            mask &= mask - 1;
        }
        let inv_det = inv_det.to_array()[best];
        Some((best, t[best], v.to_array()[best] * inv_det, w.to_array()[best] * inv_det))
    }

    /// Whether any lane has a hit in `(t_min, t_max)`.
    #[inline(always)]
    pub fn any(&self, tri: &Tri4, t_min: f32, t_max: f32) -> bool {
        self.test(tri, t_min, t_max).0 != 0
    }
}

/// Recomputes `u, v, w` in double precision in the lanes of `lanes` (the scalar test's
/// fallback when an edge function is exactly zero).
#[cold]
#[inline(never)]
fn edge_functions_f64(lanes: i32, uvw: [f32x4; 3], p: [f32x4; 6]) -> (f32x4, f32x4, f32x4) {
    let [mut u, mut v, mut w] = uvw.map(|x| x.to_array());
    let [ax, ay, bx, by, cx, cy] = p.map(|x| x.to_array());
    let f = |p: f32, q: f32, r: f32, s: f32| (p as f64 * q as f64 - r as f64 * s as f64) as f32;
    for i in 0..4 {
        if lanes & (1 << i) != 0 {
            u[i] = f(cx[i], by[i], cy[i], bx[i]);
            v[i] = f(ax[i], cy[i], ay[i], cx[i]);
            w[i] = f(bx[i], ay[i], by[i], ax[i]);
        }
    }
    (f32x4::from(u), f32x4::from(v), f32x4::from(w))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::triangle::RayShear;
    use crate::sampling::warp::square_to_uniform_sphere;
    use crate::sampling::Sampler;

    /// Every lane agrees exactly with the scalar test, including rays through shared
    /// vertices (where the f64 fallback runs).
    #[test]
    fn lanes_match_the_scalar_test_exactly() {
        for k in 0..20_000u64 {
            let mut s = Sampler::for_domain(21, k, 1);
            let mut tris: Vec<[Vec3; 3]> =
                (0..4).map(|_| [(); 3].map(|_| square_to_uniform_sphere(s.next_2d()))).collect();
            if k % 4 == 0 {
                tris[1][0] = tris[0][0];
            }
            let n = 1 + (k % 4) as usize;
            let block = Tri4::pack(tris.iter().take(n).enumerate().map(|(i, t)| (i as u32, *t)));
            let o = square_to_uniform_sphere(s.next_2d()) * 2.0;
            let target = if k % 4 == 0 { tris[0][0] } else { square_to_uniform_sphere(s.next_2d()) * 0.3 };
            let ray = Ray::new(o, (target - o).normalize());
            let scalar = RayShear::new(&ray);
            let expected = tris
                .iter()
                .take(n)
                .enumerate()
                .filter_map(|(i, t)| scalar.intersect(t[0], t[1], t[2], 0.0, f32::INFINITY).map(|h| (i, h)))
                .min_by(|a, b| a.1 .0.total_cmp(&b.1 .0));
            let got = Shear4::new(&ray).closest(&block, 0.0, f32::INFINITY);
            assert_eq!(got.map(|(lane, t, b1, b2)| (lane, (t, b1, b2))), expected, "ray {k}");
            assert_eq!(Shear4::new(&ray).any(&block, 0.0, f32::INFINITY), expected.is_some());
        }
    }
}
