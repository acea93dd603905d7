//! Lights other than area lights: environment furnaces with known answers, a χ² test of
//! environment-map sampling, and delta lights against their closed forms.

use std::sync::Arc;

use parallax_core::accel::AccelKind;
use parallax_core::camera::{Camera, FovAxis};
use parallax_core::geometry::Geometry;
use parallax_core::integrator::path::PathIntegrator;
use parallax_core::integrator::Integrator;
use parallax_core::light::{ConstantLight, EnvmapLight, Light, LightSet, PointLight};
use parallax_core::material::Material;
use parallax_core::render::{Cancel, NoProgress, RenderSettings};
use parallax_core::sampling::Sampler;
use parallax_core::scene::{MeshInput, SceneBuilder};
use parallax_core::texture::Bitmap;
use parallax_core::{Color, Mat3, Vec3};
use parallax_testkit::chi_square;

use crate::common::look_at;

/// A one-sided diffuse floor seen from above under `light`; returns the image mean.
fn floor_under(light: Light, rho: f32, spp: u32) -> Vec3 {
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
    b.add_light(light);
    let cam = Camera::new(
        look_at(Vec3::new(0.0, 1.0, 0.0), Vec3::ZERO, Vec3::Z),
        30.0,
        FovAxis::X,
        16,
        16,
        1e-3,
        1e4,
    )
    .unwrap();
    let scene = b.build(cam, AccelKind::Obvhs).unwrap();
    let settings = RenderSettings { spp, seed: 2, ..Default::default() };
    PathIntegrator::default()
        .render(&scene, &settings, &NoProgress, &Cancel::new())
        .expect("render")
        .film
        .develop()
        .beauty
        .mean()
}

#[test]
fn constant_environment_over_a_diffuse_floor_gives_rho_times_l() {
    // E = π L over the open hemisphere, so L_out = ρ E / π = ρ L.
    let mean = floor_under(Light::Constant(ConstantLight { radiance: Color::splat(2.0) }), 0.5, 64);
    assert!((mean - Vec3::splat(1.0)).abs().max_element() < 0.02, "{mean}");
}

#[test]
fn uniform_envmap_matches_the_constant_environment() {
    let bitmap = Arc::new(Bitmap { width: 8, height: 4, pixels: vec![Vec3::splat(0.5); 32] });
    let light = Light::Envmap(EnvmapLight::new(bitmap, 4.0, Mat3::IDENTITY));
    let mean = floor_under(light, 0.5, 64);
    assert!((mean - Vec3::splat(1.0)).abs().max_element() < 0.02, "{mean}");
}

#[test]
fn point_light_irradiance_follows_the_inverse_square_law() {
    // A point light of intensity I at height h over a diffuse floor: the pixel straight
    // below sees ρ I / (π h²). With a narrow view the image mean is close to that.
    let (i, h, rho) = (10.0, 1.0, 0.5);
    let light =
        Light::Point(PointLight { position: Vec3::new(0.0, h + 1e-3, 0.0), intensity: Color::splat(i) });
    let mean = floor_under(light, rho, 4);
    let center = rho * i / (std::f32::consts::PI * h * h);
    // 30° view from height 1 covers |x| ≤ 0.27: cos³ falloff drops the mean by under 10%.
    assert!(mean.x < center * 1.001 && mean.x > center * 0.88, "{mean} vs {center}");
}

