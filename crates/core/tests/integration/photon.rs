//! The global photon map and the `photon` integrator: a furnace where the density
//! estimate converges to the exact answer, thread-count independence of the map, and the
//! final-gather image against the path tracer.

use parallax_core::accel::AccelKind;
use parallax_core::image::metrics::rel_mse;
use parallax_core::integrator::common::PhotonMapParams;
use parallax_core::integrator::path::PathIntegrator;
use parallax_core::integrator::photon::PhotonIntegrator;
use parallax_core::integrator::{create, Integrator, ParamValue, Params};
use parallax_core::photon_map::{PhotonMap, PhotonSettings};
use parallax_core::render::{Cancel, NoProgress, RenderSettings};
use parallax_core::{Color, Vec3};

use crate::common::{furnace_box, little_room};

/// Query points on the six inner walls of the furnace box [-1, 1]³: an n×n grid of cell
/// centres per face, with the inward normal.
fn wall_points(n: usize) -> Vec<(Vec3, Vec3)> {
    let mut out = Vec::new();
    for axis in 0..3 {
        for side in [-1.0f32, 1.0] {
            for i in 0..n {
                for j in 0..n {
                    let a = -1.0 + 2.0 * (i as f32 + 0.5) / n as f32;
                    let b = -1.0 + 2.0 * (j as f32 + 0.5) / n as f32;
                    let mut p = Vec3::ZERO;
                    p[axis] = side;
                    p[(axis + 1) % 3] = a;
                    p[(axis + 2) % 3] = b;
                    let mut nrm = Vec3::ZERO;
                    nrm[axis] = -side;
                    out.push((p, nrm));
                }
            }
        }
    }
    out
}

#[test]
fn furnace_density_estimate_converges_to_the_exact_answer() {
    // ρ = 0.5, Le = 0.5: L = Le/(1−ρ) = 1, of which ρE/π = Le ρ/(1−ρ) = 0.5 is reflected.
    let (rho, le) = (0.5f32, 0.5f32);
    let exact = le * rho / (1.0 - rho);
    let scene = furnace_box(rho, le, 4, 4, AccelKind::Obvhs);
    let points = wall_points(8);
    let mut errors = Vec::new();
    // More photons and more of them per estimate: the radius (the k-th distance) shrinks
    // as 1/sqrt(N/k) while the noise falls as 1/sqrt(k).
    for (photons, lookup) in [(4_000u64, 16usize), (16_000, 40), (64_000, 100)] {
        let settings = PhotonSettings {
            photons,
            lookup,
            radius: 1.0,
            seed: 5,
            radiance_photons: 0.0,
            ..Default::default()
        };
        let (map, stats) = PhotonMap::build(&scene, &settings);
        assert!(stats.stored > photons, "every photon lands on a wall, most bounce");
        let (mut sum, mut sum2) = (0.0f64, 0.0f64);
        for (p, n) in &points {
            let l = map.diffuse_radiance(*p, *n, Color::splat(rho)).x as f64;
            let rel = l / exact as f64 - 1.0;
            sum += rel;
            sum2 += rel * rel;
        }
        let m = points.len() as f64;
        let (bias, rms) = (sum / m, (sum2 / m).sqrt());
        eprintln!("furnace: {photons} photons, k = {lookup}: mean rel. error {bias:+.4}, rms {rms:.4}");
        errors.push((bias.abs(), rms));
    }
    for w in errors.windows(2) {
        assert!(w[1].1 < w[0].1, "rms error must fall as photons grow: {errors:?}");
    }
    let (bias, rms) = errors[errors.len() - 1];
    // k = 100: per-estimate noise ≈ 1/sqrt(k) = 0.1; mean over 384 points ≈ 0.005.
    assert!(rms < 0.15, "rms {rms}");
    assert!(bias < 0.03, "bias {bias}");
}

#[test]
fn an_estimate_that_finds_no_photon_is_none_not_zero() {
    // Inside the furnace every photon lands on a wall's inner side; a wall's outer side has
    // none within the radius.
    let scene = furnace_box(0.5, 0.5, 4, 4, AccelKind::Obvhs);
    let settings = PhotonSettings { photons: 4_000, lookup: 16, radius: 1.0, seed: 5, ..Default::default() };
    let (map, _) = PhotonMap::build(&scene, &settings);
    let (p, n) = wall_points(2)[0];
    let inside = map.irradiance_k_as_built_if_found(&scene, p, n, 16);
    assert!(inside.is_some_and(|e| e.x > 0.0), "{inside:?}");
    assert_eq!(inside, Some(map.irradiance_k_as_built(&scene, p, n, 16)));
    assert_eq!(map.irradiance_k_as_built_if_found(&scene, p, -n, 16), None);
    assert_eq!(map.irradiance_k_as_built(&scene, p, -n, 16), Color::ZERO);
}

