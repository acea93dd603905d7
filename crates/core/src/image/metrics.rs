//! Error metrics between a render and a reference, as defined in the references' README:
//!
//! - relMSE = mean over pixels and channels of (x − r)² / (r² + ε), ε = 0.01;
//! - robust relMSE: both images box-downsampled 4x, then the per-block relMSE averaged over
//!   all blocks but the worst 0.1% (residual fireflies in references would swamp it);
//! - mean-luminance ratio mean(Y(x)) / mean(Y(r)), Y = 0.2126 R + 0.7152 G + 0.0722 B;
//! - the same ratio without the pixels at visible emitters: those whose reference Y exceeds
//!   `BRIGHT_FACTOR` times the reference's mean Y, and their 8 neighbours. A few such
//!   pixels can hold most of an image's luminance (the bathroom's 10 bulb-edge pixels put
//!   +3.3% on its mean at 4 spp by antialiasing noise alone), so this ratio is the one that
//!   shows a method's bias in the light it computes.

use glam::Vec3;

use super::{Image, ImageError};
use crate::math::luminance;

pub const REL_MSE_EPSILON: f32 = 0.01;
/// Reference pixels brighter than this many times the reference's mean luminance are
/// left out (with their neighbours) of `mean_luminance_ratio_unlit`.
pub const BRIGHT_FACTOR: f32 = 20.0;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Comparison {
    pub rmse: f64,
    pub rel_mse: f64,
    pub robust_rel_mse: f64,
    pub mean_luminance_ratio: f64,
    /// The mean-luminance ratio over the pixels not at or beside a very bright reference
    /// pixel (see the module docs).
    pub mean_luminance_ratio_unlit: f64,
    /// Pixels left out of `mean_luminance_ratio_unlit`.
    pub bright_pixels: usize,
    /// Pixels of the image that are NaN or infinite.
    pub nonfinite_pixels: usize,
}

fn check_sizes(a: &Image, b: &Image) -> Result<(), ImageError> {
    if a.width != b.width || a.height != b.height {
        return Err(ImageError::SizeMismatch(a.width, a.height, b.width, b.height));
    }
    Ok(())
}

/// Per-pixel relMSE (mean over the three channels).
pub fn rel_mse_per_pixel(image: &Image, reference: &Image) -> Result<Vec<f64>, ImageError> {
    check_sizes(image, reference)?;
    Ok(image
        .pixels
        .iter()
        .zip(&reference.pixels)
        .map(|(x, r)| {
            let mut s = 0.0f64;
            for c in 0..3 {
                let (x, r) = (x[c] as f64, r[c] as f64);
                let x = if x.is_finite() { x } else { 0.0 };
                s += (x - r) * (x - r) / (r * r + REL_MSE_EPSILON as f64);
            }
            s / 3.0
        })
        .collect())
}

pub fn rel_mse(image: &Image, reference: &Image) -> Result<f64, ImageError> {
    let per = rel_mse_per_pixel(image, reference)?;
    Ok(per.iter().sum::<f64>() / per.len().max(1) as f64)
}

/// relMSE of 4x-downsampled images over all but the worst 0.1% of blocks.
pub fn robust_rel_mse(image: &Image, reference: &Image) -> Result<f64, ImageError> {
    check_sizes(image, reference)?;
    let factor = if image.width >= 4 && image.height >= 4 { 4 } else { 1 };
    let mut per = rel_mse_per_pixel(&image.downsample(factor), &reference.downsample(factor))?;
    per.sort_by(|a, b| a.total_cmp(b));
    let keep = per.len() - per.len() / 1000;
    Ok(per[..keep].iter().sum::<f64>() / keep.max(1) as f64)
}

pub fn compare(image: &Image, reference: &Image) -> Result<Comparison, ImageError> {
    check_sizes(image, reference)?;
    let n = image.pixels.len().max(1) as f64;
    let mut se = 0.0f64;
    let (mut ly, mut lr) = (0.0f64, 0.0f64);
    let mut nonfinite = 0;
    for (x, r) in image.pixels.iter().zip(&reference.pixels) {
        if !x.is_finite() {
            nonfinite += 1;
        }
        let xs = if x.is_finite() { *x } else { Vec3::ZERO };
        se += (xs - *r).length_squared() as f64 / 3.0;
        ly += luminance(xs) as f64;
        lr += luminance(*r) as f64;
    }
    let bright = bright_mask(reference, (lr / n) as f32 * BRIGHT_FACTOR);
    let (mut ly_unlit, mut lr_unlit) = (0.0f64, 0.0f64);
    for ((x, r), &b) in image.pixels.iter().zip(&reference.pixels).zip(&bright) {
        if !b {
            ly_unlit += if x.is_finite() { luminance(*x) as f64 } else { 0.0 };
            lr_unlit += luminance(*r) as f64;
        }
    }
    Ok(Comparison {
        rmse: (se / n).sqrt(),
        rel_mse: rel_mse(image, reference)?,
        robust_rel_mse: robust_rel_mse(image, reference)?,
        mean_luminance_ratio: if lr > 0.0 { ly / lr } else { f64::NAN },
        mean_luminance_ratio_unlit: if lr_unlit > 0.0 { ly_unlit / lr_unlit } else { f64::NAN },
        bright_pixels: bright.iter().filter(|&&b| b).count(),
        nonfinite_pixels: nonfinite,
    })
}

