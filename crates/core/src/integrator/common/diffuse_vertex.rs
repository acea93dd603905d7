//! The first diffuse vertex of a camera path: where `decomp` and `irrcache` stop a path
//! and read their caches, and where their preprocesses place shading points.

use glam::Vec3;

use super::mask::MaskPassThroughs;
use crate::bsdf::Bsdf;
use crate::geometry::ray::offset_origin;
use crate::geometry::Ray;
use crate::math::Frame;
use crate::sampling::Sampler;
use crate::scene::Scene;

/// Most vertices of a camera path before its first diffuse vertex.
pub const MAX_DEPTH: u32 = 16;

/// A shading point with its normals: what a cache must serve (a camera path's first
/// diffuse vertex).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrientedPoint {
    pub p: Vec3,
    /// Unit shading normal on the side being shaded.
    pub n: Vec3,
    /// Unit geometric normal on the same side (rays leave along it).
    pub ng: Vec3,
}

/// A diffuse vertex as the cache sees it.
#[derive(Clone, Copy, Debug)]
pub struct DiffuseVertex {
    pub p: Vec3,
    /// Unit shading normal on the side being shaded.
    pub n: Vec3,
    /// Unit geometric normal on the same side.
    pub ng: Vec3,
    /// The scene triangle.
    pub prim: u32,
}

impl DiffuseVertex {
    /// The vertex without its triangle.
    pub fn point(&self) -> OrientedPoint {
        OrientedPoint { p: self.p, n: self.n, ng: self.ng }
    }
}

/// Follows a camera ray through non-diffuse vertices (sampling their BSDFs) to its first
/// diffuse vertex, seen from a side it scatters on.
pub fn first_diffuse_vertex(scene: &Scene, mut ray: Ray, sampler: &mut Sampler) -> Option<DiffuseVertex> {
    let mut masks = MaskPassThroughs::default();
    for _ in 0..MAX_DEPTH {
        let hit = scene.intersect(&ray)?;
        let si = scene.geometry.surface(&hit);
        let material = scene.material(si.prim);
        if let Some(beyond) = masks.pass(material, &si, &ray, sampler) {
            ray = beyond;
            continue;
        }
        let wo = -ray.d;
        let bsdf = material.at(si.uv);
        let frame = Frame::from_normal(si.ns);
        let wo_local = frame.to_local(wo);
        if wo.dot(si.ng) * wo_local.z <= 0.0 {
            return None;
        }
        if let Bsdf::Diffuse(_) = bsdf.bsdf {
            if wo_local.z < 0.0 && !bsdf.two_sided {
                return None;
            }
            let side = wo_local.z.signum();
            return Some(DiffuseVertex { p: si.p, n: si.ns * side, ng: si.ng * side, prim: si.prim });
        }
        let bs = bsdf.sample(wo_local, sampler.next_1d(), sampler.next_2d())?;
        let wi = frame.to_world(bs.wi);
        if wi.dot(si.ng) * bs.wi.z <= 0.0 {
            return None;
        }
        ray = Ray::new(offset_origin(si.p, si.ng, wi), wi);
    }
    None
}
