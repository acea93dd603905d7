//! Irradiance decomposition (`method.md` §6): the near field against a brute-force
//! gather, the near sum served by its spatial index, the far field approaching the photon
//! final gather as the threshold shrinks, and the whole method on a furnace and a small
//! Cornell-like room against the path tracer, independent of the thread count.

use parallax_core::accel::AccelKind;
use parallax_core::camera::{Camera, FovAxis};
use parallax_core::geometry::ray::offset_origin;
use parallax_core::geometry::Ray;
use parallax_core::image::metrics::rel_mse;
use parallax_core::image::Image;
use parallax_core::integrator::common::PhotonMapParams;
use parallax_core::integrator::decomp::NearField;
use parallax_core::integrator::decomp::{DecompIntegrator, DecompMode};
use parallax_core::integrator::path::PathIntegrator;
use parallax_core::integrator::photon::PhotonIntegrator;
use parallax_core::integrator::{create, Integrator, ParamValue, Params};
use parallax_core::material::Material;
use parallax_core::math::Frame;
use parallax_core::render::{Cancel, NoProgress, RenderSettings};
use parallax_core::sampling::warp::square_to_cosine_hemisphere;
use parallax_core::sampling::Sampler;
use parallax_core::scene::{MeshInput, Scene, SceneBuilder};
use parallax_core::{Color, Vec3};

use crate::common::{furnace_box, little_room, look_at};

fn render(integrator: &dyn Integrator, scene: &Scene, spp: u32, seed: u64) -> Image {
    integrator
        .render(scene, &RenderSettings { spp, seed, ..Default::default() }, &NoProgress, &Cancel::new())
        .expect("render")
        .film
        .develop()
        .beauty
}

fn mean(image: &Image) -> Vec3 {
    image.pixels.iter().copied().sum::<Vec3>() / image.pixels.len() as f32
}

/// Winds `t` so that its front faces `p`.
fn facing(p: Vec3, t: [Vec3; 3]) -> [Vec3; 3] {
    let n = (t[1] - t[0]).cross(t[2] - t[0]);
    if (p - t[0]).dot(n) > 0.0 {
        t
    } else {
        [t[0], t[2], t[1]]
    }
}

/// A floor with a receiver point P on it, and a few triangles around P that do not hide
/// one another from P: a wall, a slab above, one straddling P's horizon, one turned away.
fn near_scene(p: Vec3) -> (Scene, Vec<f32>) {
    let mut b = SceneBuilder::new();
    let floor = [
        [Vec3::new(-1.0, 0.0, -1.0), Vec3::new(1.0, 0.0, 1.0), Vec3::new(1.0, 0.0, -1.0)],
        [Vec3::new(-1.0, 0.0, -1.0), Vec3::new(-1.0, 0.0, 1.0), Vec3::new(1.0, 0.0, 1.0)],
    ];
    let wall = [
        [Vec3::new(0.6, 0.0, -0.5), Vec3::new(0.6, 0.0, 0.5), Vec3::new(0.6, 0.8, 0.5)],
        [Vec3::new(0.6, 0.0, -0.5), Vec3::new(0.6, 0.8, 0.5), Vec3::new(0.6, 0.8, -0.5)],
    ];
    let slab =
        [facing(p, [Vec3::new(-0.5, 0.6, -0.3), Vec3::new(-0.2, 0.7, 0.4), Vec3::new(-0.7, 0.5, 0.3)])];
    let straddling =
        [facing(p, [Vec3::new(-0.3, -0.2, -0.6), Vec3::new(0.3, 0.4, -0.6), Vec3::new(-0.1, 0.3, -0.75)])];
    let turned = facing(p, [Vec3::new(0.0, 0.3, 0.7), Vec3::new(0.3, 0.6, 0.7), Vec3::new(-0.3, 0.6, 0.75)]);
    let away = [[turned[0], turned[2], turned[1]]];
    let mut albedos = Vec::new();
    for (tris, rho) in
        [(&floor[..], 0.5), (&wall[..], 0.8), (&slab[..], 0.6), (&straddling[..], 0.3), (&away[..], 0.9)]
    {
        let m = b.add_material(Material::diffuse(Color::splat(rho)));
        let positions: Vec<Vec3> = tris.iter().flatten().copied().collect();
        let triangles: Vec<[u32; 3]> =
            (0..tris.len() as u32).map(|i| [3 * i, 3 * i + 1, 3 * i + 2]).collect();
        b.add_mesh(&MeshInput {
            name: "near",
            positions: &positions,
            normals: &[],
            uvs: &[],
            triangles: &triangles,
            material: m,
            emission: None,
            sphere: None,
            emission_texture: None,
        })
        .unwrap();
        albedos.extend(std::iter::repeat_n(rho, tris.len()));
    }
    let camera = Camera::new(
        look_at(Vec3::new(0.0, 2.0, -3.0), Vec3::ZERO, Vec3::Y),
        40.0,
        FovAxis::X,
        4,
        4,
        1e-3,
        100.0,
    )
    .unwrap();
    (b.build(camera, AccelKind::Brute).unwrap(), albedos)
}

