//! Pure-Rust backend on the obvhs crate: a compressed 8-wide BVH (Ylitie et al. 2017) built
//! by PLOC with reinsertion, traversed with our watertight triangle test. Triangles are
//! stored in the BVH's leaf order so a leaf's triangles sit together in memory.
//!
//! obvhs' CWBVH was reported to miss hits very close to the ray origin (contact shadows).
//! The cause: its node test clamps a child box's entry distance to at least an absolute
//! 1e-4 (`cwbvh/node.rs` and `cwbvh/simd.rs`, `EPSILON`, marked "ray.tmin?"), so a box the
//! ray leaves within 1e-4 of its origin is culled with every hit inside it. We trace a ray
//! whose origin is moved back by `ORIGIN_SHIFT` > 1e-4 and shift distances back, while the
//! triangle test itself runs on the unshifted ray. A second fault: a direction component
//! of -0.0 gets a negative reciprocal (`safe_inverse` uses `signum`) while the node test
//! picks slab ends by `direction < 0.0`, which is false for -0.0; the slab is inverted and
//! every box is missed (rays straight down on a floor). Adding +0.0 turns -0.0 into +0.0.
//! `tests/integration/accel.rs` checks
//! this backend against the brute-force oracle on exactly such rays.

use std::time::Duration;

use glam::{Vec3, Vec3A};
use obvhs::aabb::Aabb;
use obvhs::cwbvh::CwBvh;
use obvhs::ray::RayHit;
use obvhs::BvhBuildParams;

use super::Accelerator;
use crate::geometry::triangle::RayShear;
use crate::geometry::{Geometry, Hit, Ray};

/// How far back along the ray the BVH traversal starts (see the module docs).
const ORIGIN_SHIFT: f32 = 2e-4;

pub struct ObvhsBvh {
    bvh: CwBvh,
    /// Triangle vertices in BVH primitive order.
    triangles: Vec<[Vec3; 3]>,
}

impl ObvhsBvh {
    pub fn new(geometry: &Geometry) -> Self {
        // Boxes are padded so none is flat: CWBVH's quantised child boxes lose hits near
        // the ray origin on zero-thickness, axis-aligned nodes (an axis-aligned floor),
        // which shows as light leaking through contact shadows.
        let (lo, hi) = geometry.bounds();
        let pad = Vec3A::splat(1e-6 * (hi - lo).max_element().max(1e-6) + 1e-7);
        let boxes: Vec<Aabb> = (0..geometry.triangle_count() as u32)
            .map(|i| {
                let [a, b, c] = geometry.vertices(i);
                let mut bb = Aabb::from_points(&[a.into(), b.into(), c.into()]);
                bb.min -= pad;
                bb.max += pad;
                bb
            })
            .collect();
        let mut build_time = Duration::ZERO;
        let bvh = obvhs::cwbvh::builder::build_cwbvh(&boxes, BvhBuildParams::medium_build(), &mut build_time);
        let triangles = bvh.primitive_indices.iter().map(|&i| geometry.vertices(i)).collect();
        ObvhsBvh { bvh, triangles }
    }

    /// The traversal ray: origin moved back by `ORIGIN_SHIFT` (for unit directions; the
    /// shift is in units of `t`), limits shifted to match.
    fn to_obvhs(ray: &Ray) -> obvhs::ray::Ray {
        let o = ray.o - ray.d * ORIGIN_SHIFT;
        let d = Vec3A::from(ray.d) + Vec3A::ZERO;
        obvhs::ray::Ray::new(Vec3A::from(o), d, ray.t_min + ORIGIN_SHIFT, ray.t_max + ORIGIN_SHIFT)
    }
}

impl Accelerator for ObvhsBvh {
    fn name(&self) -> &'static str {
        "obvhs"
    }

    fn intersect(&self, ray: &Ray) -> Option<Hit> {
        if self.triangles.is_empty() {
            return None;
        }
        let shear = RayShear::new(ray);
        let mut hit = RayHit::none();
        let mut bary = (0.0f32, 0.0f32);
        let t_min = ray.t_min;
        let found = self.bvh.ray_traverse(Self::to_obvhs(ray), &mut hit, |r, id| {
            let [a, b, c] = self.triangles[id];
            match shear.intersect(a, b, c, t_min, r.tmax - ORIGIN_SHIFT) {
                // Accept exactly when the traversal will (the shift can round).
                Some((t, b1, b2)) if t + ORIGIN_SHIFT < r.tmax => {
                    bary = (b1, b2);
                    t + ORIGIN_SHIFT
                }
                _ => f32::INFINITY,
            }
        });
        // `bary` belongs to the last accepted candidate, which is the closest: traversal
        // only accepts a candidate nearer than every earlier one.
        found.then(|| Hit {
            t: hit.t - ORIGIN_SHIFT,
            prim: self.bvh.primitive_indices[hit.primitive_id as usize],
            b1: bary.0,
            b2: bary.1,
        })
    }

    fn occluded(&self, ray: &Ray) -> bool {
        if self.triangles.is_empty() {
            return false;
        }
        let shear = RayShear::new(ray);
        let t_min = ray.t_min;
        !self.bvh.ray_traverse_miss(Self::to_obvhs(ray), |r, id| {
            let [a, b, c] = self.triangles[id];
            shear
                .intersect(a, b, c, t_min, r.tmax - ORIGIN_SHIFT)
                .map_or(f32::INFINITY, |h| h.0 + ORIGIN_SHIFT)
        })
    }
}
