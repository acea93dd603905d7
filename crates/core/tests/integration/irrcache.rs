//! Irradiance caching (`irrcache`): gradients against a dense gather, the whole method
//! against the path tracer and independent of the thread count, the accuracy knob, known
//! answers for both gathers, parameters, and the cache file.

use std::path::PathBuf;

use parallax_core::accel::AccelKind;
use parallax_core::camera::{Camera, FovAxis};
use parallax_core::image::metrics::rel_mse;
use parallax_core::image::Image;
use parallax_core::integrator::common::{PhotonCoarse, PhotonMapParams};
use parallax_core::integrator::irrcache::hemisphere::{gather, HemisphereLayout};
use parallax_core::integrator::irrcache::io::{self, CacheFileError};
use parallax_core::integrator::irrcache::IrrCacheIntegrator;
use parallax_core::integrator::irrcache::{CacheSettings, GatherKind, IrrCache, Record, WeightKind};
use parallax_core::integrator::path::PathIntegrator;
use parallax_core::integrator::{create, Integrator, ParamValue, Params};
use parallax_core::light::{ConstantLight, Light};
use parallax_core::material::Material;
use parallax_core::math::luminance;
use parallax_core::photon_map::PhotonMap;
use parallax_core::render::PhaseReport;
use parallax_core::render::RayCounters;
use parallax_core::render::{Cancel, Component, NoProgress, RenderOutcome, RenderSettings};
use parallax_core::sampling::Sampler;
use parallax_core::scene::{MeshInput, Scene, SceneBuilder};
use parallax_core::{Color, Vec3};
use rayon::prelude::*;

use crate::common::{furnace_box, little_room, look_at};

fn settings(spp: u32, seed: u64) -> RenderSettings {
    RenderSettings { spp, seed, ..Default::default() }
}

fn render(integrator: &dyn Integrator, scene: &Scene, spp: u32, seed: u64) -> Image {
    integrator
        .render(scene, &settings(spp, seed), &NoProgress, &Cancel::new())
        .expect("render")
        .film
        .develop()
        .beauty
}

fn mean(image: &Image) -> Vec3 {
    image.pixels.iter().copied().sum::<Vec3>() / image.pixels.len() as f32
}

fn bits(image: &Image) -> Vec<u32> {
    image.pixels.iter().flat_map(|p| p.to_array().map(f32::to_bits)).collect()
}

fn count(outcome: &RenderOutcome, name: &str) -> f64 {
    outcome.count(name).unwrap_or(f64::NAN)
}

/// The first pass of `ic` over `scene` with its own photon map (as `render` makes them).
fn build(ic: &IrrCacheIntegrator, scene: &Scene, seed: u64) -> IrrCache {
    let (map, _) = PhotonMap::build(scene, &ic.photon_map.photon_settings(scene, seed));
    let mut report = PhaseReport::default();
    let cache = ic.build_cache(scene, Some(&map), seed, &NoProgress, &Cancel::new(), &mut report);
    let names: Vec<&str> = report.phases.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["points", "records"]);
    let gather_rays = report.counts.first_pass.expect("the first pass ran").gather_rays;
    assert!(report.rays >= gather_rays && report.rays > 0);
    cache
}

/// A small, fast configuration.
fn quick(photons: u64, rays: u32) -> IrrCacheIntegrator {
    IrrCacheIntegrator {
        photon_map: PhotonMapParams { photons, ..Default::default() },
        rays,
        ..Default::default()
    }
}