#[test]
fn near_field_matches_a_brute_force_gather_of_the_near_triangles() {
    let p = Vec3::new(0.1, 0.0, 0.05);
    let n = Vec3::Y;
    let (scene, albedos) = near_scene(p);
    // Unit irradiance everywhere: B = ρ on the front of each triangle. x = 1.5 covers every
    // triangle and splits the larger ones (pieces below 0.75 from centroid to corner).
    let (near, stats) = NearField::build(&scene, 1.5);
    assert!(stats.triangles > stats.source_triangles, "the wall and floor must be split");
    let sum = near.gather(p, n, 0, &|_| Color::ZERO, &|_, _| Some(Color::ONE));
    assert!(sum.viable >= 4, "{sum:?}");
    // Brute force: cosine-weighted rays from P; a ray that hits the front of a triangle
    // sees L = B/π, so E = π · mean(L) = mean(B).
    let frame = Frame::from_normal(n);
    let rays = 400_000u64;
    let mut total = 0.0f64;
    for i in 0..rays {
        let mut s = Sampler::for_domain(77, i, 1);
        let d = frame.to_world(square_to_cosine_hemisphere(s.next_2d()));
        if let Some(hit) = scene.intersect(&Ray::new(offset_origin(p, n, d), d)) {
            let si = scene.geometry.surface(&hit);
            if si.ng.dot(-d) > 0.0 {
                total += albedos[si.prim as usize] as f64;
            }
        }
    }
    let brute = total / rays as f64;
    let ours = sum.fb.x as f64;
    eprintln!(
        "near field at P: Σ F B = {ours:.5}, brute-force gather {brute:.5} ({} viable pieces)",
        sum.viable
    );
    // The gather's standard error is below 0.001 here.
    assert!((ours - brute).abs() < 0.004, "near {ours} vs brute force {brute}");
    // And the far field enters only through the subtraction: Σ F π L_far with L_far = 1.
    let with_far = near.gather(p, n, 0, &|_| Color::ONE, &|_, _| Some(Color::ONE));
    assert!((with_far.f_far.x - std::f32::consts::PI * with_far.f).abs() < 1e-4);

    // A piece the coarse solution has no estimate for (no photon at its centroid) is left
    // to the far field: out of all three sums, not summed as black.
    let (near, _) = NearField::build(&scene, 1.5);
    let starved_half = |c: Vec3, _: Vec3| (c.x > 0.0).then_some(Color::ONE);
    let partial = near.gather(p, n, 0, &|_| Color::ONE, &starved_half);
    assert!(partial.viable > 0 && partial.viable < with_far.viable, "{partial:?} vs {with_far:?}");
    assert!(partial.f < with_far.f && (partial.f_far.x - std::f32::consts::PI * partial.f).abs() < 1e-4);
    let (near, _) = NearField::build(&scene, 1.5);
    let none = near.gather(p, n, 0, &|_| Color::ONE, &|_, _| None);
    assert_eq!((none.viable, none.f, none.fb, none.f_far), (0, 0.0, Color::ZERO, Color::ZERO));
}

#[test]
fn the_near_sum_is_served_by_the_spatial_index() {
    // A floor of 2·300² triangles; x small: a query must look at a tiny part of them.
    let (nx, size) = (300usize, 3.0f32);
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    for j in 0..=nx {
        for i in 0..=nx {
            positions.push(Vec3::new(i as f32 / nx as f32 * size, 0.0, j as f32 / nx as f32 * size));
        }
    }
    let idx = |i: usize, j: usize| (j * (nx + 1) + i) as u32;
    for j in 0..nx {
        for i in 0..nx {
            triangles.push([idx(i, j), idx(i + 1, j + 1), idx(i + 1, j)]);
            triangles.push([idx(i, j), idx(i, j + 1), idx(i + 1, j + 1)]);
        }
    }
    // A second, tilted copy above so that queries find viable pieces.
    let lift: Vec<Vec3> = positions.iter().map(|p| Vec3::new(p.x, 0.1 + 0.05 * p.x, p.z)).collect();
    let mut b = SceneBuilder::new();
    let m = b.add_material(Material::diffuse(Color::splat(0.5)));
    let flipped: Vec<[u32; 3]> = triangles.iter().map(|t| [t[0], t[2], t[1]]).collect();
    for (pos, tris) in [(&positions, &triangles), (&lift, &flipped)] {
        b.add_mesh(&MeshInput {
            name: "floor",
            positions: pos,
            normals: &[],
            uvs: &[],
            triangles: tris,
            material: m,
            emission: None,
            sphere: None,
            emission_texture: None,
        })
        .unwrap();
    }
    let camera = Camera::new(
        look_at(Vec3::new(1.5, 3.0, -3.0), Vec3::new(1.5, 0.0, 1.5), Vec3::Y),
        40.0,
        FovAxis::X,
        4,
        4,
        1e-3,
        100.0,
    )
    .unwrap();
    let scene = b.build(camera, AccelKind::Bvh).unwrap();
    let x = 0.25;
    let (near, stats) = NearField::build(&scene, x);
    assert_eq!(stats.triangles, 4 * nx as u64 * nx as u64, "pieces are already small: none split");
    let q = Vec3::new(1.51, 0.0, 1.49);
    let sum = near.gather(q, Vec3::Y, u32::MAX, &|_| Color::ZERO, &|_, _| Some(Color::ONE));
    let in_range = near.triangles().iter().filter(|t| (t.centre - q).length() < x).count();
    eprintln!(
        "near sum over {} pieces: {} within x, {} examined, {} used",
        stats.triangles, in_range, sum.examined, sum.viable
    );
    assert!(sum.viable > 100);
    // Cost proportional to what lies within x, not to the mesh.
    assert!((sum.examined as usize) < 3 * in_range, "examined {} for {in_range} in range", sum.examined);
    assert!((sum.examined as u64) < stats.triangles / 20, "examined {} of {}", sum.examined, stats.triangles);
}

