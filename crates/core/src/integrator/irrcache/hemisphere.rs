//! The hemisphere gather that makes a record: one jittered ray per cell of a stratified
//! cosine hemisphere (M elevation × N azimuth cells of equal projected solid angle, as
//! Ward & Heckbert 1992 and Pixie lay them out), each bringing the radiance a
//! [`CoarseRadiance`] reads where it lands (the photon map, or a path traced on).
//!
//! E = π/(MN) Σ L_jk (cosine-weighted: the cosine cancels the density cos θ/π). The
//! gradients are `gradients`'; the raw radii are the harmonic mean of the hit distances
//! (Ward 1988; a miss counts as infinitely far) and the minimum hit distance over rays
//! more than 10° above the horizon (Tabellion & Lamorlette; Mitsuba 0.6's rule).

use std::f32::consts::{PI, TAU};

use glam::Vec3;

use super::gradients::{self, Cells};
use crate::geometry::ray::offset_origin;
use crate::geometry::Ray;
use crate::integrator::common::CoarseRadiance;
use crate::math::Frame;
use crate::render::RayCounters;
use crate::sampling::Sampler;
use crate::scene::Scene;
use crate::Color;

/// cos 80°: rays closer than 10° to the horizon do not set the minimum distance.
const MIN_DISTANCE_COS: f32 = 0.173_648_2;

/// M × N cells.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct HemisphereLayout {
    pub m: u32,
    pub n: u32,
}

impl HemisphereLayout {
    /// About `rays` cells, M = round(sqrt(rays/π)) by N = round(rays/M) (N ≈ π M, so
    /// cells are roughly square in solid angle, as Pixie's nt × np).
    pub fn for_rays(rays: u32) -> Self {
        let m = ((rays.max(1) as f32 / PI).sqrt().round() as u32).max(1);
        let n = ((rays.max(1) as f32 / m as f32).round() as u32).max(1);
        HemisphereLayout { m, n }
    }

    pub fn rays(&self) -> u32 {
        self.m * self.n
    }
}

/// What one gather measured, in world axes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gathered {
    pub e: Color,
    pub grad_r: [Vec3; 3],
    pub grad_t: [Vec3; 3],
    /// Harmonic mean of the hit distances (∞ when every ray missed).
    pub harmonic_distance: f32,
    /// Minimum hit distance more than 10° above the horizon (∞ when none hit).
    pub min_distance: f32,
}

/// Gathers at `p` over the hemisphere of the unit shading normal `n`; rays leave on the
/// side of the geometric normal `ng` (a cell whose direction falls below it sees
/// nothing). Gradients are computed only when `with_gradients`.
#[allow(clippy::too_many_arguments)]
pub fn gather(
    scene: &Scene,
    p: Vec3,
    n: Vec3,
    ng: Vec3,
    layout: HemisphereLayout,
    source: &dyn CoarseRadiance,
    with_gradients: bool,
    sampler: &mut Sampler,
    counters: &mut RayCounters,
) -> Gathered {
    let (m, nn) = (layout.m as usize, layout.n as usize);
    let frame = Frame::from_normal(n);
    let mut radiance = vec![Color::ZERO; m * nn];
    let mut distance = vec![f32::INFINITY; m * nn];
    let mut sum = Color::ZERO;
    let mut inv_distance = 0.0f64;
    let mut min_distance = f32::INFINITY;
    for j in 0..m {
        for k in 0..nn {
            let u = sampler.next_2d();
            let sin2 = ((j as f32 + u.x) / m as f32).min(1.0);
            let (sin_t, cos_t) = (sin2.sqrt(), (1.0 - sin2).max(0.0).sqrt());
            let phi = TAU * (k as f32 + u.y) / nn as f32;
            let d = frame.to_world(Vec3::new(sin_t * phi.cos(), sin_t * phi.sin(), cos_t));
            if !(d.dot(ng) > 0.0) {
                continue;
            }
            let ray = Ray::new(offset_origin(p, ng, d), d);
            counters.rays += 1;
            let Some(hit) = scene.intersect(&ray) else { continue };
            let l = source.incident(scene, &ray, hit, sampler, counters);
            let l = if l.is_finite() { l.max(Color::ZERO) } else { Color::ZERO };
            let cell = j * nn + k;
            radiance[cell] = l;
            distance[cell] = hit.t;
            sum += l;
            if hit.t > 0.0 {
                inv_distance += 1.0 / hit.t as f64;
            }
            if cos_t > MIN_DISTANCE_COS {
                min_distance = min_distance.min(hit.t);
            }
        }
    }
    let cells = m * nn;
    let e = sum * (PI / cells as f32);
    let harmonic_distance =
        if inv_distance > 0.0 { (cells as f64 / inv_distance) as f32 } else { f32::INFINITY };
    let (grad_r, grad_t) = if with_gradients {
        let c = Cells { m, n: nn, radiance: &radiance, distance: &distance };
        let world = |g: [Vec3; 3]| g.map(|v| frame.to_world(v));
        (world(gradients::rotational(&c)), world(gradients::translational(&c)))
    } else {
        ([Vec3::ZERO; 3], [Vec3::ZERO; 3])
    };
    Gathered { e, grad_r, grad_t, harmonic_distance, min_distance }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layouts_are_near_the_requested_count_and_square_ish() {
        for rays in [1u32, 16, 64, 256, 512, 1024, 4096] {
            let l = HemisphereLayout::for_rays(rays);
            let got = l.rays() as f32;
            assert!(got >= 1.0 && (got - rays as f32).abs() <= 0.1 * rays as f32 + 2.0, "{rays}: {l:?}");
            if rays >= 64 {
                let ratio = l.n as f32 / l.m as f32;
                assert!((2.5..3.8).contains(&ratio), "{rays}: {l:?}");
            }
        }
        assert_eq!(HemisphereLayout::for_rays(512), HemisphereLayout { m: 13, n: 39 });
    }
}
