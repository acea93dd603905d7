//! Spectra to linear sRGB, exactly as Mitsuba 3's RGB variants convert them at load time.
//!
//! Parallax renders in linear sRGB (Rec. 709 primaries), so every spectrum in a scene file is
//! converted once, here. The procedure below is Mitsuba 3.9.1's (`Properties::get_texture`
//! and `spectrum_list_to_srgb` in `src/core/{properties,spectrum}.cpp`), verified against
//! `mi.traverse` of the Cornell box in variant `scalar_rgb` (the numbers are in the tests).
//!
//! ```xml
//! <spectrum name="reflectance" value="400:0.343, 404:0.445, ..., 700:0.737"/>
//! <spectrum name="radiance"    value="400:0, 500:8, 600:15.6, 700:18.4"/>
//! <spectrum name="reflectance" value="0.5"/>           <!-- uniform -->
//! <blackbody name="radiance" temperature="3500"/>      <!-- Mitsuba 0.x tag -->
//! ```
//!
//! **`wavelength:value` lists.** Wavelengths must be strictly increasing (at least two
//! pairs). The spectrum is sampled at 1000 equally spaced wavelengths
//! `w_i = 360 + 470 · i / 999` nm (i = 0..999). Samples outside `[first, last]` given
//! wavelength contribute nothing (no extrapolation, no clamping to the end values); inside,
//! the value is linearly interpolated between the neighbouring pairs. Each sample adds
//! `xyz(w_i) · v(w_i) · W(w_i)`, where `xyz` is the CIE 1931 2° table of
//! [`crate::cie_tables`] (5 nm steps, linearly interpolated) and the weight `W` is
//! - for reflectances (and other bounded quantities): the D65 illuminant normalised so
//!   that it integrates to luminance 1 (`D65(w) / 98.99741751876255`), so a flat
//!   reflectance ρ gives ≈ (ρ, ρ, ρ) in sRGB, whose white point is D65;
//! - for emission (`radiance` of emitters): 1, i.e. the radiance spectrum is taken as
//!   absolute (equal-energy white gives a slightly purple sRGB colour).
//!
//! The sum is multiplied by `470 / 1000` (the sample spacing Mitsuba uses, note: not
//! 470/999) and by `1 / 106.7502593994140625` (Mitsuba's `MI_CIE_Y_NORMALIZATION`), then
//! converted XYZ → linear sRGB with Mitsuba's matrix ([`xyz_to_srgb`]). Finally reflectances
//! are clamped to `[0, 1]` and emission to `≥ 0` (Mitsuba logs "clamping out-of-gamut
//! color"; we add a warning).
//!
//! **Uniform spectra** (a single value v): a reflectance is `(v, v, v)`; an emitter's
//! radiance is `v · xyz_to_srgb(1, 1, 1) = v · (1.204794, 0.948291, 0.908916)` (Mitsuba does
//! this on purpose so that RGB variants match its spectral ones). `<float>` and `<rgb>`
//! values are taken as they are in both roles.
//!
//! **Blackbody** (`<blackbody temperature=.. scale=..>`, Mitsuba 0.x): Planck's law in
//! W m⁻² sr⁻¹ nm⁻¹ (exact SI 2019 constants), integrated as an emission list. Mitsuba 3's RGB
//! variants cannot load this tag; the result is the RGB the shared Mitsuba references use
//! for the bathroom's 3500 K bulbs (2172.67, 1239.45, 563.58).

use glam::DVec3;

use crate::cie_tables::{
    CIE1931_XYZ, CIE_D65_NORMALIZATION, CIE_MAX, CIE_MIN, CIE_SAMPLES, CIE_Y_NORMALIZATION, D65,
};

/// How a spectrum is used, which decides the weighting and clamping.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum ColorRole {
    /// Albedos: D65-weighted, clamped to [0, 1].
    Reflectance,
    /// Emitted radiance: unweighted, clamped to ≥ 0.
    Emission,
}

/// Result of a conversion: the colour, and the unclamped colour when clamping changed it.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Converted {
    pub rgb: DVec3,
    pub clamped_from: Option<DVec3>,
}