#[test]
fn far_field_approaches_the_photon_final_gather_as_the_threshold_shrinks() {
    let scene = little_room(24, 24, AccelKind::Bvh);
    let photon = PhotonIntegrator {
        map: PhotonMapParams { photons: 60_000, radiance_lookup: false, ..Default::default() },
        caustic_photons: 0,
        fg_samples: 256,
        ..Default::default()
    };
    let reference = render(&photon, &scene, 16, 3);
    let mut errors = Vec::new();
    for x in [0.3f32, 0.1, 0.03] {
        let far_only = DecompIntegrator {
            photon_map: photon.map,
            threshold: x,
            rays: 256,
            points_per_pixel: 4,
            mode: DecompMode::Far,
            ..Default::default()
        };
        let image = render(&far_only, &scene, 16, 3);
        let err = rel_mse(&image, &reference).unwrap();
        eprintln!("far field only, x = {x}: relMSE vs photon final gather {err:.5}");
        errors.push(err);
    }
    assert!(errors[2] < errors[0], "{errors:?}");
    assert!(errors[2] < 0.01, "{errors:?}");
}

#[test]
fn furnace_image_is_exact_within_the_photon_map_error() {
    // ρ = 0.5, Le = 0.5: L = 1 everywhere inside; the near and far fields share it.
    let scene = furnace_box(0.5, 0.5, 16, 16, AccelKind::Bvh);
    let decomp = DecompIntegrator {
        photon_map: PhotonMapParams { photons: 100_000, lookup: 100, ..Default::default() },
        threshold: 0.5,
        rays: 128,
        ..Default::default()
    };
    let image = render(&decomp, &scene, 4, 1);
    let m = mean(&image);
    let worst = image.pixels.iter().map(|p| (p.x - 1.0).abs()).fold(0.0f32, f32::max);
    eprintln!("furnace: decomp mean {m}, worst pixel error {worst:.4}");
    assert!((m.x - 1.0).abs() < 0.03, "mean {m}");
    assert!(worst < 0.15, "worst pixel error {worst}");
}

#[test]
fn little_room_is_close_to_the_path_tracer_and_independent_of_threads() {
    let scene = little_room(32, 32, AccelKind::Bvh);
    let reference = render(&PathIntegrator::default(), &scene, 512, 1);
    let decomp = DecompIntegrator {
        photon_map: PhotonMapParams { photons: 60_000, ..Default::default() },
        ..Default::default()
    };
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| render(&decomp, &scene, 16, 2))
    };
    let (one, two) = (run(1), run(2));
    let bits =
        |img: &Image| img.pixels.iter().flat_map(|p| p.to_array().map(f32::to_bits)).collect::<Vec<u32>>();
    assert!(bits(&one) == bits(&two), "the image depends on the thread count");
    let err = rel_mse(&one, &reference).unwrap();
    let ratio = mean(&one).dot(Vec3::ONE) / mean(&reference).dot(Vec3::ONE);
    eprintln!("little room: decomp 16 spp vs path 512 spp: relMSE {err:.5}, mean ratio {ratio:.4}");
    assert!(one.pixels.iter().all(|p| p.is_finite()));
    assert!(err < 0.03, "relMSE {err}");
    assert!((ratio - 1.0).abs() < 0.05, "mean ratio {ratio}");
}

#[test]
fn pixel_near_sums_serve_most_samples_and_change_the_image_little() {
    // The little room has no glossy surface, so nearly every sample's first diffuse vertex
    // lies on its pixel's shading-point triangle within 1.5 footprints; the image must stay
    // as close to the path tracer as summing at every sample, and close to that image.
    // At 32×32 a pixel spans more than x/2, so the far field is interpolated per sample;
    // at 160×160 most samples lie within x/2 of their pixel's point and reuse its SH too.
    pixel_sums_serve_samples(32, 512, 16, false);
    pixel_sums_serve_samples(160, 32, 2, true);
}

fn pixel_sums_serve_samples(size: u32, reference_spp: u32, spp: u32, far_reused: bool) {
    let scene = little_room(size, size, AccelKind::Bvh);
    let reference = render(&PathIntegrator::default(), &scene, reference_spp, 1);
    let base = DecompIntegrator {
        photon_map: PhotonMapParams { photons: 60_000, ..Default::default() },
        ..Default::default()
    };
    assert_eq!(base.near_reuse, 1.5);
    let go = |near_reuse: f32| {
        let d = DecompIntegrator { near_reuse, ..base.clone() };
        let out = d
            .render(
                &scene,
                &RenderSettings { spp, seed: 2, ..Default::default() },
                &NoProgress,
                &Cancel::new(),
            )
            .expect("render");
        let count = |name: &str| out.count(name).unwrap_or(0.0);
        let (sums, reused) = (count("near_sums"), count("near_reused"));
        (out.film.develop().beauty, sums, reused, count("far_reused"))
    };
    let (every, sums_every, reused_none, _) = go(0.0);
    let (shared, sums_shared, reused, far) = go(1.5);
    let (e_every, e_shared) = (rel_mse(&every, &reference).unwrap(), rel_mse(&shared, &reference).unwrap());
    let between = rel_mse(&shared, &every).unwrap();
    eprintln!(
        "little room {size}² {spp} spp: near sums {sums_every} without reuse, {sums_shared} + {reused} reused \
         with ({far} with the far SH); relMSE vs path {e_every:.5} / {e_shared:.5}, between them {between:.6}"
    );
    assert_eq!(reused_none, 0.0);
    if far_reused {
        assert!(far >= 0.6 * reused, "only {far} of {reused} reusing samples took the far SH");
    } else {
        assert!(far <= 0.1 * reused, "{far} of {reused} reusing samples took the far SH of a coarse pixel");
    }
    assert!(
        reused >= 0.9 * (sums_shared + reused),
        "only {reused} of {} samples reused",
        sums_shared + reused
    );
    assert!(e_shared <= 1.05 * e_every, "reuse made the image worse: {e_shared} vs {e_every}");
    assert!(between < 0.1 * e_every, "reuse changed the image by {between} (error {e_every})");
}

