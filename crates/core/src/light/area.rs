//! A diffuse area light on one triangle: radiance `Le` (optionally textured) leaving the front side
//! (the side of the winding-order normal), sampled uniformly by area.
//!
//! Scene snippet: `<shape type="obj"> … <emitter type="area"><rgb name="radiance"
//! value="17, 12, 4"/></emitter></shape>`

use std::f32::consts::PI;

use std::sync::Arc;

use glam::{Vec2, Vec3};

use super::LightSample;
use crate::geometry::Geometry;
use crate::sampling::warp::square_to_triangle_barycentric;
use crate::texture::Texture;
use crate::Color;

#[derive(Clone, Debug)]
pub struct AreaLight {
    pub prim: u32,
    pub radiance: Color,
    /// Multiplies `radiance` at the surface's texture coordinates (Mitsuba's textured
    /// `radiance`).
    pub texture: Option<Arc<Texture>>,
}

impl AreaLight {
    /// Radiance leaving the light at a point with normal `n` and texture coordinates `uv`
    /// in direction `w` (unit).
    #[inline]
    pub fn le(&self, n: Vec3, w: Vec3, uv: Vec2) -> Color {
        if n.dot(w) <= 0.0 {
            return Color::ZERO;
        }
        match &self.texture {
            None => self.radiance,
            Some(t) => self.radiance * t.eval(uv),
        }
    }

    pub fn power(&self, geometry: &Geometry) -> Color {
        let mean = self.texture.as_ref().map_or(Color::ONE, |t| t.mean());
        self.radiance * mean * PI * geometry.area(self.prim)
    }

    pub fn sample(&self, geometry: &Geometry, p: Vec3, u: Vec2) -> Option<LightSample> {
        let [a, b, c] = geometry.vertices(self.prim);
        let bary = square_to_triangle_barycentric(u);
        let q = a * (1.0 - bary.x - bary.y) + b * bary.x + c * bary.y;
        let cross = (b - a).cross(c - a);
        let area = 0.5 * cross.length();
        if area <= 0.0 {
            return None;
        }
        let n = cross / (2.0 * area);
        let to_light = q - p;
        let dist2 = to_light.length_squared();
        if dist2 <= 0.0 {
            return None;
        }
        let distance = dist2.sqrt();
        let wi = to_light / distance;
        let cos_light = n.dot(-wi);
        if cos_light <= 0.0 {
            return None;
        }
        let pdf = dist2 / (cos_light * area);
        let le = match &self.texture {
            None => self.radiance,
            Some(t) => {
                let [ia, ib, ic] = geometry.triangles[self.prim as usize].map(|i| i as usize);
                let uv = geometry.uvs[ia] * (1.0 - bary.x - bary.y)
                    + geometry.uvs[ib] * bary.x
                    + geometry.uvs[ic] * bary.y;
                self.radiance * t.eval(uv)
            }
        };
        Some(LightSample { p: q, n, le, pdf, wi, distance, is_delta: false })
    }

    /// Solid-angle pdf of `sample` producing `q` (with normal `n`) as seen from `p`.
    pub fn pdf(&self, geometry: &Geometry, p: Vec3, q: Vec3, n: Vec3) -> f32 {
        let area = geometry.area(self.prim);
        let to_light = q - p;
        let dist2 = to_light.length_squared();
        let cos_light = n.dot(-to_light) / dist2.sqrt();
        if cos_light <= 0.0 || area <= 0.0 {
            return 0.0;
        }
        dist2 / (cos_light * area)
    }
}
