#![allow(clippy::excessive_precision)] // numbers exactly as Mitsuba printed them
//! The `sunsky` emitter against Mitsuba 3.9.1 (radiance for many directions, turbidities,
//! albedos, apertures, scales and sun elevations, including the bathroom's 1.7° sun behind
//! a to_world; solar positions) and a χ² test of its sampling against its pdf.
//!
//! The tables are the output of
//! `python3 crates/core/tests/integration/sunsky_mitsuba.py` (Mitsuba 3.9.1, `scalar_rgb`):
//! rows are (world direction d looked along, RGB of `emitter.eval` with `si.wi = -d`).

use parallax_core::geometry::Geometry;
use parallax_core::light::sunsky_model::{solar_direction, SolarTime};
use parallax_core::light::{Light, LightSet, SunSkyLight, SunSkyParams};
use parallax_core::math::luminance;
use parallax_core::sampling::Sampler;
use parallax_core::{Color, Mat3, Vec3};
use parallax_testkit::chi_square;

/// `t3_a03_e30`: Mitsuba's sun_direction [6.623727679e-01, 5.579088926e-01, 5.000000000e-01].
const T3_A03_E30: &[([f32; 3], [f32; 3])] = &[
    (
        [9.901515036e-01, 0.000000000e+00, -1.400000000e-01],
        [0.000000000e+00, 0.000000000e+00, 0.000000000e+00],
    ),
    (
        [-7.372213695e-01, 6.753552046e-01, -2.000000000e-02],
        [0.000000000e+00, 0.000000000e+00, 0.000000000e+00],
    ),
    (
        [8.698743884e-02, -9.911776760e-01, 1.000000000e-01],
        [1.050693393e-01, 1.566446126e-01, 1.973109692e-01],
    ),
    (
        [5.935321000e-01, 7.741573783e-01, 2.200000000e-01],
        [2.428953946e-01, 2.853637338e-01, 3.059566915e-01],
    ),
    (
        [-9.260496279e-01, -1.638050264e-01, 3.400000000e-01],
        [5.251066014e-02, 9.001781046e-02, 1.430192888e-01],
    ),
    (
        [7.491862152e-01, -4.765711016e-01, 4.600000000e-01],
        [4.325503483e-02, 7.326150686e-02, 1.207719073e-01],
    ),
    (
        [-2.114778032e-01, 7.866874467e-01, 5.800000000e-01],
        [3.803355992e-02, 6.415101141e-02, 1.079574302e-01],
    ),
    (
        [-3.291535848e-01, -6.337648757e-01, 7.000000000e-01],
        [2.323211730e-02, 4.431486130e-02, 8.283425122e-02],
    ),
    (
        [5.376332911e-01, 1.963426707e-01, 8.200000000e-01],
        [4.248156771e-02, 6.345129758e-02, 1.001342237e-01],
    ),
    (
        [-3.153630447e-01, 1.301773792e-01, 9.400000000e-01],
        [1.661102846e-02, 3.222924843e-02, 6.430626661e-02],
    ),
    (
        [6.623727679e-01, 5.579088926e-01, 5.000000000e-01],
        [2.027467773e+04, 1.594983789e+04, 1.061835352e+04],
    ),
    (
        [6.506919482e-01, 5.480702738e-01, 5.255653752e-01],
        [2.225639969e-01, 2.409359515e-01, 2.434204072e-01],
    ),
];

