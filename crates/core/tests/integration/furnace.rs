//! Furnace scenes with known answers (pbrt-v4's analytic tests): inside a closed box whose
//! walls have albedo ρ and emit Le, radiance is Le / (1 − ρ) in every direction.

use parallax_core::accel::AccelKind;
use parallax_core::integrator::path::PathIntegrator;
use parallax_core::integrator::Integrator;
use parallax_core::render::{Cancel, NoProgress, RenderSettings};

use crate::common::furnace_box;

fn mean_radiance(rho: f32, le: f32, spp: u32) -> (f64, f32, f32) {
    let scene = furnace_box(rho, le, 16, 16, AccelKind::Obvhs);
    let settings = RenderSettings { spp, seed: 3, ..Default::default() };
    let out =
        PathIntegrator::default().render(&scene, &settings, &NoProgress, &Cancel::new()).expect("render");
    let img = out.film.develop().beauty;
    let mean = img.mean();
    let min = img.pixels.iter().map(|p| p.min_element()).fold(f32::INFINITY, f32::min);
    let max = img.pixels.iter().map(|p| p.max_element()).fold(0.0, f32::max);
    (((mean.x + mean.y + mean.z) / 3.0) as f64, min, max)
}

#[test]
fn emission_only_is_exact() {
    let (mean, min, max) = mean_radiance(0.0, 0.7, 4);
    assert!((mean - 0.7).abs() < 1e-5, "{mean}");
    assert!((min - 0.7).abs() < 1e-5 && (max - 0.7).abs() < 1e-5);
}

#[test]
fn half_albedo_furnace_gives_le_over_one_minus_rho() {
    // Expected 0.5 / (1 - 0.5) = 1. Per-sample std ≈ 0.6 here (RR and MIS), so with
    // 16x16x64 samples the standard error is ≈ 5e-3; the bound is 4 sigma.
    let (mean, _, _) = mean_radiance(0.5, 0.5, 64);
    assert!((mean - 1.0).abs() < 0.02, "mean radiance {mean}, expected 1");
}

#[test]
fn high_albedo_furnace_converges_through_many_bounces() {
    // ρ = 0.9: expected 0.1 / 0.1 = 1, with paths of ~10 bounces on average.
    let (mean, _, _) = mean_radiance(0.9, 0.1, 64);
    assert!((mean - 1.0).abs() < 0.03, "mean radiance {mean}, expected 1");
}
