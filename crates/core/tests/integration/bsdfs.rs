//! Every BSDF: χ² goodness-of-fit of its sampling against its own pdf (non-delta parts,
//! with the (cos θ, φ) binning of `chi2`), its delta lobes by their exact directions,
//! weights and selection frequencies, and white-furnace energy bounds on the directional
//! albedo A(wo) = E[f cos θ / pdf].

use parallax_core::bsdf::fresnel::{fresnel_conductor, fresnel_dielectric};
use parallax_core::bsdf::{
    Bsdf, Coating, Conductor, Dielectric, Microfacet, MicrofacetKind, Plastic, RoughCoating, RoughConductor,
    RoughDielectric, RoughPlastic, ThinDielectric,
};
use parallax_core::sampling::Sampler;
use parallax_core::{Color, Vec3};
use parallax_testkit::{chi_square, sidak_alpha};
use std::sync::Arc;

use crate::chi2::{cell_of, expected_counts, COS_BINS, PHI_BINS};

const SAMPLES: usize = 200_000;
/// χ² tests in this file (for the Šidák correction).
const TESTS: usize = 24;

/// Copper's RGB complex IOR in Mitsuba 3.
const CU_ETA: Vec3 = Vec3::new(0.201005, 0.92375, 1.10222);
const CU_K: Vec3 = Vec3::new(3.91326, 2.45305, 2.14209);

fn wos() -> [Vec3; 3] {
    [
        Vec3::new(0.3, -0.2, 0.9).normalize(),
        Vec3::new(-0.8, 0.3, 0.35).normalize(),
        Vec3::new(0.1, 0.95, 0.12).normalize(),
    ]
}

fn sampler(i: usize) -> Sampler {
    Sampler::for_domain(0xb5df, i as u64, 3)
}

/// χ² of the non-delta samples of `bsdf` from `wo` against its pdf.
fn chi2_bsdf(name: &str, bsdf: &Bsdf, wo: Vec3, sub: usize) {
    let mut observed = vec![0.0; COS_BINS * PHI_BINS];
    for i in 0..SAMPLES {
        let mut s = sampler(i);
        let u1 = s.next_1d();
        if let Some(b) = bsdf.sample(wo, u1, s.next_2d()) {
            if !b.is_delta {
                observed[cell_of(b.wi)] += 1.0;
            }
        }
    }
    let mut expected = expected_counts(|w| bsdf.pdf(wo, w) as f64, SAMPLES, sub);
    // A lobe that ends sharply (refraction about near-horizontal microfacets) can leave a
    // sliver of support in a cell that the midpoint quadrature misses. Tolerate a few such
    // samples (at most 1 in 10 000) by making those cells neutral; more is a real error.
    let mut stray = 0.0;
    for (o, e) in observed.iter().zip(expected.iter_mut()) {
        if *e == 0.0 && *o > 0.0 {
            stray += *o;
            *e = *o;
        }
    }
    assert!(stray <= 1e-4 * SAMPLES as f64, "{name} wo={wo}: {stray} samples where the pdf is zero");
    let r = chi_square(&observed, &expected);
    if std::env::var("CHI2_DEBUG").is_ok() {
        let mut v: Vec<(f64, usize)> = observed
            .iter()
            .zip(&expected)
            .enumerate()
            .filter(|(_, (_, e))| **e > 0.0)
            .map(|(c, (o, e))| ((o - e) * (o - e) / e, c))
            .collect();
        v.sort_by(|a, b| b.0.total_cmp(&a.0));
        for (x, c) in v.iter().take(8) {
            eprintln!(
                "{name}: cell row {} phi {}: obs {} exp {:.1} χ² {x:.1}",
                c / PHI_BINS,
                c % PHI_BINS,
                observed[*c],
                expected[*c]
            );
        }
    }
    let alpha = sidak_alpha(0.01, TESTS);
    assert!(
        r.p_value > alpha,
        "{name} wo={wo}: χ² = {:.1}, {} dof, p = {:.2e} < {alpha:.2e}",
        r.statistic,
        r.degrees_of_freedom,
        r.p_value
    );
}