#[test]
fn photon_maps_do_not_depend_on_the_thread_count() {
    let scene = little_room(8, 8, AccelKind::Obvhs);
    // Several batches of 4096 photons.
    let settings = PhotonSettings {
        photons: 10_000,
        lookup: 20,
        radius: 0.1,
        seed: 3,
        radiance_photons: 0.25,
        ..Default::default()
    };
    let build = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| PhotonMap::build(&scene, &settings).0)
    };
    let (a, b) = (build(1), build(2));
    let bits = |m: &PhotonMap| {
        m.photons()
            .iter()
            .flat_map(|ph| [ph.p, ph.wi, ph.power, ph.n])
            .flat_map(|v| v.to_array().map(f32::to_bits))
            .collect::<Vec<u32>>()
    };
    assert!(a.len() > 10_000);
    assert_eq!(bits(&a), bits(&b));
    let e = a.irradiance(Vec3::new(0.5, 0.0, 0.5), Vec3::Y);
    assert_eq!(
        e.to_array().map(f32::to_bits),
        b.irradiance(Vec3::new(0.5, 0.0, 0.5), Vec3::Y).to_array().map(f32::to_bits)
    );
    assert!(e.min_element() > 0.0, "the floor is lit");
    let rp_bits = |m: &PhotonMap| {
        m.radiance_photons(&scene)
            .iter()
            .flat_map(|rp| [rp.p, rp.n, rp.e])
            .flat_map(|v| v.to_array().map(f32::to_bits))
            .collect::<Vec<u32>>()
    };
    assert_eq!(a.radiance_photons(&scene).len(), a.len().div_ceil(4));
    assert_eq!(rp_bits(&a), rp_bits(&b));
}

#[test]
fn radiance_photons_agree_with_the_full_estimate_in_the_furnace() {
    // Same furnace as above (exact ρE/π = 0.5 everywhere on the walls). The radiance photon
    // nearest a query carries the full estimate at a point ~ r/2 away, so the two differ by
    // the estimate's noise (≈ 1/sqrt(k) each, partly shared) and nothing systematic.
    let (rho, le) = (0.5f32, 0.5f32);
    let exact = (le * rho / (1.0 - rho)) as f64;
    let scene = furnace_box(rho, le, 4, 4, AccelKind::Obvhs);
    let settings = PhotonSettings {
        photons: 64_000,
        lookup: 100,
        radius: 1.0,
        seed: 5,
        radiance_photons: 0.25,
        ..Default::default()
    };
    let (map, stats) = PhotonMap::build(&scene, &settings);
    assert_eq!(stats.radiance_photons as usize, map.len().div_ceil(4));
    // E is computed on first use: none yet, then only the ones lookups picked.
    assert_eq!(map.radiance_photons_computed(), 0);
    let points = wall_points(8);
    let (mut diff, mut diff2, mut fast_bias) = (0.0f64, 0.0f64, 0.0f64);
    for (p, n) in &points {
        let rho = Color::splat(rho);
        let full = map.diffuse_radiance(*p, *n, rho).x as f64;
        let e = map.radiance_photon_irradiance(&scene, *p, *n).expect("a radiance photon within the radius");
        let fast = (rho * e).x as f64 / std::f64::consts::PI;
        assert!((map.fast_diffuse_radiance(&scene, *p, *n, rho).x as f64 - fast).abs() < 1e-6 * fast);
        let rel = fast / full - 1.0;
        diff += rel;
        diff2 += rel * rel;
        fast_bias += fast / exact - 1.0;
    }
    let computed = map.radiance_photons_computed();
    assert!(computed > 0 && computed <= points.len(), "{computed} computed for {} lookups", points.len());
    // Each lazily computed E is the full estimate at its photon, as precomputing gives.
    let all = map.radiance_photons(&scene);
    assert_eq!(all.len(), stats.radiance_photons as usize);
    assert_eq!(map.radiance_photons_computed(), all.len());
    for rp in all.iter().step_by(97) {
        assert_eq!(rp.e, map.irradiance(rp.p, rp.n));
    }
    let m = points.len() as f64;
    let (mean, rms, fast_bias) = (diff / m, (diff2 / m).sqrt(), fast_bias / m);
    eprintln!(
        "furnace: radiance photons vs full estimate (64k photons, k = 100): \
         mean rel. difference {mean:+.4}, rms {rms:.4}; radiance photons vs exact {fast_bias:+.4}"
    );
    assert!(mean.abs() < 0.02, "mean {mean}");
    assert!(rms < 0.15, "rms {rms}");
    assert!(fast_bias.abs() < 0.03, "bias {fast_bias}");
    // A normal no radiance photon has (the walls are axis-aligned) finds none and falls back.
    let tilted = Vec3::new(1.0, 1.0, 0.0).normalize();
    let q = Vec3::new(-1.0, -1.0, 0.0);
    assert!(map.radiance_photon_irradiance(&scene, q, tilted).is_none());
    assert_eq!(map.fast_irradiance(&scene, q, tilted), map.irradiance(q, tilted));
}