#[test]
fn gradients_make_interpolation_closer_to_a_dense_gather() {
    // Records on a grid on the little room's floor in front of the block, between the red
    // and the green wall, where indirect light changes smoothly; interpolated with and
    // without gradients at the points between them, against a dense gather there (the
    // same photon-map radiance, 16 times the rays).
    let scene = little_room(8, 8, AccelKind::Bvh);
    let photon = PhotonMapParams { photons: 100_000, ..Default::default() };
    let (map, _) = PhotonMap::build(&scene, &photon.photon_settings(&scene, 5));
    let source = PhotonCoarse::at_hits(&map, photon.radiance_lookup);
    let (up, floor) = (Vec3::Y, |x: f32, z: f32| Vec3::new(x, 0.0, z));
    let e_at = |p: Vec3, rays: u32, key: u64, gradients: bool| {
        let mut sampler = Sampler::for_domain(0x7465_7374, key, 1);
        let mut counters = RayCounters::default();
        let layout = HemisphereLayout::for_rays(rays);
        gather(&scene, p, up, up, layout, &source, gradients, &mut sampler, &mut counters)
    };
    let grid: Vec<(f32, f32)> =
        [0.1f32, 0.3, 0.5, 0.7, 0.9].iter().flat_map(|&x| [(x, 0.1f32), (x, 0.3)]).collect();
    let records: Vec<Record> = grid
        .par_iter()
        .enumerate()
        .map(|(i, &(x, z))| {
            let g = e_at(floor(x, z), 4096, i as u64, true);
            Record { p: floor(x, z), n: up, e: g.e, radius: 0.25, grad_r: g.grad_r, grad_t: g.grad_t }
        })
        .collect();
    let cache_settings = CacheSettings {
        weight: WeightKind::Ward,
        accuracy: 0.25,
        rays: 4096,
        gather: GatherKind::Photon,
        min_spacing: 1.0,
        max_spacing: 100.0,
        seed: 1,
    };
    let cache = IrrCache::from_records(cache_settings, records.clone());
    let queries: Vec<Vec3> = (1..=9)
        .flat_map(|i| [0.1f32, 0.2, 0.3].map(|z| floor(i as f32 * 0.1, z)))
        .filter(|q| records.iter().all(|r| (r.p - *q).length() > 1e-3))
        .collect();
    let reference: Vec<f32> = queries
        .par_iter()
        .enumerate()
        .map(|(i, &q)| luminance(e_at(q, 65536, 1000 + i as u64, false).e))
        .collect();
    let error = |gradients: bool| {
        let mut sum = 0.0f64;
        for (q, r) in queries.iter().zip(&reference) {
            let e = luminance(cache.interpolate(*q, up, gradients).expect("covered"));
            sum += ((e - r) / r).powi(2) as f64;
        }
        (sum / queries.len() as f64).sqrt()
    };
    let (with, without) = (error(true), error(false));
    let span =
        reference.iter().fold(0.0f32, |a, &b| a.max(b)) / reference.iter().fold(f32::MAX, |a, &b| a.min(b));
    eprintln!(
        "{} floor points between 10 records (E varies by {span:.2}x): relative RMS error {with:.4} with gradients, \
         {without:.4} without",
        queries.len()
    );
    assert!(with < without, "gradients {with} vs none {without}");

    // The translational gradient itself against central differences of dense gathers
    // (the same directions on both sides, so their noise cancels).
    for (i, &(x, z)) in [(0.1f32, 0.1f32), (0.9, 0.3)].iter().enumerate() {
        let r = records.iter().find(|r| r.p == floor(x, z)).unwrap();
        let h = 0.03;
        let lum = |p: Vec3| luminance(e_at(p, 65536, 5000 + i as u64, false).e);
        let fd = Vec3::new(
            (lum(floor(x + h, z)) - lum(floor(x - h, z))) / (2.0 * h),
            0.0,
            (lum(floor(x, z + h)) - lum(floor(x, z - h))) / (2.0 * h),
        );
        let g = Record::luminance_grad_t(&r.grad_t);
        eprintln!("record at ({x}, {z}): ∇_t E (luminance) {g}, central differences {fd}");
        assert!((g - fd).length() < 0.2 * fd.length(), "gradient {g} vs differences {fd}");
    }
}

#[test]
fn little_room_is_close_to_the_path_tracer_and_independent_of_threads() {
    let scene = little_room(32, 32, AccelKind::Bvh);
    let reference = render(&PathIntegrator::default(), &scene, 512, 1);
    let ic = quick(60_000, 256);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| ic.render(&scene, &settings(16, 2), &NoProgress, &Cancel::new()).expect("render"))
    };
    let (one, two) = (run(1), run(2));
    let (a, b) = (one.film.develop().beauty, two.film.develop().beauty);
    assert!(bits(&a) == bits(&b), "the image depends on the thread count");
    assert_eq!(one.counts.entries(), two.counts.entries(), "the counts depend on the thread count");
    let err = rel_mse(&a, &reference).unwrap();
    let ratio = mean(&a).dot(Vec3::ONE) / mean(&reference).dot(Vec3::ONE);
    let (records, final_gathers, lookups) =
        (count(&one, "records"), count(&one, "final_gathers"), count(&one, "lookups"));
    eprintln!(
        "little room: irrcache 16 spp ({records} records, {final_gathers} of {lookups} lookups gathered anew) \
         vs path 512 spp: relMSE {err:.5}, mean ratio {ratio:.4}; phases {:?}",
        one.phases
    );
    assert!(a.pixels.iter().all(|p| p.is_finite()));
    assert!(err < 0.03, "relMSE {err}");
    assert!((ratio - 1.0).abs() < 0.05, "mean ratio {ratio}");
    // Output: the records layer marks some pixels, and the stats name the phases.
    let layer = &one.extra_layers.iter().find(|(n, _)| n == "records").unwrap().1;
    let marked = layer.pixels.iter().filter(|p| p.x > 0.0).count();
    assert!(marked > 0 && marked < layer.pixels.len(), "{marked} marked pixels");
    let names: Vec<&str> = one.phases.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["photons", "points", "records", "render"]);
    assert!(final_gathers < 0.01 * lookups, "{final_gathers} of {lookups} lookups needed a gather");
}

