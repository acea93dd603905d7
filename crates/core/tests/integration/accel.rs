//! The real backends against the brute-force oracle: random rays in a cluttered scene, and
//! contact rays that start a hair above an axis-aligned floor under objects resting on it
//! (where obvhs' CWBVH was reported to lose hits).

use parallax_core::accel::{self, AccelKind, Accelerator};
use parallax_core::geometry::{Geometry, Ray};
use parallax_core::sampling::warp::square_to_uniform_sphere;
use parallax_core::sampling::Sampler;
use parallax_core::Vec3;

use crate::common::box_triangles;

/// A floor of many axis-aligned triangles with boxes standing on it and random triangles
/// floating above.
fn cluttered_geometry() -> Geometry {
    let mut g = Geometry::default();
    let n = 40;
    let mut pos = Vec::new();
    let mut tris = Vec::new();
    for i in 0..=n {
        for j in 0..=n {
            pos.push(Vec3::new(i as f32 / n as f32 * 10.0 - 5.0, 0.0, j as f32 / n as f32 * 10.0 - 5.0));
        }
    }
    for i in 0..n {
        for j in 0..n {
            let k = (i * (n + 1) + j) as u32;
            tris.push([k, k + 1, k + n as u32 + 2]);
            tris.push([k, k + n as u32 + 2, k + n as u32 + 1]);
        }
    }
    g.append(&pos, &[], &[], &tris);
    let mut s = Sampler::for_domain(7, 0, 1);
    for _ in 0..30 {
        let c = Vec3::new(s.next_1d() * 8.0 - 4.0, 0.0, s.next_1d() * 8.0 - 4.0);
        let h = Vec3::new(0.2 + s.next_1d() * 0.5, 0.2 + s.next_1d(), 0.2 + s.next_1d() * 0.5);
        let (p, t) = box_triangles(c - Vec3::new(h.x, 0.0, h.z), c + h, false);
        g.append(&p, &[], &[], &t);
    }
    for _ in 0..300 {
        let c = Vec3::new(s.next_1d() * 10.0 - 5.0, 0.5 + s.next_1d() * 3.0, s.next_1d() * 10.0 - 5.0);
        let p: Vec<Vec3> = (0..3).map(|_| c + square_to_uniform_sphere(s.next_2d()) * 0.4).collect();
        g.append(&p, &[], &[], &[[0, 1, 2]]);
    }
    g
}

fn agree(
    oracle: &dyn Accelerator,
    other: &dyn Accelerator,
    geometry: &Geometry,
    ray: &Ray,
) -> Result<(), String> {
    let a = oracle.intersect(ray);
    let b = other.intersect(ray);
    match (a, b) {
        (None, None) => {}
        (Some(a), Some(b)) => {
            if (a.t - b.t).abs() > 1e-4 * a.t.max(1.0) {
                return Err(format!(
                    "{}: t {} vs oracle {} (prims {} vs {})",
                    other.name(),
                    b.t,
                    a.t,
                    b.prim,
                    a.prim
                ));
            }
            if a.prim == b.prim && ((a.b1 - b.b1).abs() > 1e-5 || (a.b2 - b.b2).abs() > 1e-5) {
                return Err(format!("{}: barycentrics differ", other.name()));
            }
            let _ = geometry;
        }
        (a, b) => return Err(format!("{}: {:?} vs oracle {:?} for {:?}", other.name(), b, a, ray)),
    }
    if oracle.occluded(ray) != other.occluded(ray) {
        return Err(format!("{}: occlusion disagrees for {:?}", other.name(), ray));
    }
    Ok(())
}

fn backends(geometry: &Geometry) -> Vec<Box<dyn Accelerator>> {
    let mut out = vec![
        accel::build(AccelKind::Bvh, geometry).unwrap(),
        accel::build(AccelKind::Obvhs, geometry).unwrap(),
    ];
    if accel::embree_available() {
        out.push(accel::build(AccelKind::Embree, geometry).unwrap());
    }
    out
}

#[test]
fn random_rays_agree_with_the_oracle() {
    let g = cluttered_geometry();
    let oracle = accel::build(AccelKind::Brute, &g).unwrap();
    for backend in backends(&g) {
        let mut failures = Vec::new();
        for i in 0..3000 {
            let mut s = Sampler::for_domain(1, i, 2);
            let o = Vec3::new(s.next_1d() * 12.0 - 6.0, s.next_1d() * 4.0 + 0.01, s.next_1d() * 12.0 - 6.0);
            let d = square_to_uniform_sphere(s.next_2d());
            let t_max = if i % 3 == 0 { s.next_1d() * 5.0 } else { f32::INFINITY };
            let ray = Ray { o, d, t_min: 0.0, t_max };
            if let Err(e) = agree(oracle.as_ref(), backend.as_ref(), &g, &ray) {
                failures.push(e);
            }
        }
        assert!(failures.is_empty(), "{} disagreements, first: {}", failures.len(), failures[0]);
    }
}

#[test]
fn contact_rays_just_above_the_floor_find_near_hits() {
    let g = cluttered_geometry();
    let oracle = accel::build(AccelKind::Brute, &g).unwrap();
    for backend in backends(&g) {
        let mut failures = Vec::new();
        for i in 0..5000 {
            let mut s = Sampler::for_domain(2, i, 3);
            // Start 1e-4 above the floor, aim mostly sideways and down toward box bases.
            let o = Vec3::new(s.next_1d() * 8.0 - 4.0, 1e-4, s.next_1d() * 8.0 - 4.0);
            let phi = s.next_1d() * std::f32::consts::TAU;
            let d = Vec3::new(phi.cos(), -0.001 + 0.05 * s.next_1d(), phi.sin()).normalize();
            let ray = Ray { o, d, t_min: 0.0, t_max: f32::INFINITY };
            if let Err(e) = agree(oracle.as_ref(), backend.as_ref(), &g, &ray) {
                failures.push(e);
            }
            // And straight down onto the floor from a hair above.
            let down = Ray { o: Vec3::new(o.x, 8e-5, o.z), d: -Vec3::Y, t_min: 0.0, t_max: f32::INFINITY };
            if let Err(e) = agree(oracle.as_ref(), backend.as_ref(), &g, &down) {
                failures.push(e);
            }
        }
        assert!(failures.is_empty(), "{} disagreements, first: {}", failures.len(), failures[0]);
    }
}
