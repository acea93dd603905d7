//! The brute-force oracle: every query tests every triangle. Correct by construction,
//! used to check the real backends.

use glam::Vec3;

use super::Accelerator;
use crate::geometry::triangle::RayShear;
use crate::geometry::{Geometry, Hit, Ray};

pub struct BruteForce {
    triangles: Vec<[Vec3; 3]>,
}

impl BruteForce {
    pub fn new(geometry: &Geometry) -> Self {
        let triangles = (0..geometry.triangle_count() as u32).map(|i| geometry.vertices(i)).collect();
        BruteForce { triangles }
    }
}

impl Accelerator for BruteForce {
    fn name(&self) -> &'static str {
        "brute"
    }

    fn intersect(&self, ray: &Ray) -> Option<Hit> {
        let shear = RayShear::new(ray);
        let mut best: Option<Hit> = None;
        let mut t_max = ray.t_max;
        for (i, [a, b, c]) in self.triangles.iter().enumerate() {
            if let Some((t, b1, b2)) = shear.intersect(*a, *b, *c, ray.t_min, t_max) {
                t_max = t;
                best = Some(Hit { t, prim: i as u32, b1, b2 });
            }
        }
        best
    }

    fn occluded(&self, ray: &Ray) -> bool {
        let shear = RayShear::new(ray);
        self.triangles.iter().any(|[a, b, c]| shear.intersect(*a, *b, *c, ray.t_min, ray.t_max).is_some())
    }
}
