//! Mitsuba's analytic `sphere`, `disk` and `cylinder`, tessellated into triangle meshes in
//! object space (every method of Parallax, not only the path tracer, needs triangles).
//!
//! | shape | object space | tessellation | normals | uv (as Mitsuba 3) |
//! |---|---|---|---|---|
//! | sphere | unit sphere at the origin | icosphere, [`SPHERE_SUBDIVISIONS`] | exact (the unit position) | (φ / 2π, θ / π) |
//! | disk | unit disk in z = 0, facing +z | fan of [`DISK_SEGMENTS`] | face (flat) | (r, φ / 2π) |
//! | cylinder | radius 1, z ∈ [0, 1], open, facing out | [`CYLINDER_SEGMENTS`] quads | exact (radial) | (φ / 2π, z) |
//!
//! Vertices lie on the true surface, so the mesh is inscribed. At level 5 the icosphere has
//! 20,480 triangles; its largest distance from the sphere is 2.9·10⁻⁴ r (0.3 pixels for a
//! sphere 1000 pixels in radius) and its area is 0.03% below 4πr². A 256-gon misses the
//! circle by at most 7.5·10⁻⁵ r and its area by 0.01%. The relative errors do not depend on
//! the size, so the smallest light of veach-mis is as round as the largest.
//!
//! Along the uv seam (φ = 0) and at the poles (or the disk's centre) vertices are duplicated
//! so that texture coordinates do not wrap across a triangle; positions and normals of the
//! copies are identical, so the surface stays closed and smooth.
//!
//! ```xml
//! <shape type="sphere">
//!     <point name="center" x="0" y="1" z="0"/>
//!     <float name="radius" value="0.25"/>
//! </shape>
//! ```

use std::collections::HashMap;
use std::f64::consts::{PI, TAU};

use glam::{DVec3, Vec2, Vec3};

use crate::description::MeshDesc;

/// Icosphere subdivision level: 20 · 4⁵ = 20,480 triangles per sphere.
pub(crate) const SPHERE_SUBDIVISIONS: u32 = 5;
/// Segments around a disk (triangles in its fan).
pub(crate) const DISK_SEGMENTS: u32 = 256;
/// Segments around a cylinder (two triangles each).
pub(crate) const CYLINDER_SEGMENTS: u32 = 256;

/// Mitsuba 3's sphere uv: u = φ / 2π with φ in [0, 2π), v = θ / π with θ from +z.
fn sphere_uv(p: DVec3) -> Vec2 {
    let phi = p.y.atan2(p.x);
    let phi = if phi < 0.0 { phi + TAU } else { phi };
    Vec2::new((phi / TAU) as f32, (p.z.clamp(-1.0, 1.0).acos() / PI) as f32)
}