#[test]
fn bad_parameters_are_typed_errors() {
    for (name, value) in [
        ("photons", ParamValue::Integer(0)),
        ("lookup", ParamValue::Integer(-3)),
        ("radius", ParamValue::Float(-1.0)),
        ("fg_samples", ParamValue::Integer(0)),
        ("show_map", ParamValue::Integer(1)),
        ("radiance_lookup", ParamValue::Integer(1)),
        ("radiance_photons", ParamValue::Float(0.0)),
        ("radiance_photons", ParamValue::Float(1.5)),
        ("fg_sample", ParamValue::Integer(8)),
    ] {
        let mut params = Params::new();
        params.push(name, value, "--set");
        assert!(create("photon", &mut params).is_err(), "{name}");
    }
    let mut params = Params::new();
    params.push("photons", ParamValue::Integer(1000), "--set");
    params.push("show_map", ParamValue::Boolean(true), "--set");
    assert_eq!(create("photon", &mut params).unwrap().name(), "photon");
}

#[test]
fn final_gather_image_is_close_to_the_path_tracer() {
    let scene = little_room(24, 24, AccelKind::Obvhs);
    let reference = PathIntegrator::default()
        .render(
            &scene,
            &RenderSettings { spp: 256, seed: 1, ..Default::default() },
            &NoProgress,
            &Cancel::new(),
        )
        .expect("render")
        .film
        .develop()
        .beauty;
    let photon = PhotonIntegrator {
        map: PhotonMapParams { photons: 40_000, ..Default::default() },
        fg_samples: 16,
        ..Default::default()
    };
    let image = photon
        .render(
            &scene,
            &RenderSettings { spp: 8, seed: 2, ..Default::default() },
            &NoProgress,
            &Cancel::new(),
        )
        .expect("render")
        .film
        .develop()
        .beauty;
    let err = rel_mse(&image, &reference).unwrap();
    eprintln!("little room: photon (40k photons, 8 spp x 16 gathers) vs path 256 spp: relMSE {err:.4}");
    assert!(image.pixels.iter().all(|p| p.is_finite()));
    assert!(err < 0.05, "relMSE {err}");
}

#[test]
fn gathers_reach_a_near_mirror_as_exactly_as_a_mirror() {
    // The block of the little room is a silver-like near-mirror (α = 0.001): the gather
    // rays that meet it must not read the photon map through its lobe, where a few
    // photons weigh 10⁵ times the rest.
    let near_mirror = crate::common::near_mirror_silver();
    let scene = crate::common::little_room_with_block(24, 24, AccelKind::Obvhs, near_mirror);
    let render = |integrator: &dyn Integrator, spp: u32, seed: u64| {
        integrator
            .render(&scene, &RenderSettings { spp, seed, ..Default::default() }, &NoProgress, &Cancel::new())
            .expect("render")
            .film
            .develop()
            .beauty
    };
    let reference = render(&PathIntegrator::default(), 512, 1);
    let photon = PhotonIntegrator {
        map: PhotonMapParams { photons: 40_000, ..Default::default() },
        fg_samples: 16,
        ..Default::default()
    };
    let image = render(&photon, 8, 2);
    let err = rel_mse(&image, &reference).unwrap();
    let mean = |im: &parallax_core::image::Image| im.pixels.iter().map(|p| p.x as f64).sum::<f64>();
    let ratio = mean(&image) / mean(&reference);
    eprintln!("little room with a near-mirror block: photon vs path 512 spp: relMSE {err:.4}, mean ratio {ratio:.4}");
    assert!(err < 0.05, "relMSE {err}");
    assert!((ratio - 1.0).abs() < 0.03, "mean ratio {ratio}");
}