/// Directional albedo by the BSDF's own sampling; checks every non-delta sample's f and pdf
/// against eval/pdf. `undo_eta2` removes the radiance scaling of refraction (so lossless
/// interfaces integrate to 1). Returns (A, fraction of delta samples).
fn albedo(bsdf: &Bsdf, wo: Vec3, eta: f32, undo_eta2: bool) -> (Color, f64) {
    let n = 50_000;
    let mut sum = Color::ZERO;
    let mut deltas = 0usize;
    for i in 0..n {
        let mut s = sampler(i + 7_000_000);
        let u1 = s.next_1d();
        let Some(b) = bsdf.sample(wo, u1, s.next_2d()) else { continue };
        assert!(b.pdf > 0.0 && b.f.is_finite() && b.wi.is_finite(), "{b:?}");
        assert!((b.wi.length() - 1.0).abs() < 1e-3, "{b:?}");
        if b.is_delta {
            deltas += 1;
        } else {
            let f = bsdf.eval(wo, b.wi);
            let p = bsdf.pdf(wo, b.wi);
            assert!((f - b.f).abs().max_element() <= 1e-4 * f.max_element().max(1.0), "{f} vs {:?}", b);
            assert!((p - b.pdf).abs() <= 1e-3 * p.max(1.0), "{p} vs {:?}", b);
        }
        let mut w = b.f * (b.wi.z.abs() / b.pdf);
        if undo_eta2 && wo.z * b.wi.z < 0.0 {
            w *= if wo.z > 0.0 { eta * eta } else { 1.0 / (eta * eta) };
        }
        sum += w;
    }
    (sum / n as f32, deltas as f64 / n as f64)
}

fn assert_range(name: &str, a: Color, lo: f32, hi: f32) {
    assert!(a.min_element() >= lo && a.max_element() <= hi, "{name}: albedo {a} outside [{lo}, {hi}]");
}

fn microfacets() -> Vec<Microfacet> {
    vec![
        Microfacet::new(MicrofacetKind::Ggx, 0.3, 0.3, true),
        Microfacet::new(MicrofacetKind::Beckmann, 0.3, 0.3, true),
        Microfacet::new(MicrofacetKind::Ggx, 0.2, 0.5, true),
        Microfacet::new(MicrofacetKind::Beckmann, 0.4, 0.25, false),
    ]
}

#[test]
fn rough_conductor_sampling_and_energy() {
    for (k, d) in microfacets().into_iter().enumerate() {
        // eta = 0, k = 1 is Mitsuba's "none": F = 1, so only shadowing loses energy.
        let mirror = Bsdf::RoughConductor(RoughConductor {
            distribution: d,
            specular_reflectance: Color::ONE,
            eta: Vec3::ZERO,
            k: Vec3::ONE,
        });
        let wo = wos()[k % 3];
        chi2_bsdf(&format!("roughconductor {d:?}"), &mirror, wo, 8);
        let (a, _) = albedo(&mirror, Vec3::new(0.2, 0.1, 0.97).normalize(), 1.0, false);
        // Single scattering loses energy: 12.5% for GGX α = 0.3 at this angle (Mitsuba 3
        // integrates its eval to 0.87494 there; we get the same).
        assert_range("roughconductor none", a, 0.75, 1.005);
        let copper = Bsdf::RoughConductor(RoughConductor {
            distribution: d,
            specular_reflectance: Color::ONE,
            eta: CU_ETA,
            k: CU_K,
        });
        let (a, _) = albedo(&copper, wos()[1], 1.0, false);
        assert_range("roughconductor Cu", a, 0.3, 1.0);
        // Seen from the back: black (one-sided).
        assert!(mirror.sample(-wo, 0.5, parallax_core::Vec2::splat(0.5)).is_none());
    }
}

