//! The coarse solution as gathers read it: the radiance that comes back along a ray whose
//! first hit is known. The far field's rays, the irradiance cache's hemisphere gathers and
//! photon mapping's final gather all read it.

use glam::Vec3;

use super::direct::{emission_mis_weight, escaped_radiance, estimate_direct, ShadingPoint};
use super::mask::MaskPassThroughs;
use crate::bsdf::{Bsdf, SurfaceBsdf};
use crate::geometry::ray::offset_origin;
use crate::geometry::{Hit, Ray};
use crate::math::Frame;
use crate::photon_map::PhotonMap;
use crate::render::RayCounters;
use crate::sampling::Sampler;
use crate::scene::Scene;
use crate::Color;

/// Most delta bounces a gather ray follows before reading the map.
const GATHER_SPECULAR_BOUNCES: u32 = 4;

/// The radiance the coarse solution sends back along a ray whose first hit is known.
pub trait CoarseRadiance: Sync {
    fn incident(
        &self,
        scene: &Scene,
        ray: &Ray,
        hit: Hit,
        sampler: &mut Sampler,
        counters: &mut RayCounters,
    ) -> Color;
}

/// The photon map as the coarse solution: the map's outgoing-radiance estimate at the first
/// non-delta surface a ray meets, after following up to `GATHER_SPECULAR_BOUNCES` delta
/// bounces and near-mirrors (emission seen only through those bounces counts, and only
/// when no caustic map holds those paths; direct emission is next-event estimation's).
#[derive(Clone, Copy, Debug)]
pub struct PhotonCoarse<'a> {
    pub map: &'a PhotonMap,
    /// Diffuse hits read the nearest radiance photon instead of the full estimate.
    pub radiance_lookup: bool,
    /// Hits closer than `close_distance` are shaded exactly (direct light, MIS) and
    /// continued, up to this many times, before the map is read (YafaRay's option).
    pub close_bounces: u32,
    pub close_distance: f32,
    /// A caustic map carries the light that reaches the first hit through delta bounces.
    pub caustics_apart: bool,
}

impl<'a> PhotonCoarse<'a> {
    /// The map read at every hit, with no close bounces and no caustic map.
    pub fn at_hits(map: &'a PhotonMap, radiance_lookup: bool) -> Self {
        PhotonCoarse {
            map,
            radiance_lookup,
            close_bounces: 0,
            close_distance: map.radius(),
            caustics_apart: false,
        }
    }

    /// The map's outgoing radiance toward `wo` at a hit: from the radiance photons for a
    /// diffuse BSDF when `radiance_lookup` is on, else the full estimate.
    pub fn map_radiance(
        &self,
        scene: &Scene,
        p: Vec3,
        ng: Vec3,
        frame: &Frame,
        bsdf: &SurfaceBsdf,
        wo: Vec3,
    ) -> Color {
        if self.radiance_lookup {
            if let Bsdf::Diffuse(d) = &bsdf.bsdf {
                // Same sides as the full estimate: a one-sided diffuse seen from behind is black.
                if !(frame.to_local(wo).z > 0.0 || bsdf.two_sided) {
                    return Color::ZERO;
                }
                let n = if ng.dot(wo) >= 0.0 { ng } else { -ng };
                return self.map.fast_diffuse_radiance(scene, p, n, d.reflectance);
            }
        }
        self.map.radiance(p, ng, frame, bsdf, wo)
    }
}

