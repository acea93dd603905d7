//! The report's images: tonemapped as `parallax render -o x.png` does, box-downsampled by an
//! integer factor (sample layers max-pooled so that no sample disappears), stored as base64
//! JPEG data URIs of quality [`JPEG_QUALITY`].

use anyhow::Context;
use parallax_core::image::{self, Image, ToneMap};
use parallax_core::Vec3;

use super::esc;

/// Thumbnails are at most this many pixels wide.
pub const THUMB_WIDTH: u32 = 320;

/// Error maps and sample layers are stored at most this wide (shown at the thumbnails'
/// size, with square pixels): they are noisy and would dominate the file.
pub const SMALL_WIDTH: u32 = 160;
/// JPEG quality of the report's images.
pub const JPEG_QUALITY: u8 = 88;

/// Box-downsamples (or max-pools, for sample masks) by an integer factor.
pub(super) fn shrink(img: &Image, factor: u32, max: bool) -> Image {
    if factor <= 1 || img.width < factor || img.height < factor {
        return img.clone();
    }
    if !max {
        return img.downsample(factor);
    }
    let (w, h) = (img.width / factor, img.height / factor);
    let mut pixels = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let mut m = Vec3::ZERO;
            for dy in 0..factor {
                for dx in 0..factor {
                    m = m.max(img.get(x * factor + dx, y * factor + dy));
                }
            }
            pixels.push(m);
        }
    }
    Image::from_pixels(w, h, pixels)
}

/// Red where the mask is set, over the dimmed background.
pub(super) fn overlay(back: &Image, mask: &Image) -> Image {
    let (w, h) = (back.width.min(mask.width), back.height.min(mask.height));
    let mut pixels = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let set = mask.get(x, y).max_element() > 0.0;
            pixels.push(if set { Vec3::new(1.0, 0.05, 0.05) } else { back.get(x, y) * 0.35 });
        }
    }
    Image::from_pixels(w, h, pixels)
}

/// `<img>` with the image as an sRGB PNG data URI, shown `display_width` pixels wide.
pub(super) fn img_tag(id: &str, img: &Image, alt: &str, display_width: u32) -> anyhow::Result<String> {
    let id = if id.is_empty() { String::new() } else { format!(" id=\"{}\"", esc(id)) };
    let w = display_width.max(1);
    let h = (img.height as u64 * w as u64 / img.width.max(1) as u64).max(1);
    Ok(format!("<img{id} src=\"{}\" width=\"{w}\" height=\"{h}\" alt=\"{}\">", jpeg_data_uri(img)?, esc(alt)))
}

/// The image as `data:image/jpeg;base64,...`, tonemapped by `parallax_core::image::png`.
fn jpeg_data_uri(img: &Image) -> anyhow::Result<String> {
    let rgb = image::png::to_rgb8(img, &ToneMap::default());
    let mut bytes = Vec::new();
    ::image::codecs::jpeg::JpegEncoder::new_with_quality(&mut bytes, JPEG_QUALITY)
        .encode_image(&rgb)
        .context("encoding a report image as JPEG")?;
    Ok(format!("data:image/jpeg;base64,{}", base64(&bytes)))
}

fn base64(data: &[u8]) -> String {
    const T: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::with_capacity(data.len().div_ceil(3) * 4);
    for c in data.chunks(3) {
        let n = (c[0] as u32) << 16 | (*c.get(1).unwrap_or(&0) as u32) << 8 | *c.get(2).unwrap_or(&0) as u32;
        s.push(T[(n >> 18) as usize & 63] as char);
        s.push(T[(n >> 12) as usize & 63] as char);
        s.push(if c.len() > 1 { T[(n >> 6) as usize & 63] as char } else { '=' });
        s.push(if c.len() > 2 { T[n as usize & 63] as char } else { '=' });
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_pads() {
        assert_eq!(base64(b"Man"), "TWFu");
        assert_eq!(base64(b"Ma"), "TWE=");
        assert_eq!(base64(b"M"), "TQ==");
        assert_eq!(base64(b""), "");
    }

    #[test]
    fn max_pooling_keeps_isolated_samples() {
        let mut m = Image::new(4, 4);
        m.pixels[5] = Vec3::ONE;
        assert_eq!(shrink(&m, 2, true).get(0, 0), Vec3::ONE);
        assert!(shrink(&m, 2, false).get(0, 0).x < 1.0);
    }
}