#[test]
fn close_gather_hits_shaded_exactly_keep_the_furnace_exact() {
    // Every gather hit is "close" (fg_min_dist larger than the box): gather paths take two
    // next-event-estimated bounces with MIS on the emitting walls before reading the map.
    // Counting a wall's emission twice or not at all would move the furnace off L = 1.
    let scene = furnace_box(0.5, 0.5, 12, 12, AccelKind::Obvhs);
    let exact_mean = |fg_bounces: u32| {
        let photon = PhotonIntegrator {
            map: PhotonMapParams { photons: 40_000, lookup: 100, ..Default::default() },
            fg_samples: 8,
            fg_bounces,
            fg_min_dist: 10.0,
            ..Default::default()
        };
        let image = photon
            .render(
                &scene,
                &RenderSettings { spp: 4, seed: 3, ..Default::default() },
                &NoProgress,
                &Cancel::new(),
            )
            .expect("render")
            .film
            .develop()
            .beauty;
        image.pixels.iter().map(|p| p.x as f64).sum::<f64>() / image.pixels.len() as f64
    };
    for fg_bounces in [0, 1, 2] {
        let m = exact_mean(fg_bounces);
        eprintln!("furnace: photon with fg_bounces = {fg_bounces}: mean {m:.4} (exact 1)");
        assert!((m - 1.0).abs() < 0.02, "fg_bounces = {fg_bounces}: mean {m}");
    }
}

/// A floor (for the scene's bounds) lit by `light`, or by an emitting quad when `None`.
fn lit_floor(light: Option<parallax_core::light::Light>) -> parallax_core::scene::Scene {
    use parallax_core::camera::{Camera, FovAxis};
    use parallax_core::material::Material;
    use parallax_core::scene::{MeshInput, SceneBuilder};
    let mut b = SceneBuilder::new();
    let m = b.add_material(Material::diffuse(Color::splat(0.5)));
    let floor = [
        Vec3::new(-2.0, 0.0, -2.0),
        Vec3::new(2.0, 0.0, -2.0),
        Vec3::new(2.0, 0.0, 2.0),
        Vec3::new(-2.0, 0.0, 2.0),
    ];
    let mesh = |positions: &'static [Vec3], emission| MeshInput {
        name: "quad",
        positions,
        normals: &[],
        uvs: &[],
        triangles: &[[0, 2, 1], [0, 3, 2]],
        material: m,
        emission,
        sphere: None,
        emission_texture: None,
    };
    let floor: &'static [Vec3] = Box::leak(Box::new(floor));
    b.add_mesh(&mesh(floor, None)).unwrap();
    match light {
        Some(l) => b.add_light(l),
        None => {
            // 0.5 x 0.5 at height 1, facing down.
            let quad: &'static [Vec3] = Box::leak(Box::new([
                Vec3::new(-0.25, 1.0, -0.25),
                Vec3::new(-0.25, 1.0, 0.25),
                Vec3::new(0.25, 1.0, 0.25),
                Vec3::new(0.25, 1.0, -0.25),
            ]));
            b.add_mesh(&mesh(quad, Some(Color::new(2.0, 3.0, 4.0)))).unwrap();
        }
    }
    let camera = Camera::new(
        crate::common::look_at(Vec3::new(0.0, 3.0, -3.0), Vec3::ZERO, Vec3::Y),
        40.0,
        FovAxis::X,
        4,
        4,
        1e-3,
        100.0,
    )
    .unwrap();
    b.build(camera, AccelKind::Obvhs).unwrap()
}