impl CoarseRadiance for PhotonCoarse<'_> {
    fn incident(
        &self,
        scene: &Scene,
        ray: &Ray,
        hit: Hit,
        sampler: &mut Sampler,
        counters: &mut RayCounters,
    ) -> Color {
        let mut ray = *ray;
        let mut first = Some(hit);
        let mut throughput = Color::ONE;
        let mut acc = Color::ZERO;
        let mut bounces = 0u32;
        let mut masks = MaskPassThroughs::default();
        let mut close_left = self.close_bounces;
        let min_dist = self.close_distance;
        // Emission from the gather origin's direction is its next-event estimate's.
        let mut seen = Seen::Nothing;
        loop {
            let found = match first.take() {
                Some(h) => Some(h),
                None => {
                    counters.rays += 1;
                    scene.intersect(&ray)
                }
            };
            let Some(hit) = found else {
                acc += throughput
                    * match seen {
                        Seen::Nothing => Color::ZERO,
                        Seen::Unweighted => escaped_radiance(scene, ray.d, 0.0, true),
                        Seen::Mis { pdf, .. } => escaped_radiance(scene, ray.d, pdf, false),
                    };
                return acc;
            };
            let si = scene.geometry.surface(&hit);
            let wo = -ray.d;
            if seen != Seen::Nothing {
                if let Some((light, le)) = scene.emitted(si.prim, si.ng, wo, si.uv) {
                    let w = match seen {
                        Seen::Mis { p, pdf } => emission_mis_weight(scene, light, p, pdf, si.p, si.ng),
                        _ => 1.0,
                    };
                    acc += throughput * le * w;
                }
            }
            let material = scene.material(si.prim);
            if let Some(beyond) = masks.pass(material, &si, &ray, sampler) {
                ray = beyond;
                continue;
            }
            let bsdf = material.at(si.uv);
            let frame = Frame::from_normal(si.ns);
            let wo_local = frame.to_local(wo);
            let smooth = bsdf.bsdf.has_smooth_component();
            // A near-mirror is not read through the map: it is shaded exactly and the path
            // goes on, as through a delta surface (with the same bounce budget). Through so
            // narrow a lobe one photon weighs far more than the rest, so reading the map
            // there gives rare, huge radiances whose mean grows with the ray count
            // (measured: `docs/decisions/near-mirrors.md`).
            let sharp = smooth && bsdf.bsdf.is_near_mirror();
            // YafaRay's fg_bounces: a hit closer than fg_min_dist is shaded exactly (direct
            // light) and the path goes on, instead of reading the map's blur right where
            // it is worst (corners, contact).
            let close = smooth && !sharp && close_left > 0 && hit.t < min_dist;
            if smooth && !close && !sharp {
                return acc + throughput * self.map_radiance(scene, si.p, si.ng, &frame, &bsdf, wo);
            }
            if sharp && bounces >= GATHER_SPECULAR_BOUNCES {
                return acc;
            }
            if close || sharp {
                if close {
                    close_left -= 1;
                } else {
                    bounces += 1;
                }
                let sp = ShadingPoint { p: si.p, ng: si.ng, frame, wo_local, bsdf: &bsdf };
                if !sp.sides_agree(wo, wo_local) {
                    return acc;
                }
                acc += throughput * estimate_direct(scene, &sp, sampler, counters);
            } else {
                if bounces >= GATHER_SPECULAR_BOUNCES {
                    return acc;
                }
                bounces += 1;
            }
            let u_lobe = sampler.next_1d();
            let u = sampler.next_2d();
            let Some(bs) = bsdf.sample(wo_local, u_lobe, u) else {
                return acc;
            };
            let wi = frame.to_world(bs.wi);
            if !(wi.dot(si.ng) * bs.wi.z > 0.0 && wo.dot(si.ng) * wo_local.z > 0.0) {
                return acc;
            }
            throughput *= bs.f * (bs.wi.z.abs() / bs.pdf);
            seen = match (bs.is_delta, seen) {
                (false, _) => Seen::Mis { p: si.p, pdf: bs.pdf },
                // Light through delta bounces from the gather origin is a caustic: the
                // caustic map's if there is one. From a close vertex no map holds it.
                (true, Seen::Nothing) if self.caustics_apart => Seen::Nothing,
                (true, _) => Seen::Unweighted,
            };
            ray = Ray::new(offset_origin(si.p, si.ng, wi), wi);
        }
    }
}

/// What emission a gather path may count at its next hit.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Seen {
    /// None: it is a next-event estimate's (or the caustic map's).
    Nothing,
    /// All of it: it arrives through delta bounces no estimate samples.
    Unweighted,
    /// MIS-weighted: the ray was BSDF-sampled with density `pdf` at `p`, which also
    /// sampled the lights.
    Mis { p: Vec3, pdf: f32 },
}
