//! The caustic photon map (Jensen 1996; Jensen 2001, §5.2 and §7.2.1): photons whose path
//! from the light went through one or more delta (specular) bounces and then reached a
//! surface with a non-delta component (Heckbert's L S+ D), stored there, in a map of their
//! own that the `photon` integrator reads directly at camera vertices.
//!
//! **Shooting** (`CausticMap::build`): `photons` photons are emitted exactly as for the
//! global map ([`super::emit`]), but photon i draws its random numbers from
//! `Sampler::for_domain(CAUSTIC_DOMAIN, i, seed)`, a domain of its own, so the caustic map
//! does not share (or correlate with) the global map's streams; batches of
//! [`super::BATCH`] are traced in parallel and concatenated in index order, so the map
//! does not depend on the thread count. A photon is followed only while every bounce so
//! far sampled a delta lobe (a `Bsdf` sample with `is_delta`): at each hit on a surface
//! with a non-delta component after at least one delta bounce it is stored (so a photon
//! refracted through glass onto a `plastic` surface is stored there, and again on the
//! floor if the plastic's delta coating reflected it there); the first non-delta bounce
//! ends it. The first hit is never stored: direct light is next-event estimation's.
//! Weights, the adjoint corrections and Russian roulette are those of the global map
//! (`super` module docs). Jensen aims caustic photons at specular objects with projection
//! maps; here they are shot over the whole emission distribution, and the photons that
//! miss every delta surface end at their first hit (one ray each), which is cheap.
//!
//! **The global map is unchanged**: it keeps every photon hit on a non-delta surface,
//! caustic ones included, because a final-gather ray landing in a caustic must see it
//! (the path camera → D → D ← S+ ← light is indirect light at the camera vertex, found
//! only through the global map). Double counting is avoided on the camera side instead
//! (`crate::integrator::photon`): at a camera vertex, direct light comes from next-event
//! estimation, caustics (camera → D ← S+ ← light) from this map, and indirect light from
//! the final gather, whose rays, when a caustic map is in use, no longer add the emission
//! (or escaped environment radiance) they see through delta bounces: exactly the paths
//! this map holds.
//!
//! **Estimate**: the k = `lookup` nearest front-side photons (the same acceptance test as
//! the global map) within the maximum radius, weighted by Jensen's cone filter
//! (Jensen 2001, eq. 7.7–7.8) w = 1 − d/(κ r) with κ = [`CONE_K`] = 1, normalised by
//! 1 − 2/(3κ) (= 1/3):
//! L(p, ω_o) ≈ Σ f(ω_o, ω_i) Φ_i w_i / ((1 − 2/(3κ)) π r²), r the distance of the k-th
//! photon when k were found (it has weight 0 for κ = 1, so the (k − 1) correction of the
//! global map is implicit), else the maximum radius. The filter sharpens the caustic's
//! edges at the price of more noise than the box estimate.
//!
//! | setting | meaning |
//! |---|---|
//! | `photons` | photons emitted for the caustic map (all count in the 1/N); 0 = no map |
//! | `lookup` | k, photons per caustic estimate (at least 2) |
//! | `radius` | maximum search radius, world units |
//! | `seed` | keys every photon's random numbers (domain `CAUSTIC_DOMAIN`) |

use std::f32::consts::PI;
use std::time::Instant;

use glam::Vec3;

use super::emit::{emit, BoundingSphere};
use super::kdtree::{KdTree, Neighbour};
use super::{nearest_front, scatter, with_neighbours, Photon, MAX_BOUNCES};
use crate::bsdf::{Bsdf, SurfaceBsdf};
use crate::geometry::ray::offset_origin;
use crate::geometry::Ray;
use crate::math::Frame;
use crate::sampling::Sampler;
use crate::scene::Scene;
use crate::Color;