/// `t2_a015_e1p7`: Mitsuba's sun_direction [-4.159636796e-01, -9.088972211e-01, 2.966624498e-02].
const T2_A015_E1P7: &[([f32; 3], [f32; 3])] = &[
    (
        [9.901515036e-01, 0.000000000e+00, -1.400000000e-01],
        [0.000000000e+00, 0.000000000e+00, 0.000000000e+00],
    ),
    (
        [-7.372213695e-01, 6.753552046e-01, -2.000000000e-02],
        [0.000000000e+00, 0.000000000e+00, 0.000000000e+00],
    ),
    (
        [8.698743884e-02, -9.911776760e-01, 1.000000000e-01],
        [8.426819742e-02, 6.415022910e-02, 2.842920087e-02],
    ),
    (
        [5.935321000e-01, 7.741573783e-01, 2.200000000e-01],
        [4.312817752e-02, 3.918254003e-02, 2.558548748e-02],
    ),
    (
        [-9.260496279e-01, -1.638050264e-01, 3.400000000e-01],
        [2.745044604e-02, 2.943752334e-02, 2.480258979e-02],
    ),
    (
        [7.491862152e-01, -4.765711016e-01, 4.600000000e-01],
        [1.745654084e-02, 2.085129917e-02, 1.989604719e-02],
    ),
    (
        [-2.114778032e-01, 7.866874467e-01, 5.800000000e-01],
        [1.514002774e-02, 1.785408147e-02, 1.769081689e-02],
    ),
    (
        [-3.291535848e-01, -6.337648757e-01, 7.000000000e-01],
        [1.432935614e-02, 1.678870805e-02, 1.724466309e-02],
    ),
    (
        [5.376332911e-01, 1.963426707e-01, 8.200000000e-01],
        [8.459413424e-03, 1.107611042e-02, 1.225079689e-02],
    ),
    (
        [-3.153630447e-01, 1.301773792e-01, 9.400000000e-01],
        [6.231704261e-03, 8.609866723e-03, 9.967694990e-03],
    ),
    (
        [-4.159636796e-01, -9.088972211e-01, 2.966624498e-02],
        [5.598266113e+03, 1.562462280e+03, -8.665316010e+01],
    ),
    (
        [-4.152786890e-01, -9.074004895e-01, 6.455975548e-02],
        [1.967677027e-01, 1.069628447e-01, 3.000128455e-02],
    ),
];

/// `t7p3_a08_e60_ap2`: Mitsuba's sun_direction [-4.005718529e-01, 2.992360890e-01, 8.660255075e-01].
const T7P3_A08_E60_AP2: &[([f32; 3], [f32; 3])] = &[
    (
        [9.901515036e-01, 0.000000000e+00, -1.400000000e-01],
        [0.000000000e+00, 0.000000000e+00, 0.000000000e+00],
    ),
    (
        [-7.372213695e-01, 6.753552046e-01, -2.000000000e-02],
        [0.000000000e+00, 0.000000000e+00, 0.000000000e+00],
    ),
    (
        [8.698743884e-02, -9.911776760e-01, 1.000000000e-01],
        [6.886845231e-01, 8.217777610e-01, 9.809620380e-01],
    ),
    (
        [5.935321000e-01, 7.741573783e-01, 2.200000000e-01],
        [5.175895691e-01, 6.650375724e-01, 8.898061514e-01],
    ),
    (
        [-9.260496279e-01, -1.638050264e-01, 3.400000000e-01],
        [5.412366986e-01, 6.843437552e-01, 9.108225703e-01],
    ),
    (
        [7.491862152e-01, -4.765711016e-01, 4.600000000e-01],
        [2.717361450e-01, 4.009998739e-01, 6.152608395e-01],
    ),
    (
        [-2.114778032e-01, 7.866874467e-01, 5.800000000e-01],
        [5.741069317e-01, 6.945878267e-01, 8.666118383e-01],
    ),
    (
        [-3.291535848e-01, -6.337648757e-01, 7.000000000e-01],
        [2.377112359e-01, 3.428794444e-01, 5.355677605e-01],
    ),
    (
        [5.376332911e-01, 1.963426707e-01, 8.200000000e-01],
        [1.961642951e-01, 2.905827463e-01, 4.696778357e-01],
    ),
    (
        [-3.153630447e-01, 1.301773792e-01, 9.400000000e-01],
        [1.188967347e+00, 1.253775120e+00, 1.283741355e+00],
    ),
    (
        [-4.005718529e-01, 2.992360890e-01, 8.660255075e-01],
        [6.835834351e+02, 5.645053711e+02, 4.383653259e+02],
    ),
    (
        [-3.887312500e-01, 2.903908951e-01, 8.743918706e-01],
        [6.835264893e+02, 5.644316406e+02, 4.383369751e+02],
    ),
];

