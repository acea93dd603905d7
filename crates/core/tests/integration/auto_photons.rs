//! The automatic photon count (`photon_map::auto_count`, decomp's default `photons` = 0):
//! it stops once the shading points are dense enough and not much later, its rounds give
//! the photons of one shot of the final count, its count follows the goal's density, and
//! it does not depend on the thread count.

use parallax_core::accel::AccelKind;
use parallax_core::integrator::common::PhotonMapParams;
use parallax_core::integrator::decomp::{shading_points, DecompCounts, DecompIntegrator};
use parallax_core::integrator::Integrator;
use parallax_core::photon_map::auto_count::{
    build_to_density, AutoCountReport, CountLimits, DensityGoal, Probe,
};
use parallax_core::photon_map::{Photon, PhotonMap, PhotonSettings, NORMAL_COS};
use parallax_core::render::{Cancel, NoProgress, RenderSettings};
use parallax_core::scene::Scene;

use crate::common::little_room;

const SEED: u64 = 3;

fn probes(scene: &Scene) -> Vec<Probe> {
    shading_points(scene, 1, SEED).iter().map(|fp| Probe { p: fp.p, n: fp.n }).collect()
}

fn settings(scene: &Scene) -> PhotonSettings {
    DecompIntegrator::default().photon_map.photon_settings(scene, SEED)
}

/// A goal of `photons` photons within `radius_x` thresholds at half the probes.
fn goal(scene: &Scene, radius_x: f32, photons: usize) -> DensityGoal {
    let x = DecompIntegrator::default().threshold_for(scene);
    DensityGoal { radius: radius_x * x, photons, fraction: 0.5 }
}

const LIMITS: CountLimits = CountLimits { min: 8192, max: 4_000_000 };

fn build(scene: &Scene, goal: &DensityGoal) -> (PhotonMap, u64, AutoCountReport) {
    let (map, stats, report) = build_to_density(scene, &settings(scene), &probes(scene), goal, LIMITS);
    (map, stats.emitted, report)
}

/// The fraction of probes that see `goal.photons` of `photons` within `goal.radius`, by
/// brute force, with the estimates' front-side test.
fn served(probes: &[Probe], photons: &[Photon], goal: &DensityGoal) -> f64 {
    let r2 = goal.radius * goal.radius;
    let dense = probes
        .iter()
        .filter(|pr| {
            photons
                .iter()
                .filter(|ph| {
                    ph.p.distance_squared(pr.p) <= r2 && ph.n.dot(pr.n) > NORMAL_COS && ph.wi.dot(pr.n) > 0.0
                })
                .count()
                >= goal.photons
        })
        .count();
    dense as f64 / probes.len() as f64
}

#[test]
fn the_count_meets_its_goal_and_half_of_it_does_not() {
    let scene = little_room(24, 24, AccelKind::Bvh);
    let goal = goal(&scene, 2.0, 16);
    let (map, emitted, report) = build(&scene, &goal);
    let probes = probes(&scene);
    eprintln!(
        "little room: {emitted} photons in {} rounds, {:.3} of the probes served",
        report.rounds, report.served
    );
    assert!(report.met && report.rounds >= 2, "{report:?}");
    assert!(served(&probes, map.photons(), &goal) >= 0.5);
    assert!((served(&probes, map.photons(), &goal) - report.served as f64).abs() < 1e-6);
    let half = PhotonMap::build(&scene, &PhotonSettings { photons: emitted / 2, ..settings(&scene) }).0;
    let half_served = served(&probes, half.photons(), &goal);
    assert!(half_served < 0.5, "half the photons already serve {half_served}");

    // The rounds shot the photons of one shot of the final count: the same positions in the
    // same (tree) order, the powers equal up to where 1/N was applied.
    let once = PhotonMap::build(&scene, &PhotonSettings { photons: emitted, ..settings(&scene) }).0;
    assert_eq!(map.len(), once.len());
    for (a, b) in map.photons().iter().zip(once.photons()) {
        assert_eq!((a.p, a.wi, a.n), (b.p, b.wi, b.n));
        assert!((a.power - b.power).abs().max_element() <= 1e-5 * b.power.max_element(), "{a:?} {b:?}");
    }
}

