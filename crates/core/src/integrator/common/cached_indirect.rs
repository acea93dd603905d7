//! Camera paths whose indirect diffuse light comes from a cache, the render pass shared
//! by `decomp` and `irrcache`: paths as in the path tracer (next-event estimation with
//! MIS at every vertex, delta and glossy vertices continue by BSDF sampling, Russian
//! roulette from `RR_DEPTH`); at the first *diffuse* vertex (a `diffuse` BSDF, seen from
//! a side it scatters on) the path stops and adds (ρ/π)·E_indirect from the method, plus
//! the MIS-weighted emission its BSDF sample finds (the other half of direct light).
//! Paths that meet no diffuse surface within `MAX_DEPTH` vertices end there.
//!
//! `component` (`render::component`) drops the other component's terms. The `direct`
//! image still computes the cache's estimates (and throws them away), since a cache that
//! grows during the render (`irrcache`) draws the sample's random numbers for its new
//! records; the `indirect` image skips the first vertex's light sample and its BSDF-sampled
//! emission ray.

use std::f32::consts::PI;

use glam::Vec3;

use super::diffuse_vertex::{DiffuseVertex, MAX_DEPTH};
use super::direct::{
    bsdf_sampled_emission, emission_mis_weight, escaped_radiance, estimate_direct_if, ShadingPoint,
};
use super::mask::MaskPassThroughs;
use crate::bsdf::Bsdf;
use crate::film::{PixelSample, AUX_LAYERS};
use crate::geometry::ray::offset_origin;
use crate::geometry::Ray;
use crate::image::Image;
use crate::math::Frame;
use crate::render::{Component, PixelEstimator, RayCounters, Tally};
use crate::sampling::Sampler;
use crate::scene::Scene;
use crate::Color;

/// Vertex from which Russian roulette may end glossy chains.
pub const RR_DEPTH: u32 = 5;

/// A method's indirect irradiance at diffuse vertices.
pub trait IndirectIrradiance: Sync {
    /// What the method counts per tile.
    type Tally: Tally;

    /// E_indirect (W/m²) at `vertex`, the first diffuse vertex of a sample of film pixel
    /// `pixel`, and the method's layer values there (`PixelSample::aux`).
    fn indirect(
        &self,
        scene: &Scene,
        pixel: u64,
        vertex: &DiffuseVertex,
        sampler: &mut Sampler,
        counters: &mut RayCounters,
        tally: &mut Self::Tally,
    ) -> (Color, [Color; AUX_LAYERS]);
}

/// A layer that is 1 in the 3×3 pixels around every point of `points` visible from the
/// camera (where a cache's samples or records are, like the paper's figures).
pub fn visible_points_layer(scene: &Scene, points: impl Iterator<Item = Vec3>) -> Image {
    let crop = scene.film_window();
    let mut data = vec![Vec3::ZERO; crop.width as usize * crop.height as usize];
    let eye = scene.camera.origin();
    for p in points {
        let Some(film) = scene.camera.project(p) else { continue };
        let to = p - eye;
        let dist = to.length();
        // Visible: nothing between the eye and a point just in front of it.
        if scene.occluded(&Ray::segment(eye, to / dist, dist * 0.98)) {
            continue;
        }
        let (cx, cy) = (film.x as i64 - crop.x as i64, film.y as i64 - crop.y as i64);
        for dy in -1..=1 {
            for dx in -1..=1 {
                let (px, py) = (cx + dx, cy + dy);
                if px >= 0 && py >= 0 && px < crop.width as i64 && py < crop.height as i64 {
                    data[py as usize * crop.width as usize + px as usize] = Vec3::ONE;
                }
            }
        }
    }
    Image::from_pixels(crop.width, crop.height, data)
}

/// The per-ray estimator over a method's cache.
pub struct CachedIndirectPaths<'a, I: ?Sized> {
    pub indirect: &'a I,
    /// The light paths the image keeps.
    pub component: Component,
}