#[test]
fn envmap_sampling_matches_its_pdf() {
    // A lopsided map: a bright spot and a gradient, rotated.
    let (w, h) = (32usize, 16usize);
    let pixels = (0..w * h)
        .map(|k| {
            let (x, y) = (k % w, k / w);
            let spot = if x.abs_diff(20) < 3 && y.abs_diff(5) < 2 { 50.0 } else { 0.0 };
            Vec3::splat(0.1 + x as f32 / w as f32 + spot)
        })
        .collect();
    let bitmap = Arc::new(Bitmap { width: w as u32, height: h as u32, pixels });
    let rot = Mat3::from_rotation_x(0.3) * Mat3::from_rotation_y(1.1);
    let lights = LightSet::new(vec![Light::Envmap(EnvmapLight::new(bitmap, 1.0, rot))], &Geometry::default());
    let (cb, pb) = (24usize, 48usize);
    let cell = |v: Vec3| {
        let c = (((v.z + 1.0) * 0.5 * cb as f32) as usize).min(cb - 1);
        let mut phi = v.y.atan2(v.x);
        if phi < 0.0 {
            phi += std::f32::consts::TAU;
        }
        c * pb + ((phi / std::f32::consts::TAU * pb as f32) as usize).min(pb - 1)
    };
    let n = 300_000;
    let mut observed = vec![0.0; cb * pb];
    for k in 0..n {
        let mut s = Sampler::for_domain(0xe1, k, 5);
        let u = s.next_1d();
        if let Some(ls) = lights.sample(&Geometry::default(), Vec3::ZERO, u, s.next_2d()) {
            observed[cell(ls.wi)] += 1.0;
        }
    }
    // Expected counts: the pdf integrated over each cell by a midpoint rule on a 64x64
    // subgrid of equal solid angle (the pdf is piecewise constant in the map's own frame).
    let sub = 64;
    let mut expected = vec![0.0; cb * pb];
    let d_cos = 2.0 / (cb * sub) as f64;
    let d_phi = std::f64::consts::TAU / (pb * sub) as f64;
    for i in 0..cb * sub {
        let z = -1.0 + (i as f64 + 0.5) * d_cos;
        let r = (1.0 - z * z).max(0.0).sqrt();
        for j in 0..pb * sub {
            let phi = (j as f64 + 0.5) * d_phi;
            let v = Vec3::new((r * phi.cos()) as f32, (r * phi.sin()) as f32, z as f32);
            expected[(i / sub) * pb + j / sub] +=
                lights.pdf_environment(0, v) as f64 * d_cos * d_phi * n as f64;
        }
    }
    let r = chi_square(&observed, &expected);
    eprintln!("envmap χ² = {:.1} on {} dof, p = {:.3}", r.statistic, r.degrees_of_freedom, r.p_value);
    assert!(
        r.p_value > 1e-3,
        "χ² = {:.1} on {} dof, p = {:.2e}",
        r.statistic,
        r.degrees_of_freedom,
        r.p_value
    );
}

#[test]
fn textured_area_light_is_seen_and_sampled_with_its_texture() {
    use parallax_core::texture::Texture;
    // A floor lit by a large emitting ceiling whose radiance is a fine 0/2 checkerboard
    // (mean 1): the floor must receive what a uniform ceiling of radiance 1 gives, both
    // through light sampling (which reads the texture at the sampled point) and BSDF
    // sampling (which reads it at the hit).
    let render = |texture: Option<Texture>| {
        let mut b = SceneBuilder::new();
        let m = b.add_material(Material::diffuse(Color::splat(0.5)));
        let s = 50.0;
        let quad =
            |y: f32| [Vec3::new(-s, y, -s), Vec3::new(s, y, -s), Vec3::new(s, y, s), Vec3::new(-s, y, s)];
        let uvs = [
            parallax_core::Vec2::ZERO,
            parallax_core::Vec2::X,
            parallax_core::Vec2::ONE,
            parallax_core::Vec2::Y,
        ];
        b.add_mesh(&MeshInput {
            name: "floor",
            positions: &quad(0.0),
            normals: &[],
            uvs: &[],
            triangles: &[[0, 2, 1], [0, 3, 2]],
            material: m,
            emission: None,
            sphere: None,
            emission_texture: None,
        })
        .unwrap();
        b.add_mesh(&MeshInput {
            name: "ceiling",
            positions: &quad(1.0),
            normals: &[],
            uvs: &uvs,
            triangles: &[[0, 1, 2], [0, 2, 3]],
            material: m,
            emission: Some(Color::ONE),
            sphere: None,
            emission_texture: texture,
        })
        .unwrap();
        let cam = Camera::new(
            look_at(Vec3::new(0.0, 0.5, 0.0), Vec3::new(0.0, 0.0, 0.01), Vec3::Z),
            30.0,
            FovAxis::X,
            16,
            16,
            1e-3,
            1e4,
        )
        .unwrap();
        let scene = b.build(cam, AccelKind::Obvhs).unwrap();
        let settings = RenderSettings { spp: 64, seed: 4, ..Default::default() };
        PathIntegrator { max_depth: 2, ..Default::default() }
            .render(&scene, &settings, &NoProgress, &Cancel::new())
            .expect("render")
            .film
            .develop()
            .beauty
            .mean()
    };
    let checker = Texture::Checkerboard {
        color0: Color::ZERO,
        color1: Color::splat(2.0),
        to_uv: parallax_core::texture::Affine2::from_scale(parallax_core::Vec2::splat(400.0)),
    };
    let (uniform, textured) = (render(None), render(Some(checker)));
    assert!(
        (textured - uniform).abs().max_element() < 0.03 * uniform.max_element(),
        "{textured} vs {uniform}"
    );
}