#[test]
fn bad_parameters_are_typed_errors() {
    for (name, value) in [
        ("threshold", ParamValue::Float(-1.0)),
        ("threshold", ParamValue::Float(f64::NAN)),
        ("rays", ParamValue::Integer(0)),
        ("far_rays", ParamValue::String("sometimes".into())),
        ("near_combine", ParamValue::String("add".into())),
        ("mode", ParamValue::String("both".into())),
        ("falloff", ParamValue::Float(0.0)),
        ("points_per_pixel", ParamValue::Integer(0)),
        ("near_lookup", ParamValue::Integer(0)),
        ("near_reuse", ParamValue::Float(-1.0)),
        ("near_reuse", ParamValue::Float(f64::NAN)),
        ("ray_growth", ParamValue::Float(0.5)),
        ("ray_growth", ParamValue::Float(f64::NAN)),
        ("fg_samples", ParamValue::Integer(8)),
        ("photons", ParamValue::Integer(-1)),
        ("max_photons", ParamValue::Integer(0)),
    ] {
        let mut params = Params::new();
        params.push(name, value.clone(), "--set");
        let err = create("decomp", &mut params).err().map(|e| e.to_string());
        assert!(err.as_deref().is_some_and(|e| e.contains(name)), "{name} = {value}: {err:?}");
    }
    use parallax_core::integrator::decomp::FarRays;
    for far_rays in FarRays::NAMES {
        let mut params = Params::new();
        params.push("threshold", ParamValue::Float(0.25), "--set");
        params.push("far_rays", ParamValue::String(far_rays.into()), "--set");
        params.push("photons", ParamValue::Integer(1000), "--set");
        assert_eq!(DecompIntegrator::from_params(&mut params).unwrap().far_rays.name(), far_rays);
    }
    // The default follows `near_combine`: `scale` assumes `discard`'s fill.
    let default_far_rays = |combine: &str| {
        let mut params = Params::new();
        params.push("near_combine", ParamValue::String(combine.into()), "--set");
        DecompIntegrator::from_params(&mut params).unwrap().far_rays
    };
    assert_eq!(default_far_rays("subtract"), FarRays::Shared);
    assert_eq!(default_far_rays("scale"), FarRays::Discard);
}

#[test]
fn far_field_cache_round_trips_and_rejects_stale_or_damaged_files() {
    use parallax_core::cache_file::{scene_hash, CacheFileError};
    use parallax_core::integrator::decomp::io;
    use parallax_core::photon_map::PhotonMap;
    use parallax_core::render::PhaseReport;
    let scene = little_room(16, 16, AccelKind::Bvh);
    let decomp = DecompIntegrator {
        photon_map: PhotonMapParams { photons: 20_000, ..Default::default() },
        rays: 32,
        ..Default::default()
    };
    let (map, _) = PhotonMap::build(&scene, &decomp.photon_map.photon_settings(&scene, 1));
    let mut report = PhaseReport::default();
    let far = decomp.build_far_field(&scene, &map, 1, &NoProgress, &mut report);
    assert!(far.len() > 4, "{} samples", far.len());
    let hash = scene_hash(&scene);
    let bytes = io::encode(hash, &far).unwrap();
    let path = std::path::Path::new("far.pxfar");
    let loaded = io::decode(path, &bytes, hash).unwrap();
    assert_eq!(loaded.samples(), far.samples());
    assert_eq!(loaded.settings(), far.settings());
    for i in 0..50u64 {
        let mut s = Sampler::for_domain(5, i, 2);
        let p = Vec3::new(s.next_1d(), s.next_1d() * 0.01, s.next_1d());
        assert_eq!(loaded.lookup(p, Vec3::Y), far.lookup(p, Vec3::Y), "lookup {i}");
    }
    // The same render from the loaded cache.
    let a = render(&decomp.clone().with_far_field(far), &scene, 2, 4);
    let b = render(&decomp.clone().with_far_field(loaded), &scene, 2, 4);
    assert_eq!(a.pixels, b.pixels);

    let other = furnace_box(0.5, 0.5, 4, 4, AccelKind::Bvh);
    let err = io::decode(path, &bytes, scene_hash(&other)).unwrap_err();
    assert!(matches!(err, CacheFileError::SceneMismatch { .. }), "{err}");
    assert!(err.to_string().contains("far-field cache was built for another scene"), "{err}");
    let mut damaged = bytes.clone();
    let mid = damaged.len() / 2;
    damaged[mid] ^= 0x10;
    assert!(matches!(io::decode(path, &damaged, hash).unwrap_err(), CacheFileError::Checksum { .. }));
    for len in [0, 7, 20, bytes.len() - 1] {
        let err = io::decode(path, &bytes[..len], hash).unwrap_err();
        assert!(matches!(err, CacheFileError::Truncated { .. }), "length {len}: {err}");
    }
    let photon_file = parallax_core::photon_map::io::encode(
        &scene,
        &map,
        &decomp.photon_map.photon_settings(&scene, 1),
        None,
    );
    assert!(matches!(io::decode(path, &photon_file, hash).unwrap_err(), CacheFileError::BadMagic { .. }));
}

