//! A spot light: a point light restricted to a cone around its local +z axis, with
//! Mitsuba 3's falloff (full intensity inside `beam_width`, then linear in angle to zero
//! at `cutoff_angle`).
//!
//! | parameter | default | meaning |
//! |---|---|---|
//! | `intensity` | 1 | radiant intensity on the axis, W sr⁻¹ |
//! | `cutoff_angle` | 20 | half-angle of the cone, degrees |
//! | `beam_width` | 3/4 of `cutoff_angle` | half-angle of the full-intensity core, degrees |
//! | `to_world` | identity | places the light; it shines along local +z |
//!
//! Scene snippet: `<emitter type="spot"><transform name="to_world"><lookat origin="0,3,0"
//! target="0,0,0"/></transform><float name="cutoff_angle" value="30"/></emitter>`

use std::f32::consts::PI;

use glam::Vec3;

use super::LightSample;
use crate::Color;

#[derive(Clone, Debug)]
pub struct SpotLight {
    pub position: Vec3,
    /// Unit axis the light shines along (world space).
    pub axis: Vec3,
    pub intensity: Color,
    /// Half-angles in radians.
    pub cutoff: f32,
    pub beam_width: f32,
}

impl SpotLight {
    /// Relative intensity toward unit direction `w` (leaving the light).
    pub fn falloff(&self, w: Vec3) -> f32 {
        let cos_theta = w.dot(self.axis);
        if cos_theta <= self.cutoff.cos() {
            return 0.0;
        }
        if cos_theta >= self.beam_width.cos() {
            return 1.0;
        }
        let transition = (self.cutoff - self.beam_width).max(1e-6);
        ((self.cutoff - cos_theta.clamp(-1.0, 1.0).acos()) / transition).clamp(0.0, 1.0)
    }

    pub fn power(&self) -> Color {
        // The cone's solid angle at the mean of the two angles, as pbrt estimates it.
        let half = 0.5 * (self.cutoff + self.beam_width);
        self.intensity * 2.0 * PI * (1.0 - half.cos())
    }

    pub fn sample(&self, p: Vec3) -> Option<LightSample> {
        let to = self.position - p;
        let d2 = to.length_squared();
        if d2 <= 0.0 {
            return None;
        }
        let distance = d2.sqrt();
        let wi = to / distance;
        let f = self.falloff(-wi);
        if f <= 0.0 {
            return None;
        }
        Some(LightSample {
            p: self.position,
            n: Vec3::ZERO,
            le: self.intensity * (f / d2),
            pdf: 1.0,
            wi,
            distance,
            is_delta: true,
        })
    }
}