#[test]
fn rough_dielectric_sampling_and_energy() {
    for (k, d) in microfacets().into_iter().enumerate() {
        for eta in [1.5f32, 1.0 / 1.33] {
            let b = Bsdf::RoughDielectric(RoughDielectric {
                distribution: d,
                eta,
                specular_reflectance: Color::ONE,
                specular_transmittance: Color::ONE,
            });
            // Not the grazing wos()[2]: refraction there peaks sharply at the horizon,
            // beyond what the midpoint quadrature of the expected counts resolves.
            let wo = wos()[k % 2];
            // From outside and from inside.
            let wo = if eta < 1.0 { -wo } else { wo };
            if k < 3 {
                // The refraction lobe ends sharply where microfacets turn horizontal: a
                // finer quadrature keeps cells at its edge from getting a zero expectation.
                chi2_bsdf(&format!("roughdielectric {d:?} eta {eta}"), &b, wo, 24);
            }
            let (a, _) = albedo(&b, Vec3::new(0.2, 0.1, 0.97).normalize() * wo.z.signum(), eta, true);
            assert_range(&format!("roughdielectric {d:?} eta {eta}"), a, 0.9, 1.01);
        }
    }
}

#[test]
fn smooth_conductor_is_an_exact_mirror() {
    for wo in wos() {
        let b = Bsdf::Conductor(Conductor {
            specular_reflectance: Color::new(1.0, 0.5, 0.25),
            eta: CU_ETA,
            k: CU_K,
        });
        let s = b.sample(wo, 0.3, parallax_core::Vec2::new(0.2, 0.7)).unwrap();
        assert!(s.is_delta && (s.wi - Vec3::new(-wo.x, -wo.y, wo.z)).length() < 1e-6);
        let w = s.f * s.wi.z / s.pdf;
        let want = fresnel_conductor(wo.z, CU_ETA, CU_K) * Color::new(1.0, 0.5, 0.25);
        assert!((w - want).abs().max_element() < 1e-5, "{w} vs {want}");
        assert_eq!(b.eval(wo, s.wi), Color::ZERO);
        assert_eq!(b.pdf(wo, s.wi), 0.0);
        let none =
            Bsdf::Conductor(Conductor { specular_reflectance: Color::ONE, eta: Vec3::ZERO, k: Vec3::ONE });
        let (a, deltas) = albedo(&none, wo, 1.0, false);
        assert!((a - Color::ONE).abs().max_element() < 1e-5 && deltas == 1.0, "{a}");
    }
}

#[test]
fn smooth_dielectric_delta_lobes() {
    for eta in [1.5f32, 1.33] {
        let b = Bsdf::Dielectric(Dielectric {
            eta,
            specular_reflectance: Color::ONE,
            specular_transmittance: Color::ONE,
        });
        for wo in wos().into_iter().chain(wos().map(|w| -w)) {
            let fr = fresnel_dielectric(wo.z, eta);
            let (mut reflected, n) = (0usize, 20_000);
            for i in 0..n {
                let mut s = sampler(i);
                let u1 = s.next_1d();
                let bs = b.sample(wo, u1, s.next_2d()).unwrap();
                assert!(bs.is_delta);
                let w = bs.f * bs.wi.z.abs() / bs.pdf;
                if bs.wi.z * wo.z > 0.0 {
                    reflected += 1;
                    assert!((bs.wi - Vec3::new(-wo.x, -wo.y, wo.z)).length() < 1e-5);
                    assert!((w - Color::ONE).abs().max_element() < 1e-5);
                } else {
                    // Snell: η_o sin θo = η_i sin θi; radiance scaled by eta_ti².
                    let (n_o, n_i) = if wo.z > 0.0 { (1.0, eta) } else { (eta, 1.0) };
                    let sin_o = (1.0 - wo.z * wo.z).sqrt();
                    let sin_i = (1.0 - bs.wi.z * bs.wi.z).sqrt();
                    assert!((n_o * sin_o - n_i * sin_i).abs() < 1e-4, "{wo} {bs:?}");
                    assert!(bs.wi.x * wo.x <= 0.0 && bs.wi.y * wo.y <= 0.0);
                    let want = (fr.eta_ti * fr.eta_ti) as f32;
                    assert!((w - Color::splat(want)).abs().max_element() < 1e-4, "{w} vs {want}");
                }
            }
            // Reflection chosen with probability F (binomial, 5σ).
            let p = reflected as f64 / n as f64;
            let sigma = (fr.r as f64 * (1.0 - fr.r as f64) / n as f64).sqrt().max(1e-9);
            assert!((p - fr.r as f64).abs() < 5.0 * sigma + 1e-9, "eta {eta} wo {wo}: {p} vs F = {}", fr.r);
            let (a, _) = albedo(&b, wo, eta, true);
            assert!((a - Color::ONE).abs().max_element() < 1e-4, "{a}");
        }
    }
}

