//! The global photon map and the `photon` integrator: a furnace where the density
//! estimate converges to the exact answer, thread-count independence of the map, and the
//! final-gather image against the path tracer.

use parallax_core::accel::AccelKind;
use parallax_core::image::metrics::rel_mse;
use parallax_core::integrator::path::PathIntegrator;
use parallax_core::integrator::photon::PhotonIntegrator;
use parallax_core::integrator::{create, Integrator, ParamValue, Params};
use parallax_core::photon::{PhotonMap, PhotonSettings};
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
        let settings = PhotonSettings { photons, lookup, radius: 1.0, seed: 5, radiance_photons: 0.0 };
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
fn photon_maps_do_not_depend_on_the_thread_count() {
    let scene = little_room(8, 8, AccelKind::Obvhs);
    // Several batches of 4096 photons.
    let settings =
        PhotonSettings { photons: 10_000, lookup: 20, radius: 0.1, seed: 3, radiance_photons: 0.25 };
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
        m.radiance_photons()
            .iter()
            .flat_map(|rp| [rp.p, rp.n, rp.e])
            .flat_map(|v| v.to_array().map(f32::to_bits))
            .collect::<Vec<u32>>()
    };
    assert_eq!(a.radiance_photons().len(), a.len().div_ceil(4));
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
    let settings =
        PhotonSettings { photons: 64_000, lookup: 100, radius: 1.0, seed: 5, radiance_photons: 0.25 };
    let (map, stats) = PhotonMap::build(&scene, &settings);
    assert_eq!(stats.radiance_photons as usize, map.len().div_ceil(4));
    let points = wall_points(8);
    let (mut diff, mut diff2, mut fast_bias) = (0.0f64, 0.0f64, 0.0f64);
    for (p, n) in &points {
        let rho = Color::splat(rho);
        let full = map.diffuse_radiance(*p, *n, rho).x as f64;
        let e = map.radiance_photon_irradiance(*p, *n).expect("a radiance photon within the radius");
        let fast = (rho * e).x as f64 / std::f64::consts::PI;
        assert!((map.fast_diffuse_radiance(*p, *n, rho).x as f64 - fast).abs() < 1e-6 * fast);
        let rel = fast / full - 1.0;
        diff += rel;
        diff2 += rel * rel;
        fast_bias += fast / exact - 1.0;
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
    assert!(map.radiance_photon_irradiance(q, tilted).is_none());
    assert_eq!(map.fast_irradiance(q, tilted), map.irradiance(q, tilted));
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
        .film
        .develop()
        .beauty;
    let photon = PhotonIntegrator { photons: 40_000, fg_samples: 16, ..Default::default() };
    let image = photon
        .render(
            &scene,
            &RenderSettings { spp: 8, seed: 2, ..Default::default() },
            &NoProgress,
            &Cancel::new(),
        )
        .film
        .develop()
        .beauty;
    let err = rel_mse(&image, &reference).unwrap();
    eprintln!("little room: photon (40k photons, 8 spp x 16 gathers) vs path 256 spp: relMSE {err:.4}");
    assert!(image.pixels.iter().all(|p| p.is_finite()));
    assert!(err < 0.05, "relMSE {err}");
}

#[test]
fn close_gather_hits_shaded_exactly_keep_the_furnace_exact() {
    // Every gather hit is "close" (fg_min_dist larger than the box): gather paths take two
    // next-event-estimated bounces with MIS on the emitting walls before reading the map.
    // Counting a wall's emission twice or not at all would move the furnace off L = 1.
    let scene = furnace_box(0.5, 0.5, 12, 12, AccelKind::Obvhs);
    let exact_mean = |fg_bounces: u32| {
        let photon = PhotonIntegrator {
            photons: 40_000,
            lookup: 100,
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