/// Mitsuba's XYZ → linear sRGB (Rec. 709) matrix; its entries are `f32` constants there.
pub(crate) fn xyz_to_srgb(xyz: DVec3) -> DVec3 {
    const M: [[f32; 3]; 3] =
        [[3.240479, -1.53715, -0.498535], [-0.969256, 1.875991, 0.041556], [0.055648, -0.204043, 1.057311]];
    let row = |r: [f32; 3]| f64::from(r[0]) * xyz.x + f64::from(r[1]) * xyz.y + f64::from(r[2]) * xyz.z;
    DVec3::new(row(M[0]), row(M[1]), row(M[2]))
}

/// Interpolation position in the 5 nm tables, as Mitsuba computes it; `None` outside.
fn table_pos(w: f64) -> Option<(usize, f64)> {
    if !(CIE_MIN..=CIE_MAX).contains(&w) {
        return None;
    }
    let t = (w - CIE_MIN) * ((CIE_SAMPLES - 1) as f64 / (CIE_MAX - CIE_MIN));
    // t >= 0 here; the cast truncates like Mitsuba's UInt32(t).
    let i0 = (t as usize).min(CIE_SAMPLES - 2);
    Some((i0, t - i0 as f64))
}

/// CIE 1931 x̄, ȳ, z̄ at `w` nm (zero outside 360–830 nm).
pub(crate) fn cie1931_xyz(w: f64) -> DVec3 {
    let Some((i0, w1)) = table_pos(w) else {
        return DVec3::ZERO;
    };
    let w0 = 1.0 - w1;
    let a = CIE1931_XYZ[i0];
    let b = CIE1931_XYZ[i0 + 1];
    let lerp = |k: usize| w0 * f64::from(a[k]) + w1 * f64::from(b[k]);
    DVec3::new(lerp(0), lerp(1), lerp(2))
}

/// D65, normalised to unit luminance, at `w` nm (zero outside 360–830 nm).
pub(crate) fn cie_d65(w: f64) -> f64 {
    let Some((i0, w1)) = table_pos(w) else {
        return 0.0;
    };
    let v = (1.0 - w1) * f64::from(D65[i0]) + w1 * f64::from(D65[i0 + 1]);
    v * CIE_D65_NORMALIZATION
}

/// Checks a `wavelength:value` list: at least two pairs, strictly increasing, finite.
pub(crate) fn check_pairs(pairs: &[(f64, f64)]) -> Result<(), String> {
    if pairs.len() < 2 {
        return Err("a wavelength:value spectrum needs at least two pairs".into());
    }
    if pairs.iter().any(|(w, v)| !w.is_finite() || !v.is_finite()) {
        return Err("spectrum values must be finite numbers".into());
    }
    if pairs.windows(2).any(|p| p[1].0 <= p[0].0) {
        return Err("wavelengths must be given in strictly increasing order".into());
    }
    Ok(())
}

/// Integrates a sampled spectrum (any function of wavelength in nm) the way
/// `spectrum_list_to_srgb` does, over `[lo, hi]` nm; returns XYZ.
fn integrate_xyz(lo: f64, hi: f64, d65: bool, value: impl Fn(f64) -> f64) -> DVec3 {
    const STEPS: usize = 1000;
    let mut xyz = DVec3::ZERO;
    for i in 0..STEPS {
        let w = CIE_MIN + (i as f64 / (STEPS - 1) as f64) * (CIE_MAX - CIE_MIN);
        if w < lo || w > hi {
            continue;
        }
        let weight = if d65 { cie_d65(w) } else { 1.0 };
        xyz += cie1931_xyz(w) * (value(w) * weight);
    }
    xyz * ((CIE_MAX - CIE_MIN) / STEPS as f64) * CIE_Y_NORMALIZATION
}

fn clamp(rgb: DVec3, role: ColorRole) -> Converted {
    let clamped = match role {
        ColorRole::Reflectance => rgb.clamp(DVec3::ZERO, DVec3::ONE),
        ColorRole::Emission => rgb.max(DVec3::ZERO),
    };
    Converted { rgb: clamped, clamped_from: (clamped != rgb).then_some(rgb) }
}

