//! 8-bit PNG for viewing: linear values scaled by the exposure, clamped to [0, 1] and
//! encoded with the sRGB transfer curve (or a plain gamma), as Mitsuba's `ldrfilm` does;
//! by default no exposure change, like the references' previews.

use std::path::Path;

use super::{Image, ImageError, ToneMap};

#[inline]
pub fn linear_to_srgb(v: f32) -> f32 {
    let v = if v.is_finite() { v.clamp(0.0, 1.0) } else { 0.0 };
    if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

pub fn to_rgb8(image: &Image, tonemap: &ToneMap) -> image::RgbImage {
    let mut out = image::RgbImage::new(image.width, image.height);
    let scale = tonemap.exposure.exp2();
    let encode = |v: f32| match tonemap.gamma {
        None => linear_to_srgb(v * scale),
        Some(g) => {
            let v = v * scale;
            if v.is_finite() {
                v.clamp(0.0, 1.0).powf(1.0 / g)
            } else {
                0.0
            }
        }
    };
    for (i, p) in out.pixels_mut().enumerate() {
        let c = image.pixels[i];
        let q = |v: f32| (encode(v) * 255.0 + 0.5) as u8;
        *p = image::Rgb([q(c.x), q(c.y), q(c.z)]);
    }
    out
}

pub fn write(path: &Path, image: &Image, tonemap: &ToneMap) -> Result<(), ImageError> {
    to_rgb8(image, tonemap)
        .save_with_format(path, image::ImageFormat::Png)
        .map_err(|e| ImageError::io(path, e))
}
