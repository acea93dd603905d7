//! Triangle-mesh helpers shared by the parsers: reading OBJ files ([`objfile`]), PLY files
//! ([`ply`]) and Mitsuba's `.serialized` files ([`serialized`]), Mitsuba's built-in shapes
//! ([`primitives`], and the tessellated [`quadrics`]), and the operations every loaded mesh
//! goes through: placing it in the world ([`transform`]), flipping it ([`flip`]), Mitsuba's
//! smooth vertex normals ([`compute_vertex_normals`]) and a final sanity check ([`validate`]).
//!
//! ```ignore
//! let mut mesh = objfile::parse_obj(&text, &no_materials)?.merged();
//! transform(&mut mesh, &to_world)?;
//! if mesh.normals.is_empty() && !face_normals { compute_vertex_normals(&mut mesh); }
//! validate(&mesh)?;
//! ```

pub(crate) mod objfile;
pub(crate) mod ply;
pub(crate) mod primitives;
pub(crate) mod quadrics;
pub(crate) mod serialized;

use glam::{DMat3, DMat4, DVec3, Vec3};

use crate::description::MeshDesc;

/// Applies `to_world` to positions, and its inverse transpose to normals (renormalised).
pub(crate) fn transform(mesh: &mut MeshDesc, to_world: &DMat4) -> Result<(), String> {
    if *to_world == DMat4::IDENTITY {
        return Ok(());
    }
    if !to_world.is_finite() {
        return Err("the to_world transform contains non-finite numbers".into());
    }
    let linear = DMat3::from_mat4(*to_world);
    let det = linear.determinant();
    if det == 0.0 || !det.is_finite() {
        return Err("the to_world transform is singular (it flattens the shape)".into());
    }
    for p in &mut mesh.positions {
        *p = to_world.transform_point3(p.as_dvec3()).as_vec3();
    }
    let normal_matrix = linear.inverse().transpose();
    for n in &mut mesh.normals {
        *n = (normal_matrix * n.as_dvec3()).normalize_or_zero().as_vec3();
    }
    Ok(())
}

/// Reverses the orientation: normals negated and winding swapped, so the geometric normal
/// (from the winding) and the shading normals keep agreeing.
pub(crate) fn flip(mesh: &mut MeshDesc) {
    for n in &mut mesh.normals {
        *n = -*n;
    }
    for t in &mut mesh.indices {
        t.swap(1, 2);
    }
}

/// Smooth per-vertex normals as Mitsuba 3 computes them for meshes that have none
/// (`Mesh::recompute_vertex_normals`): each face adds its unit normal weighted by its angle
/// at the vertex (Thürmer and Wüthrich 1998), then the sums are normalised.
pub(crate) fn compute_vertex_normals(mesh: &mut MeshDesc) {
    let mut sums = vec![DVec3::ZERO; mesh.positions.len()];
    for tri in &mesh.indices {
        let Some(v) = tri_positions(mesh, tri) else {
            continue;
        };
        let n = (v[1] - v[0]).cross(v[2] - v[0]);
        let len = n.length();
        if len == 0.0 || !len.is_finite() {
            continue;
        }
        let n = n / len;
        for i in 0..3 {
            let d0 = (v[(i + 1) % 3] - v[i]).normalize_or_zero();
            let d1 = (v[(i + 2) % 3] - v[i]).normalize_or_zero();
            let angle = d0.dot(d1).clamp(-1.0, 1.0).acos();
            if angle.is_finite() {
                sums[tri[i] as usize] += n * angle;
            }
        }
    }
    mesh.normals = sums
        .into_iter()
        .map(|s| {
            let n = s.normalize_or_zero();
            // An unused or fully degenerate vertex gets an arbitrary unit normal.
            if n == DVec3::ZERO {
                Vec3::Z
            } else {
                n.as_vec3()
            }
        })
        .collect();
}

/// The three corner positions of a triangle, or `None` for an index out of range.
pub(crate) fn tri_positions(mesh: &MeshDesc, tri: &[u32; 3]) -> Option<[DVec3; 3]> {
    let p = |i: u32| mesh.positions.get(i as usize).map(|v| v.as_dvec3());
    Some([p(tri[0])?, p(tri[1])?, p(tri[2])?])
}

/// Total surface area.
#[cfg(test)]
pub(crate) fn area(mesh: &MeshDesc) -> f64 {
    mesh.indices
        .iter()
        .filter_map(|t| tri_positions(mesh, t))
        .map(|v| 0.5 * (v[1] - v[0]).cross(v[2] - v[0]).length())
        .sum()
}

