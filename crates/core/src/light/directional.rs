//! A directional light (the sun as a delta): irradiance E (W m⁻²) on a surface facing it,
//! arriving from infinitely far along one direction.
//!
//! | parameter | default | meaning |
//! |---|---|---|
//! | `irradiance` | 1 | W m⁻² on a surface perpendicular to the light |
//! | `direction` or `to_world` | +z | direction the light travels |
//!
//! Scene snippet: `<emitter type="directional"><vector name="direction" x="0" y="-1"
//! z="0"/><rgb name="irradiance" value="3"/></emitter>`

use std::f32::consts::PI;

use glam::Vec3;

use super::LightSample;
use crate::Color;

#[derive(Clone, Debug)]
pub struct DirectionalLight {
    /// Unit direction the light travels.
    pub direction: Vec3,
    pub irradiance: Color,
}

impl DirectionalLight {
    /// Power through the scene's bounding disc of radius `scene_radius`.
    pub fn power(&self, scene_radius: f32) -> Color {
        self.irradiance * PI * scene_radius * scene_radius
    }

    pub fn sample(&self) -> Option<LightSample> {
        Some(LightSample {
            p: Vec3::ZERO,
            n: Vec3::ZERO,
            le: self.irradiance,
            pdf: 1.0,
            wi: -self.direction,
            distance: f32::INFINITY,
            is_delta: true,
        })
    }
}