/// A grey diffuse (ρ = 0.5) closed box from (−3, 0, −3) to (3, 6, 3) seen from inside, plus
/// `extra` meshes of the same material, with a 4 × 4 camera (for far-field tests that build
/// the cache directly and never render).
fn grey_box_with(extra: &[(&[Vec3], &[[u32; 3]])]) -> Scene {
    let mut b = SceneBuilder::new();
    let m = b.add_material(Material::diffuse(Color::splat(0.5)));
    let (box_pos, box_tris) =
        crate::common::box_triangles(Vec3::new(-3.0, 0.0, -3.0), Vec3::new(3.0, 6.0, 3.0), true);
    for &(positions, triangles) in [(&box_pos[..], &box_tris[..])].iter().chain(extra) {
        b.add_mesh(&MeshInput {
            name: "m",
            positions,
            normals: &[],
            uvs: &[],
            triangles,
            material: m,
            emission: None,
            sphere: None,
            emission_texture: None,
        })
        .unwrap();
    }
    let camera = Camera::new(
        look_at(Vec3::new(0.0, 3.0, -2.9), Vec3::ZERO, Vec3::Y),
        40.0,
        FovAxis::X,
        4,
        4,
        1e-3,
        100.0,
    )
    .unwrap();
    b.build(camera, AccelKind::Bvh).unwrap()
}

/// The order-2 SH projection of `radiance` over the hemisphere about `up_y` × (0, 1, 0),
/// zero below, on a dense 512 × 512 midpoint grid (the exact far field to compare with).
fn dense_projection(up_y: f32, radiance: impl Fn(Vec3) -> Color) -> parallax_core::integrator::decomp::Sh9 {
    let mut exact = parallax_core::integrator::decomp::Sh9::ZERO;
    let side = 512;
    for i in 0..side {
        for j in 0..side {
            let u = parallax_core::Vec2::new((i as f32 + 0.5) / side as f32, (j as f32 + 0.5) / side as f32);
            let w = parallax_core::sampling::warp::square_to_uniform_hemisphere(u);
            let w = Vec3::new(w.x, up_y * w.z, w.y);
            exact.add_sample(w, radiance(w), 2.0 * std::f32::consts::PI / (side * side) as f32);
        }
    }
    exact
}

/// A unit square at height 0.2 over the origin, wound to face up (0, 1, 2), (0, 2, 3).
const QUAD_OVER_ORIGIN: [Vec3; 4] = [
    Vec3::new(-0.5, 0.2, -0.5),
    Vec3::new(-0.5, 0.2, 0.5),
    Vec3::new(0.5, 0.2, 0.5),
    Vec3::new(0.5, 0.2, -0.5),
];

#[test]
fn far_rays_see_what_the_near_field_does_not_hold() {
    use parallax_core::geometry::Hit;
    use parallax_core::integrator::common::{CoarseRadiance, OrientedPoint};
    use parallax_core::integrator::decomp::{FarField, FarRays, FarSettings};
    use parallax_core::render::RayCounters;
    // P on a floor under a one-sided quad turned away from it (P sees its black back) at
    // height 0.2, inside a tall box whose walls glow (radiance 1 on their front sides).
    let quad = QUAD_OVER_ORIGIN;
    let scene = grey_box_with(&[(&quad[..], &[[0u32, 1, 2], [0, 2, 3]][..])]);
    let nq = scene.geometry.face_normal(scene.geometry.triangle_count() as u32 - 1);
    assert!(nq.y > 0.5, "the quad faces up, away from P: {nq}");
    struct FrontGlow;
    impl CoarseRadiance for FrontGlow {
        fn incident(
            &self,
            scene: &Scene,
            ray: &Ray,
            hit: Hit,
            _: &mut Sampler,
            _: &mut RayCounters,
        ) -> Color {
            if ray.d.dot(scene.geometry.face_normal(hit.prim)) < 0.0 {
                Color::ONE
            } else {
                Color::ZERO
            }
        }
    }
    let p = OrientedPoint { p: Vec3::new(0.0, 0.0, 0.0), n: Vec3::Y, ng: Vec3::Y };
    let settings = FarSettings {
        threshold: 1.0,
        rays: 4096,
        far_rays: FarRays::Discard,
        normal_split: true,
        falloff: 1.5,
        split_reach: 1.0,
        ray_growth: 1.0,
        gradients: false,
        split_gradient: 0.0,
        seed: 1,
    };
    let (far, _) = FarField::build(&scene, &mut [p], &settings, &FrontGlow);
    let e = far.lookup(p.p, p.n).irradiance(p.n).x;
    // The quad's back (black, not in the near field) covers most of the hemisphere's cosine
    // weight. The far field must see it black: the order-2 projection of "0 under the
    // quad, 1 elsewhere above the horizon" (projected here densely), not π (the glowing
    // walls' mean filled into the quad's directions).
    let f_quad = parallax_core::integrator::decomp::form_factor::polygon_form_factor(p.p, p.n, &quad);
    let exact = dense_projection(1.0, |w| {
        let t = (0.2 / w.y.max(1e-9)) * w;
        let under_quad = t.x.abs() < 0.5 && t.z.abs() < 0.5;
        if under_quad {
            Color::ZERO
        } else {
            Color::ONE
        }
    });
    let expect = exact.irradiance(p.n).x;
    eprintln!(
        "far field under a black back: E = {e:.4}, its order-2 projection {expect:.4}, true π(1 − F) = {:.4}",
        std::f32::consts::PI * (1.0 - f_quad)
    );
    assert!((e - expect).abs() < 0.03, "E {e} vs {expect}");
}

