//! Ray–triangle intersection: the watertight test of Woop, Benthin and Wald, "Watertight
//! Ray/Triangle Intersection", JCGT 2(1), 2013. Rays through a shared edge or vertex hit at
//! least one of the triangles that share it, so light does not leak through meshes.
//! Both faces are hit (no culling); the integrators decide what a back face means.

use glam::Vec3;

use super::ray::Ray;

/// Per-ray constants of the watertight test: the axis permutation that makes the ray's
/// largest direction component `z`, and the shear that maps the ray onto +z.
#[derive(Clone, Copy, Debug)]
pub struct RayShear {
    kx: usize,
    ky: usize,
    kz: usize,
    sx: f32,
    sy: f32,
    sz: f32,
    origin: Vec3,
}

impl RayShear {
    #[inline]
    pub fn new(ray: &Ray) -> Self {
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
        RayShear { kx, ky, kz, sx: d[kx] / d[kz], sy: d[ky] / d[kz], sz: 1.0 / d[kz], origin: ray.o }
    }

    /// `(t, b1, b2)` for a hit with `t_min < t < t_max`; barycentrics of v1 and v2.
    #[inline]
    pub fn intersect(&self, v0: Vec3, v1: Vec3, v2: Vec3, t_min: f32, t_max: f32) -> Option<(f32, f32, f32)> {
        let a = v0 - self.origin;
        let b = v1 - self.origin;
        let c = v2 - self.origin;
        let (kx, ky, kz) = (self.kx, self.ky, self.kz);
        let ax = a[kx] - self.sx * a[kz];
        let ay = a[ky] - self.sy * a[kz];
        let bx = b[kx] - self.sx * b[kz];
        let by = b[ky] - self.sy * b[kz];
        let cx = c[kx] - self.sx * c[kz];
        let cy = c[ky] - self.sy * c[kz];
        let mut u = cx * by - cy * bx;
        let mut v = ax * cy - ay * cx;
        let mut w = bx * ay - by * ax;
        if u == 0.0 || v == 0.0 || w == 0.0 {
            // Edge case: redo the 2D edge functions in double precision so shared edges
            // are decided consistently.
            let f = |p: f32, q: f32, r: f32, s: f32| (p as f64 * q as f64 - r as f64 * s as f64) as f32;
            u = f(cx, by, cy, bx);
            v = f(ax, cy, ay, cx);
            w = f(bx, ay, by, ax);
        }
        if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
            return None;
        }
        let det = u + v + w;
        if det == 0.0 {
            return None;
        }
        let az = self.sz * a[kz];
        let bz = self.sz * b[kz];
        let cz = self.sz * c[kz];
        let t_scaled = u * az + v * bz + w * cz;
        let inv_det = 1.0 / det;
        let t = t_scaled * inv_det;
        if !(t > t_min && t < t_max) {
            return None;
        }
        Some((t, v * inv_det, w * inv_det))
    }
}

/// One-shot intersection of `ray` with a triangle.
#[inline]
pub fn intersect_triangle(ray: &Ray, v0: Vec3, v1: Vec3, v2: Vec3) -> Option<(f32, f32, f32)> {
    RayShear::new(ray).intersect(v0, v1, v2, ray.t_min, ray.t_max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hits_inside_and_reports_barycentrics() {
        let (v0, v1, v2) = (Vec3::ZERO, Vec3::X, Vec3::Y);
        let ray = Ray::new(Vec3::new(0.25, 0.5, 1.0), -Vec3::Z);
        let (t, b1, b2) = intersect_triangle(&ray, v0, v1, v2).unwrap();
        assert!((t - 1.0).abs() < 1e-6);
        assert!((b1 - 0.25).abs() < 1e-6 && (b2 - 0.5).abs() < 1e-6);
        // Back face too.
        let ray = Ray::new(Vec3::new(0.25, 0.5, -1.0), Vec3::Z);
        assert!(intersect_triangle(&ray, v0, v1, v2).is_some());
    }

    #[test]
    fn misses_outside_and_outside_the_segment() {
        let (v0, v1, v2) = (Vec3::ZERO, Vec3::X, Vec3::Y);
        assert!(intersect_triangle(&Ray::new(Vec3::new(0.8, 0.8, 1.0), -Vec3::Z), v0, v1, v2).is_none());
        let short = Ray::segment(Vec3::new(0.2, 0.2, 1.0), -Vec3::Z, 0.5);
        assert!(intersect_triangle(&short, v0, v1, v2).is_none());
    }

    #[test]
    fn shared_edge_never_leaks() {
        // Two triangles sharing the diagonal of a unit square; rays exactly on the diagonal.
        let (a, b, c, d) = (Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y);
        for i in 1..100 {
            let s = i as f32 / 100.0;
            let ray = Ray::new(Vec3::new(s, s, 1.0), Vec3::new(0.0, 0.0, -1.0));
            let hit1 = intersect_triangle(&ray, a, b, c).is_some();
            let hit2 = intersect_triangle(&ray, a, c, d).is_some();
            assert!(hit1 || hit2, "leak at {s}");
        }
    }
}