#[test]
fn thin_dielectric_delta_lobes() {
    let b = Bsdf::ThinDielectric(ThinDielectric {
        eta: 1.5,
        specular_reflectance: Color::ONE,
        specular_transmittance: Color::ONE,
    });
    for wo in wos().into_iter().chain(wos().map(|w| -w)) {
        let r = fresnel_dielectric(wo.z.abs(), 1.5).r;
        let r = 2.0 * r / (1.0 + r);
        let n = 20_000;
        let mut reflected = 0;
        for i in 0..n {
            let mut s = sampler(i);
            let u1 = s.next_1d();
            let bs = b.sample(wo, u1, s.next_2d()).unwrap();
            let w = bs.f * bs.wi.z.abs() / bs.pdf;
            assert!(bs.is_delta && (w - Color::ONE).abs().max_element() < 1e-5);
            if bs.wi.z * wo.z > 0.0 {
                reflected += 1;
                assert!((bs.wi - Vec3::new(-wo.x, -wo.y, wo.z)).length() < 1e-6);
            } else {
                assert!((bs.wi + wo).length() < 1e-6);
            }
        }
        let p = reflected as f64 / n as f64;
        let sigma = (r as f64 * (1.0 - r as f64) / n as f64).sqrt();
        assert!((p - r as f64).abs() < 5.0 * sigma, "{p} vs {r}");
    }
}

#[test]
fn plastic_sampling_delta_lobe_and_energy() {
    for (eta, nonlinear) in [(1.5f32, false), (1.9, true)] {
        let kd = Color::new(0.94, 0.27, 0.36);
        let coating = Coating::smooth(eta, nonlinear, (kd.x + kd.y + kd.z) / 3.0, 1.0);
        let b = Bsdf::Plastic(Plastic { diffuse_reflectance: kd, specular_reflectance: Color::ONE, coating });
        for wo in wos() {
            chi2_bsdf("plastic", &b, wo, 8);
            let f_o = fresnel_dielectric(wo.z, eta).r;
            let (mut specular, n) = (0usize, 20_000);
            for i in 0..n {
                let mut s = sampler(i);
                let u1 = s.next_1d();
                let bs = b.sample(wo, u1, s.next_2d()).unwrap();
                if bs.is_delta {
                    specular += 1;
                    assert!((bs.wi - Vec3::new(-wo.x, -wo.y, wo.z)).length() < 1e-6);
                    let w = bs.f * bs.wi.z / bs.pdf;
                    assert!((w * bs.pdf - Color::splat(f_o)).abs().max_element() < 1e-5);
                }
            }
            let w = coating.specular_sampling_weight;
            let ps = f_o * w / (f_o * w + (1.0 - f_o) * (1.0 - w));
            let p = specular as f64 / n as f64;
            assert!((p - ps as f64).abs() < 5.0 * (ps as f64 * (1.0 - ps as f64) / n as f64).sqrt() + 1e-9);
        }
        // White base: the linear model is (nearly) lossless.
        let white = Bsdf::Plastic(Plastic {
            diffuse_reflectance: Color::ONE,
            specular_reflectance: Color::ONE,
            coating: Coating::smooth(eta, false, 1.0, 1.0),
        });
        for wo in wos() {
            let (a, _) = albedo(&white, wo, eta, false);
            assert_range("plastic white", a, 0.95, 1.02);
        }
    }
}

fn rough_plastic_case(kind: MicrofacetKind, alpha: f32, eta: f32) {
    let kd = Color::new(0.94, 0.27, 0.36);
    let coating = Arc::new(RoughCoating::new(kind, alpha, true, eta, true, (kd.x + kd.y + kd.z) / 3.0, 1.0));
    let b = Bsdf::RoughPlastic(RoughPlastic {
        diffuse_reflectance: kd,
        specular_reflectance: Color::ONE,
        coating: coating.clone(),
    });
    for wo in wos() {
        chi2_bsdf(&format!("roughplastic {kind:?}"), &b, wo, 8);
    }
    // The same tables, white and linear.
    let mut white_coating = (*coating).clone();
    white_coating.coating.nonlinear = false;
    white_coating.coating.specular_sampling_weight = 0.5;
    let white = Bsdf::RoughPlastic(RoughPlastic {
        diffuse_reflectance: Color::ONE,
        specular_reflectance: Color::ONE,
        coating: Arc::new(white_coating),
    });
    for wo in wos() {
        let (a, _) = albedo(&white, wo, eta, false);
        // Mitsuba's model is far from lossless: 0.69 for GGX α = 0.3 at wos()[0].
        assert_range(&format!("roughplastic white {kind:?}"), a, 0.55, 1.02);
    }
}

