//! A constant environment: radiance L arrives equally from every direction not blocked by
//! the scene. Sampled uniformly over the sphere.
//!
//! | parameter | default | meaning |
//! |---|---|---|
//! | `radiance` | 1 | W m⁻² sr⁻¹ |
//!
//! Scene snippet: `<emitter type="constant"><rgb name="radiance" value="0.5"/></emitter>`

use std::f32::consts::PI;

use glam::{Vec2, Vec3};

use super::LightSample;
use crate::sampling::warp::{square_to_uniform_sphere, UNIFORM_SPHERE_PDF};
use crate::Color;

#[derive(Clone, Debug)]
pub struct ConstantLight {
    pub radiance: Color,
}

impl ConstantLight {
    pub fn power(&self, scene_radius: f32) -> Color {
        self.radiance * PI * PI * scene_radius * scene_radius * 4.0
    }

    pub fn sample(&self, u: Vec2) -> Option<LightSample> {
        let wi = square_to_uniform_sphere(u);
        Some(LightSample {
            p: Vec3::ZERO,
            n: Vec3::ZERO,
            le: self.radiance,
            pdf: UNIFORM_SPHERE_PDF,
            wi,
            distance: f32::INFINITY,
            is_delta: false,
        })
    }

    pub fn pdf(&self) -> f32 {
        UNIFORM_SPHERE_PDF
    }
}
