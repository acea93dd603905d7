//! The benchmark's workload: a generated, deterministic, closed interior (tessellated
//! walls, displaced spheres, rotated tessellated boxes) and its three ray sets (camera,
//! diffuse bounce, shadow), made once and shared by every backend.

use glam::{Vec2, Vec3};
use rayon::prelude::*;

use parallax_core::accel::{self, AccelError, AccelKind};
use parallax_core::geometry::ray::{offset_origin, shadow_segment};
use parallax_core::geometry::{Geometry, Ray};
use parallax_core::math::Frame;
use parallax_core::sampling::warp::{square_to_cosine_hemisphere, square_to_uniform_sphere};
use parallax_core::sampling::Sampler;

use super::RaySet;

// ---------------------------------------------------------------------------------------
// Scene and rays.

/// Room half extent in x and z, and height.
const ROOM_HALF: f32 = 10.0;
const ROOM_HEIGHT: f32 = 6.0;
const CAMERA_POS: Vec3 = Vec3::new(0.0, 3.0, -9.0);
const CAMERA_TARGET: Vec3 = Vec3::new(0.0, 1.5, 0.0);
/// Vertical field of view of the camera, radians.
const CAMERA_FOV: f32 = 1.2;
/// Half size of the square ceiling light, centred over the room.
const LIGHT_HALF: f32 = 3.0;

/// A closed room of about `target_triangles` triangles: tessellated walls, then displaced
/// spheres and rotated tessellated boxes (resting on the floor or floating) until the
/// target is reached. Deterministic in `seed`.
pub fn interior_scene(target_triangles: usize, seed: u64) -> Geometry {
    let mut g = Geometry::default();
    // Walls: 32x32 quads per face, normals facing in.
    let lo = Vec3::new(-ROOM_HALF, 0.0, -ROOM_HALF);
    let hi = Vec3::new(ROOM_HALF, ROOM_HEIGHT, ROOM_HALF);
    let c = (lo + hi) * 0.5;
    let h = (hi - lo) * 0.5;
    for axis in 0..3 {
        for sign in [-1.0f32, 1.0] {
            let n = Vec3::AXES[axis] * sign;
            let u = Vec3::AXES[(axis + 1) % 3];
            let v = Vec3::AXES[(axis + 2) % 3];
            let center = c + n * h[axis];
            let (hu, hv) = (u * h[(axis + 1) % 3], v * h[(axis + 2) % 3]);
            // Wound so the normal faces into the room (-n).
            add_grid(&mut g, center, hu, hv, 32, sign > 0.0);
        }
    }

    let mut i = 0u64;
    while g.triangle_count() < target_triangles {
        let mut s = Sampler::for_domain(0xbe4c, i, seed);
        i += 1;
        let size = 0.2 + 0.8 * s.next_1d() * s.next_1d();
        let x = (s.next_1d() * 2.0 - 1.0) * (ROOM_HALF - size - 0.1);
        let z = (s.next_1d() * 2.0 - 1.0) * (ROOM_HALF - size - 0.1);
        let floating = s.next_1d() < 0.4;
        let y = if floating {
            size + 0.3 + s.next_1d() * (ROOM_HEIGHT - 2.0 * size - 0.6).max(0.0)
        } else {
            size
        };
        let center = Vec3::new(x, y, z);
        // Keep the camera's surroundings clear so the view is not one object.
        if center.distance(CAMERA_POS) < size + 1.5 {
            continue;
        }
        if s.next_1d() < 0.7 {
            add_displaced_sphere(&mut g, center, size, 24, &mut s);
        } else {
            let angle = s.next_1d() * std::f32::consts::TAU;
            let half = Vec3::new(size * (0.5 + 0.5 * s.next_1d()), size, size * (0.5 + 0.5 * s.next_1d()));
            add_box(&mut g, center, half, angle, 12);
        }
    }
    g
}

/// A `k`x`k` quad grid spanning `center ± hu ± hv`; `flip` reverses the winding.
fn add_grid(g: &mut Geometry, center: Vec3, hu: Vec3, hv: Vec3, k: u32, flip: bool) {
    let mut pos = Vec::with_capacity(((k + 1) * (k + 1)) as usize);
    for i in 0..=k {
        for j in 0..=k {
            let a = i as f32 / k as f32 * 2.0 - 1.0;
            let b = j as f32 / k as f32 * 2.0 - 1.0;
            pos.push(center + hu * a + hv * b);
        }
    }
    let mut tris = Vec::with_capacity((2 * k * k) as usize);
    for i in 0..k {
        for j in 0..k {
            let p = i * (k + 1) + j;
            let (a, b, c, d) = (p, p + k + 1, p + k + 2, p + 1);
            if flip {
                tris.push([a, c, b]);
                tris.push([a, d, c]);
            } else {
                tris.push([a, b, c]);
                tris.push([a, c, d]);
            }
        }
    }
    g.append(&pos, &[], &[], &tris);
}