/// A `wavelength:value` list (already checked with [`check_pairs`]) to linear sRGB.
pub(crate) fn pairs_to_srgb(pairs: &[(f64, f64)], role: ColorRole) -> Converted {
    let (Some(first), Some(last)) = (pairs.first(), pairs.last()) else {
        return Converted { rgb: DVec3::ZERO, clamped_from: None };
    };
    let value = |w: f64| {
        // Largest index with pairs[idx].0 <= w, kept within [0, len - 2].
        let idx = pairs.partition_point(|p| p.0 <= w).saturating_sub(1).min(pairs.len().saturating_sub(2));
        let (w0, v0) = pairs[idx];
        let (w1, v1) = pairs[(idx + 1).min(pairs.len() - 1)];
        if w1 == w0 {
            return v0;
        }
        ((w - w1) * v0 + (w0 - w) * v1) / (w0 - w1)
    };
    let xyz = integrate_xyz(first.0, last.0, role == ColorRole::Reflectance, value);
    clamp(xyz_to_srgb(xyz), role)
}

/// A uniform spectrum value to linear sRGB.
pub(crate) fn uniform_to_srgb(v: f64, role: ColorRole) -> DVec3 {
    match role {
        ColorRole::Reflectance => DVec3::splat(v),
        ColorRole::Emission => xyz_to_srgb(DVec3::ONE) * v,
    }
}

/// Planck's law: spectral radiance of a blackbody in W m⁻² sr⁻¹ nm⁻¹.
pub(crate) fn planck(wavelength_nm: f64, temperature_k: f64) -> f64 {
    const C: f64 = 2.997_924_58e8; // m/s
    const H: f64 = 6.626_070_15e-34; // J s
    const K: f64 = 1.380_649e-23; // J/K
    let l = wavelength_nm * 1e-9;
    let denom = (H * C / (l * K * temperature_k)).exp_m1();
    (2.0 * H * C * C) / l.powi(5) / denom * 1e-9
}

