//! Rays and ray hits, and the origin offset that keeps a spawned ray off its own surface.

use glam::Vec3;

use crate::math::max_abs_component;

/// A ray segment `o + t d` for `t` in `[t_min, t_max]`. `d` need not be normalised, but
/// every ray the integrators trace has a unit direction, so `t` is a distance.
#[derive(Clone, Copy, Debug)]
pub struct Ray {
    pub o: Vec3,
    pub d: Vec3,
    pub t_min: f32,
    pub t_max: f32,
}

impl Ray {
    pub fn new(o: Vec3, d: Vec3) -> Self {
        Ray { o, d, t_min: 0.0, t_max: f32::INFINITY }
    }

    pub fn segment(o: Vec3, d: Vec3, t_max: f32) -> Self {
        Ray { o, d, t_min: 0.0, t_max }
    }

    #[inline]
    pub fn at(&self, t: f32) -> Vec3 {
        self.o + self.d * t
    }
}

/// The closest intersection found by an accelerator: distance, global triangle index and
/// the barycentrics of vertices 1 and 2.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub t: f32,
    pub prim: u32,
    pub b1: f32,
    pub b2: f32,
}

/// Relative epsilon for offsetting ray origins, as a fraction of the position's magnitude.
/// Mitsuba 3 uses 1500 f32 ulps at 1 (≈ 8.9e-5) for the same purpose.
pub const RAY_EPSILON: f32 = 8.9e-5;

/// Moves `p` off the surface with geometric normal `ng`, to the side `dir` points to, by an
/// amount proportional to the float spacing at `p`.
#[inline]
pub fn offset_origin(p: Vec3, ng: Vec3, dir: Vec3) -> Vec3 {
    let eps = RAY_EPSILON * (1.0 + max_abs_component(p));
    if ng.dot(dir) >= 0.0 {
        p + ng * eps
    } else {
        p - ng * eps
    }
}

/// A shadow-ray segment from a surface point to a target point (on a light), shortened at
/// both ends so neither surface occludes itself.
#[inline]
pub fn shadow_segment(p: Vec3, ng: Vec3, target: Vec3, target_ng: Vec3) -> Ray {
    let dir0 = target - p;
    let o = offset_origin(p, ng, dir0);
    let end = offset_origin(target, target_ng, -dir0);
    let d = end - o;
    let dist = d.length();
    Ray { o, d: d / dist, t_min: 0.0, t_max: dist * (1.0 - 1e-4) }
}
