//! Statistics for Parallax's tests, on plain numbers (no renderer types):
//! Pearson's χ² goodness-of-fit with pooling of sparse cells (as Mitsuba's and pbrt's
//! sampling tests do), the regularised incomplete gamma function for its p-value, and a
//! two-sided Z-test.

/// Regularised lower incomplete gamma P(a, x), by its series for x < a + 1 and the
/// continued fraction (modified Lentz) otherwise (Numerical Recipes §6.2).
pub fn gamma_p(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    let ln_gamma_a = ln_gamma(a);
    if x < a + 1.0 {
        let mut sum = 1.0 / a;
        let mut term = sum;
        let mut ap = a;
        for _ in 0..10_000 {
            ap += 1.0;
            term *= x / ap;
            sum += term;
            if term.abs() < sum.abs() * 1e-15 {
                break;
            }
        }
        (sum.ln() - x + a * x.ln() - ln_gamma_a).exp()
    } else {
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..10_000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let delta = d * c;
            h *= delta;
            if (delta - 1.0).abs() < 1e-15 {
                break;
            }
        }
        1.0 - (-x + a * x.ln() - ln_gamma_a).exp() * h
    }
}

/// ln Γ(x) for x > 0 (Lanczos, g = 7, n = 9).
pub fn ln_gamma(x: f64) -> f64 {
    const G: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = G[0];
    let t = x + 7.5;
    for (i, g) in G.iter().enumerate().skip(1) {
        a += g / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// Result of a χ² test.
#[derive(Clone, Debug)]
pub struct ChiSquare {
    pub statistic: f64,
    pub degrees_of_freedom: usize,
    pub p_value: f64,
    /// Cells with expected count below the pooling threshold, merged into one.
    pub pooled_cells: usize,
}

/// Pearson's χ² of `observed` counts against `expected` counts (same total). Cells with an
/// expected count below 5 are pooled; an observation in a cell with zero expectation makes
/// the test fail outright (p = 0).
pub fn chi_square(observed: &[f64], expected: &[f64]) -> ChiSquare {
    assert_eq!(observed.len(), expected.len());
    let mut idx: Vec<usize> = (0..expected.len()).collect();
    idx.sort_by(|&a, &b| expected[a].total_cmp(&expected[b]));
    let (mut pooled_obs, mut pooled_exp, mut pooled_cells) = (0.0, 0.0, 0);
    let mut stat = 0.0;
    let mut dof = 0usize;
    for &i in &idx {
        if expected[i] == 0.0 {
            if observed[i] > 0.0 {
                return ChiSquare {
                    statistic: f64::INFINITY,
                    degrees_of_freedom: 0,
                    p_value: 0.0,
                    pooled_cells: 0,
                };
            }
            continue;
        }
        if expected[i] < 5.0 || pooled_exp > 0.0 && pooled_exp < 5.0 {
            pooled_obs += observed[i];
            pooled_exp += expected[i];
            pooled_cells += 1;
            continue;
        }
        let d = observed[i] - expected[i];
        stat += d * d / expected[i];
        dof += 1;
    }
    if pooled_exp > 0.0 {
        let d = pooled_obs - pooled_exp;
        stat += d * d / pooled_exp;
        dof += 1;
    }
    let dof = dof.saturating_sub(1).max(1);
    let p_value = 1.0 - gamma_p(dof as f64 / 2.0, stat / 2.0);
    ChiSquare { statistic: stat, degrees_of_freedom: dof, p_value, pooled_cells }
}

/// The significance for one of `tests` χ² tests run together, Šidák-corrected so the whole
/// family fails by chance with probability `alpha`.
pub fn sidak_alpha(alpha: f64, tests: usize) -> f64 {
    1.0 - (1.0 - alpha).powf(1.0 / tests.max(1) as f64)
}

/// Two-sided p-value of a standard-normal statistic z.
pub fn z_test_p(z: f64) -> f64 {
    // erfc(|z|/√2) via P(1/2, z²/2).
    1.0 - gamma_p(0.5, z * z / 2.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gamma_p_known_values() {
        // P(1, x) = 1 − e^−x; P(1/2, x) = erf(√x).
        assert!((gamma_p(1.0, 2.0) - (1.0 - (-2.0f64).exp())).abs() < 1e-12);
        assert!((gamma_p(0.5, 1.0) - 0.842_700_792_949_714_9).abs() < 1e-10);
        // 1 − e^−30 Σ_{k<10} 30^k / k!
        assert!((gamma_p(10.0, 30.0) - 0.999_992_878_249_137).abs() < 1e-10);
        assert!((ln_gamma(5.0) - 24f64.ln()).abs() < 1e-12);
    }

    #[test]
    fn chi_square_accepts_a_fit_and_rejects_a_misfit() {
        let expected = vec![100.0; 50];
        let mut good = expected.clone();
        for (i, g) in good.iter_mut().enumerate() {
            *g += if i % 2 == 0 { 7.0 } else { -7.0 };
        }
        assert!(chi_square(&good, &expected).p_value > 0.5);
        // χ² = 2 · 60² / 100 = 72 more on 49 dof: p ≈ 0.02, a misfit at 5%.
        let mut bad = good.clone();
        bad[0] += 60.0;
        bad[1] -= 60.0;
        assert!(chi_square(&bad, &expected).p_value < 0.05);
        bad[2] += 60.0;
        bad[3] -= 60.0;
        assert!(chi_square(&bad, &expected).p_value < 1e-6);
    }

    #[test]
    fn z_test_two_sided() {
        assert!((z_test_p(1.959_964) - 0.05).abs() < 1e-5);
    }
}