/// `t10_rgb_e85`: Mitsuba's sun_direction [4.709044844e-02, 7.333903015e-02, 9.961947203e-01].
const T10_RGB_E85: &[([f32; 3], [f32; 3])] = &[
    (
        [9.901515036e-01, 0.000000000e+00, -1.400000000e-01],
        [0.000000000e+00, 0.000000000e+00, 0.000000000e+00],
    ),
    (
        [-7.372213695e-01, 6.753552046e-01, -2.000000000e-02],
        [0.000000000e+00, 0.000000000e+00, 0.000000000e+00],
    ),
    (
        [8.698743884e-02, -9.911776760e-01, 1.000000000e-01],
        [1.208940744e-01, 2.035254836e-01, 2.873257995e-01],
    ),
    (
        [5.935321000e-01, 7.741573783e-01, 2.200000000e-01],
        [1.279806048e-01, 2.038575709e-01, 2.778338790e-01],
    ),
    (
        [-9.260496279e-01, -1.638050264e-01, 3.400000000e-01],
        [1.038054973e-01, 1.613171399e-01, 2.321240455e-01],
    ),
    (
        [7.491862152e-01, -4.765711016e-01, 4.600000000e-01],
        [1.071686670e-01, 1.620902717e-01, 2.247324884e-01],
    ),
    (
        [-2.114778032e-01, 7.866874467e-01, 5.800000000e-01],
        [1.293711662e-01, 1.840675026e-01, 2.352870405e-01],
    ),
    (
        [-3.291535848e-01, -6.337648757e-01, 7.000000000e-01],
        [1.141762659e-01, 1.604913771e-01, 2.115736455e-01],
    ),
    (
        [5.376332911e-01, 1.963426707e-01, 8.200000000e-01],
        [2.690527737e-01, 3.118539751e-01, 3.219422400e-01],
    ),
    (
        [-3.153630447e-01, 1.301773792e-01, 9.400000000e-01],
        [4.455986917e-01, 4.636663795e-01, 4.416381717e-01],
    ),
    (
        [4.709044844e-02, 7.333903015e-02, 9.961947203e-01],
        [1.494821582e+04, 1.213613184e+04, 9.813706055e+03],
    ),
    (
        [4.550367467e-02, 7.086777636e-02, 9.964472760e-01],
        [1.494821582e+04, 1.213612891e+04, 9.813704102e+03],
    ),
];

/// `t1_e8`: Mitsuba's sun_direction [-9.803580642e-01, 1.397466511e-01, 1.391731203e-01].
const T1_E8: &[([f32; 3], [f32; 3])] = &[
    (
        [9.901515036e-01, 0.000000000e+00, -1.400000000e-01],
        [0.000000000e+00, 0.000000000e+00, 0.000000000e+00],
    ),
    (
        [-7.372213695e-01, 6.753552046e-01, -2.000000000e-02],
        [0.000000000e+00, 0.000000000e+00, 0.000000000e+00],
    ),
    (
        [8.698743884e-02, -9.911776760e-01, 1.000000000e-01],
        [6.286440790e-02, 7.832122594e-02, 6.517183781e-02],
    ),
    (
        [5.935321000e-01, 7.741573783e-01, 2.200000000e-01],
        [4.624822736e-02, 6.449231505e-02, 7.038821280e-02],
    ),
    (
        [-9.260496279e-01, -1.638050264e-01, 3.400000000e-01],
        [4.580230266e-02, 6.732668728e-02, 8.054485917e-02],
    ),
    (
        [7.491862152e-01, -4.765711016e-01, 4.600000000e-01],
        [2.907057852e-02, 4.460820183e-02, 5.865998566e-02],
    ),
    (
        [-2.114778032e-01, 7.866874467e-01, 5.800000000e-01],
        [1.847591251e-02, 3.037410788e-02, 4.562982544e-02],
    ),
    (
        [-3.291535848e-01, -6.337648757e-01, 7.000000000e-01],
        [1.391384192e-02, 2.400177531e-02, 3.804774210e-02],
    ),
    (
        [5.376332911e-01, 1.963426707e-01, 8.200000000e-01],
        [1.088791713e-02, 1.968383230e-02, 3.188022599e-02],
    ),
    (
        [-3.153630447e-01, 1.301773792e-01, 9.400000000e-01],
        [8.469165303e-03, 1.647500135e-02, 2.736592852e-02],
    ),
    (
        [-9.803580642e-01, 1.397466511e-01, 1.391731203e-01],
        [1.548039355e+04, 8.760144531e+03, 2.433082031e+03],
    ),
    (
        [-9.750259255e-01, 1.389865731e-01, 1.732257978e-01],
        [8.278316259e-02, 1.098945886e-01, 1.065632924e-01],
    ),
];