#[test]
fn near_hits_are_kept_unless_the_whole_set_shares_them() {
    use parallax_core::geometry::Hit;
    use parallax_core::integrator::common::{CoarseRadiance, OrientedPoint};
    use parallax_core::integrator::decomp::{FarField, FarRays, FarSettings};
    use parallax_core::render::RayCounters;
    // Points on the floor of the glowing box (radiance 1), under a quad at height 0.2 that
    // faces them and glows twice as bright: a near surface (x = 1) the near field holds.
    let quad = QUAD_OVER_ORIGIN;
    let scene = grey_box_with(&[(&quad[..], &[[0u32, 2, 1], [0, 3, 2]][..])]);
    let first_quad_triangle = scene.geometry.triangle_count() as u32 - 2;
    assert!(scene.geometry.face_normal(first_quad_triangle).y < -0.5, "the quad faces the floor");
    struct BrightQuad(u32);
    impl CoarseRadiance for BrightQuad {
        fn incident(&self, _: &Scene, _: &Ray, hit: Hit, _: &mut Sampler, _: &mut RayCounters) -> Color {
            Color::splat(if hit.prim >= self.0 { 2.0 } else { 1.0 })
        }
    }
    let on_floor = |x: f32| OrientedPoint { p: Vec3::new(x, 0.0, 0.0), n: Vec3::Y, ng: Vec3::Y };
    // `split_reach` 0.1 keeps a pair of points one set: no ray meets anything that close
    // to their centroid.
    let build = |far_rays, points: &[OrientedPoint]| {
        let settings = FarSettings {
            threshold: 1.0,
            rays: 4096,
            far_rays,
            normal_split: true,
            falloff: 1.5,
            split_reach: 0.1,
            ray_growth: 1.0,
            gradients: true,
            split_gradient: 0.0,
            seed: 1,
        };
        let (far, stats) =
            FarField::build(&scene, &mut points.to_vec(), &settings, &BrightQuad(first_quad_triangle));
        assert_eq!(far.len(), 1, "{stats:?}");
        (far.samples()[0], stats)
    };
    let e = |sample: &parallax_core::integrator::decomp::FarSample| sample.sh.irradiance(Vec3::Y).x;

    // One point under the quad. `keep` sees the quad as it is: the order-2 projection of "2
    // under the quad, 1 elsewhere"; `discard` fills its directions with the others' mean, 1.
    let p = [on_floor(0.0)];
    let (kept, kept_stats) = build(FarRays::Keep, &p);
    let (discarded, discarded_stats) = build(FarRays::Discard, &p);
    assert!(kept_stats.near_hits > 1000, "{kept_stats:?}");
    assert_eq!(kept_stats.near_hits, discarded_stats.near_hits);
    let exact = dense_projection(1.0, |w| {
        let t = (0.2 / w.y.max(1e-9)) * w;
        Color::splat(if t.x.abs() < 0.5 && t.z.abs() < 0.5 { 2.0 } else { 1.0 })
    });
    let expect = exact.irradiance(Vec3::Y).x;
    eprintln!(
        "far field under a bright near quad: keep E = {:.4} (projection {expect:.4}), discard {:.4} (π)",
        e(&kept),
        e(&discarded)
    );
    assert!((e(&kept) - expect).abs() < 0.03 * expect, "keep: E {} vs {expect}", e(&kept));
    assert!(
        (e(&discarded) - std::f32::consts::PI).abs() < 0.03 * std::f32::consts::PI,
        "discard: E {}",
        e(&discarded)
    );
    // The same rays, and neither lets a near hit into the gradient: the walls' terms alone,
    // the same to the bit.
    assert!(!kept.gradient.is_zero(), "the walls beyond x give a gradient");
    assert_eq!(kept.gradient, discarded.gradient);

    // `shared` discards what is within x of the whole set: for one point, what `discard`
    // drops; for a set wider than x, nothing; in between, some of it.
    assert_eq!(build(FarRays::Shared, &p).0, discarded);
    let wide = [on_floor(-1.2), on_floor(1.2)];
    let (wide_shared, wide_stats) = build(FarRays::Shared, &wide);
    assert!(wide_stats.near_hits > 10, "{wide_stats:?}");
    assert_eq!(wide_shared, build(FarRays::Keep, &wide).0);
    let pair = [on_floor(-0.6), on_floor(0.6)];
    let [e_discard, e_shared, e_keep] =
        [FarRays::Discard, FarRays::Shared, FarRays::Keep].map(|rule| e(&build(rule, &pair).0));
    eprintln!("a pair 1.2 apart: E discard {e_discard:.4}, shared {e_shared:.4}, keep {e_keep:.4}");
    assert!(e_discard < e_shared && e_shared < e_keep, "{e_discard} {e_shared} {e_keep}");
}

