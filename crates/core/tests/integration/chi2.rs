//! χ² goodness-of-fit tests of the sampling routines (Mitsuba 3's approach): sampled
//! directions are binned on a (cos θ, φ) grid of equal solid angle and compared with the
//! expected counts from numerically integrating the routine's own pdf over each cell.

use std::f64::consts::PI;

use parallax_core::bsdf::{Bsdf, Diffuse};
use parallax_core::geometry::triangle::intersect_triangle;
use parallax_core::geometry::{Geometry, Ray};
use parallax_core::light::{AreaLight, Light, LightSet};
use parallax_core::sampling::warp;
use parallax_core::sampling::Sampler;
use parallax_core::{Color, Vec2, Vec3};
use parallax_testkit::{chi_square, sidak_alpha};

pub(crate) const COS_BINS: usize = 20;
pub(crate) const PHI_BINS: usize = 40;
const SAMPLES: usize = 400_000;
/// Tests in this file, for the Šidák correction.
const TESTS: usize = 5;

pub(crate) fn cell_of(w: Vec3) -> usize {
    let c = ((w.z as f64 + 1.0) * 0.5 * COS_BINS as f64).clamp(0.0, COS_BINS as f64 - 1.0) as usize;
    let mut phi = (w.y as f64).atan2(w.x as f64);
    if phi < 0.0 {
        phi += 2.0 * PI;
    }
    let p = (phi / (2.0 * PI) * PHI_BINS as f64).clamp(0.0, PHI_BINS as f64 - 1.0) as usize;
    c * PHI_BINS + p
}

/// Expected counts: ∫ pdf over each cell by a midpoint rule on a finer grid.
/// `sub` subdivisions per cell side; pdfs with sharp edges (a light's outline) need more.
pub(crate) fn expected_counts(pdf: impl Fn(Vec3) -> f64, n: usize, sub: usize) -> Vec<f64> {
    let mut out = vec![0.0; COS_BINS * PHI_BINS];
    let d_cos = 2.0 / (COS_BINS * sub) as f64;
    let d_phi = 2.0 * PI / (PHI_BINS * sub) as f64;
    for i in 0..COS_BINS * sub {
        let z = -1.0 + (i as f64 + 0.5) * d_cos;
        let r = (1.0 - z * z).max(0.0).sqrt();
        for j in 0..PHI_BINS * sub {
            let phi = (j as f64 + 0.5) * d_phi;
            let w = Vec3::new((r * phi.cos()) as f32, (r * phi.sin()) as f32, z as f32);
            out[(i / sub) * PHI_BINS + j / sub] += pdf(w) * d_cos * d_phi * n as f64;
        }
    }
    out
}

fn run(
    name: &str,
    sub: usize,
    mut sample: impl FnMut(&mut Sampler) -> Option<Vec3>,
    pdf: impl Fn(Vec3) -> f64,
) {
    let mut observed = vec![0.0; COS_BINS * PHI_BINS];
    for i in 0..SAMPLES {
        let mut s = Sampler::for_domain(0xc41, i as u64, 17);
        if let Some(w) = sample(&mut s) {
            observed[cell_of(w)] += 1.0;
        }
    }
    let expected = expected_counts(pdf, SAMPLES, sub);
    let result = chi_square(&observed, &expected);
    let alpha = sidak_alpha(0.01, TESTS);
    assert!(
        result.p_value > alpha,
        "{name}: χ² = {:.1} with {} dof, p = {:.2e} < {alpha:.2e}",
        result.statistic,
        result.degrees_of_freedom,
        result.p_value
    );
}

#[test]
fn cosine_hemisphere_warp() {
    run(
        "cosine hemisphere",
        8,
        |s| Some(warp::square_to_cosine_hemisphere(s.next_2d())),
        |w| warp::cosine_hemisphere_pdf(w.z) as f64,
    );
}

#[test]
fn mixed_cosine_hemisphere_warp() {
    run(
        "mixed cosine hemisphere",
        8,
        |s| Some(warp::square_to_mixed_cosine_hemisphere(s.next_2d())),
        |w| warp::mixed_cosine_hemisphere_pdf(w.z) as f64,
    );
}

#[test]
fn uniform_sphere_and_hemisphere_warps() {
    run(
        "uniform sphere",
        8,
        |s| Some(warp::square_to_uniform_sphere(s.next_2d())),
        |_| warp::UNIFORM_SPHERE_PDF as f64,
    );
    run(
        "uniform hemisphere",
        8,
        |s| Some(warp::square_to_uniform_hemisphere(s.next_2d())),
        |w| {
            if w.z > 0.0 {
                warp::UNIFORM_HEMISPHERE_PDF as f64
            } else {
                0.0
            }
        },
    );
}

#[test]
fn diffuse_bsdf_sampling_matches_its_pdf() {
    let bsdf = Bsdf::Diffuse(Diffuse { reflectance: Color::splat(0.8) });
    let wo = Vec3::new(0.3, -0.2, 0.9).normalize();
    run("diffuse", 8, |s| bsdf.sample(wo, 0.5, s.next_2d()).map(|b| b.wi), |w| bsdf.pdf(wo, w) as f64);
}

#[test]
fn triangle_light_sampling_matches_its_solid_angle_pdf() {
    // A tilted triangle light seen from the origin; the pdf of a direction is that of the
    // point the direction hits (zero if it misses the light).
    let mut geometry = Geometry::default();
    let verts = [Vec3::new(-0.8, -0.3, 0.6), Vec3::new(0.9, -0.5, 0.8), Vec3::new(0.1, 0.9, 0.4)];
    let (a, b, c) = (verts[0], verts[1], verts[2]);
    // Wind so the front faces the origin.
    let tri = if (b - a).cross(c - a).dot(-a) > 0.0 { [0, 1, 2] } else { [0, 2, 1] };
    geometry.append(&verts, &[], &[], &[tri]);
    let lights = LightSet::new(
        vec![Light::Area(AreaLight { prim: 0, radiance: Color::ONE, texture: None })],
        &geometry,
    );
    let p = Vec3::ZERO;
    let n_light = geometry.face_normal(0);
    run(
        "triangle light",
        48,
        |s| {
            let u_sel = s.next_1d();
            lights.sample(&geometry, p, u_sel, s.next_2d()).map(|ls| ls.wi)
        },
        |w| match intersect_triangle(&Ray::new(p, w), a, b, c) {
            Some((t, _, _)) => lights.pdf_area(&geometry, 0, p, p + w * t, n_light) as f64,
            None => 0.0,
        },
    );
    let _ = Vec2::ZERO;
}