/// Checks what the renderer relies on: finite data, consistent lengths, indices in range.
pub(crate) fn validate(mesh: &MeshDesc) -> Result<(), String> {
    let n = mesh.positions.len();
    if n > u32::MAX as usize {
        return Err(format!("too many vertices ({n})"));
    }
    if let Some(i) = mesh.positions.iter().position(|p| !p.is_finite()) {
        return Err(format!("vertex {} has a non-finite position {:?}", i + 1, mesh.positions[i]));
    }
    if !mesh.normals.is_empty() {
        if mesh.normals.len() != n {
            return Err(format!("{} normals for {n} vertices", mesh.normals.len()));
        }
        if let Some(i) = mesh.normals.iter().position(|v| !v.is_finite()) {
            return Err(format!("vertex {} has a non-finite normal {:?}", i + 1, mesh.normals[i]));
        }
    }
    if !mesh.uvs.is_empty() {
        if mesh.uvs.len() != n {
            return Err(format!("{} texture coordinates for {n} vertices", mesh.uvs.len()));
        }
        if let Some(i) = mesh.uvs.iter().position(|v| !v.is_finite()) {
            return Err(format!("vertex {} has non-finite texture coordinates {:?}", i + 1, mesh.uvs[i]));
        }
    }
    if let Some((t, tri)) = mesh.indices.iter().enumerate().find(|(_, t)| t.iter().any(|&i| i as usize >= n))
    {
        return Err(format!("triangle {} has a vertex index out of range {tri:?} ({n} vertices)", t + 1));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;

    fn tri() -> MeshDesc {
        MeshDesc {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y],
            normals: vec![Vec3::Z; 3],
            uvs: vec![Vec2::ZERO; 3],
            indices: vec![[0, 1, 2]],
        }
    }

    #[test]
    fn transform_moves_points_and_normals() {
        let mut m = tri();
        let t =
            DMat4::from_translation(DVec3::new(1.0, 2.0, 3.0)) * DMat4::from_scale(DVec3::new(2.0, 1.0, 1.0));
        transform(&mut m, &t).unwrap();
        assert_eq!(m.positions[1], Vec3::new(3.0, 2.0, 3.0));
        assert!((m.normals[0] - Vec3::Z).length() < 1e-6);
        assert!((area(&m) - 1.0).abs() < 1e-9);
        assert!(transform(&mut m, &DMat4::from_scale(DVec3::new(0.0, 1.0, 1.0))).is_err());
    }

    #[test]
    fn flip_reverses_winding_and_normals() {
        let mut m = tri();
        flip(&mut m);
        assert_eq!(m.indices[0], [0, 2, 1]);
        assert_eq!(m.normals[0], -Vec3::Z);
    }

    #[test]
    fn validate_catches_bad_data() {
        let mut m = tri();
        assert!(validate(&m).is_ok());
        m.positions[1].x = f32::NAN;
        assert!(validate(&m).unwrap_err().contains("non-finite"));
        let mut m = tri();
        m.indices.push([0, 1, 3]);
        assert!(validate(&m).unwrap_err().contains("out of range"));
        let mut m = tri();
        m.normals.pop();
        assert!(validate(&m).is_err());
    }

    #[test]
    fn smooth_normals_match_mitsuba() {
        // Mitsuba 3.9.1 (scalar_rgb) on this OBJ, read back with mi.traverse(...)['m.vertex_normals']
        // (printed to 5 decimals; Mitsuba's vertex order differs, rows reordered to the file's).
        let positions = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.3],
            [1.0, 1.0, 1.0],
            [0.0, 1.0, 1.0],
            [0.0, 2.0, 0.0],
            [1.5, 2.5, 0.2],
            [2.0, 1.0, 0.0],
        ];
        let mut m = MeshDesc {
            positions: positions.iter().map(|p| Vec3::from_array(*p)).collect(),
            indices: vec![[0, 1, 2], [0, 2, 3], [3, 2, 5], [3, 5, 4], [2, 1, 6]],
            ..Default::default()
        };
        compute_vertex_normals(&mut m);
        let want = [
            [-0.13399, -0.63053, 0.76451],
            [0.11214, -0.56985, 0.81406],
            [0.15819, -0.1825, 0.9704],
            [-0.10079, -0.08102, 0.9916],
            [-0.31336, 0.67149, 0.67149],
            [-0.19356, 0.60534, 0.77208],
            [0.63372, -0.44361, 0.63372],
        ];
        for (got, want) in m.normals.iter().zip(want) {
            assert!((*got - Vec3::from_array(want)).length() < 3e-5, "{got:?} vs {want:?}");
        }
    }
}