/// A UV sphere with `stacks` rings and `2 stacks` segments, its radius displaced by a
/// smooth random function of the direction (sum of sines), so it is lumpy but closed.
fn add_displaced_sphere(g: &mut Geometry, center: Vec3, radius: f32, stacks: u32, s: &mut Sampler) {
    let waves: Vec<(Vec3, f32, f32)> = (0..4)
        .map(|k| {
            let dir = square_to_uniform_sphere(s.next_2d());
            let freq = 2.0 + 3.0 * s.next_1d() * (k + 1) as f32;
            let phase = s.next_1d() * std::f32::consts::TAU;
            (dir * freq, phase, 0.12 / (k + 1) as f32)
        })
        .collect();
    let displaced = |n: Vec3| {
        let d: f32 = waves.iter().map(|(w, p, a)| a * (w.dot(n) + p).sin()).sum();
        center + n * radius * (1.0 + d)
    };
    let slices = 2 * stacks;
    let mut pos = vec![displaced(Vec3::Y)];
    for i in 1..stacks {
        let theta = std::f32::consts::PI * i as f32 / stacks as f32;
        for j in 0..slices {
            let phi = std::f32::consts::TAU * j as f32 / slices as f32;
            let n = Vec3::new(theta.sin() * phi.cos(), theta.cos(), theta.sin() * phi.sin());
            pos.push(displaced(n));
        }
    }
    pos.push(displaced(-Vec3::Y));
    let bottom = pos.len() as u32 - 1;
    let ring = |i: u32, j: u32| 1 + (i - 1) * slices + j % slices;
    let mut tris = Vec::new();
    for j in 0..slices {
        tris.push([0, ring(1, j + 1), ring(1, j)]);
        tris.push([bottom, ring(stacks - 1, j), ring(stacks - 1, j + 1)]);
    }
    for i in 1..stacks - 1 {
        for j in 0..slices {
            let (a, b, c, d) = (ring(i, j), ring(i, j + 1), ring(i + 1, j + 1), ring(i + 1, j));
            tris.push([a, b, c]);
            tris.push([a, c, d]);
        }
    }
    g.append(&pos, &[], &[], &tris);
}

/// A box of half extents `half` around `center`, turned by `angle` about +y, each face a
/// `k`x`k` grid (outward normals).
fn add_box(g: &mut Geometry, center: Vec3, half: Vec3, angle: f32, k: u32) {
    let (sin, cos) = angle.sin_cos();
    let rot = |v: Vec3| Vec3::new(cos * v.x + sin * v.z, v.y, -sin * v.x + cos * v.z);
    for axis in 0..3 {
        for sign in [-1.0f32, 1.0] {
            let n = Vec3::AXES[axis] * sign;
            let u = Vec3::AXES[(axis + 1) % 3] * half[(axis + 1) % 3];
            let v = Vec3::AXES[(axis + 2) % 3] * half[(axis + 2) % 3];
            let face_center = center + rot(n * half[axis]);
            add_grid(g, face_center, rot(u), rot(v), k, sign < 0.0);
        }
    }
}

/// The three ray sets. Primary hits come from the best available backend.
pub(super) fn make_ray_sets(
    scene: &Geometry,
    camera_rays: usize,
    seed: u64,
) -> Result<Vec<(RaySet, Vec<Ray>)>, AccelError> {
    let width = ((camera_rays as f64).sqrt().ceil() as usize).max(1);
    let height = camera_rays.div_ceil(width).max(1);
    let forward = (CAMERA_TARGET - CAMERA_POS).normalize();
    let right = forward.cross(Vec3::Y).normalize();
    let up = right.cross(forward);
    let tan_half = (CAMERA_FOV * 0.5).tan();
    let aspect = width as f32 / height as f32;

    // Pixels in 16x16 tile order, so consecutive camera rays are coherent.
    let mut camera = Vec::with_capacity(width * height);
    for ty in (0..height).step_by(16) {
        for tx in (0..width).step_by(16) {
            for y in ty..(ty + 16).min(height) {
                for x in tx..(tx + 16).min(width) {
                    let u = ((x as f32 + 0.5) / width as f32 * 2.0 - 1.0) * tan_half * aspect;
                    let v = (1.0 - (y as f32 + 0.5) / height as f32 * 2.0) * tan_half;
                    let d = (forward + right * u + up * v).normalize();
                    camera.push(Ray::new(CAMERA_POS, d));
                }
            }
        }
    }
    camera.truncate(camera_rays.max(1));

    let reference = accel::build(AccelKind::best_available(), scene)?;
    let hits: Vec<_> =
        camera.par_iter().map(|r| reference.intersect(r).map(|h| (r.d, scene.surface(&h)))).collect();
    let light_y = ROOM_HEIGHT - 1e-3;
    let (diffuse, shadow): (Vec<Option<Ray>>, Vec<Option<Ray>>) = hits
        .par_iter()
        .enumerate()
        .map(|(i, h)| {
            let Some((d_in, hit)) = h else {
                return (None, None);
            };
            if hit.ng == Vec3::ZERO {
                return (None, None);
            }
            // The side the camera sees.
            let n = if hit.ng.dot(*d_in) > 0.0 { -hit.ng } else { hit.ng };
            let mut s = Sampler::for_domain(0x5e7, i as u64, seed);
            let dir = Frame::from_normal(n).to_world(square_to_cosine_hemisphere(s.next_2d()));
            let diffuse = Ray::new(offset_origin(hit.p, n, dir), dir);
            let l = s.next_2d() * 2.0 - Vec2::ONE;
            let target = Vec3::new(l.x * LIGHT_HALF, light_y, l.y * LIGHT_HALF);
            let shadow = ((target - hit.p).dot(n) > 0.0).then(|| shadow_segment(hit.p, n, target, -Vec3::Y));
            (Some(diffuse), shadow)
        })
        .unzip();
    Ok(vec![
        (RaySet::Camera, camera),
        (RaySet::Diffuse, diffuse.into_iter().flatten().collect()),
        (RaySet::Shadow, shadow.into_iter().flatten().collect()),
    ])
}
