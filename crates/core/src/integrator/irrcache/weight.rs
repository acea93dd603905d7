//! Error control: which records may serve a point, and with what weight.
//!
//! Every record stores its *influence radius* R (module docs of `crate::integrator::irrcache`): the
//! distance at which, with equal normals, its estimated error reaches the accuracy. Both
//! weights are written in that normalised form, so a record never serves a point farther
//! than R and one octree query radius serves both:
//!
//! * `ward` (Ward, Rubinstein & Clear 1988; the test ε_i < a with
//!   ε_i = |x − x_i|/R_i + sqrt(1 − n·n_i) and R_i = a·R here):
//!   e = |x − x_i|/R + sqrt(1 − n·n_i)/a, used when e < 1 with w = 1/e (capped at 10³,
//!   as Radiance does, where the record sits on the point).
//! * `tabellion` (Tabellion & Lamorlette 2004, as Mitsuba 0.6 writes it):
//!   e = max(|x − x_i|/R, κ·sqrt(1 − n·n_i)/sqrt(1 − cos 10°)), w = 1 − e when positive,
//!   with κ = `TABELLION_ACCURACY` / a (so a = 0.25 is Mitsuba's κ = 1).
//!
//! Records facing away (n·n_i ≤ 0) are never used, nor records "in front" of the point
//! (Ward 1988): (x − x_i)·(n + n_i)/2 < −`IN_FRONT_TOLERANCE`·R, i.e. x_i lies above x's
//! tangent plane and may see past an occluder that x does not.
//!
//! A point counts as *covered* during the first pass when Σw reaches
//! [`Weighting::cover_threshold`] (pbrt-v2's priming pass asks 1.5 × its final minimum
//! weight, so that the final pass, which uses any Σw > 0, finds records a little beyond
//! the points the first pass looked at).

use glam::Vec3;

use super::WeightKind;

/// sqrt(1 − cos 10°): Tabellion & Lamorlette's normal error scale.
pub const TABELLION_NORMAL_SCALE: f32 = 0.123_26;
/// The accuracy at which `tabellion`'s κ is 1.
pub const TABELLION_ACCURACY: f32 = 0.25;
/// Tolerance of the "in front" test, as a fraction of the record's radius.
pub const IN_FRONT_TOLERANCE: f32 = 0.05;
/// The largest Ward weight (a point on the record itself).
const WARD_MAX_WEIGHT: f32 = 1e3;
/// Σw a first-pass point needs to count as covered (`ward`: one record with e ≤ 2/3).
const WARD_COVER: f32 = 1.5;
/// `tabellion`: pbrt-v2's minimum weight 0.5 times its priming factor 1.5.
const TABELLION_COVER: f32 = 0.75;

/// The weight function of a cache: its kind and accuracy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Weighting {
    pub kind: WeightKind,
    /// Ward's a (smaller is more accurate).
    pub accuracy: f32,
}

impl Weighting {
    pub fn new(kind: WeightKind, accuracy: f32) -> Self {
        Weighting { kind, accuracy }
    }

    /// κ of `tabellion` for this accuracy.
    pub fn kappa(&self) -> f32 {
        TABELLION_ACCURACY / self.accuracy
    }

    /// Influence radius per unit of the gather's raw radius: `ward` a (of the harmonic
    /// mean hit distance), `tabellion` 1/(2κ) (of the minimum hit distance).
    pub fn radius_scale(&self) -> f32 {
        match self.kind {
            WeightKind::Ward => self.accuracy,
            WeightKind::Tabellion => 0.5 / self.kappa(),
        }
    }

    /// Σw a point needs in the first pass to need no record of its own.
    pub fn cover_threshold(&self) -> f32 {
        match self.kind {
            WeightKind::Ward => WARD_COVER,
            WeightKind::Tabellion => TABELLION_COVER,
        }
    }