#[test]
fn a_near_mirror_is_seen_by_the_far_field_not_summed_as_radiosity() {
    // The little room's block is a silver-like near-mirror (α = 0.001). Its light is a
    // reflection, not diffuse radiosity: the near field must leave it out and the far
    // field's rays see it as it is (traced, not read from the map or extrapolated).
    let near_mirror = crate::common::near_mirror_silver();
    let scene = crate::common::little_room_with_block(24, 24, AccelKind::Obvhs, near_mirror);
    // Ten wall triangles, then the block's twelve, then the light's two.
    let block = 10..22u32;
    assert!(block.clone().all(|t| scene.material(t).at(parallax_core::Vec2::ZERO).bsdf.is_near_mirror()));
    let (near, _) = NearField::build(&scene, 0.05);
    assert!(!near.triangles().is_empty());
    assert!(
        near.triangles().iter().all(|t| !block.contains(&t.source)),
        "near-mirror triangles were split into the near field"
    );
    let reference = render(&PathIntegrator::default(), &scene, 512, 1);
    let decomp = DecompIntegrator {
        photon_map: PhotonMapParams { photons: 60_000, ..Default::default() },
        ..Default::default()
    };
    let image = render(&decomp, &scene, 16, 2);
    let err = rel_mse(&image, &reference).unwrap();
    let ratio = mean(&image).dot(Vec3::ONE) / mean(&reference).dot(Vec3::ONE);
    eprintln!("little room with a near-mirror block: decomp 16 spp vs path 512 spp: relMSE {err:.5}, mean ratio {ratio:.4}");
    assert!(err < 0.03, "relMSE {err}");
    assert!((ratio - 1.0).abs() < 0.05, "mean ratio {ratio}");
}

#[test]
fn far_samples_serving_many_points_get_more_rays_and_less_noise() {
    use parallax_core::geometry::Hit;
    use parallax_core::integrator::common::{CoarseRadiance, OrientedPoint};
    use parallax_core::integrator::decomp::far_field::sample_rays;
    use parallax_core::integrator::decomp::{FarField, FarRays, FarSettings};
    use parallax_core::render::RayCounters;

    // The rule: √(n / n̄) times `rays` rounded to a power of two, never fewer than `rays`,
    // at most `ray_growth` times (rounded down to a power of two).
    assert_eq!(sample_rays(16, 8.0, 10, 40.0), 16);
    assert_eq!(sample_rays(16, 8.0, 60, 40.0), 16); // √1.5 = 1.22
    assert_eq!(sample_rays(16, 8.0, 100, 40.0), 32); // √2.5 = 1.58
    assert_eq!(sample_rays(16, 8.0, 160, 40.0), 32);
    assert_eq!(sample_rays(16, 8.0, 40_000, 40.0), 128);
    assert_eq!(sample_rays(16, 6.0, 40_000, 40.0), 64);
    assert_eq!(sample_rays(16, 1.0, 160, 40.0), 16);

    // Inside a closed box 6 high, the coarse solution sends L(ω) = 1 + 0.8 ω_x whatever is
    // hit, so every sample's exact SH is the same. 500 points face down from the middle of
    // the ceiling, 500 face up from a strip of the floor along a wall. With x = 0.25 and
    // `split_reach` 2 the ceiling's points stay one set (their rays meet nothing within
    // twice its radius), like the Cornell box's ceiling, while the strip's sets see the
    // wall and split down to a few points each.
    let scene = grey_box_with(&[]);
    struct Tilted;
    impl CoarseRadiance for Tilted {
        fn incident(&self, _: &Scene, ray: &Ray, _: Hit, _: &mut Sampler, _: &mut RayCounters) -> Color {
            Color::splat(1.0 + 0.8 * ray.d.x)
        }
    }
    let mut points = Vec::new();
    for i in 0..20 {
        for j in 0..25 {
            let p = Vec3::new(-1.0 + (i as f32 + 0.5) / 10.0, 6.0, -1.0 + (j as f32 + 0.5) / 12.5);
            points.push(OrientedPoint { p, n: -Vec3::Y, ng: -Vec3::Y });
        }
    }
    for i in 0..10 {
        for j in 0..50 {
            let p = Vec3::new(-2.9 + 0.1 * i as f32, 0.0, -2.45 + 0.1 * j as f32);
            points.push(OrientedPoint { p, n: Vec3::Y, ng: Vec3::Y });
        }
    }
    let exact = dense_projection(-1.0, |w| Color::splat(1.0 + 0.8 * w.x));
    // The tilt shows in E at a normal tipped towards +x.
    let probe = Vec3::new(0.5, -1.0, 0.0).normalize();
    let expect = exact.irradiance(probe).x;

    let rays = 16;
    let mut squared_error = [0.0f64; 2];
    let mut ceiling_samples = 0;
    const SEEDS: u64 = 16;
    for seed in 0..SEEDS {
        let mut built = Vec::new();
        for (k, growth) in [1.0f32, 8.0].into_iter().enumerate() {
            let settings = FarSettings {
                threshold: 0.25,
                rays,
                far_rays: FarRays::Discard,
                normal_split: true,
                falloff: 1.5,
                split_reach: 2.0,
                ray_growth: growth,
                gradients: false,
                split_gradient: 0.0,
                seed,
            };
            let (far, stats) = FarField::build(&scene, &mut points.clone(), &settings, &Tilted);
            let uniform = rays as u64 * stats.samples;
            if growth == 1.0 {
                assert_eq!((stats.grown_samples, stats.sample_rays), (0, uniform), "{stats:?}");
            } else {
                assert!(stats.grown_samples > 0, "{stats:?}");
                assert!(stats.sample_rays > uniform && stats.sample_rays <= 8 * uniform, "{stats:?}");
            }
            for s in far.samples() {
                if s.p.y > 5.0 {
                    squared_error[k] += (s.sh.irradiance(probe).x - expect).powi(2) as f64;
                    ceiling_samples += (k == 0) as usize;
                }
            }
            built.push(far.samples().iter().map(|s| (s.p, s.radius)).collect::<Vec<_>>());
        }
        assert_eq!(built[0], built[1], "the sets do not depend on the rays they get");
    }
    let ratio = squared_error[1] / squared_error[0];
    let per_sample = |e: f64| e / ceiling_samples as f64;
    eprintln!(
        "{ceiling_samples} ceiling samples over {SEEDS} seeds: mean squared E error {:.3e} with {rays} rays \
         each, {:.3e} with growth (ratio {ratio:.3})",
        per_sample(squared_error[0]),
        per_sample(squared_error[1])
    );
    assert_eq!(ceiling_samples, SEEDS as usize, "the ceiling's points are one set");
    // The ceiling's sample gets 4 × 16 rays (√(500 / n̄) ≈ 4.3): Monte Carlo would cut its
    // squared error to 1/4, the stratified pattern does better.
    assert!(ratio < 0.25, "growth must cut the large samples' noise: ratio {ratio}");
}

