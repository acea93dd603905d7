//! Next-event estimation with multiple importance sampling, shared by every method: one
//! light sample per shading point, chosen by power, weighted against the BSDF's own
//! sampling with the power heuristic (Veach 1997, §9.2.4). The matching weight for a
//! BSDF-sampled ray that lands on a light is `emission_mis_weight`.

use glam::Vec3;

use crate::bsdf::SurfaceBsdf;
use crate::geometry::ray::{offset_origin, shadow_segment};
use crate::geometry::Ray;
use crate::math::Frame;
use crate::render::RayCounters;
use crate::sampling::warp::power_heuristic;
use crate::sampling::Sampler;
use crate::scene::Scene;
use crate::Color;

/// A shading point as seen by direct lighting: position, front-side geometric normal,
/// the shading frame (front side) and `wo` in that frame.
pub struct ShadingPoint<'a> {
    pub p: Vec3,
    pub ng: Vec3,
    pub frame: Frame,
    pub wo_local: Vec3,
    pub bsdf: &'a SurfaceBsdf,
}

impl ShadingPoint<'_> {
    /// A world direction and its local form must lie on the same side of the surface for
    /// the geometric and the shading normal alike; otherwise interpolated normals would
    /// let light through the surface.
    #[inline]
    pub fn sides_agree(&self, w: Vec3, w_local: Vec3) -> bool {
        w.dot(self.ng) * w_local.z > 0.0
    }
}

/// Sampler dimensions one light sample draws ([`estimate_direct`]).
pub const LIGHT_SAMPLE_DIMENSIONS: u32 = 3;

/// [`estimate_direct`] when `keep`; otherwise zero, with the light sample's dimensions
/// drawn all the same (its path length is outside the image's `Component`), so that the
/// numbers after it stay those of a full render.
pub fn estimate_direct_if(
    keep: bool,
    scene: &Scene,
    sp: &ShadingPoint<'_>,
    sampler: &mut Sampler,
    counters: &mut RayCounters,
) -> Color {
    if keep {
        return estimate_direct(scene, sp, sampler, counters);
    }
    for _ in 0..LIGHT_SAMPLE_DIMENSIONS {
        sampler.next_1d();
    }
    Color::ZERO
}

/// Reflected radiance toward `wo` from one light sample, MIS-weighted. Uses
/// [`LIGHT_SAMPLE_DIMENSIONS`] sampler dimensions.
pub fn estimate_direct(
    scene: &Scene,
    sp: &ShadingPoint<'_>,
    sampler: &mut Sampler,
    counters: &mut RayCounters,
) -> Color {
    let u_select = sampler.next_1d();
    let u_light = sampler.next_2d();
    if scene.lights.is_empty() || !sp.bsdf.bsdf.has_smooth_component() {
        return Color::ZERO;
    }
    let Some(ls) = scene.lights.sample(&scene.geometry, sp.p, u_select, u_light) else {
        return Color::ZERO;
    };
    let wi_local = sp.frame.to_local(ls.wi);
    if !sp.sides_agree(ls.wi, wi_local) {
        return Color::ZERO;
    }
    let f = sp.bsdf.eval(sp.wo_local, wi_local) * wi_local.z.abs();
    if f == Color::ZERO {
        return Color::ZERO;
    }
    counters.shadow_rays += 1;
    let shadow = if ls.distance.is_infinite() {
        Ray::new(offset_origin(sp.p, sp.ng, ls.wi), ls.wi)
    } else if ls.n == Vec3::ZERO {
        // A point light: no surface of its own to step off.
        let o = offset_origin(sp.p, sp.ng, ls.wi);
        let d = ls.p - o;
        let dist = d.length();
        Ray::segment(o, d / dist, dist * (1.0 - 1e-5))
    } else {
        shadow_segment(sp.p, sp.ng, ls.p, ls.n)
    };
    if scene.occluded(&shadow) {
        return Color::ZERO;
    }
    if ls.is_delta {
        return f * ls.le / ls.pdf;
    }
    let bsdf_pdf = sp.bsdf.pdf(sp.wo_local, wi_local);
    let weight = power_heuristic(ls.pdf, bsdf_pdf);
    f * ls.le * (weight / ls.pdf)
}

/// The BSDF-sampled half of MIS direct light at `p`: the emission (or escaped
/// environment radiance) that `ray`, sampled with solid-angle density `bsdf_pdf` from a
/// non-delta lobe, meets first, weighted against light sampling, times the path weight
/// `beta`. One traced ray.
pub fn bsdf_sampled_emission(
    scene: &Scene,
    p: Vec3,
    ray: &Ray,
    bsdf_pdf: f32,
    beta: Color,
    counters: &mut RayCounters,
) -> Color {
    counters.rays += 1;
    match scene.intersect(ray) {
        None => beta * escaped_radiance(scene, ray.d, bsdf_pdf, false),
        Some(h) => {
            let s = scene.geometry.surface(&h);
            match scene.emitted(s.prim, s.ng, -ray.d, s.uv) {
                Some((light, le)) => beta * le * emission_mis_weight(scene, light, p, bsdf_pdf, s.p, s.ng),
                None => Color::ZERO,
            }
        }
    }
}

/// MIS weight of emission found by a BSDF-sampled ray from `p_prev` (sampled with solid-
/// angle density `bsdf_pdf`) hitting light `light` at `q` with normal `n`.
pub fn emission_mis_weight(
    scene: &Scene,
    light: usize,
    p_prev: Vec3,
    bsdf_pdf: f32,
    q: Vec3,
    n: Vec3,
) -> f32 {
    let light_pdf = scene.lights.pdf_area(&scene.geometry, light, p_prev, q, n);
    power_heuristic(bsdf_pdf, light_pdf)
}

/// Radiance of the environment lights seen by a ray that escaped in direction `w`, MIS-
/// weighted against light sampling unless the ray came from a delta lobe (or the camera).
pub fn escaped_radiance(scene: &Scene, w: Vec3, bsdf_pdf: f32, from_delta: bool) -> Color {
    let mut total = Color::ZERO;
    for &i in &scene.lights.environment {
        let le = scene.lights.lights[i].le_escaped(w);
        if le == Color::ZERO {
            continue;
        }
        let weight =
            if from_delta { 1.0 } else { power_heuristic(bsdf_pdf, scene.lights.pdf_environment(i, w)) };
        total += le * weight;
    }
    total
}