/// Pixels whose luminance in `reference` exceeds `threshold`, grown by one pixel in each
/// direction (8-neighbourhood), row-major.
fn bright_mask(reference: &Image, threshold: f32) -> Vec<bool> {
    let (w, h) = (reference.width as usize, reference.height as usize);
    let mut mask = vec![false; w * h];
    for y in 0..h {
        for x in 0..w {
            if luminance(reference.pixels[y * w + x]) > threshold {
                for yy in y.saturating_sub(1)..(y + 2).min(h) {
                    for xx in x.saturating_sub(1)..(x + 2).min(w) {
                        mask[yy * w + xx] = true;
                    }
                }
            }
        }
    }
    mask
}

/// A false-colour map of per-pixel relMSE on a log scale from 1e-4 (black) through blue,
/// green, yellow to 1 and above (white).
pub fn error_map(image: &Image, reference: &Image) -> Result<Image, ImageError> {
    let per = rel_mse_per_pixel(image, reference)?;
    let stops = [
        Vec3::ZERO,
        Vec3::new(0.0, 0.0, 1.0),
        Vec3::new(0.0, 1.0, 0.0),
        Vec3::new(1.0, 1.0, 0.0),
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::ONE,
    ];
    let pixels = per
        .iter()
        .map(|&e| {
            let t = ((e.max(1e-12).log10() + 4.0) / 4.0).clamp(0.0, 1.0) as f32 * (stops.len() - 1) as f32;
            let i = (t.floor() as usize).min(stops.len() - 2);
            stops[i].lerp(stops[i + 1], t - i as f32)
        })
        .collect();
    Ok(Image::from_pixels(image.width, image.height, pixels))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identical_images_score_zero_and_ratio_one() {
        let img = Image::from_pixels(8, 8, (0..64).map(|i| Vec3::splat(i as f32 / 64.0)).collect());
        let c = compare(&img, &img).unwrap();
        assert_eq!(c.rel_mse, 0.0);
        assert_eq!(c.rmse, 0.0);
        assert!((c.mean_luminance_ratio - 1.0).abs() < 1e-12);
    }

    #[test]
    fn rel_mse_matches_the_formula() {
        let r = Image::from_pixels(1, 1, vec![Vec3::new(1.0, 0.0, 0.5)]);
        let x = Image::from_pixels(1, 1, vec![Vec3::new(1.1, 0.1, 0.5)]);
        let expected = (0.01 / 1.01 + 0.01 / 0.01 + 0.0) / 3.0;
        assert!((rel_mse(&x, &r).unwrap() - expected).abs() < 1e-6);
    }

    #[test]
    fn the_unlit_ratio_leaves_out_bright_reference_pixels_and_their_neighbours() {
        // A dim 5x5 reference with one emitter pixel in the middle; the image gets the
        // emitter 50% too bright and everything else 10% too bright.
        let mut r = Image::from_pixels(5, 5, vec![Vec3::splat(1.0); 25]);
        r.pixels[12] = Vec3::splat(1000.0);
        let mut x = Image::from_pixels(5, 5, vec![Vec3::splat(1.1); 25]);
        x.pixels[12] = Vec3::splat(1500.0);
        let c = compare(&x, &r).unwrap();
        assert_eq!(c.bright_pixels, 9);
        assert!((c.mean_luminance_ratio_unlit - 1.1).abs() < 1e-6, "{}", c.mean_luminance_ratio_unlit);
        assert!(c.mean_luminance_ratio > 1.4);
        // Nothing bright: the two ratios agree.
        let flat = compare(
            &Image::from_pixels(2, 2, vec![Vec3::splat(2.0); 4]),
            &Image::from_pixels(2, 2, vec![Vec3::ONE; 4]),
        )
        .unwrap();
        assert_eq!(flat.bright_pixels, 0);
        assert!((flat.mean_luminance_ratio_unlit - flat.mean_luminance_ratio).abs() < 1e-12);
    }

    #[test]
    fn size_mismatch_is_an_error() {
        assert!(compare(&Image::new(2, 2), &Image::new(2, 3)).is_err());
    }
}