/// Domain tag of caustic photon random streams (see `Sampler::for_domain`).
pub const CAUSTIC_DOMAIN: u64 = 0x4341_5553; // "CAUS"
/// κ of the cone filter w = 1 − d/(κ r) (Jensen 2001, eq. 7.7).
pub const CONE_K: f32 = 1.0;

#[derive(Clone, Debug)]
pub struct CausticSettings {
    /// Photons emitted; 0 = an empty map without tracing.
    pub photons: u64,
    pub lookup: usize,
    pub radius: f32,
    pub seed: u64,
}

/// What building the caustic map cost.
#[derive(Clone, Copy, Debug, Default)]
pub struct CausticStats {
    pub emitted: u64,
    pub stored: u64,
    pub rays: u64,
    pub trace_seconds: f64,
    pub build_seconds: f64,
}

/// The caustic photon map with its lookup settings.
#[derive(Clone, Debug)]
pub struct CausticMap {
    photons: Vec<Photon>,
    tree: KdTree,
    lookup: usize,
    radius: f32,
}

impl CausticMap {
    /// Shoots `settings.photons` caustic photons into `scene` and builds the map.
    pub fn build(scene: &Scene, settings: &CausticSettings) -> (CausticMap, CausticStats) {
        let start = Instant::now();
        let (photons, rays) = shoot_caustic(scene, settings.photons, settings.seed);
        let trace_seconds = start.elapsed().as_secs_f64();
        let start = Instant::now();
        let map = CausticMap::from_photons(photons, settings.lookup, settings.radius);
        let stats = CausticStats {
            emitted: settings.photons,
            stored: map.photons.len() as u64,
            rays,
            trace_seconds,
            build_seconds: start.elapsed().as_secs_f64(),
        };
        (map, stats)
    }

    /// A map over given photons (their powers already divided by the emitted count).
    pub fn from_photons(mut photons: Vec<Photon>, lookup: usize, radius: f32) -> CausticMap {
        let tree = KdTree::build(&mut photons, |ph| ph.p);
        CausticMap { photons, tree, lookup: lookup.max(1), radius }
    }

    /// A map over photons already in tree order with their tree (as saved; see `photon_map::io`).
    pub(crate) fn from_parts(photons: Vec<Photon>, tree: KdTree, lookup: usize, radius: f32) -> CausticMap {
        CausticMap { photons, tree, lookup: lookup.max(1), radius }
    }

    /// The kd-tree over the photons (for saving).
    pub(crate) fn tree(&self) -> &KdTree {
        &self.tree
    }

    /// The stored photons, in tree order.
    pub fn photons(&self) -> &[Photon] {
        &self.photons
    }

    pub fn len(&self) -> usize {
        self.photons.len()
    }

    pub fn is_empty(&self) -> bool {
        self.photons.is_empty()
    }

    /// The front-side photons nearest `p` and the squared radius of the disc they cover.
    fn gather(&self, p: Vec3, n: Vec3, out: &mut Vec<Neighbour>) -> f32 {
        let r2_max = self.radius * self.radius;
        nearest_front(&self.photons, &self.tree, p, n, self.lookup, r2_max, out);
        if out.len() >= self.lookup {
            out.iter().map(|nb| nb.d2).fold(0.0, f32::max)
        } else {
            r2_max
        }
    }

    /// Σ weight(photon) · w_cone / ((1 − 2/(3κ)) π r²) over the photons near (p, n).
    fn cone_estimate(&self, p: Vec3, n: Vec3, weight: impl Fn(&Photon) -> Color) -> Color {
        if self.photons.is_empty() {
            return Color::ZERO;
        }
        with_neighbours(|out| {
            let r2 = self.gather(p, n, out);
            let mut sum = Color::ZERO;
            if r2 > 0.0 {
                let inv_r = 1.0 / (CONE_K * r2.sqrt());
                for nb in out.iter() {
                    let w = (1.0 - nb.d2.sqrt() * inv_r).max(0.0);
                    if w > 0.0 {
                        sum += weight(&self.photons[nb.index as usize]) * w;
                    }
                }
            }
            if r2 > 0.0 {
                sum / ((1.0 - 2.0 / (3.0 * CONE_K)) * PI * r2)
            } else {
                Color::ZERO
            }
        })
    }

