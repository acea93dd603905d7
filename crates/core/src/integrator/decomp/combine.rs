//! How the near sums and the far field's irradiance make E_indirect (`near_combine`).

use super::near_field::NearSum;
use crate::Color;

/// How the near and far fields are combined (`near_combine`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NearCombine {
    /// max(0, E_far + (Σ F B − Σ F π L_far(ω_t)) / max(1, Σ F)): the seed's per-direction
    /// subtraction. Visible pieces cover at most the hemisphere (Σ F ≤ 1); without
    /// visibility, pieces hidden behind others count too, so a larger Σ F says by how much
    /// the sums over-count, and the net near term is scaled back by it ([`near_overlap_scale`]).
    Subtract,
    /// Σ F B / max(1, Σ F) + max(0, 1 − Σ F) E_far: Pixie's variant, with the same
    /// over-count division as `Subtract` (measured: `docs/decisions/near-combine.md`).
    Scale,
}

/// 1 / max(1, Σ F): the near sums' over-count where pieces hide one another. It happens
/// in slits and at coincident faces: a point close to two parallel faces, which between
/// them cover its whole hemisphere, also sums every piece hidden behind them (measured:
/// `docs/decisions/near-combine.md`).
pub fn near_overlap_scale(f: f32) -> f32 {
    1.0 / f.max(1.0)
}

/// Indirect irradiance from the far field's E and the near sums.
pub fn combine(mode: NearCombine, e_far: Color, near: &NearSum) -> Color {
    match mode {
        NearCombine::Subtract => {
            (e_far + (near.fb - near.f_far) * near_overlap_scale(near.f)).max(Color::ZERO)
        }
        NearCombine::Scale => near.fb * near_overlap_scale(near.f) + e_far * (1.0 - near.f).max(0.0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn subtraction_scales_an_over_covered_near_term_back_to_the_hemisphere() {
        let e_far = Color::splat(3.0);
        let near = |f: f32| NearSum {
            fb: Color::splat(1.0 * f),
            f,
            f_far: Color::splat(2.0 * f),
            ..Default::default()
        };
        // Σ F ≤ 1: the seed's subtraction as it is.
        assert_eq!(combine(NearCombine::Subtract, e_far, &near(0.5)), Color::splat(2.5));
        assert_eq!(combine(NearCombine::Subtract, e_far, &near(1.0)), Color::splat(2.0));
        // Σ F = 2: pieces stacked twice over count once.
        assert_eq!(combine(NearCombine::Subtract, e_far, &near(2.0)), Color::splat(2.0));
        // Pixie's variant over-counts the same way.
        let scale = |f: f32| combine(NearCombine::Scale, e_far, &near(f));
        assert_eq!(scale(0.5), Color::splat(0.5 + 1.5));
        assert_eq!(scale(2.0), Color::splat(1.0));
        // Still clamped at zero.
        let dark = NearSum { fb: Color::ZERO, f: 0.9, f_far: Color::splat(4.0), ..Default::default() };
        assert_eq!(combine(NearCombine::Subtract, e_far, &dark), Color::ZERO);
    }
}
