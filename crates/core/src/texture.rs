//! Textures: colours that vary over a surface with its (u, v) coordinates. A closed set,
//! evaluated per shading point.
//!
//! | kind | Mitsuba plugin | parameters |
//! |---|---|---|
//! | `Constant` | (a plain `rgb`/`spectrum`/`float`) | the value |
//! | `Bitmap` | `bitmap` | an image in linear RGB, bilinear (or nearest) filtering, repeat wrap, `to_uv` |
//! | `Checkerboard` | `checkerboard` | `color0`, `color1`, `to_uv` |
//! | `Scale` | `scale` | `scale` times a nested texture |

use std::sync::Arc;

pub use glam::Affine2;
use glam::{Vec2, Vec3};

use crate::Color;

/// A bitmap already decoded to linear RGB (sRGB decoding happens at load time).
#[derive(Clone, Debug)]
pub struct Bitmap {
    pub width: u32,
    pub height: u32,
    /// Row-major from the top row of the image.
    pub pixels: Vec<Vec3>,
}

impl Bitmap {
    #[inline]
    fn texel(&self, x: i64, y: i64) -> Vec3 {
        let (w, h) = (self.width as i64, self.height as i64);
        let x = x.rem_euclid(w) as usize;
        let y = y.rem_euclid(h) as usize;
        self.pixels[y * self.width as usize + x]
    }

    /// Nearest-texel lookup with repeat wrapping (v = 0 the top row, as `lookup`).
    pub fn lookup_nearest(&self, uv: Vec2) -> Vec3 {
        if self.pixels.is_empty() || !(uv.x.is_finite() && uv.y.is_finite()) {
            return Vec3::ZERO;
        }
        let x = (uv.x * self.width as f32).floor() as i64;
        let y = (uv.y * self.height as f32).floor() as i64;
        self.texel(x, y)
    }

    /// Bilinear lookup with repeat wrapping; v = 0 is the image's top row, as in Mitsuba 3
    /// (whose OBJ loader flips v at load time, `flip_tex_coords`).
    pub fn lookup(&self, uv: Vec2) -> Vec3 {
        if self.pixels.is_empty() {
            return Vec3::ZERO;
        }
        let x = uv.x * self.width as f32 - 0.5;
        let y = uv.y * self.height as f32 - 0.5;
        if !(x.is_finite() && y.is_finite()) {
            return Vec3::ZERO;
        }
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let (xi, yi) = (x0 as i64, y0 as i64);
        let a = self.texel(xi, yi).lerp(self.texel(xi + 1, yi), fx);
        let b = self.texel(xi, yi + 1).lerp(self.texel(xi + 1, yi + 1), fx);
        a.lerp(b, fy)
    }
}

#[derive(Clone, Debug)]
pub enum Texture {
    Constant(Color),
    Bitmap { bitmap: Arc<Bitmap>, to_uv: Affine2, nearest: bool },
    Checkerboard { color0: Color, color1: Color, to_uv: Affine2 },
    Scale { scale: f32, inner: Box<Texture> },
}

impl Texture {
    #[inline]
    pub fn eval(&self, uv: Vec2) -> Color {
        match self {
            Texture::Constant(c) => *c,
            Texture::Bitmap { bitmap, to_uv, nearest: false } => bitmap.lookup(to_uv.transform_point2(uv)),
            Texture::Bitmap { bitmap, to_uv, nearest: true } => {
                bitmap.lookup_nearest(to_uv.transform_point2(uv))
            }
            Texture::Checkerboard { color0, color1, to_uv } => {
                // Mitsuba: cells of half a unit; color0 where both or neither of the
                // half-coordinates are in the lower half.
                let p = to_uv.transform_point2(uv);
                let fx = p.x - p.x.floor();
                let fy = p.y - p.y.floor();
                if (fx > 0.5) == (fy > 0.5) {
                    *color0
                } else {
                    *color1
                }
            }
            Texture::Scale { scale, inner } => inner.eval(uv) * *scale,
        }
    }

    /// A scalar value (roughness, opacity): the luminance, as Mitsuba's `eval_1` of an RGB
    /// texture; a grey texture gives its value.
    #[inline]
    pub fn eval_1(&self, uv: Vec2) -> f32 {
        crate::math::luminance(self.eval(uv))
    }

    /// Mean value, for light power and albedo estimates.
    pub fn mean(&self) -> Color {
        match self {
            Texture::Constant(c) => *c,
            Texture::Bitmap { bitmap, .. } => {
                let n = bitmap.pixels.len().max(1) as f32;
                bitmap.pixels.iter().copied().sum::<Vec3>() / n
            }
            Texture::Checkerboard { color0, color1, .. } => (*color0 + *color1) * 0.5,
            Texture::Scale { scale, inner } => inner.mean() * *scale,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bilinear_lookup_interpolates_and_wraps() {
        let bm = Bitmap { width: 2, height: 1, pixels: vec![Vec3::ZERO, Vec3::ONE] };
        // Texel centres at u = 0.25 and 0.75.
        assert!((bm.lookup(Vec2::new(0.25, 0.5)) - Vec3::ZERO).length() < 1e-6);
        assert!((bm.lookup(Vec2::new(0.5, 0.5)) - Vec3::splat(0.5)).length() < 1e-6);
        // u = 1.0 is halfway between the last texel and the first (wrapped).
        assert!((bm.lookup(Vec2::new(1.0, 0.5)) - Vec3::splat(0.5)).length() < 1e-6);
    }

    #[test]
    fn checkerboard_alternates() {
        let t = Texture::Checkerboard { color0: Vec3::ZERO, color1: Vec3::ONE, to_uv: Affine2::IDENTITY };
        assert_eq!(t.eval(Vec2::new(0.25, 0.25)), Vec3::ZERO);
        assert_eq!(t.eval(Vec2::new(0.75, 0.25)), Vec3::ONE);
        assert_eq!(t.eval(Vec2::new(0.75, 0.75)), Vec3::ZERO);
    }
}