#[test]
fn the_gradient_limit_holds_where_min_spacing_sets_the_radius() {
    // A coarse image and a large min_spacing: most records in the little room's corners
    // and around the block get the floor radius, larger than the gradient limit allows.
    // Their translational gradients must be scaled back (|∇_t E|·R ≤ a·E), or the
    // extrapolation blows up at contacts and the image gets worse with gradients.
    let scene = little_room(24, 24, AccelKind::Bvh);
    // Compared on indirect light alone: the direct light's noise, the same with and
    // without gradients, would swamp the difference.
    let indirect = |spp: u32, seed: u64| RenderSettings {
        spp,
        seed,
        component: Component::Indirect,
        ..Default::default()
    };
    let render_indirect = |integrator: &dyn Integrator, spp: u32, seed: u64| {
        integrator
            .render(&scene, &indirect(spp, seed), &NoProgress, &Cancel::new())
            .expect("render")
            .film
            .develop()
            .beauty
    };
    let reference = render_indirect(&PathIntegrator::default(), 1024, 1);
    let ic = IrrCacheIntegrator { min_spacing: 4.0, ..quick(60_000, 256) };
    let cache = build(&ic, &scene, 2);
    let a = cache.weighting().radius_scale();
    let mut limited = 0;
    for r in cache.records() {
        let change = Record::luminance_grad_t(&r.grad_t).length() * r.radius;
        let level = luminance(r.e);
        assert!(
            change <= a * level * 1.0001 + 1e-6,
            "record at {}: |∇E|·R {change} > a·E {}",
            r.p,
            a * level
        );
        limited += (change >= 0.999 * a * level && level > 0.0) as usize;
    }
    let outcome = ic.render(&scene, &indirect(16, 2), &NoProgress, &Cancel::new()).expect("render");
    let counted = count(&outcome, "gradient_limited");
    eprintln!("{} records, {limited} at the gradient limit, {counted} counted as limited", cache.len());
    assert!(counted > 0.0 && limited > 0, "the case is not exercised");
    let with = rel_mse(&outcome.film.develop().beauty, &reference).unwrap();
    let plain = IrrCacheIntegrator { gradients: false, ..ic };
    let without = rel_mse(&render_indirect(&plain, 16, 2), &reference).unwrap();
    eprintln!("indirect light, relMSE against path 1024 spp: {with:.5} with gradients, {without:.5} without");
    assert!(with <= without, "gradients made the image worse: {with} vs {without}");
}

#[test]
fn smaller_accuracy_places_more_records() {
    let scene = little_room(24, 24, AccelKind::Bvh);
    for weight in [WeightKind::Ward, WeightKind::Tabellion] {
        let mut counts = Vec::new();
        for accuracy in [0.5f32, 0.25, 0.125] {
            let ic = IrrCacheIntegrator {
                accuracy,
                weight,
                min_spacing: 0.5,
                max_spacing: 40.0,
                ..quick(10_000, 32)
            };
            let cache = build(&ic, &scene, 3);
            counts.push(cache.len());
        }
        eprintln!("{weight:?}: records at accuracy 0.5, 0.25, 0.125: {counts:?}");
        assert!(counts[0] < counts[1] && counts[1] < counts[2], "{weight:?}: {counts:?}");
    }
}

/// A large one-sided diffuse floor seen from above, under a constant sky.
fn floor_under_sky(rho: f32, sky: f32) -> Scene {
    let mut b = SceneBuilder::new();
    let m = b.add_material(Material::diffuse(Color::splat(rho)));
    let s = 100.0;
    let floor = [Vec3::new(-s, 0.0, -s), Vec3::new(s, 0.0, -s), Vec3::new(s, 0.0, s), Vec3::new(-s, 0.0, s)];
    b.add_mesh(&MeshInput {
        name: "floor",
        positions: &floor,
        normals: &[],
        uvs: &[],
        triangles: &[[0, 2, 1], [0, 3, 2]],
        material: m,
        emission: None,
        sphere: None,
        emission_texture: None,
    })
    .unwrap();
    b.add_light(Light::Constant(ConstantLight { radiance: Color::splat(sky) }));
    let cam = Camera::new(
        look_at(Vec3::new(0.0, 1.0, 0.0), Vec3::ZERO, Vec3::Z),
        30.0,
        FovAxis::X,
        8,
        8,
        1e-3,
        1e4,
    )
    .unwrap();
    b.build(cam, AccelKind::Bvh).unwrap()
}

