//! The caustic photon map: empty without delta surfaces, independent of the thread count,
//! and, under a glass sphere, bringing the `photon` image closer to the path tracer.

use parallax_core::accel::AccelKind;
use parallax_core::camera::{Camera, FovAxis};
use parallax_core::image::metrics::rel_mse;
use parallax_core::integrator::common::PhotonMapParams;
use parallax_core::integrator::path::PathIntegrator;
use parallax_core::integrator::photon::PhotonIntegrator;
use parallax_core::integrator::{create, Integrator, ParamValue, Params};
use parallax_core::material::{Material, MaterialModel};
use parallax_core::photon_map::caustic::{CausticMap, CausticSettings};
use parallax_core::render::{Cancel, NoProgress, RenderSettings};
use parallax_core::scene::{MeshInput, Scene, SceneBuilder};
use parallax_core::texture::Texture;
use parallax_core::{Color, Vec3};

use crate::common::{diffuse, furnace_box, little_room, look_at};

/// A UV sphere (outward winding, smooth normals): `rings` × `segments` quads.
fn uv_sphere(center: Vec3, radius: f32, rings: u32, segments: u32) -> (Vec<Vec3>, Vec<Vec3>, Vec<[u32; 3]>) {
    let mut normals = Vec::new();
    for i in 0..=rings {
        let theta = std::f32::consts::PI * i as f32 / rings as f32;
        for j in 0..=segments {
            let phi = 2.0 * std::f32::consts::PI * j as f32 / segments as f32;
            normals.push(Vec3::new(theta.sin() * phi.cos(), theta.cos(), theta.sin() * phi.sin()));
        }
    }
    let positions = normals.iter().map(|n| center + *n * radius).collect();
    let idx = |i: u32, j: u32| i * (segments + 1) + j;
    let mut tris = Vec::new();
    for i in 0..rings {
        for j in 0..segments {
            let (a, b, c, d) = (idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1));
            if i > 0 {
                tris.push([a, d, b]);
            }
            if i + 1 < rings {
                tris.push([b, d, c]);
            }
        }
    }
    (positions, normals, tris)
}

/// A glass (η = 1.5) sphere of radius 0.25 floating over a white diffuse floor, lit by a
/// small square area light above and to the side: its caustic falls on the floor.
pub fn glass_sphere_scene(width: u32, height: u32) -> Scene {
    let mut b = SceneBuilder::new();
    let white = b.add_material(diffuse(0.75));
    let glass = b.add_material(Material::new(
        MaterialModel::Dielectric {
            eta: 1.5,
            specular_reflectance: Texture::Constant(Color::ONE),
            specular_transmittance: Texture::Constant(Color::ONE),
        },
        false,
    ));
    let floor = [
        Vec3::new(-1.5, 0.0, -1.5),
        Vec3::new(1.5, 0.0, -1.5),
        Vec3::new(1.5, 0.0, 1.5),
        Vec3::new(-1.5, 0.0, 1.5),
    ];
    b.add_mesh(&MeshInput {
        name: "floor",
        positions: &floor,
        normals: &[],
        uvs: &[],
        triangles: &[[0, 2, 1], [0, 3, 2]],
        material: white,
        emission: None,
        sphere: None,
        emission_texture: None,
    })
    .unwrap();
    let (sp, sn, st) = uv_sphere(Vec3::new(0.0, 0.3, 0.0), 0.25, 24, 48);
    b.add_mesh(&MeshInput {
        name: "glass",
        positions: &sp,
        normals: &sn,
        uvs: &[],
        triangles: &st,
        material: glass,
        emission: None,
        sphere: None,
        emission_texture: None,
    })
    .unwrap();
    let (x, y, z, h) = (0.8f32, 1.2f32, 0.0f32, 0.1f32);
    let light = [
        Vec3::new(x - h, y, z - h),
        Vec3::new(x + h, y, z - h),
        Vec3::new(x + h, y, z + h),
        Vec3::new(x - h, y, z + h),
    ];
    b.add_mesh(&MeshInput {
        name: "light",
        positions: &light,
        normals: &[],
        uvs: &[],
        triangles: &[[0, 1, 2], [0, 2, 3]],
        material: white,
        emission: Some(Color::splat(100.0)),
        sphere: None,
        emission_texture: None,
    })
    .unwrap();
    let camera = Camera::new(
        look_at(Vec3::new(-0.3, 1.0, -1.0), Vec3::new(-0.2, 0.1, 0.1), Vec3::Y),
        40.0,
        FovAxis::X,
        width,
        height,
        1e-3,
        100.0,
    )
    .unwrap();
    b.build(camera, AccelKind::Obvhs).unwrap()
}