#[test]
fn far_field_gradients_follow_radiance_that_changes_across_a_sample() {
    use parallax_core::geometry::Hit;
    use parallax_core::integrator::common::{CoarseRadiance, OrientedPoint};
    use parallax_core::integrator::decomp::{FarField, FarRays, FarSettings, Sh9};
    use parallax_core::render::RayCounters;
    // A strip of floor 3 long in the grey box (walls at x = ±3), whose walls send
    // L = 1 + 0.3 x_hit: the far field brightens toward +x. With x = 0.5 and the seed's
    // split rule, the strip sees nothing within its bounding sphere and stays one sample,
    // at its middle. Without gradients every point of the strip gets that sample's
    // radiance; with them, its first-order change.
    let scene = grey_box_with(&[]);
    struct Sloped;
    fn sloped(ray: &Ray, hit: Hit) -> Color {
        Color::splat(1.0 + 0.3 * ray.at(hit.t).x)
    }
    impl CoarseRadiance for Sloped {
        fn incident(&self, _: &Scene, ray: &Ray, hit: Hit, _: &mut Sampler, _: &mut RayCounters) -> Color {
            sloped(ray, hit)
        }
    }
    let mut points = Vec::new();
    for i in 0..60 {
        for j in 0..10 {
            let p = Vec3::new(-1.5 + (i as f32 + 0.5) * 0.05, 0.0, -0.25 + (j as f32 + 0.5) * 0.05);
            points.push(OrientedPoint { p, n: Vec3::Y, ng: Vec3::Y });
        }
    }
    // The exact projection at q, by a dense ray-cast hemisphere.
    let exact = |q: Vec3| {
        let mut sh = Sh9::ZERO;
        let side = 256;
        let weight = 2.0 * std::f32::consts::PI / (side * side) as f32;
        for i in 0..side {
            for j in 0..side {
                let u =
                    parallax_core::Vec2::new((i as f32 + 0.5) / side as f32, (j as f32 + 0.5) / side as f32);
                let w = parallax_core::sampling::warp::square_to_uniform_hemisphere(u);
                let d = Vec3::new(w.x, w.z, w.y);
                let ray = Ray::new(offset_origin(q, Vec3::Y, d), d);
                if let Some(hit) = scene.intersect(&ray) {
                    sh.add_sample(d, sloped(&ray, hit), weight);
                }
            }
        }
        sh.irradiance(Vec3::Y).x
    };
    let queries: Vec<Vec3> = [-1.4f32, -0.9, 0.9, 1.4].iter().map(|&x| Vec3::new(x, 0.0, 0.0)).collect();
    let expect: Vec<f32> = queries.iter().map(|&q| exact(q)).collect();
    let spread = expect[3] - expect[0];
    let mut errors = Vec::new();
    for gradients in [false, true] {
        let settings = FarSettings {
            threshold: 0.5,
            rays: 4096,
            far_rays: FarRays::Discard,
            normal_split: true,
            falloff: 2.0,
            split_reach: 1.0,
            ray_growth: 1.0,
            gradients,
            split_gradient: 0.0,
            seed: 5,
        };
        let (far, stats) = FarField::build(&scene, &mut points.clone(), &settings, &Sloped);
        assert_eq!(stats.samples, 1, "{stats:?}");
        assert_eq!(far.samples()[0].gradient.is_zero(), !gradients);
        let worst = queries
            .iter()
            .zip(&expect)
            .map(|(&q, &e)| (far.lookup(q, Vec3::Y).irradiance(Vec3::Y).x - e).abs())
            .fold(0.0f32, f32::max);
        errors.push(worst);
    }
    eprintln!(
        "E across the strip {:.4}..{:.4} (spread {spread:.4}); worst error without gradients {:.4}, with {:.4}",
        expect[0], expect[3], errors[0], errors[1]
    );
    assert!(spread > 0.1, "the far field must change across the strip: {expect:?}");
    assert!(errors[0] > 0.4 * spread, "without gradients the strip's ends are wrong: {errors:?}");
    assert!(errors[1] < 0.15 * errors[0], "gradients must carry the change: {errors:?}");

    // `split_gradient`: E changes by about spread / E ≈ 50% across the strip, i.e. by
    // about a third of E across its radius (1.5); a set splits when that exceeds the
    // fraction, until its halves are no larger than x.
    let samples_with = |split_gradient: f32| {
        let settings = FarSettings {
            threshold: 0.5,
            rays: 1024,
            far_rays: FarRays::Discard,
            normal_split: true,
            falloff: 2.0,
            split_reach: 1.0,
            ray_growth: 1.0,
            gradients: true,
            split_gradient,
            seed: 5,
        };
        FarField::build(&scene, &mut points.clone(), &settings, &Sloped).1.samples
    };
    assert_eq!(samples_with(0.0), 1);
    assert_eq!(samples_with(0.6), 1, "a change of a third of E is below 0.6");
    let split = samples_with(0.15);
    assert!(split >= 2, "a change of a third of E must split at 0.15: {split} samples");
}
