//! Mitsuba's built-in shapes that are triangle meshes in disguise, in object space.
//!
//! - `rectangle`: the square [-1, 1]² in the z = 0 plane, facing +z, uv = ((x+1)/2, (y+1)/2)
//!   (Mitsuba's analytic rectangle, as two triangles: exact, since it is flat).
//! - `cube`: [-1, 1]³ with outward faces, 24 vertices (4 per face, so each face is flat),
//!   12 triangles, Mitsuba's vertex order and uvs.
//!
//! Both use face normals (empty `normals`). Place them with `to_world`:
//!
//! ```xml
//! <shape type="rectangle">
//!     <transform name="to_world"><scale x="0.5" y="0.5"/><translate z="2"/></transform>
//! </shape>
//! ```

use glam::{Vec2, Vec3};

use crate::description::MeshDesc;

pub(crate) fn rectangle() -> MeshDesc {
    MeshDesc {
        positions: vec![
            Vec3::new(-1.0, -1.0, 0.0),
            Vec3::new(1.0, -1.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(-1.0, 1.0, 0.0),
        ],
        normals: Vec::new(),
        uvs: vec![Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0), Vec2::new(1.0, 1.0), Vec2::new(0.0, 1.0)],
        indices: vec![[0, 1, 2], [0, 2, 3]],
    }
}

pub(crate) fn cube() -> MeshDesc {
    // Per face: four corners in Mitsuba 3's order (read back from its `cube` plugin).
    #[rustfmt::skip]
    const CORNERS: [[f32; 3]; 24] = [
        [1.0, -1.0, -1.0], [1.0, -1.0, 1.0], [-1.0, -1.0, 1.0], [-1.0, -1.0, -1.0], // -y
        [1.0, 1.0, -1.0], [-1.0, 1.0, -1.0], [-1.0, 1.0, 1.0], [1.0, 1.0, 1.0],     // +y
        [1.0, -1.0, -1.0], [1.0, 1.0, -1.0], [1.0, 1.0, 1.0], [1.0, -1.0, 1.0],     // +x
        [1.0, -1.0, 1.0], [1.0, 1.0, 1.0], [-1.0, 1.0, 1.0], [-1.0, -1.0, 1.0],     // +z
        [-1.0, -1.0, 1.0], [-1.0, 1.0, 1.0], [-1.0, 1.0, -1.0], [-1.0, -1.0, -1.0], // -x
        [1.0, 1.0, -1.0], [1.0, -1.0, -1.0], [-1.0, -1.0, -1.0], [-1.0, 1.0, -1.0], // -z
    ];
    const FACE_UVS: [[f32; 2]; 4] = [[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]];
    let positions = CORNERS.iter().map(|c| Vec3::from_array(*c)).collect();
    let uvs = (0..24).map(|i| Vec2::from_array(FACE_UVS[i % 4])).collect();
    let indices =
        (0..6u32).flat_map(|f| [[4 * f, 4 * f + 1, 4 * f + 2], [4 * f + 3, 4 * f, 4 * f + 2]]).collect();
    MeshDesc { positions, normals: Vec::new(), uvs, indices }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::{area, tri_positions, validate};

    fn face_normal(m: &MeshDesc, t: usize) -> Vec3 {
        let v = tri_positions(m, &m.indices[t]).unwrap();
        (v[1] - v[0]).cross(v[2] - v[0]).normalize().as_vec3()
    }

    #[test]
    fn rectangle_is_a_unit_square_facing_z() {
        let m = rectangle();
        validate(&m).unwrap();
        assert_eq!(m.indices.len(), 2);
        assert!((area(&m) - 4.0).abs() < 1e-12);
        for t in 0..2 {
            assert_eq!(face_normal(&m, t), Vec3::Z);
        }
        // uv = ((x + 1) / 2, (y + 1) / 2)
        for (p, uv) in m.positions.iter().zip(&m.uvs) {
            assert_eq!(*uv, Vec2::new((p.x + 1.0) / 2.0, (p.y + 1.0) / 2.0));
        }
    }

    #[test]
    fn cube_faces_point_outwards() {
        let m = cube();
        validate(&m).unwrap();
        assert_eq!(m.indices.len(), 12);
        assert_eq!(m.positions.len(), 24);
        assert!((area(&m) - 24.0).abs() < 1e-12);
        let mut seen = Vec::new();
        for t in 0..12 {
            let n = face_normal(&m, t);
            let v = tri_positions(&m, &m.indices[t]).unwrap();
            let centre = ((v[0] + v[1] + v[2]) / 3.0).as_vec3();
            // Outward: the normal is the axis the face lies on, pointing away from the centre.
            assert!(n.dot(centre) > 0.3, "triangle {t}: normal {n:?} at {centre:?}");
            assert!((n.abs().max_element() - 1.0).abs() < 1e-6);
            seen.push(n);
        }
        for axis in [Vec3::X, Vec3::Y, Vec3::Z] {
            assert_eq!(seen.iter().filter(|n| **n == axis).count(), 2);
            assert_eq!(seen.iter().filter(|n| **n == -axis).count(), 2);
        }
    }
}