    /// The weight of a record at `rp` with unit normal `rn` and influence radius `radius`
    /// for the point `x` with unit normal `n`; 0 when it must not be used.
    #[inline]
    pub fn weight(&self, x: Vec3, n: Vec3, rp: Vec3, rn: Vec3, radius: f32) -> f32 {
        let cos = n.dot(rn);
        if !(cos > 0.0) || !(radius > 0.0) {
            return 0.0;
        }
        let to = x - rp;
        let d2 = to.length_squared();
        if !(d2 < radius * radius) {
            return 0.0;
        }
        if to.dot(n + rn) * 0.5 < -IN_FRONT_TOLERANCE * radius {
            return 0.0;
        }
        let d = d2.sqrt() / radius;
        let normal = (1.0 - cos).max(0.0).sqrt();
        match self.kind {
            WeightKind::Ward => {
                let e = d + normal / self.accuracy;
                if e < 1.0 {
                    (1.0 / e).min(WARD_MAX_WEIGHT)
                } else {
                    0.0
                }
            }
            WeightKind::Tabellion => {
                let e = d.max(self.kappa() * normal / TABELLION_NORMAL_SCALE);
                (1.0 - e).max(0.0)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ward_weight_follows_the_distance_and_normal_terms() {
        let w = Weighting::new(WeightKind::Ward, 0.25);
        let (p, n) = (Vec3::ZERO, Vec3::Y);
        // Half the radius away, same normal: e = 0.5, w = 2.
        assert!((w.weight(Vec3::new(0.5, 0.0, 0.0), n, p, n, 1.0) - 2.0).abs() < 1e-6);
        // On the record: capped.
        assert_eq!(w.weight(p, n, p, n, 1.0), WARD_MAX_WEIGHT);
        // Beyond the radius, or facing away: unused.
        assert_eq!(w.weight(Vec3::new(1.01, 0.0, 0.0), n, p, n, 1.0), 0.0);
        assert_eq!(w.weight(Vec3::ZERO, -n, p, n, 1.0), 0.0);
        // Normals 20° apart: sqrt(1 − cos 20°)/0.25 = 0.98 < 1, 21° is over.
        let tilt = |deg: f32| Vec3::new(deg.to_radians().sin(), deg.to_radians().cos(), 0.0);
        assert!(w.weight(p, tilt(20.0), p, n, 1.0) > 1.0);
        assert_eq!(w.weight(p, tilt(21.0), p, n, 1.0), 0.0);
    }

    #[test]
    fn tabellion_weight_at_kappa_one_allows_ten_degrees() {
        let w = Weighting::new(WeightKind::Tabellion, TABELLION_ACCURACY);
        assert!((w.kappa() - 1.0).abs() < 1e-6);
        assert!((w.radius_scale() - 0.5).abs() < 1e-6);
        let (p, n) = (Vec3::ZERO, Vec3::Y);
        assert!((w.weight(Vec3::new(0.25, 0.0, 0.0), n, p, n, 1.0) - 0.75).abs() < 1e-6);
        let tilt = |deg: f32| Vec3::new(deg.to_radians().sin(), deg.to_radians().cos(), 0.0);
        assert!(w.weight(p, tilt(9.5), p, n, 1.0) > 0.0);
        assert_eq!(w.weight(p, tilt(10.5), p, n, 1.0), 0.0);
        // Smaller accuracy: larger κ, tighter normal test.
        let strict = Weighting::new(WeightKind::Tabellion, 0.125);
        assert_eq!(strict.weight(p, tilt(6.0), p, n, 1.0), 0.0);
    }

    #[test]
    fn records_in_front_of_the_point_are_rejected() {
        let w = Weighting::new(WeightKind::Ward, 0.25);
        let n = Vec3::Y;
        // A record on a step 0.2 above the point (its plane above x): rejected.
        let upper = Vec3::new(0.3, 0.2, 0.0);
        assert_eq!(w.weight(Vec3::ZERO, n, upper, n, 1.0), 0.0);
        // The point on the step, the record below: fine.
        assert!(w.weight(upper, n, Vec3::ZERO, n, 1.0) > 0.0);
        // Within the tolerance (0.05 R): fine.
        assert!(w.weight(Vec3::ZERO, n, Vec3::new(0.3, 0.04, 0.0), n, 1.0) > 0.0);
    }
}