/// The unit sphere with outward normals and Mitsuba's uvs.
pub(crate) fn sphere(subdivisions: u32) -> MeshDesc {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    #[rustfmt::skip]
    let mut points: Vec<DVec3> = [
        [-1.0, t, 0.0], [1.0, t, 0.0], [-1.0, -t, 0.0], [1.0, -t, 0.0],
        [0.0, -1.0, t], [0.0, 1.0, t], [0.0, -1.0, -t], [0.0, 1.0, -t],
        [t, 0.0, -1.0], [t, 0.0, 1.0], [-t, 0.0, -1.0], [-t, 0.0, 1.0],
    ]
    .iter()
    .map(|p| DVec3::from_array(*p).normalize())
    .collect();
    #[rustfmt::skip]
    let mut faces: Vec<[u32; 3]> = vec![
        [0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4],
        [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8],
        [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1],
    ];
    for _ in 0..subdivisions {
        let mut midpoints: HashMap<(u32, u32), u32> = HashMap::new();
        let mut mid = |a: u32, b: u32, points: &mut Vec<DVec3>| -> u32 {
            *midpoints.entry((a.min(b), a.max(b))).or_insert_with(|| {
                points.push(((points[a as usize] + points[b as usize]) * 0.5).normalize());
                points.len() as u32 - 1
            })
        };
        let mut next = Vec::with_capacity(faces.len() * 4);
        for [a, b, c] in faces {
            let (ab, bc, ca) = (mid(a, b, &mut points), mid(b, c, &mut points), mid(c, a, &mut points));
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        faces = next;
    }
    // uvs, duplicating vertices where a triangle crosses the seam or touches a pole.
    let mut mesh = MeshDesc::default();
    let mut copies: HashMap<(u32, u32), u32> = HashMap::new();
    let mut vertex = |mesh: &mut MeshDesc, i: u32, uv: Vec2| -> u32 {
        *copies.entry((i, uv.x.to_bits())).or_insert_with(|| {
            let p = points[i as usize];
            mesh.positions.push(p.as_vec3());
            mesh.normals.push(p.as_vec3());
            mesh.uvs.push(uv);
            mesh.positions.len() as u32 - 1
        })
    };
    for tri in faces {
        let mut uv = tri.map(|i| sphere_uv(points[i as usize]));
        let pole = tri.map(|i| points[i as usize].truncate().length() < 1e-9);
        let u_max = (0..3).filter(|&k| !pole[k]).map(|k| uv[k].x).fold(0.0, f32::max);
        for k in 0..3 {
            if !pole[k] && u_max - uv[k].x > 0.5 {
                uv[k].x += 1.0;
            }
        }
        for k in 0..3 {
            if pole[k] {
                let others: Vec<f32> = (0..3).filter(|&j| !pole[j]).map(|j| uv[j].x).collect();
                uv[k].x = others.iter().sum::<f32>() / others.len().max(1) as f32;
            }
        }
        let idx = [0, 1, 2].map(|k| vertex(&mut mesh, tri[k], uv[k]));
        mesh.indices.push(idx);
    }
    mesh
}

/// The unit disk in the z = 0 plane, facing +z (face normals).
pub(crate) fn disk(segments: u32) -> MeshDesc {
    let mut mesh = MeshDesc::default();
    for k in 0..=segments {
        let phi = TAU * k as f64 / segments as f64;
        mesh.positions.push(Vec3::new(phi.cos() as f32, phi.sin() as f32, 0.0));
        mesh.uvs.push(Vec2::new(1.0, (k as f64 / segments as f64) as f32));
    }
    mesh.positions[segments as usize] = mesh.positions[0];
    for k in 0..segments {
        mesh.positions.push(Vec3::ZERO);
        mesh.uvs.push(Vec2::new(0.0, ((k as f64 + 0.5) / segments as f64) as f32));
        mesh.indices.push([segments + 1 + k, k, k + 1]);
    }
    mesh
}

/// The open unit cylinder of radius 1 from z = 0 to z = 1, normals pointing out.
pub(crate) fn cylinder(segments: u32) -> MeshDesc {
    let mut mesh = MeshDesc::default();
    for k in 0..=segments {
        let phi = TAU * (k % segments) as f64 / segments as f64;
        let n = Vec3::new(phi.cos() as f32, phi.sin() as f32, 0.0);
        let u = (k as f64 / segments as f64) as f32;
        for z in [0.0, 1.0] {
            mesh.positions.push(n + Vec3::new(0.0, 0.0, z));
            mesh.normals.push(n);
            mesh.uvs.push(Vec2::new(u, z));
        }
    }
    for k in 0..segments {
        let (a, b, c, d) = (2 * k, 2 * k + 2, 2 * k + 3, 2 * k + 1);
        mesh.indices.extend([[a, b, c], [a, c, d]]);
    }
    mesh
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::{area, tri_positions, validate};

    fn face_normal(m: &MeshDesc, t: &[u32; 3]) -> DVec3 {
        let v = tri_positions(m, t).unwrap_or_default();
        (v[1] - v[0]).cross(v[2] - v[0])
    }

    #[test]
    fn sphere_is_round_closed_and_outward() {
        let m = sphere(SPHERE_SUBDIVISIONS);
        validate(&m).unwrap();
        assert_eq!(m.indices.len(), 20 * 4usize.pow(SPHERE_SUBDIVISIONS));
        let rel = area(&m) / (4.0 * PI) - 1.0;
        assert!(rel < 0.0 && rel > -5e-4, "area error {rel}");
        for (p, n) in m.positions.iter().zip(&m.normals) {
            assert!((p.length() - 1.0).abs() < 1e-6 && (*p - *n).length() < 1e-6);
        }
        for t in &m.indices {
            let v = tri_positions(&m, t).unwrap_or_default();
            let centre = (v[0] + v[1] + v[2]) / 3.0;
            assert!(face_normal(&m, t).dot(centre) > 0.0, "inward triangle {t:?}");
            assert!(1.0 - centre.length() < 3e-4);
            // No triangle's uvs wrap around the seam (pole triangles span 1/6 of a turn).
            let us = t.map(|i| m.uvs[i as usize].x);
            let spread =
                us.iter().cloned().fold(f32::MIN, f32::max) - us.iter().cloned().fold(f32::MAX, f32::min);
            assert!(spread < 0.2, "{t:?}: {us:?}");
        }
        // Mitsuba's uv at a point: +y is φ = π/2, the equator is v = 1/2.
        assert!((sphere_uv(DVec3::Y) - Vec2::new(0.25, 0.5)).length() < 1e-6);
        // Closed: every edge is shared by exactly two triangles (by position).
        let key = |i: u32| m.positions[i as usize].to_array().map(f32::to_bits);
        let mut edges: HashMap<_, i32> = HashMap::new();
        for t in &m.indices {
            for k in 0..3 {
                let (a, b) = (key(t[k]), key(t[(k + 1) % 3]));
                *edges.entry((a.min(b), a.max(b))).or_default() += 1;
            }
        }
        assert!(edges.values().all(|&n| n == 2));
    }

    #[test]
    fn disk_and_cylinder() {
        let d = disk(DISK_SEGMENTS);
        validate(&d).unwrap();
        let rel = area(&d) / PI - 1.0;
        assert!(rel < 0.0 && rel > -2e-4, "{rel}");
        assert!(d.indices.iter().all(|t| face_normal(&d, t).z > 0.0));
        let c = cylinder(CYLINDER_SEGMENTS);
        validate(&c).unwrap();
        let rel = area(&c) / TAU - 1.0;
        assert!(rel < 0.0 && rel > -2e-4, "{rel}");
        for t in &c.indices {
            let v = tri_positions(&c, t).unwrap_or_default();
            let centre = (v[0] + v[1] + v[2]) / 3.0;
            assert!(face_normal(&c, t).dot(centre.truncate().extend(0.0)) > 0.0);
        }
    }
}
