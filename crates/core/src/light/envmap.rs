//! An environment map: radiance from a latitude–longitude image around the scene, in
//! Mitsuba's convention (local +y up; u = atan2(x, −z) / 2π, v = acos(y) / π, so the
//! image's top row is straight up), looked up bilinearly and importance-sampled by
//! luminance × sin θ over its pixels.
//!
//! | parameter | default | meaning |
//! |---|---|---|
//! | `filename` | — | lat-long image (EXR, or PNG/JPEG decoded from sRGB) |
//! | `scale` | 1 | multiplies the radiance |
//! | `to_world` | identity | rotates the map (rotations only) |
//!
//! Scene snippet: `<emitter type="envmap"><string name="filename" value="sky.exr"/>
//! <float name="scale" value="2"/></emitter>`

use std::f32::consts::PI;
use std::sync::Arc;

use glam::{Mat3, Vec2, Vec3};

use super::LightSample;
use crate::math::luminance;
use crate::sampling::Distribution2D;
use crate::texture::Bitmap;
use crate::Color;

#[derive(Clone, Debug)]
pub struct EnvmapLight {
    bitmap: Arc<Bitmap>,
    scale: f32,
    to_world: Mat3,
    to_local: Mat3,
    distribution: Distribution2D,
    mean_radiance: Color,
}

impl EnvmapLight {
    /// `to_world` must be a rotation (it is orthonormalised by its inverse transpose use).
    pub fn new(bitmap: Arc<Bitmap>, scale: f32, to_world: Mat3) -> Self {
        let (w, h) = (bitmap.width as usize, bitmap.height as usize);
        let mut weights = Vec::with_capacity(w * h);
        let mut mean = Color::ZERO;
        let mut solid_angle = 0.0;
        for y in 0..h {
            let sin_theta = (PI * (y as f32 + 0.5) / h as f32).sin();
            for x in 0..w {
                let c = bitmap.pixels[y * w + x];
                let c = if c.is_finite() { c.max(Color::ZERO) } else { Color::ZERO };
                // A floor keeps dark pixels reachable, so bilinear lookups that bleed into
                // them are never given zero density.
                weights.push((luminance(c) + 1e-4 * (1.0 + luminance(c))) * sin_theta);
                mean += c * sin_theta;
                solid_angle += sin_theta;
            }
        }
        let mean_radiance = if solid_angle > 0.0 { mean / solid_angle * scale } else { Color::ZERO };
        EnvmapLight {
            distribution: Distribution2D::new(&weights, w, h),
            bitmap,
            scale,
            to_world,
            to_local: to_world.inverse(),
            mean_radiance,
        }
    }

    fn direction_to_uv(&self, w: Vec3) -> Vec2 {
        let v = self.to_local * w;
        let u = v.x.atan2(-v.z) * (0.5 / PI);
        let u = u - u.floor();
        let t = v.y.clamp(-1.0, 1.0).acos() / PI;
        Vec2::new(u, t)
    }

    fn uv_to_direction(&self, uv: Vec2) -> (Vec3, f32) {
        let (sin_t, cos_t) = (uv.y * PI).sin_cos();
        let (sin_p, cos_p) = (uv.x * 2.0 * PI).sin_cos();
        let local = Vec3::new(sin_p * sin_t, cos_t, -cos_p * sin_t);
        ((self.to_world * local).normalize(), sin_t)
    }

    /// Radiance arriving along `-w`, i.e. seen looking in direction `w`.
    pub fn le(&self, w: Vec3) -> Color {
        let uv = self.direction_to_uv(w);
        self.bitmap.lookup(uv) * self.scale
    }

    pub fn pdf(&self, w: Vec3) -> f32 {
        let uv = self.direction_to_uv(w);
        let sin_t = (uv.y * PI).sin();
        if sin_t <= 0.0 {
            return 0.0;
        }
        self.distribution.pdf(uv) / (2.0 * PI * PI * sin_t)
    }

    pub fn sample(&self, u: Vec2) -> Option<LightSample> {
        let (uv, pdf_uv) = self.distribution.sample(u)?;
        let (wi, sin_t) = self.uv_to_direction(uv);
        if sin_t <= 0.0 || pdf_uv <= 0.0 {
            return None;
        }
        let pdf = pdf_uv / (2.0 * PI * PI * sin_t);
        Some(LightSample {
            p: Vec3::ZERO,
            n: Vec3::ZERO,
            le: self.le(wi),
            pdf,
            wi,
            distance: f32::INFINITY,
            is_delta: false,
        })
    }

    pub fn power(&self, scene_radius: f32) -> Color {
        self.mean_radiance * PI * PI * scene_radius * scene_radius * 4.0
    }
}