/// `bathroom`: Mitsuba's sun_direction [-9.995623827e-01, 2.922090888e-02, -4.608001560e-03].
const BATHROOM: &[([f32; 3], [f32; 3])] = &[
    (
        [0.000000000e+00, -1.400000000e-01, 9.901515036e-01],
        [0.000000000e+00, 0.000000000e+00, 0.000000000e+00],
    ),
    (
        [-6.753552046e-01, -2.000000000e-02, -7.372213695e-01],
        [0.000000000e+00, 0.000000000e+00, 0.000000000e+00],
    ),
    (
        [9.911776760e-01, 1.000000000e-01, 8.698743884e-02],
        [4.712543488e-01, 3.585105538e-01, 1.637281626e-01],
    ),
    (
        [-7.741573783e-01, 2.200000000e-01, 5.935321000e-01],
        [4.173876941e-01, 3.534127474e-01, 2.245510221e-01],
    ),
    (
        [1.638050264e-01, 3.400000000e-01, -9.260496279e-01],
        [1.820214391e-01, 1.972655952e-01, 1.664810479e-01],
    ),
    (
        [4.765711016e-01, 4.600000000e-01, 7.491862152e-01],
        [1.500018835e-01, 1.686773002e-01, 1.558632255e-01],
    ),
    (
        [-7.866874467e-01, 5.800000000e-01, -2.114778032e-01],
        [1.794485301e-01, 1.817158312e-01, 1.648174524e-01],
    ),
    (
        [6.337648757e-01, 7.000000000e-01, -3.291535848e-01],
        [9.472503513e-02, 1.150458604e-01, 1.198356077e-01],
    ),
    (
        [-1.963426707e-01, 8.200000000e-01, 5.376332911e-01],
        [6.838532537e-02, 8.947894722e-02, 9.970814735e-02],
    ),
    (
        [-1.301773792e-01, 9.400000000e-01, -3.153630447e-01],
        [4.985293746e-02, 6.911087781e-02, 8.046682179e-02],
    ),
    (
        [-9.995623827e-01, 2.922090888e-02, -4.608001560e-03],
        [3.055210352e+04, 8.253376953e+03, -4.649154663e+02],
    ),
    (
        [-9.979318389e-01, 6.411614803e-02, -4.600484722e-03],
        [2.328935146e+00, 1.071288466e+00, 2.216390520e-01],
    ),
];

fn sun(elev_deg: f32, az: f32) -> Vec3 {
    let e = elev_deg.to_radians();
    Vec3::new(e.cos() * az.cos(), e.cos() * az.sin(), e.sin())
}

/// Local Z-up to the bathroom's world (Mitsuba 3 frame onto Mitsuba 0.6's Y-up one).
fn bathroom_to_world() -> Mat3 {
    Mat3::from_cols(Vec3::new(0.0, 0.0, 1.0), Vec3::new(-1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0))
}

fn bathroom_time() -> SolarTime {
    SolarTime { year: 2019, month: 9, day: 20, hour: 17.0, minute: 30.0, second: 0.0, ..Default::default() }
}

