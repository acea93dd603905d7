//! The scene's triangles, flattened into one indexed mesh so a triangle is named by one
//! global index everywhere (accelerators, lights, the near field).

use glam::{Vec2, Vec3};

use super::ray::Hit;

/// All triangles of a scene in world space. `normals` and `uvs` are per vertex; a zero
/// normal means "no shading normal here, use the geometric one".
#[derive(Clone, Debug, Default)]
pub struct Geometry {
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    pub uvs: Vec<Vec2>,
    pub triangles: Vec<[u32; 3]>,
}

/// What the integrators need to know about a ray hit.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceHit {
    pub p: Vec3,
    pub t: f32,
    /// Unit geometric normal from the winding order (front side).
    pub ng: Vec3,
    /// Unit shading normal, on the same side as `ng`.
    pub ns: Vec3,
    pub uv: Vec2,
    pub prim: u32,
}

impl Geometry {
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    #[inline]
    pub fn vertices(&self, prim: u32) -> [Vec3; 3] {
        let [a, b, c] = self.triangles[prim as usize];
        [self.positions[a as usize], self.positions[b as usize], self.positions[c as usize]]
    }

    /// Appends a mesh, offsetting its indices; returns the range of new triangle indices.
    /// `normals`/`uvs` may be empty (then zero normals / zero uvs are stored).
    pub fn append(
        &mut self,
        positions: &[Vec3],
        normals: &[Vec3],
        uvs: &[Vec2],
        triangles: &[[u32; 3]],
    ) -> std::ops::Range<u32> {
        let base = self.positions.len() as u32;
        let first = self.triangles.len() as u32;
        self.positions.extend_from_slice(positions);
        if normals.len() == positions.len() {
            self.normals.extend_from_slice(normals);
        } else {
            self.normals.extend(std::iter::repeat_n(Vec3::ZERO, positions.len()));
        }
        if uvs.len() == positions.len() {
            self.uvs.extend_from_slice(uvs);
        } else {
            self.uvs.extend(std::iter::repeat_n(Vec2::ZERO, positions.len()));
        }
        self.triangles.extend(triangles.iter().map(|t| [t[0] + base, t[1] + base, t[2] + base]));
        first..self.triangles.len() as u32
    }

    #[inline]
    pub fn area(&self, prim: u32) -> f32 {
        let [a, b, c] = self.vertices(prim);
        0.5 * (b - a).cross(c - a).length()
    }

    /// Unit geometric normal (zero for a degenerate triangle).
    #[inline]
    pub fn face_normal(&self, prim: u32) -> Vec3 {
        let [a, b, c] = self.vertices(prim);
        (b - a).cross(c - a).normalize_or_zero()
    }

    /// Point and interpolated shading normal at barycentrics (b1, b2).
    pub fn surface_at(&self, prim: u32, b1: f32, b2: f32, t: f32) -> SurfaceHit {
        let [ia, ib, ic] = self.triangles[prim as usize].map(|i| i as usize);
        let b0 = 1.0 - b1 - b2;
        let (a, b, c) = (self.positions[ia], self.positions[ib], self.positions[ic]);
        let p = a * b0 + b * b1 + c * b2;
        let ng = (b - a).cross(c - a).normalize_or_zero();
        let n_interp = self.normals[ia] * b0 + self.normals[ib] * b1 + self.normals[ic] * b2;
        let mut ns = n_interp.normalize_or_zero();
        if ns == Vec3::ZERO || self.normals[ia] == Vec3::ZERO {
            ns = ng;
        } else if ns.dot(ng) < 0.0 {
            // Shading normals that disagree with the winding follow the winding's side.
            ns = -ns;
        }
        let uv = self.uvs[ia] * b0 + self.uvs[ib] * b1 + self.uvs[ic] * b2;
        SurfaceHit { p, t, ng, ns, uv, prim }
    }

    pub fn surface(&self, hit: &Hit) -> SurfaceHit {
        self.surface_at(hit.prim, hit.b1, hit.b2, hit.t)
    }

    /// Axis-aligned bounds of all vertices that triangles use.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        for p in &self.positions {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        (lo, hi)
    }
}
