//! The photon map's boundary-bias correction (`photon_map::coverage`): the probed disc
//! coverage against the exact areas at a wall, an edge and a corner, and, in a furnace
//! (E = π on every wall), corrected estimates beside the edges against uncorrected ones.

use std::f32::consts::PI;

use parallax_core::accel::AccelKind;
use parallax_core::photon_map::coverage::{DiscCoverage, COVERAGE_PROBES};
use parallax_core::photon_map::{Photon, PhotonMap, PhotonSettings};
use parallax_core::Color;
use parallax_core::Vec3;

use crate::common::furnace_box;

#[test]
fn disc_coverage_matches_the_surface_part_of_the_disc() {
    // The furnace is the closed box (−1, 1)³ seen from inside; its floor is y = −1.
    let scene = furnace_box(0.5, 0.5, 4, 4, AccelKind::Obvhs);
    let up = Vec3::Y;
    let r = 0.3;
    let fraction = |p: Vec3| DiscCoverage::probe(&scene, p, up, r).fraction();
    // One probe point either way of the exact area.
    let step = 1.0 / COVERAGE_PROBES as f32 + 1e-4;
    let inside = fraction(Vec3::new(0.0, -1.0, 0.0));
    assert_eq!(inside, 1.0, "the middle of the floor");
    // Just inside the wall (a point on it would see the wall at t = 0).
    let edge = fraction(Vec3::new(1.0 - 1e-3, -1.0, 0.0));
    assert!((edge - 0.5).abs() <= step, "on the floor's edge: {edge}, expected 1/2");
    let corner = fraction(Vec3::new(1.0 - 1e-3, -1.0, 1.0 - 1e-3));
    // In a corner the innermost point, which always counts, may lie outside the quarter.
    assert!((corner - 0.25).abs() <= 2.0 * step, "in the floor's corner: {corner}, expected 1/4");
    // Half a radius from the wall: the disc loses a segment of r²(θ − sin θ cos θ), θ = 60°.
    let theta = PI / 3.0;
    let exact = 1.0 - (theta - theta.sin() * theta.cos()) / PI;
    let near = fraction(Vec3::new(1.0 - 0.5 * r, -1.0, 0.0));
    assert!((near - exact).abs() <= step, "half a radius from the wall: {near}, expected {exact:.3}");

    let p = Vec3::new(0.9, -1.0, 0.0);
    let cover = DiscCoverage::probe(&scene, p, up, r);
    assert!(cover.covers(Vec3::new(0.8, -1.0, 0.05)), "a floor point on the same side");
    assert!(!cover.covers(Vec3::new(1.15, -1.0, 0.0)), "a point beyond the wall");
    // A disc of no size covers everything.
    assert_eq!(DiscCoverage::probe(&scene, p, up, 0.0).fraction(), 1.0);
}

#[test]
fn the_correction_removes_the_darkening_beside_edges_in_a_furnace() {
    // ρ = Le = 0.5: L = 1 everywhere inside, so E = π on every wall, edges and corners
    // included. k-nearest discs beside an edge reach past it and read dark.
    let scene = furnace_box(0.5, 0.5, 4, 4, AccelKind::Obvhs);
    let settings = PhotonSettings {
        photons: 200_000,
        lookup: 50,
        radius: 1.0,
        seed: 7,
        boundary_correction: true,
        ..Default::default()
    };
    let (map, _) = PhotonMap::build(&scene, &settings);
    let up = Vec3::Y;
    let (mut plain, mut corrected) = (0.0f64, 0.0f64);
    let n = 256;
    for i in 0..n {
        // Points 0.01 from the floor's four edges, spread along them.
        let t = -0.9 + 1.8 * (i as f32 + 0.5) / n as f32;
        let p = match i % 4 {
            0 => Vec3::new(0.99, -1.0, t),
            1 => Vec3::new(-0.99, -1.0, t),
            2 => Vec3::new(t, -1.0, 0.99),
            _ => Vec3::new(t, -1.0, -0.99),
        };
        plain += map.irradiance_k(p, up, 50).x as f64 / PI as f64;
        corrected += map.irradiance_k_covered(&scene, p, up, 50).x as f64 / PI as f64;
    }
    let (plain, corrected) = (plain / n as f64, corrected / n as f64);
    eprintln!(
        "furnace, beside the floor's edges: E/π uncorrected {plain:.4}, corrected {corrected:.4} (exact 1)"
    );
    assert!(plain < 0.85, "the uncorrected estimate should be dark beside an edge: {plain}");
    // Measured 0.646 and 0.929. Dividing the same photons by the exact area of a disc cut
    // by the wall gives 0.966 at such points (400 of them, all four edges; the overlapping
    // discs along an edge make the mean noisier than 256 independent estimates). The rest
    // is the probe cells' staircase: a covered cell straddling the edge counts area beyond
    // it, while the photons of an uncovered straddling cell are left out. Counting those
    // (a ray each where the cell is hidden) gave 0.958 here but a worse veach-ajar.
    assert!((corrected - 1.0).abs() < 0.08, "corrected {corrected}");
    assert!((corrected - 1.0).abs() < 0.25 * (plain - 1.0).abs(), "corrected {corrected}, plain {plain}");
    // Away from the edges nothing changes, to the bit.
    for p in [Vec3::new(0.0, -1.0, 0.0), Vec3::new(0.3, -1.0, -0.4)] {
        assert_eq!(map.irradiance_k(p, up, 50), map.irradiance_k_covered(&scene, p, up, 50), "{p}");
    }
}

#[test]
fn an_estimate_whose_photons_all_lie_beyond_the_edge_is_not_corrected_to_zero() {
    // Photons with the floor's orientation, but beyond the furnace's x = 1 wall: the
    // coverage probes from a point on the floor beside the wall see none of them on the
    // floor's side. The correction has nothing to count, and the plain estimate stands.
    let scene = furnace_box(0.5, 0.5, 4, 4, AccelKind::Obvhs);
    let up = Vec3::Y;
    let photon =
        |x: f32, z: f32| Photon { p: Vec3::new(x, -1.0, z), wi: up, power: Color::splat(0.01), n: up };
    let beyond: Vec<Photon> = (0..8).map(|i| photon(1.05 + 0.02 * i as f32, 0.01 * i as f32)).collect();
    let map = PhotonMap::from_photons(beyond.clone(), 4, 1.0);
    let p = Vec3::new(0.97, -1.0, 0.0);
    let plain = map.irradiance_k(p, up, 4);
    assert!(plain.x > 0.0, "{plain:?}");
    assert_eq!(map.irradiance_k_covered(&scene, p, up, 4), plain);
    // With photons on the floor's side as well, those beyond the wall are left out.
    let mut mixed = beyond;
    mixed.extend((0..8).map(|i| photon(0.99 - 0.01 * i as f32, 0.01 * i as f32)));
    let map = PhotonMap::from_photons(mixed, 8, 1.0);
    let corrected = map.irradiance_k_covered(&scene, p, up, 8);
    assert!(corrected.x > 0.0 && corrected != map.irradiance_k(p, up, 8), "{corrected:?}");
}
