//! Unidirectional path tracing with next-event estimation and MIS (Veach 1997, ch. 9), as
//! one camera ray's estimate: the `path` method's, and what `irrcache`'s `gather = path`
//! traces from its gather hits. Russian roulette from `rr_depth`; `max_depth` counts
//! vertices as Mitsuba does (2 = direct light only).

use super::direct::{emission_mis_weight, escaped_radiance, estimate_direct_if, ShadingPoint};
use super::mask::MaskPassThroughs;
use crate::film::PixelSample;
use crate::geometry::ray::offset_origin;
use crate::geometry::Ray;
use crate::math::Frame;
use crate::render::{Component, PixelEstimator, RayCounters};
use crate::sampling::Sampler;
use crate::scene::Scene;
use crate::Color;

/// What a path tracer's paths do.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PathSettings {
    /// Longest path in vertices, Mitsuba's count (-1: unbounded).
    pub max_depth: i32,
    /// Vertex from which Russian roulette may end paths.
    pub rr_depth: u32,
    /// Emitters seen directly by the first ray (and the escaped environment) are black.
    pub hide_emitters: bool,
}

impl Default for PathSettings {
    fn default() -> Self {
        PathSettings { max_depth: -1, rr_depth: 5, hide_emitters: false }
    }
}

/// The path tracer's per-ray estimator: `params` restricted to `component`'s paths.
#[derive(Clone, Copy, Debug)]
pub struct PathEstimator {
    pub params: PathSettings,
    pub component: Component,
}

impl PathEstimator {
    /// Every light path (what other methods' gathers read).
    pub fn all(params: PathSettings) -> Self {
        PathEstimator { params, component: Component::All }
    }
}

impl PixelEstimator for PathEstimator {
    type Tally = ();

    fn estimate(
        &self,
        scene: &Scene,
        _pixel: u64,
        mut ray: Ray,
        sampler: &mut Sampler,
        counters: &mut RayCounters,
        _: &mut (),
    ) -> PixelSample {
        let mut out = PixelSample::default();
        let mut radiance = Color::ZERO;
        let mut throughput = Color::ONE;
        let mut depth: u32 = 0;
        // The previous vertex and how the current ray left it, for MIS on emission hits.
        let mut prev_p = ray.o;
        let mut prev_pdf = 0.0f32;
        let mut prev_delta = true;
        // Surfaces a ray passed through by their opacity (`mask`), bounded for safety.
        let mut masks = MaskPassThroughs::default();
        loop {
            counters.rays += 1;
            let Some(hit) = scene.intersect(&ray) else {
                if (depth > 0 || !self.params.hide_emitters) && self.component.keeps(depth + 1) {
                    radiance += throughput * escaped_radiance(scene, ray.d, prev_pdf, prev_delta);
                }
                break;
            };
            let si = scene.geometry.surface(&hit);
            let wo = -ray.d;

            if let Some((light_index, le)) = scene.emitted(si.prim, si.ng, wo, si.uv) {
                if le != Color::ZERO && self.component.keeps(depth + 1) {
                    if depth == 0 {
                        if !self.params.hide_emitters {
                            radiance += throughput * le;
                        }
                    } else if prev_delta {
                        radiance += throughput * le;
                    } else {
                        let w = emission_mis_weight(scene, light_index, prev_p, prev_pdf, si.p, si.ng);
                        radiance += throughput * le * w;
                    }
                }
            }

            let material = scene.material(si.prim);
            if let Some(beyond) = masks.pass(material, &si, &ray, sampler) {
                // Reached only by passing (shadow rays see masks as opaque): no MIS.
                prev_delta = true;
                ray = beyond;
                continue;
            }
            let bsdf = material.at(si.uv);
            if depth == 0 {
                out.albedo = bsdf.bsdf.albedo();
                out.normal = si.ns;
            }
            depth += 1;
            let max_depth = self.params.max_depth;
            if (max_depth >= 0 && depth >= max_depth as u32) || !self.component.keeps_longer_than(depth) {
                break;
            }
            let frame = Frame::from_normal(si.ns);
            let wo_local = frame.to_local(wo);
            let sp = ShadingPoint { p: si.p, ng: si.ng, frame, wo_local, bsdf: &bsdf };
            if !sp.sides_agree(wo, wo_local) {
                break;
            }

            let keep = self.component.keeps(depth + 1);
            radiance += throughput * estimate_direct_if(keep, scene, &sp, sampler, counters);

            let u_lobe = sampler.next_1d();
            let u = sampler.next_2d();
            let Some(bs) = bsdf.sample(wo_local, u_lobe, u) else {
                break;
            };
            let wi = frame.to_world(bs.wi);
            if !sp.sides_agree(wi, bs.wi) {
                break;
            }
            throughput *= bs.f * (bs.wi.z.abs() / bs.pdf);
            prev_p = si.p;
            prev_pdf = bs.pdf;
            prev_delta = bs.is_delta;
            ray = Ray::new(offset_origin(si.p, si.ng, wi), wi);

            let u_rr = sampler.next_1d();
            if depth >= self.params.rr_depth {
                let q = throughput.max_element().min(0.95);
                if !(u_rr < q) {
                    break;
                }
                throughput /= q;
            }
        }
        out.radiance = radiance;
        out
    }
}