#[test]
fn a_goal_half_as_wide_needs_about_four_times_the_photons() {
    // Counts within a disc grow as the photons times the disc's area.
    let scene = little_room(24, 24, AccelKind::Bvh);
    let (_, wide, _) = build(&scene, &goal(&scene, 2.0, 16));
    let (_, narrow, report) = build(&scene, &goal(&scene, 1.0, 16));
    let ratio = narrow as f64 / wide as f64;
    eprintln!(
        "little room: {wide} photons for 2 x, {narrow} for 1 x ({} rounds): ratio {ratio:.2}",
        report.rounds
    );
    assert!(report.met);
    assert!((2.5..6.0).contains(&ratio), "ratio {ratio}");
}

#[test]
fn the_count_and_the_map_do_not_depend_on_the_thread_count() {
    let scene = little_room(16, 16, AccelKind::Bvh);
    let goal = goal(&scene, 2.0, 16);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| build(&scene, &goal))
    };
    let ((one, n1, r1), (two, n2, r2)) = (run(1), run(2));
    assert_eq!((n1, r1), (n2, r2));
    assert!(one.photons() == two.photons());
}

#[test]
fn decomp_counts_photons_by_default_and_reports_the_count() {
    let scene = little_room(16, 16, AccelKind::Bvh);
    let decomp = DecompIntegrator::default();
    assert!(decomp.automatic_photons());
    let outcome = decomp
        .render(
            &scene,
            &RenderSettings { spp: 1, seed: SEED, ..Default::default() },
            &NoProgress,
            &Cancel::new(),
        )
        .expect("render");
    let count = |name: &str| outcome.count(name);
    let emitted = count("photons_emitted").expect("photons_emitted");
    assert!(count("photon_rounds").is_some_and(|r| r >= 1.0));
    assert!(emitted > 0.0 && emitted <= decomp.max_photons as f64);
    assert!(outcome.film.develop().beauty.pixels.iter().all(|p| p.is_finite()));
    // A fixed count is still a fixed count.
    let fixed =
        DecompIntegrator { photon_map: PhotonMapParams { photons: 5000, ..decomp.photon_map }, ..decomp };
    let outcome = fixed
        .render(
            &scene,
            &RenderSettings { spp: 1, seed: SEED, ..Default::default() },
            &NoProgress,
            &Cancel::new(),
        )
        .expect("render");
    let counts = outcome.counts.as_any().downcast_ref::<DecompCounts>().expect("decomp's counts");
    assert_eq!((counts.photons_emitted, counts.photon_rounds), (Some(5000), None));
}

#[test]
fn more_samples_per_pixel_ask_for_a_denser_map() {
    // The goal's photon count grows as the square root of spp, and so does the map.
    let decomp = DecompIntegrator::default();
    let lookup = decomp.photon_map.lookup;
    assert_eq!(decomp.auto_photon_goal(16), lookup);
    assert_eq!(decomp.auto_photon_goal(256), 4 * lookup);
    assert!(decomp.auto_photon_goal(0) == decomp.auto_photon_goal(1) && decomp.auto_photon_goal(1) >= 1);
    let scene = little_room(16, 16, AccelKind::Bvh);
    let radius = settings(&scene).radius;
    let count = |spp: u32| {
        let goal = DensityGoal { radius, photons: decomp.auto_photon_goal(spp) / 3, fraction: 0.5 };
        build(&scene, &goal).1
    };
    let (few, many) = (count(4), count(64));
    eprintln!("little room: {few} photons at 4 spp, {many} at 64 spp");
    assert!(few > LIMITS.min, "the first round already met the goal at 4 spp");
    assert!((2.5..6.0).contains(&(many as f64 / few as f64)), "{few} -> {many}");
}
