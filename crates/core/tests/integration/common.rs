//! Scenes built in code for the tests.

use parallax_core::accel::AccelKind;
use parallax_core::camera::{Camera, FovAxis};
use parallax_core::material::Material;
use parallax_core::scene::{MeshInput, Scene, SceneBuilder};
use parallax_core::{Color, Mat4, Vec3};

/// The 12 triangles of the box [lo, hi], wound so normals face inward (or outward).
pub fn box_triangles(lo: Vec3, hi: Vec3, inward: bool) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let p = |x: usize, y: usize, z: usize| Vec3::new([lo.x, hi.x][x], [lo.y, hi.y][y], [lo.z, hi.z][z]);
    let mut positions = Vec::new();
    let mut tris = Vec::new();
    // Each face as 4 corners counter-clockwise seen from outside.
    let faces = [
        [p(0, 0, 0), p(0, 0, 1), p(0, 1, 1), p(0, 1, 0)], // -x
        [p(1, 0, 0), p(1, 1, 0), p(1, 1, 1), p(1, 0, 1)], // +x
        [p(0, 0, 0), p(1, 0, 0), p(1, 0, 1), p(0, 0, 1)], // -y
        [p(0, 1, 0), p(0, 1, 1), p(1, 1, 1), p(1, 1, 0)], // +y
        [p(0, 0, 0), p(0, 1, 0), p(1, 1, 0), p(1, 0, 0)], // -z
        [p(0, 0, 1), p(1, 0, 1), p(1, 1, 1), p(0, 1, 1)], // +z
    ];
    for f in faces {
        let base = positions.len() as u32;
        positions.extend_from_slice(&f);
        if inward {
            tris.push([base, base + 2, base + 1]);
            tris.push([base, base + 3, base + 2]);
        } else {
            tris.push([base, base + 1, base + 2]);
            tris.push([base, base + 2, base + 3]);
        }
    }
    (positions, tris)
}

pub fn look_at(origin: Vec3, target: Vec3, up: Vec3) -> Mat4 {
    let forward = (target - origin).normalize();
    let left = up.cross(forward).normalize();
    let up = forward.cross(left);
    Mat4::from_cols(left.extend(0.0), up.extend(0.0), forward.extend(0.0), origin.extend(1.0))
}

pub fn diffuse(rho: f32) -> Material {
    Material::diffuse(Color::splat(rho))
}

/// A closed box whose inside walls all have albedo `rho` and emit `le`: the radiance is
/// `le / (1 - rho)` everywhere inside.
pub fn furnace_box(rho: f32, le: f32, width: u32, height: u32, accel: AccelKind) -> Scene {
    let mut b = SceneBuilder::new();
    let m = b.add_material(diffuse(rho));
    let (positions, triangles) = box_triangles(Vec3::splat(-1.0), Vec3::splat(1.0), true);
    b.add_mesh(&MeshInput {
        name: "furnace",
        positions: &positions,
        normals: &[],
        uvs: &[],
        triangles: &triangles,
        material: m,
        emission: Some(Color::splat(le)),
        sphere: None,
        emission_texture: None,
    })
    .unwrap();
    let camera = Camera::new(
        look_at(Vec3::new(0.1, 0.2, -0.5), Vec3::new(0.3, 0.0, 1.0), Vec3::Y),
        70.0,
        FovAxis::X,
        width,
        height,
        1e-3,
        100.0,
    )
    .unwrap();
    b.build(camera, accel).unwrap()
}

/// A small Cornell-like room: white walls, a red and a green wall, a ceiling light, a box.
pub fn little_room(width: u32, height: u32, accel: AccelKind) -> Scene {
    little_room_with_block(width, height, accel, diffuse(0.75))
}

/// A silver-like rough conductor as smooth as a mirror (GGX, α = 0.001): a near-mirror.
pub fn near_mirror_silver() -> Material {
    use parallax_core::bsdf::MicrofacetKind;
    use parallax_core::material::{MaterialModel, Roughness};
    use parallax_core::texture::Texture;
    let alpha = Texture::Constant(Color::splat(0.001));
    Material::new(
        MaterialModel::RoughConductor {
            specular_reflectance: Texture::Constant(Color::ONE),
            eta: Vec3::new(0.155, 0.117, 0.138),
            k: Vec3::new(4.83, 3.12, 2.15),
            roughness: Roughness {
                kind: MicrofacetKind::Ggx,
                alpha_u: alpha.clone(),
                alpha_v: alpha,
                sample_visible: true,
            },
        },
        false,
    )
}

/// [`little_room`] with the block made of `block`.
pub fn little_room_with_block(width: u32, height: u32, accel: AccelKind, block: Material) -> Scene {
    let mut b = SceneBuilder::new();
    let white = b.add_material(diffuse(0.75));
    let block = b.add_material(block);
    let red = b.add_material(Material::diffuse(Color::new(0.6, 0.05, 0.05)));
    let green = b.add_material(Material::diffuse(Color::new(0.1, 0.5, 0.1)));
    let (pos, tris) = box_triangles(Vec3::ZERO, Vec3::ONE, true);
    // Faces 0 (-x) red, 1 (+x) green, the rest white; the front (-z) is left open.
    for (k, mat) in [(0, red), (1, green), (2, white), (3, white), (5, white)] {
        b.add_mesh(&MeshInput {
            name: "wall",
            positions: &pos,
            normals: &[],
            uvs: &[],
            triangles: &tris[2 * k..2 * k + 2],
            material: mat,
            emission: None,
            sphere: None,
            emission_texture: None,
        })
        .unwrap();
    }
    let (bp, bt) = box_triangles(Vec3::new(0.2, 0.0, 0.5), Vec3::new(0.5, 0.4, 0.8), false);
    b.add_mesh(&MeshInput {
        name: "block",
        positions: &bp,
        normals: &[],
        uvs: &[],
        triangles: &bt,
        material: block,
        emission: None,
        sphere: None,
        emission_texture: None,
    })
    .unwrap();
    let light = [
        Vec3::new(0.4, 0.999, 0.4),
        Vec3::new(0.6, 0.999, 0.4),
        Vec3::new(0.6, 0.999, 0.6),
        Vec3::new(0.4, 0.999, 0.6),
    ];
    b.add_mesh(&MeshInput {
        name: "light",
        positions: &light,
        normals: &[],
        uvs: &[],
        triangles: &[[0, 1, 2], [0, 2, 3]],
        material: white,
        emission: Some(Color::new(12.0, 10.0, 8.0)),
        sphere: None,
        emission_texture: None,
    })
    .unwrap();
    let camera = Camera::new(
        look_at(Vec3::new(0.5, 0.5, -0.9), Vec3::new(0.5, 0.5, 0.0), Vec3::Y),
        45.0,
        FovAxis::X,
        width,
        height,
        1e-3,
        100.0,
    )
    .unwrap();
    b.build(camera, accel).unwrap()
}
