//! Unidirectional path tracing: the ground truth every other method is measured against.
//! At each vertex, next-event estimation (one light sample) and BSDF sampling are combined
//! with the power heuristic; Russian roulette from `rr_depth` on with survival probability
//! min(max throughput, 0.95), as in Mitsuba 3, so images agree with its references.
//! A material with an opacity (Mitsuba `mask`) is passed through stochastically with
//! probability 1 − α without counting a bounce (Mitsuba counts its null lobe as one);
//! shadow rays treat masked surfaces as opaque, and light found behind one is not MIS-weighted.
//!
//! | parameter | default | meaning |
//! |---|---|---|
//! | `max_depth` | -1 | longest path in segments (1: emitters seen directly, 2: direct light); -1 unbounded |
//! | `rr_depth` | 5 | vertex from which Russian roulette may end paths |
//! | `hide_emitters` | false | emitters seen directly from the camera are black |
//! | `strict_normals` | true | accepted for Mitsuba 0.x scenes; Parallax is always strict |
//!
//! `RenderSettings::component` (`--component`) keeps only the direct or the indirect light
//! paths (`render::component`); `max_depth` still bounds them.
//!
//! Scene snippet: `<integrator type="path"><integer name="max_depth" value="-1"/></integrator>`

use super::direct::{emission_mis_weight, escaped_radiance, estimate_direct_if, ShadingPoint};
use super::mask::MaskPassThroughs;
use super::{Integrator, ParamError, Params, PixelEstimator, TraceCounters};
use crate::film::PixelSample;
use crate::geometry::ray::offset_origin;
use crate::geometry::Ray;
use crate::math::Frame;
use crate::render::{self, Cancel, Component, ProgressSink, RenderOutcome, RenderSettings};
use crate::sampling::Sampler;
use crate::scene::Scene;
use crate::Color;

#[derive(Clone, Debug)]
pub struct PathIntegrator {
    pub max_depth: i32,
    pub rr_depth: u32,
    pub hide_emitters: bool,
    /// The name it was created under (`path`, or `direct` for the depth-2 variant).
    pub name: &'static str,
}

impl Default for PathIntegrator {
    fn default() -> Self {
        PathIntegrator { max_depth: -1, rr_depth: 5, hide_emitters: false, name: "path" }
    }
}

impl PathIntegrator {
    pub fn from_params(params: &mut Params) -> Result<Self, ParamError> {
        params.set_integrator("path");
        let d = Self::default();
        let max_depth = params.integer("max_depth", d.max_depth as i64)?;
        if max_depth < -1 || max_depth > i32::MAX as i64 {
            return Err(params.out_of_range("max_depth", "must be -1 (unbounded) or a non-negative depth"));
        }
        let rr_depth = params.integer("rr_depth", d.rr_depth as i64)?;
        if !(1..=u32::MAX as i64).contains(&rr_depth) {
            return Err(params.out_of_range("rr_depth", "must be at least 1"));
        }
        let hide_emitters = params.boolean("hide_emitters", d.hide_emitters)?;
        // Mitsuba 0.x's `strictNormals`: Parallax always requires geometric and shading
        // normals to agree on the side of a direction (`ShadingPoint::sides_agree`).
        if !params.boolean("strict_normals", true)? {
            tracing::warn!(
                "path: strict_normals = false is not supported; normals are always treated strictly"
            );
        }
        Ok(PathIntegrator {
            max_depth: max_depth as i32,
            rr_depth: rr_depth as u32,
            hide_emitters,
            name: "path",
        })
    }
}

impl PathIntegrator {
    /// Mitsuba's `direct` integrator: emission plus one bounce of direct light, which is
    /// this path tracer stopped at depth 2. Its `emitter_samples` and `bsdf_samples` (how
    /// many of each per camera sample) change only the noise, not the expected image;
    /// they are accepted and each pixel sample takes one of each.
    pub fn direct_from_params(params: &mut Params) -> Result<Self, ParamError> {
        params.set_integrator("direct");
        for name in ["emitter_samples", "bsdf_samples", "shading_samples"] {
            if params.integer(name, 1)? < 0 {
                return Err(params.out_of_range(name, "must be non-negative"));
            }
        }
        let hide_emitters = params.boolean("hide_emitters", false)?;
        let _strict = params.boolean("strict_normals", true)?;
        Ok(PathIntegrator { max_depth: 2, rr_depth: u32::MAX, hide_emitters, name: "direct" })
    }
}

impl Integrator for PathIntegrator {
    fn name(&self) -> &'static str {
        self.name
    }

    fn render(
        &self,
        scene: &Scene,
        settings: &RenderSettings,
        progress: &dyn ProgressSink,
        cancel: &Cancel,
    ) -> RenderOutcome {
        let estimator = PathEstimator { params: self, component: settings.component };
        render::render_tiles(scene, &estimator, settings, progress, cancel)
    }
}

/// The path tracer's per-ray estimator: `params` restricted to `component`'s paths.
#[derive(Clone, Copy, Debug)]
pub struct PathEstimator<'a> {
    pub params: &'a PathIntegrator,
    pub component: Component,
}

impl<'a> PathEstimator<'a> {
    /// Every light path (what other methods' gathers read).
    pub fn all(params: &'a PathIntegrator) -> Self {
        PathEstimator { params, component: Component::All }
    }
}

impl PixelEstimator for PathEstimator<'_> {
    fn estimate(
        &self,
        scene: &Scene,
        _pixel: u64,
        mut ray: Ray,
        sampler: &mut Sampler,
        counters: &mut TraceCounters,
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
