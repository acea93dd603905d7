//! Error metrics between a render and a reference, as defined in the references' README:
//!
//! - relMSE = mean over pixels and channels of (x − r)² / (r² + ε), ε = 0.01;
//! - robust relMSE: both images box-downsampled 4x, then the per-block relMSE averaged over
//!   all blocks but the worst 0.1% (residual fireflies in references would swamp it);
//! - mean-luminance ratio mean(Y(x)) / mean(Y(r)), Y = 0.2126 R + 0.7152 G + 0.0722 B.

use glam::Vec3;

use super::{Image, ImageError};
use crate::math::luminance;

pub const REL_MSE_EPSILON: f32 = 0.01;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Comparison {
    pub rmse: f64,
    pub rel_mse: f64,
    pub robust_rel_mse: f64,
    pub mean_luminance_ratio: f64,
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
    Ok(Comparison {
        rmse: (se / n).sqrt(),
        rel_mse: rel_mse(image, reference)?,
        robust_rel_mse: robust_rel_mse(image, reference)?,
        mean_luminance_ratio: if lr > 0.0 { ly / lr } else { f64::NAN },
        nonfinite_pixels: nonfinite,
    })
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
    fn size_mismatch_is_an_error() {
        assert!(compare(&Image::new(2, 2), &Image::new(2, 3)).is_err());
    }
}