#[test]
fn rough_plastic_ggx_sampling_and_energy() {
    rough_plastic_case(MicrofacetKind::Ggx, 0.3, 1.5);
}

#[test]
fn rough_plastic_beckmann_sampling_and_energy() {
    rough_plastic_case(MicrofacetKind::Beckmann, 0.25, 1.9);
}

/// Directional albedos that Mitsuba 3.9.1 (`scalar_rgb`) gives by integrating its own
/// `eval` over the hemisphere (`tools/mitsuba/bsdf_albedo.py`): our BSDFs must agree.
#[test]
fn albedos_match_mitsuba() {
    let ggx = Microfacet::new(MicrofacetKind::Ggx, 0.3, 0.3, true);
    let mirror = Bsdf::RoughConductor(RoughConductor {
        distribution: ggx,
        specular_reflectance: Color::ONE,
        eta: Vec3::ZERO,
        k: Vec3::ONE,
    });
    let (a, _) = albedo(&mirror, Vec3::new(0.2, 0.1, 0.97).normalize(), 1.0, false);
    assert!((a.x - 0.874944).abs() < 0.006, "roughconductor: {a}");
    let coating = Arc::new(RoughCoating::new(MicrofacetKind::Ggx, 0.3, true, 1.5, false, 1.0, 1.0));
    let white = Bsdf::RoughPlastic(RoughPlastic {
        diffuse_reflectance: Color::ONE,
        specular_reflectance: Color::ONE,
        coating,
    });
    for (wo, want) in wos().into_iter().zip([0.689846f32, 0.660823, 0.631520]) {
        let (a, _) = albedo(&white, wo, 1.5, false);
        assert!((a.x - want).abs() < 0.006, "roughplastic at {wo}: {a} vs Mitsuba {want}");
    }
}

/// Values of Mitsuba 3.9.1's `roughplastic` (`scalar_rgb`; eval includes the cosine) for the
/// veach-mis plates' parameters, from `tools/mitsuba/bsdf_eval.py`.
#[test]
fn rough_plastic_eval_matches_mitsuba() {
    let kd = Color::new(0.07, 0.09, 0.13);
    let coating = Arc::new(RoughCoating::new(
        MicrofacetKind::Beckmann,
        0.1,
        true,
        2.0,
        false,
        (kd.x + kd.y + kd.z) / 3.0,
        1.0,
    ));
    let b = Bsdf::RoughPlastic(RoughPlastic {
        diffuse_reflectance: kd,
        specular_reflectance: Color::ONE,
        coating,
    });
    let wo = Vec3::new(0.3, -0.2, 0.9).normalize();
    for (wi, f, pdf) in [
        (Vec3::new(-0.3, 0.2, 0.9), Color::new(0.9739468, 0.9791011, 0.9894096), 4.974145),
        (Vec3::new(-0.25, 0.22, 0.9), Color::new(0.8981784, 0.9033867, 0.9138034), 4.593225),
        (Vec3::new(0.5, 0.5, 0.3), Color::new(0.0067726, 0.0087076, 0.0125777), 0.0540481),
        (Vec3::new(-0.6, 0.1, 0.5), Color::new(0.0122568, 0.0157000, 0.0225862), 0.0888871),
    ] {
        let wi = wi.normalize();
        let ours = b.eval(wo, wi) * wi.z;
        assert!(((ours - f) / f).abs().max_element() < 2e-3, "{wi}: {ours} vs Mitsuba {f}");
        let p = b.pdf(wo, wi);
        assert!(((p - pdf) / pdf).abs() < 2e-3, "{wi}: pdf {p} vs Mitsuba {pdf}");
    }
}