#[test]
fn furnace_and_open_sky_have_known_answers_with_both_gathers() {
    // Furnace, ρ = Le = 0.5: L = 1 everywhere, half of it (at every surface) direct.
    let furnace = furnace_box(0.5, 0.5, 8, 8, AccelKind::Bvh);
    // A floor under a sky of L = 2: gather rays escape, and the sky is direct light, so
    // E_indirect = 0 and the image is ρ L = 1 (2 if a gather counted the sky).
    let sky = floor_under_sky(0.5, 2.0);
    for gather in [GatherKind::Photon, GatherKind::Path] {
        let ic = IrrCacheIntegrator { gather, ..quick(50_000, 64) };
        let m = mean(&render(&ic, &furnace, 4, 1));
        let s = mean(&render(&ic, &sky, 4, 1));
        eprintln!("{gather:?} gather: furnace mean {m} (exact 1), floor under the sky {s} (exact 1)");
        assert!((m - Vec3::ONE).abs().max_element() < 0.03, "{gather:?}: furnace {m}");
        assert!((s - Vec3::ONE).abs().max_element() < 0.02, "{gather:?}: sky {s}");
    }
}

#[test]
fn bad_parameters_are_typed_errors() {
    for (name, value) in [
        ("accuracy", ParamValue::Float(0.0)),
        ("accuracy", ParamValue::Float(-0.2)),
        ("accuracy", ParamValue::Float(f64::NAN)),
        ("rays", ParamValue::Integer(0)),
        ("rays", ParamValue::Float(1.5)),
        ("min_spacing", ParamValue::Float(0.0)),
        ("max_spacing", ParamValue::Float(2.0)),
        ("gradients", ParamValue::String("yes".into())),
        ("weight", ParamValue::String("gaussian".into())),
        ("gather", ParamValue::String("both".into())),
        ("photons", ParamValue::Integer(0)),
        ("fg_samples", ParamValue::Integer(8)),
    ] {
        let mut params = Params::new();
        params.push(name, value.clone(), "--set");
        let err = create("irrcache", &mut params).err().map(|e| e.to_string());
        assert!(err.as_deref().is_some_and(|e| e.contains(name)), "{name} = {value}: {err:?}");
    }
    let mut params = Params::new();
    for (name, value) in [
        ("accuracy", ParamValue::Float(0.2)),
        ("rays", ParamValue::Integer(1024)),
        ("min_spacing", ParamValue::Integer(2)),
        ("max_spacing", ParamValue::Float(30.0)),
        ("gradients", ParamValue::Boolean(false)),
        ("weight", ParamValue::String("tabellion".into())),
        ("gather", ParamValue::String("path".into())),
        ("photons", ParamValue::Integer(1000)),
    ] {
        params.push(name, value, "--set");
    }
    assert_eq!(create("irrcache", &mut params).unwrap().name(), "irrcache");
    let mut params = Params::new();
    params.push("gradients", ParamValue::Boolean(false), "--set");
    params.push("weight", ParamValue::String("tabellion".into()), "--set");
    let ic = IrrCacheIntegrator::from_params(&mut params).unwrap();
    assert!(!ic.gradients && ic.weight == WeightKind::Tabellion && ic.gather == GatherKind::Photon);
    assert_eq!((ic.accuracy, ic.rays, ic.min_spacing, ic.max_spacing), (0.5, 512, 3.0, 20.0));
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("parallax-irrcache-io-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn record_bits(cache: &IrrCache) -> Vec<u32> {
    cache
        .records()
        .iter()
        .flat_map(|r| {
            let mut v = vec![r.p, r.n, r.e];
            v.extend(r.grad_r.iter().chain(&r.grad_t));
            let mut out: Vec<u32> = v.iter().flat_map(|x| x.to_array().map(f32::to_bits)).collect();
            out.push(r.radius.to_bits());
            out
        })
        .collect()
}

/// A small cache of the little room, its integrator and its file.
fn saved(name: &str) -> (Scene, IrrCacheIntegrator, IrrCache, PathBuf) {
    let scene = little_room(16, 16, AccelKind::Bvh);
    let ic = quick(10_000, 64);
    let cache = build(&ic, &scene, 4);
    let path = scratch(name);
    io::save(&path, &scene, &cache).unwrap();
    (scene, ic, cache, path)
}

#[test]
fn a_saved_cache_loads_bit_for_bit_and_renders_the_same_image() {
    let (scene, ic, cache, path) = saved("roundtrip.pxic");
    let loaded = io::load(&path, &scene).unwrap();
    assert!(cache.len() > 20, "{} records", cache.len());
    assert_eq!(record_bits(&cache), record_bits(&loaded));
    assert_eq!(cache.settings(), loaded.settings());
    // The image rendered right after the first pass equals the one over the loaded cache.
    let built = ic.render(&scene, &settings(2, 4), &NoProgress, &Cancel::new()).expect("render");
    let reused = ic
        .clone()
        .with_cache(loaded)
        .render(&scene, &settings(2, 4), &NoProgress, &Cancel::new())
        .expect("render");
    assert_eq!(bits(&built.film.develop().beauty), bits(&reused.film.develop().beauty));
    let names: Vec<&str> = reused.phases.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["photons", "render"], "a preloaded cache skips the first pass");
    assert_eq!(count(&reused, "records"), cache.len() as f64);
    let (fresh, lookups) = (count(&reused, "final_gathers"), count(&reused, "lookups"));
    assert!(fresh < 0.02 * lookups, "{fresh} of {lookups} lookups gathered anew");
    // Saving the loaded cache again gives the same file.
    let again = scratch("roundtrip-again.pxic");
    io::save(&again, &scene, &io::load(&path, &scene).unwrap()).unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), std::fs::read(&again).unwrap());
}