fn caustic_settings(photons: u64) -> CausticSettings {
    CausticSettings { photons, lookup: 50, radius: 0.1, seed: 4 }
}

#[test]
fn caustic_map_is_empty_without_delta_surfaces() {
    for scene in [furnace_box(0.5, 0.5, 4, 4, AccelKind::Obvhs), little_room(4, 4, AccelKind::Obvhs)] {
        let (map, stats) = CausticMap::build(&scene, &caustic_settings(20_000));
        assert!(stats.rays >= 20_000, "every photon was traced");
        assert!(map.is_empty(), "{} caustic photons without a delta surface", map.len());
        assert_eq!(map.irradiance(Vec3::new(0.0, -1.0, 0.0), Vec3::Y), Color::ZERO);
    }
    let (map, stats) = CausticMap::build(&glass_sphere_scene(4, 4), &caustic_settings(20_000));
    eprintln!("glass sphere: {} of 20000 caustic photons stored", stats.stored);
    assert!(!map.is_empty());
    // Stored only on non-delta surfaces: the floor, or the (white, emitting) light quad.
    assert!(map.photons().iter().all(|ph| ph.p.y.abs() < 1e-3 || (ph.p.y - 1.2).abs() < 1e-3));
}

#[test]
fn caustic_map_does_not_depend_on_the_thread_count() {
    let scene = glass_sphere_scene(4, 4);
    let settings = caustic_settings(3 * 4096 + 17);
    let build = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| CausticMap::build(&scene, &settings).0)
    };
    let bits = |m: &CausticMap| {
        m.photons()
            .iter()
            .flat_map(|ph| [ph.p, ph.wi, ph.power, ph.n])
            .flat_map(|v| v.to_array().map(f32::to_bits))
            .collect::<Vec<u32>>()
    };
    let (a, b) = (build(1), build(2));
    assert!(!a.is_empty());
    assert_eq!(bits(&a), bits(&b));
}

#[test]
fn caustic_parameters_are_checked() {
    for (name, value) in
        [("caustic_photons", ParamValue::Integer(-1)), ("caustic_lookup", ParamValue::Integer(1))]
    {
        let mut params = Params::new();
        params.push(name, value, "--set");
        assert!(create("photon", &mut params).is_err(), "{name}");
    }
    let mut params = Params::new();
    params.push("caustic_photons", ParamValue::Integer(0), "--set");
    assert!(create("photon", &mut params).is_ok());
}

#[test]
fn caustic_map_brings_the_glass_sphere_closer_to_the_path_tracer() {
    let (w, h) = (32, 24);
    let scene = glass_sphere_scene(w, h);
    let reference = PathIntegrator::default()
        .render(
            &scene,
            &RenderSettings { spp: 4096, seed: 1, ..Default::default() },
            &NoProgress,
            &Cancel::new(),
        )
        .expect("render")
        .film
        .develop()
        .beauty;
    let render = |caustic_photons: u64| {
        let photon = PhotonIntegrator {
            map: PhotonMapParams { photons: 40_000, ..Default::default() },
            fg_samples: 16,
            caustic_photons,
            ..Default::default()
        };
        photon
            .render(
                &scene,
                &RenderSettings { spp: 8, seed: 2, ..Default::default() },
                &NoProgress,
                &Cancel::new(),
            )
            .expect("render")
            .film
            .develop()
            .beauty
    };
    let without = render(0);
    let with = render(PhotonIntegrator::default().caustic_photons);
    assert!(with.pixels.iter().all(|p| p.is_finite()));
    let (e0, e1) = (rel_mse(&without, &reference).unwrap(), rel_mse(&with, &reference).unwrap());
    eprintln!(
        "glass sphere: photon (40k photons, 8 spp x 16 gathers) vs path 4096 spp: relMSE {e0:.4} \
         without the caustic map, {e1:.4} with it (default caustic_photons)"
    );
    // Measured (32×24): 0.389 without, 0.112 with; two 4096-spp path-traced images differ
    // by 0.026, so most of what remains is the photon image's own error.
    assert!(e1 < 0.5 * e0, "with the caustic map {e1}, without {e0}");
}