fn check(name: &str, light: &SunSkyLight, rows: &[([f32; 3], [f32; 3])]) {
    let mut worst = 0.0f32;
    for (d, expected) in rows {
        let d = Vec3::from_array(*d);
        let expected = Color::from_array(*expected);
        let got = light.le(d);
        let tol = 5e-4 * expected.abs().max_element() + 1e-6;
        assert!(
            (got - expected).abs().max_element() <= tol,
            "{name}: direction {d}: Parallax {got}, Mitsuba {expected}"
        );
        worst = worst.max((got - expected).abs().max_element() / expected.abs().max_element().max(1e-6));
    }
    eprintln!("{name}: largest difference from Mitsuba {worst:.2e} of the largest channel");
}

#[test]
fn radiance_matches_mitsuba() {
    let p = SunSkyParams::default();
    let at = |s: Vec3| SunSkyParams { sun_local: s, ..p };
    check("t3_a03_e30", &SunSkyLight::new(&at(sun(30.0, 0.7))), T3_A03_E30);
    check(
        "t2_a015_e1p7",
        &SunSkyLight::new(&SunSkyParams { turbidity: 2.0, albedo: Color::splat(0.15), ..at(sun(1.7, -2.0)) }),
        T2_A015_E1P7,
    );
    check(
        "t7p3_a08_e60_ap2",
        &SunSkyLight::new(&SunSkyParams {
            turbidity: 7.3,
            albedo: Color::splat(0.8),
            sun_aperture_degrees: 2.0,
            sun_scale: 0.5,
            sky_scale: 3.0,
            ..at(sun(60.0, 2.5))
        }),
        T7P3_A08_E60_AP2,
    );
    check(
        "t10_rgb_e85",
        &SunSkyLight::new(&SunSkyParams {
            turbidity: 10.0,
            albedo: Color::new(0.1, 0.5, 0.9),
            ..at(sun(85.0, 1.0))
        }),
        T10_RGB_E85,
    );
    check(
        "t1_e8",
        &SunSkyLight::new(&SunSkyParams { turbidity: 1.0, albedo: Color::ZERO, ..at(sun(8.0, 3.0)) }),
        T1_E8,
    );
}

#[test]
fn bathroom_sky_matches_mitsuba() {
    let light = SunSkyLight::new(&SunSkyParams {
        albedo: Color::splat(0.15),
        sun_scale: 8.0,
        sky_scale: 8.0,
        sun_local: solar_direction(&bathroom_time()),
        to_world: bathroom_to_world(),
        ..Default::default()
    });
    let mitsuba_sun = Vec3::new(-9.995623827e-01, 2.922090888e-02, -4.608001560e-03);
    let angle = light.sun_direction().dot(mitsuba_sun).min(1.0).acos().to_degrees();
    assert!(angle < 0.01, "sun {} vs Mitsuba's {mitsuba_sun}: {angle}°", light.sun_direction());
    check("bathroom", &light, BATHROOM);
}

#[test]
fn solar_position_matches_mitsuba() {
    let d = SolarTime::default();
    let cases = [
        (d, [5.138544738e-02, 6.917479634e-01, 7.203084826e-01]),
        (SolarTime { hour: 9.25, ..d }, [1.182899028e-01, -5.682294369e-01, 8.143235445e-01]),
        (
            SolarTime {
                latitude: -33.9,
                longitude: 18.4,
                timezone: 2.0,
                month: 12,
                day: 21,
                hour: 12.0,
                ..d
            },
            [-1.720363945e-01, -1.767953038e-01, 9.690959454e-01],
        ),
        (
            SolarTime {
                latitude: 64.1,
                longitude: -21.9,
                timezone: 0.0,
                year: 2024,
                month: 3,
                day: 1,
                hour: 10.0,
                minute: 42.0,
                second: 7.0,
            },
            [6.926898360e-01, -6.943001151e-01, 1.952641010e-01],
        ),
    ];
    for (t, expected) in cases {
        let got = solar_direction(&t);
        let angle = got.dot(Vec3::from_array(expected)).min(1.0).acos().to_degrees();
        assert!(angle < 0.01, "{t:?}: {got} vs Mitsuba {expected:?} ({angle}°)");
    }
}