/// A blackbody emitter's radiance to linear sRGB.
pub(crate) fn blackbody_to_srgb(temperature_k: f64, scale: f64) -> DVec3 {
    let xyz = integrate_xyz(CIE_MIN, CIE_MAX, false, |w| planck(w, temperature_k));
    clamp(xyz_to_srgb(xyz), ColorRole::Emission).rgb * scale
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(list: &str) -> Vec<(f64, f64)> {
        list.split(',')
            .map(|p| {
                let (w, v) = p.trim().split_once(':').unwrap();
                (w.parse().unwrap(), v.parse().unwrap())
            })
            .collect()
    }

    fn assert_rel(got: DVec3, want: [f64; 3], tol: f64) {
        for k in 0..3 {
            let (g, w) = (got[k], want[k]);
            assert!((g - w).abs() <= tol * w.abs().max(1e-6), "component {k}: got {got:?}, want {want:?}");
        }
    }

    // The Cornell box spectra, from /work/shared/scenes/cornell-box-mitsuba3/cbox.xml.
    const WHITE: &str = "400:0.343, 404:0.445, 408:0.551, 412:0.624, 416:0.665, 420:0.687, 424:0.708, 428:0.723, 432:0.715, 436:0.71, 440:0.745, 444:0.758, 448:0.739, 452:0.767, 456:0.777, 460:0.765, 464:0.751, 468:0.745, 472:0.748, 476:0.729, 480:0.745, 484:0.757, 488:0.753, 492:0.75, 496:0.746, 500:0.747, 504:0.735, 508:0.732, 512:0.739, 516:0.734, 520:0.725, 524:0.721, 528:0.733, 532:0.725, 536:0.732, 540:0.743, 544:0.744, 548:0.748, 552:0.728, 556:0.716, 560:0.733, 564:0.726, 568:0.713, 572:0.74, 576:0.754, 580:0.764, 584:0.752, 588:0.736, 592:0.734, 596:0.741, 600:0.74, 604:0.732, 608:0.745, 612:0.755, 616:0.751, 620:0.744, 624:0.731, 628:0.733, 632:0.744, 636:0.731, 640:0.712, 644:0.708, 648:0.729, 652:0.73, 656:0.727, 660:0.707, 664:0.703, 668:0.729, 672:0.75, 676:0.76, 680:0.751, 684:0.739, 688:0.724, 692:0.73, 696:0.74, 700:0.737";
    const RED: &str = "400:0.04, 404:0.046, 408:0.048, 412:0.053, 416:0.049, 420:0.05, 424:0.053, 428:0.055, 432:0.057, 436:0.056, 440:0.059, 444:0.057, 448:0.061, 452:0.061, 456:0.06, 460:0.062, 464:0.062, 468:0.062, 472:0.061, 476:0.062, 480:0.06, 484:0.059, 488:0.057, 492:0.058, 496:0.058, 500:0.058, 504:0.056, 508:0.055, 512:0.056, 516:0.059, 520:0.057, 524:0.055, 528:0.059, 532:0.059, 536:0.058, 540:0.059, 544:0.061, 548:0.061, 552:0.063, 556:0.063, 560:0.067, 564:0.068, 568:0.072, 572:0.08, 576:0.09, 580:0.099, 584:0.124, 588:0.154, 592:0.192, 596:0.255, 600:0.287, 604:0.349, 608:0.402, 612:0.443, 616:0.487, 620:0.513, 624:0.558, 628:0.584, 632:0.62, 636:0.606, 640:0.609, 644:0.651, 648:0.612, 652:0.61, 656:0.65, 660:0.638, 664:0.627, 668:0.62, 672:0.63, 676:0.628, 680:0.642, 684:0.639, 688:0.657, 692:0.639, 696:0.635, 700:0.642";
    const GREEN: &str = "400:0.092, 404:0.096, 408:0.098, 412:0.097, 416:0.098, 420:0.095, 424:0.095, 428:0.097, 432:0.095, 436:0.094, 440:0.097, 444:0.098, 448:0.096, 452:0.101, 456:0.103, 460:0.104, 464:0.107, 468:0.109, 472:0.112, 476:0.115, 480:0.125, 484:0.14, 488:0.16, 492:0.187, 496:0.229, 500:0.285, 504:0.343, 508:0.39, 512:0.435, 516:0.464, 520:0.472, 524:0.476, 528:0.481, 532:0.462, 536:0.447, 540:0.441, 544:0.426, 548:0.406, 552:0.373, 556:0.347, 560:0.337, 564:0.314, 568:0.285, 572:0.277, 576:0.266, 580:0.25, 584:0.23, 588:0.207, 592:0.186, 596:0.171, 600:0.16, 604:0.148, 608:0.141, 612:0.136, 616:0.13, 620:0.126, 624:0.123, 628:0.121, 632:0.122, 636:0.119, 640:0.114, 644:0.115, 648:0.117, 652:0.117, 656:0.118, 660:0.12, 664:0.122, 668:0.128, 672:0.132, 676:0.139, 680:0.144, 684:0.146, 688:0.15, 692:0.152, 696:0.157, 700:0.159";
    const LIGHT_REFL: &str = "400:0.78, 500:0.78, 600:0.78, 700:0.78";
    const LIGHT_RADIANCE: &str = "400:0, 500:8, 600:15.6, 700:18.4";

    // Reference values from Mitsuba 3.9.1, variant scalar_rgb, obtained with
    //   pip install mitsuba==3.9.1 drjit==1.5.0
    //   python -c "import mitsuba as mi; mi.set_variant('scalar_rgb');
    //     p = mi.traverse(mi.load_file('shared/references/cornell-box-mitsuba3/scene-mi3.xml'));
    //     [print(k, '%.9g %.9g %.9g' % tuple(p[k])) for k in p.keys() if 'reflectance' in k or 'radiance' in k]"
    // ("box" and "white" share the WHITE spectrum).
    const MI_WHITE: [f64; 3] = [0.735013008, 0.735624611, 0.736264348];
    const MI_RED: [f64; 3] = [0.491320044, 0.0492281057, 0.0509218983];
    const MI_GREEN: [f64; 3] = [0.0682825372, 0.397760183, 0.0862908736];
    const MI_LIGHT_REFL: [f64; 3] = [0.77636677, 0.779810011, 0.77602911];
    const MI_LIGHT_RADIANCE: [f64; 3] = [20.7108364, 10.8546343, 2.77115202];

    #[test]
    fn cornell_reflectances_match_mitsuba() {
        for (list, want) in [(WHITE, MI_WHITE), (RED, MI_RED), (GREEN, MI_GREEN), (LIGHT_REFL, MI_LIGHT_REFL)]
        {
            let pairs = parse(list);
            check_pairs(&pairs).unwrap();
            let c = pairs_to_srgb(&pairs, ColorRole::Reflectance);
            assert!(c.clamped_from.is_none());
            assert_rel(c.rgb, want, 1e-5);
        }
    }

    #[test]
    fn cornell_light_radiance_matches_mitsuba() {
        let c = pairs_to_srgb(&parse(LIGHT_RADIANCE), ColorRole::Emission);
        assert_rel(c.rgb, MI_LIGHT_RADIANCE, 1e-5);
    }

    #[test]
    fn uniform_and_clamping_match_mitsuba() {
        // Mitsuba 3.9.1 scalar_rgb: <spectrum name="radiance" value="1"/> -> [1.20479, 0.948291, 0.908916]
        assert_rel(uniform_to_srgb(1.0, ColorRole::Emission), [1.204794, 0.948291, 0.908916], 1e-6);
        assert_rel(uniform_to_srgb(0.3, ColorRole::Reflectance), [0.3, 0.3, 0.3], 1e-12);
        // "400:1.5, 700:1.5" reflectance: Mitsuba warns about [1.49301, 1.49963, 1.49236] and clamps to 1.
        let c = pairs_to_srgb(&[(400.0, 1.5), (700.0, 1.5)], ColorRole::Reflectance);
        assert_eq!(c.rgb, DVec3::ONE);
        assert_rel(c.clamped_from.unwrap(), [1.49301, 1.49963, 1.49236], 1e-5);
        // "600:0, 650:1, 700:0" reflectance: [0.369566, -0.0263817, -0.0041921] -> [0.369566, 0, 0]
        let c = pairs_to_srgb(&[(600.0, 0.0), (650.0, 1.0), (700.0, 0.0)], ColorRole::Reflectance);
        assert_rel(c.rgb, [0.369566, 0.0, 0.0], 1e-5);
        // "440:0, 450:10, 460:0" radiance: [0.133045, -0.165825, 1.75353] -> [0.133045, 0, 1.75353]
        let c = pairs_to_srgb(&[(440.0, 0.0), (450.0, 10.0), (460.0, 0.0)], ColorRole::Emission);
        assert_rel(c.rgb, [0.133045, 0.0, 1.75353], 1e-5);
        // "300:1, 900:1" radiance (beyond the tables): [1.20488, 0.948228, 0.909267]
        let c = pairs_to_srgb(&[(300.0, 1.0), (900.0, 1.0)], ColorRole::Emission);
        assert_rel(c.rgb, [1.20488, 0.948228, 0.909267], 1e-5);
    }

    #[test]
    fn blackbody_matches_the_shared_references() {
        // shared/references/contemporary-bathroom-mitsuba/scene-mi3.xml: 3500 K -> 2172.67, 1239.45, 563.58
        assert_rel(blackbody_to_srgb(3500.0, 1.0), [2172.67, 1239.45, 563.58], 5e-6);
    }

    #[test]
    fn bad_lists_are_rejected() {
        assert!(check_pairs(&[(500.0, 1.0)]).is_err());
        assert!(check_pairs(&[(500.0, 1.0), (400.0, 1.0)]).is_err());
        assert!(check_pairs(&[(400.0, 1.0), (400.0, 1.0)]).is_err());
        assert!(check_pairs(&[(400.0, f64::NAN), (500.0, 1.0)]).is_err());
    }
}