#[test]
fn emitted_photons_carry_each_light_types_exact_power() {
    use parallax_core::light::{ConstantLight, DirectionalLight, Light, PointLight, SpotLight};
    use parallax_core::photon_map::emit::{emit, BoundingSphere};
    use parallax_core::sampling::Sampler;
    use std::f64::consts::PI;
    let intensity = Color::new(1.0, 2.0, 3.0);
    // ∫ falloff dω of a spot whose falloff is linear in angle from `beam` to `cutoff`.
    let spot_solid_angle = |beam: f64, cutoff: f64| {
        let steps = 20_000;
        (0..steps)
            .map(|i| {
                let theta = (i as f64 + 0.5) / steps as f64 * cutoff;
                let falloff =
                    if theta <= beam { 1.0 } else { ((cutoff - theta) / (cutoff - beam)).clamp(0.0, 1.0) };
                falloff * 2.0 * PI * theta.sin() * cutoff / steps as f64
            })
            .sum::<f64>()
    };
    let (beam, cutoff) = (20f32.to_radians(), 40f32.to_radians());
    // (name, light (None: an emitting quad), exact power per unit of emission given R)
    type Case = (&'static str, Option<Light>, Box<dyn Fn(f64) -> f64>);
    let cases: Vec<Case> = vec![
        ("area", None, Box::new(|_| PI * 0.25)), // π A per unit Le (Le = 2, 3, 4 below)
        ("point", Some(Light::Point(PointLight { position: Vec3::Y, intensity })), Box::new(|_| 4.0 * PI)),
        (
            "spot",
            Some(Light::Spot(SpotLight {
                position: Vec3::Y,
                axis: -Vec3::Y,
                intensity,
                cutoff,
                beam_width: beam,
            })),
            Box::new(move |_| spot_solid_angle(beam as f64, cutoff as f64)),
        ),
        (
            "directional",
            Some(Light::Directional(DirectionalLight {
                direction: Vec3::new(0.3, -1.0, 0.1).normalize(),
                irradiance: intensity,
            })),
            Box::new(|r| PI * r * r),
        ),
        (
            "constant",
            Some(Light::Constant(ConstantLight { radiance: intensity })),
            Box::new(|r| 4.0 * PI * PI * r * r),
        ),
    ];
    for (name, light, per_unit) in cases {
        let scene = lit_floor(light);
        let bounds = BoundingSphere::of_scene(&scene);
        let n = 200_000u64;
        let (mut sum, mut sum2) = (Vec3::ZERO.as_dvec3(), 0.0f64);
        for i in 0..n {
            let mut s = Sampler::for_domain(0x70, i, 9);
            if let Some(ph) = emit(&scene, &bounds, &mut s) {
                sum += ph.power.as_dvec3();
                sum2 += (ph.power.y as f64).powi(2);
            }
        }
        let mean = sum / n as f64;
        let sigma = ((sum2 / n as f64 - mean.y * mean.y).max(0.0) / n as f64).sqrt();
        let scale = if name == "area" { Vec3::new(2.0, 3.0, 4.0) } else { intensity };
        let expect = scale.as_dvec3() * per_unit(bounds.radius as f64);
        eprintln!("{name}: mean photon power {mean:.4} vs exact {expect:.4} (σ of the mean {sigma:.2e})");
        let err = (mean - expect).abs().max_element() / expect.max_element();
        assert!(err < 1e-4 + 4.0 * sigma / expect.y, "{name}: {mean} vs {expect}");
    }
}

#[test]
fn epanechnikov_estimate_is_unbiased_in_the_furnace_and_weighs_near_photons_more() {
    use parallax_core::photon_map::Kernel;
    let (rho, le) = (0.5f32, 0.5f32);
    let exact = (le * rho / (1.0 - rho)) as f64;
    let scene = furnace_box(rho, le, 4, 4, AccelKind::Obvhs);
    let points = wall_points(8);
    let settings = PhotonSettings {
        photons: 64_000,
        lookup: 100,
        radius: 1.0,
        seed: 5,
        kernel: Kernel::Epanechnikov,
        ..Default::default()
    };
    let (map, _) = PhotonMap::build(&scene, &settings);
    assert_eq!(map.kernel(), Kernel::Epanechnikov);
    let mean =
        points.iter().map(|(p, n)| map.diffuse_radiance(*p, *n, Color::splat(rho)).x as f64).sum::<f64>()
            / points.len() as f64;
    eprintln!("furnace: Epanechnikov estimate mean {mean:.4} (exact {exact})");
    assert!((mean / exact - 1.0).abs() < 0.03, "mean {mean}");
    // The weights: 2 at the centre, 0 on the rim, mean 1 over the disc.
    let k = Kernel::Epanechnikov;
    assert_eq!((k.weight(0.0, 1.0), k.weight(1.0, 1.0)), (2.0, 0.0));
    let n = 100_000;
    let disc_mean = (0..n).map(|i| k.weight((i as f32 + 0.5) / n as f32, 1.0) as f64).sum::<f64>() / n as f64;
    assert!((disc_mean - 1.0).abs() < 1e-4, "{disc_mean}");
}