#[test]
fn damaged_stale_and_malformed_cache_files_are_errors() {
    let (scene, _, _, path) = saved("damaged.pxic");
    let good = std::fs::read(&path).unwrap();
    let hash = io::scene_hash(&scene);
    let decode = |bytes: &[u8]| io::decode(&path, bytes, hash);
    assert!(decode(&good).is_ok());
    for at in [20, 40, good.len() / 2, good.len() - 9] {
        let mut bad = good.clone();
        bad[at] ^= 0x04;
        let err = decode(&bad).unwrap_err();
        assert!(matches!(err, CacheFileError::Checksum { .. }), "byte {at}: {err}");
    }
    for len in [0, 7, 30, good.len() / 2, good.len() - 1] {
        let err = decode(&good[..len]).unwrap_err();
        assert!(matches!(err, CacheFileError::Truncated { .. }), "length {len}: {err}");
    }
    let mut foreign = good.clone();
    foreign[..8].copy_from_slice(b"PLXPHMAP");
    assert!(matches!(decode(&foreign).unwrap_err(), CacheFileError::BadMagic { .. }));
    let mut future = good.clone();
    future[8] = 9;
    assert!(matches!(decode(&future).unwrap_err(), CacheFileError::Version { found: 9, .. }));
    // Another scene: stale.
    let other = furnace_box(0.5, 0.5, 16, 16, AccelKind::Bvh);
    let err = io::load(&path, &other).unwrap_err();
    assert!(matches!(err, CacheFileError::SceneMismatch { .. }), "{err}");
    assert!(err.to_string().contains("irradiance cache was built for another scene"), "{err}");
    // Valid checksums over bad contents: a huge count, a bad flag, a zero normal.
    let reseal = |mut bytes: Vec<u8>| {
        let n = bytes.len() - 8;
        let sum = parallax_core::cache_file::fnv1a64(&bytes[..n]);
        bytes[n..].copy_from_slice(&sum.to_le_bytes());
        bytes
    };
    // Payload starts after the 32-byte header; the settings take 26 bytes.
    let (settings_at, count_at) = (32, 32 + 26);
    let mut huge = good.clone();
    huge[count_at..count_at + 8].copy_from_slice(&(u64::MAX / 4).to_le_bytes());
    let mut flag = good.clone();
    flag[settings_at] = 7;
    let mut normal = good.clone();
    let first_normal = count_at + 8 + 12;
    normal[first_normal..first_normal + 12].fill(0);
    let mut accuracy = good.clone();
    accuracy[settings_at + 2..settings_at + 6].copy_from_slice(&(-1.0f32).to_le_bytes());
    for (what, bytes) in [("count", huge), ("flag", flag), ("normal", normal), ("accuracy", accuracy)] {
        let err = decode(&reseal(bytes)).unwrap_err();
        assert!(matches!(err, CacheFileError::Malformed { .. }), "{what}: {err}");
    }
}
