//! Smooth conductor: a perfect mirror weighted by the conductor Fresnel term of a complex
//! IOR η + ik per RGB channel (Mitsuba 3 `conductor`). One-sided: black from the back
//! (wrap it in `twosided` for both sides).
//!
//! | parameter | default | meaning |
//! |---|---|---|
//! | `material` | `none` | named preset (`Cu`, `Au`, `Ag`, `Al`, `Cr`, ...; see `parallax_scene`'s table); `none` is η = 0, k = 1: F = 1, a perfect mirror |
//! | `eta`, `k` | from `material` | real and imaginary IOR per channel (instead of `material`) |
//! | `ext_eta` | 1 | 0.x files only: IOR outside, η and k are divided by it (Mitsuba 3 has no such parameter) |
//! | `specular_reflectance` | 1 | factor on the reflection (not physical; texturable) |
//!
//! Scene snippet: `<bsdf type="conductor"><string name="material" value="Au"/></bsdf>`

use glam::{Vec2, Vec3};

use super::fresnel::{fresnel_conductor, reflect};
use super::BsdfSample;
use crate::Color;

#[derive(Clone, Debug)]
pub struct Conductor {
    pub specular_reflectance: Color,
    /// Complex IOR η + ik relative to the outside.
    pub eta: Vec3,
    pub k: Vec3,
}

impl Conductor {
    #[inline]
    pub fn eval(&self, _wo: Vec3, _wi: Vec3) -> Color {
        Color::ZERO
    }

    #[inline]
    pub fn pdf(&self, _wo: Vec3, _wi: Vec3) -> f32 {
        0.0
    }

    #[inline]
    pub fn sample(&self, wo: Vec3, _u1: f32, _u2: Vec2) -> Option<BsdfSample> {
        if wo.z <= 0.0 {
            return None;
        }
        let wi = reflect(wo);
        let f = fresnel_conductor(wo.z, self.eta, self.k) * self.specular_reflectance / wi.z;
        Some(BsdfSample { wi, f, pdf: 1.0, is_delta: true })
    }

    pub fn albedo(&self) -> Color {
        fresnel_conductor(1.0, self.eta, self.k) * self.specular_reflectance
    }
}