/// χ² of `LightSet::sample` against `pdf_environment` on cells of equal solid angle in the
/// light's own frame (so its horizon is a cell boundary); `to_world` is the light's.
fn chi2_of(light: SunSkyLight, to_world: Mat3, label: &str) {
    let lights = LightSet::new(vec![Light::SunSky(light)], &Geometry::default());
    let (cb, pb) = (24usize, 48usize);
    let cell = |v: Vec3| {
        let c = (((v.z + 1.0) * 0.5 * cb as f32) as usize).min(cb - 1);
        let mut phi = v.y.atan2(v.x);
        if phi < 0.0 {
            phi += std::f32::consts::TAU;
        }
        c * pb + ((phi / std::f32::consts::TAU * pb as f32) as usize).min(pb - 1)
    };
    let n = 200_000;
    let mut observed = vec![0.0; cb * pb];
    for k in 0..n {
        let mut s = Sampler::for_domain(0x5c, k, 3);
        let u = s.next_1d();
        if let Some(ls) = lights.sample(&Geometry::default(), Vec3::ZERO, u, s.next_2d()) {
            observed[cell(to_world.transpose() * ls.wi)] += 1.0;
        }
    }
    let sub = 48;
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
                lights.pdf_environment(0, to_world * v) as f64 * d_cos * d_phi * n as f64;
        }
    }
    let r = chi_square(&observed, &expected);
    eprintln!(
        "sunsky {label}: χ² = {:.1} on {} dof, p = {:.3}",
        r.statistic, r.degrees_of_freedom, r.p_value
    );
    assert!(
        r.p_value > 1e-3,
        "{label}: χ² = {:.1} on {} dof, p = {:.2e}",
        r.statistic,
        r.degrees_of_freedom,
        r.p_value
    );
}

#[test]
fn sunsky_sampling_matches_its_pdf() {
    // A sun widened to 20° so the cells resolve its cone; rotated frame; mid and low sun.
    let rot = Mat3::from_rotation_x(0.4) * Mat3::from_rotation_z(1.3);
    for (elev, label) in [(35.0, "35°"), (8.0, "8°")] {
        let light = SunSkyLight::new(&SunSkyParams {
            sun_local: sun(elev, 0.5),
            sun_aperture_degrees: 20.0,
            to_world: rot,
            ..Default::default()
        });
        chi2_of(light, rot, label);
    }
}

#[test]
fn sun_samples_land_in_the_disk_in_proportion() {
    // The real 0.5358° sun: the fraction of samples inside the disk is the sun's share plus
    // the sky's (tiny) mass there, and each carries the sun's radiance.
    let light = SunSkyLight::new(&SunSkyParams {
        albedo: Color::splat(0.15),
        sun_local: solar_direction(&bathroom_time()),
        to_world: bathroom_to_world(),
        ..Default::default()
    });
    let sun_dir = light.sun_direction();
    let cos_sun = (0.5358f32 * 0.5).to_radians().cos();
    let (n, mut inside, mut mass) = (20_000, 0, 0.0f64);
    for k in 0..n {
        let mut s = Sampler::for_domain(0x5d, k, 3);
        let Some(ls) = light.sample(s.next_2d()) else { continue };
        if ls.wi.dot(sun_dir) >= cos_sun {
            inside += 1;
            assert!(luminance(ls.le) > 100.0);
        }
        // ∫ L dω estimated by L / pdf: the sampling is unbiased for the total.
        mass += luminance(ls.le) as f64 / ls.pdf as f64 / n as f64;
    }
    let frac = inside as f64 / n as f64;
    assert!(frac > 0.2 && frac < 0.99, "sun fraction {frac}");
    let power = luminance(light.power(1.0)) as f64 / std::f64::consts::PI;
    assert!((mass / power - 1.0).abs() < 0.02, "∫L dω: sampled {mass}, tabulated {power}");
}