impl<I: IndirectIrradiance + ?Sized> PixelEstimator for CachedIndirectPaths<'_, I> {
    type Tally = I::Tally;

    fn estimate(
        &self,
        scene: &Scene,
        pixel: u64,
        mut ray: Ray,
        sampler: &mut Sampler,
        counters: &mut RayCounters,
        tally: &mut I::Tally,
    ) -> PixelSample {
        let mut out = PixelSample::default();
        let mut radiance = Color::ZERO;
        let mut throughput = Color::ONE;
        let mut depth = 0u32;
        let mut prev_p = ray.o;
        let mut prev_pdf = 0.0f32;
        let mut prev_delta = true;
        let mut masks = MaskPassThroughs::default();
        let mut layers_done = false;
        while depth < MAX_DEPTH {
            counters.rays += 1;
            let Some(hit) = scene.intersect(&ray) else {
                if self.component.keeps(depth + 1) {
                    radiance += throughput * escaped_radiance(scene, ray.d, prev_pdf, prev_delta);
                }
                break;
            };
            let si = scene.geometry.surface(&hit);
            let wo = -ray.d;
            if let Some((light, le)) =
                scene.emitted(si.prim, si.ng, wo, si.uv).filter(|_| self.component.keeps(depth + 1))
            {
                let w = if prev_delta {
                    1.0
                } else {
                    emission_mis_weight(scene, light, prev_p, prev_pdf, si.p, si.ng)
                };
                radiance += throughput * le * w;
            }
            let material = scene.material(si.prim);
            if let Some(beyond) = masks.pass(material, &si, &ray, sampler) {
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
            let frame = Frame::from_normal(si.ns);
            let wo_local = frame.to_local(wo);
            let sp = ShadingPoint { p: si.p, ng: si.ng, frame, wo_local, bsdf: &bsdf };
            if !sp.sides_agree(wo, wo_local) {
                break;
            }
            // Paths from here have at least depth + 1 segments: a light sample exactly that.
            let direct_here = self.component.keeps(depth + 1);
            radiance += throughput * estimate_direct_if(direct_here, scene, &sp, sampler, counters);
            let diffuse = match &bsdf.bsdf {
                Bsdf::Diffuse(d) => Some(d.reflectance),
                _ => None,
            };
            if let Some(rho) = diffuse {
                if wo_local.z > 0.0 || bsdf.two_sided {
                    let side = wo_local.z.signum();
                    let vertex = DiffuseVertex { p: si.p, n: si.ns * side, ng: si.ng * side, prim: si.prim };
                    let (e, layers) = self.indirect.indirect(scene, pixel, &vertex, sampler, counters, tally);
                    // Light that reached the vertex after a bounce: at least depth + 2 segments.
                    radiance += throughput * rho * (self.component.weight(depth + 2) / PI) * e;
                    if !layers_done {
                        out.aux = layers;
                        layers_done = true;
                    }
                }
            }
            let u_lobe = sampler.next_1d();
            let u = sampler.next_2d();
            let Some(bs) = bsdf.sample(wo_local, u_lobe, u) else {
                break;
            };
            let wi = frame.to_world(bs.wi);
            if !sp.sides_agree(wi, bs.wi) {
                break;
            }
            let weight = bs.f * (bs.wi.z.abs() / bs.pdf);
            let next = Ray::new(offset_origin(si.p, si.ng, wi), wi);
            if diffuse.is_some() {
                // Indirect light came from the cache; this sample only supplies the
                // BSDF-sampled half of the MIS direct light.
                if direct_here {
                    radiance +=
                        bsdf_sampled_emission(scene, si.p, &next, bs.pdf, throughput * weight, counters);
                }
                break;
            }
            throughput *= weight;
            prev_p = si.p;
            prev_pdf = bs.pdf;
            prev_delta = bs.is_delta;
            ray = next;
            let u_rr = sampler.next_1d();
            if depth >= RR_DEPTH {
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