    /// Caustic irradiance E(p, n) on the side `n` faces (n unit), cone-filtered.
    pub fn irradiance(&self, p: Vec3, n: Vec3) -> Color {
        self.cone_estimate(p, n, |ph| ph.power)
    }

    /// Caustic radiance toward `wo` (world, unit) at `p` with geometric normal `ng` (either
    /// side) and shading frame `frame` for `bsdf`: Σ f Φ w / ((1 − 2/(3κ)) π r²).
    pub fn radiance(&self, p: Vec3, ng: Vec3, frame: &Frame, bsdf: &SurfaceBsdf, wo: Vec3) -> Color {
        let n = if ng.dot(wo) >= 0.0 { ng } else { -ng };
        let wo_local = frame.to_local(wo);
        self.cone_estimate(p, n, |ph| {
            let wi_local = frame.to_local(ph.wi);
            if wi_local.z * wo_local.z > 0.0 {
                bsdf.eval(wo_local, wi_local) * ph.power
            } else {
                Color::ZERO
            }
        })
    }
}

/// Traces caustic photons 0..count in parallel batches; returns the stored photons in
/// index order and the number of rays traced.
pub fn shoot_caustic(scene: &Scene, count: u64, seed: u64) -> (Vec<Photon>, u64) {
    super::shoot_with(scene, count, seed, CAUSTIC_DOMAIN, trace_caustic_photon)
}

/// Traces one caustic photon, appending what it deposits; returns the rays traced.
fn trace_caustic_photon(
    scene: &Scene,
    bounds: &BoundingSphere,
    sampler: &mut Sampler,
    scale: f32,
    out: &mut Vec<Photon>,
) -> u64 {
    let Some(e) = emit(scene, bounds, sampler) else {
        return 0;
    };
    let mut ray = e.ray;
    let mut beta = e.power * scale;
    let mut rays = 0;
    let mut delta_bounces = 0u32;
    for _ in 0..MAX_BOUNCES {
        rays += 1;
        let Some(hit) = scene.intersect(&ray) else {
            break;
        };
        let si = scene.geometry.surface(&hit);
        let wo = -ray.d;
        let material = scene.material(si.prim);
        if material.opacity.is_some() && sampler.next_1d() >= material.opacity_at(si.uv) {
            ray = Ray::new(offset_origin(si.p, si.ng, ray.d), ray.d);
            continue;
        }
        let bsdf = material.at(si.uv);
        let smooth = bsdf.bsdf.has_smooth_component();
        if delta_bounces == 0
            && matches!(bsdf.bsdf, Bsdf::Diffuse(_) | Bsdf::RoughConductor(_) | Bsdf::RoughDielectric(_))
        {
            // A first hit on a surface without a delta lobe: no caustic can follow (the
            // BSDF sample below would end the photon anyway; this skips it).
            break;
        }
        let frame = Frame::from_normal(si.ns);
        let wo_local = frame.to_local(wo);
        let cos_o_g = wo.dot(si.ng);
        if !(cos_o_g * wo_local.z > 0.0) {
            break;
        }
        if smooth && delta_bounces > 0 {
            let n = if cos_o_g > 0.0 { si.ng } else { -si.ng };
            out.push(Photon { p: si.p, wi: wo, power: beta, n });
        }
        // Only delta bounces keep a caustic path going.
        match scatter(&bsdf, &frame, si.p, si.ng, wo_local, cos_o_g, beta, sampler) {
            Some(next) if next.is_delta => (ray, beta) = (next.ray, next.beta),
            _ => break,
        }
        delta_bounces += 1;
    }
    rays
}
