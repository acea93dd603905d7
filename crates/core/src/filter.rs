//! Pixel reconstruction filters, applied by importance sampling (pbrt-v4 §8.8): each camera
//! sample's offset from its pixel centre is drawn from the filter itself, so every sample
//! stays in its own pixel with weight 1. The expected image equals the filtered one that
//! Mitsuba's splatting estimates, and pixels stay independent (no sharing across tiles).
//!
//! | filter | parameter | default (Mitsuba 3) | shape |
//! |---|---|---|---|
//! | `box` | — | one pixel | uniform over the pixel |
//! | `tent` | `radius` | 1 | 1 − \|x\|/r per axis |
//! | `gaussian` | `stddev` | 0.5 | exp(−x²/2σ²) − exp(−r²/2σ²) per axis, r = 4σ |

use glam::Vec2;

use crate::sampling::Distribution1D;

/// Bins of the tabulated filter profile used for sampling the Gaussian.
const GAUSSIAN_BINS: usize = 256;

#[derive(Clone, Debug)]
pub enum PixelFilter {
    Box,
    Tent {
        radius: f32,
    },
    /// Tabulated over [-radius, radius]; sampled per axis.
    Gaussian {
        stddev: f32,
        radius: f32,
        table: Distribution1D,
    },
}

impl PixelFilter {
    pub fn tent(radius: f32) -> Self {
        PixelFilter::Tent { radius: radius.max(1e-3) }
    }

    pub fn gaussian(stddev: f32) -> Self {
        let stddev = stddev.max(1e-3);
        let radius = 4.0 * stddev;
        let alpha = -1.0 / (2.0 * stddev * stddev);
        let bias = (alpha * radius * radius).exp();
        let weights: Vec<f32> = (0..GAUSSIAN_BINS)
            .map(|i| {
                let x = -radius + (i as f32 + 0.5) / GAUSSIAN_BINS as f32 * 2.0 * radius;
                ((alpha * x * x).exp() - bias).max(0.0)
            })
            .collect();
        PixelFilter::Gaussian { stddev, radius, table: Distribution1D::new(&weights) }
    }

    /// Offset from the pixel centre for a uniform `u` in [0,1)².
    #[inline]
    pub fn sample_offset(&self, u: Vec2) -> Vec2 {
        match self {
            PixelFilter::Box => u - Vec2::splat(0.5),
            PixelFilter::Tent { radius } => Vec2::new(sample_tent(u.x, *radius), sample_tent(u.y, *radius)),
            PixelFilter::Gaussian { radius, table, .. } => {
                let axis = |u: f32| match table.sample(u) {
                    Some((i, _, within)) => {
                        -radius + (i as f32 + within) / GAUSSIAN_BINS as f32 * 2.0 * radius
                    }
                    None => 0.0,
                };
                Vec2::new(axis(u.x), axis(u.y))
            }
        }
    }
}

/// Inverse CDF of the triangle 1 − |x|/r on [−r, r].
#[inline]
fn sample_tent(u: f32, r: f32) -> f32 {
    if u < 0.5 {
        -r + r * (2.0 * u).sqrt()
    } else {
        r - r * (2.0 - 2.0 * u).max(0.0).sqrt()
    }
}

/// The part of the image to render (Mitsuba's crop window), in pixels of the full image.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CropWindow {
    pub x: u32,
    pub y: u32,
    pub width: u32,
    pub height: u32,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn moments(f: &PixelFilter) -> (f32, f32, f32) {
        let n = 100_000;
        let (mut m1, mut m2, mut max) = (0.0f64, 0.0f64, 0.0f32);
        for i in 0..n {
            let u = (i as f32 + 0.5) / n as f32;
            let x = f.sample_offset(Vec2::new(u, 0.5)).x;
            m1 += x as f64;
            m2 += (x * x) as f64;
            max = max.max(x.abs());
        }
        ((m1 / n as f64) as f32, (m2 / n as f64) as f32, max)
    }

    #[test]
    fn filters_have_the_right_spread() {
        let (m, v, max) = moments(&PixelFilter::Box);
        assert!(m.abs() < 1e-4 && (v - 1.0 / 12.0).abs() < 1e-3 && max <= 0.5);
        // Tent of radius r: variance r²/6.
        let (m, v, max) = moments(&PixelFilter::tent(1.0));
        assert!(m.abs() < 1e-4 && (v - 1.0 / 6.0).abs() < 1e-3 && max <= 1.0, "{m} {v} {max}");
        // Truncated Gaussian at 4σ minus its value there: variance a little under σ².
        let (m, v, max) = moments(&PixelFilter::gaussian(0.5));
        assert!(m.abs() < 1e-3 && v > 0.2 && v < 0.25 && max <= 2.0, "{m} {v} {max}");
    }
}
