//! An isotropic point light: intensity I (W sr⁻¹), irradiance I cos θ / d² at a surface.
//!
//! | parameter | default | meaning |
//! |---|---|---|
//! | `intensity` | 1 | radiant intensity, W sr⁻¹ (linear sRGB) |
//! | `position` or `to_world` | origin | where the light is |
//!
//! Scene snippet: `<emitter type="point"><point name="position" x="0" y="2" z="0"/>
//! <rgb name="intensity" value="10"/></emitter>`

use std::f32::consts::PI;

use glam::Vec3;

use super::LightSample;
use crate::Color;

#[derive(Clone, Debug)]
pub struct PointLight {
    pub position: Vec3,
    pub intensity: Color,
}

impl PointLight {
    pub fn power(&self) -> Color {
        self.intensity * 4.0 * PI
    }

    pub fn sample(&self, p: Vec3) -> Option<LightSample> {
        let to = self.position - p;
        let d2 = to.length_squared();
        if d2 <= 0.0 {
            return None;
        }
        let distance = d2.sqrt();
        // A delta light: `pdf` is the discrete probability 1 and `le` carries 1/d².
        Some(LightSample {
            p: self.position,
            n: Vec3::ZERO,
            le: self.intensity / d2,
            pdf: 1.0,
            wi: to / distance,
            distance,
            is_delta: true,
        })
    }
}
