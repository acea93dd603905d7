//! Deterministic sampling: every random number is a pure function of
//! (pixel, sample index, dimension, seed), so an image never depends on thread scheduling.
//! `warp` maps uniform numbers to directions and points; `distribution` samples discrete
//! sets in proportion to weights.

pub mod distribution;
pub mod distribution2d;
pub mod warp;

pub use distribution::Distribution1D;
pub use distribution2d::Distribution2D;

/// A stream of uniform numbers in [0, 1) for one pixel sample (or one photon, one cache
/// ray, ...). The stream is keyed; `next_1d` advances the dimension.
#[derive(Clone, Debug)]
pub struct Sampler {
    key: u64,
    dimension: u32,
}

#[inline]
fn mix64(mut z: u64) -> u64 {
    // SplitMix64's finaliser: a bijective avalanche mix of 64 bits.
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

impl Sampler {
    /// The stream for sample `sample_index` of pixel `pixel_index` under `seed`.
    pub fn new(pixel_index: u64, sample_index: u64, seed: u64) -> Self {
        let key = mix64(mix64(mix64(seed ^ 0x5851_f42d_4c95_7f2d) ^ pixel_index) ^ sample_index);
        Sampler { key, dimension: 0 }
    }

    /// A stream keyed by an arbitrary domain tag, for work that is not a pixel sample.
    pub fn for_domain(domain: u64, index: u64, seed: u64) -> Self {
        Sampler::new(domain.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ index, 0, seed)
    }

    #[inline]
    pub fn dimension(&self) -> u32 {
        self.dimension
    }

    #[inline]
    pub fn next_1d(&mut self) -> f32 {
        let bits = mix64(self.key ^ (self.dimension as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15));
        self.dimension += 1;
        // 24 high bits give every representable f32 step in [0, 1) without rounding to 1.
        (bits >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
    }

    #[inline]
    pub fn next_2d(&mut self) -> glam::Vec2 {
        let a = self.next_1d();
        let b = self.next_1d();
        glam::Vec2::new(a, b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_are_deterministic_and_distinct() {
        let mut a = Sampler::new(7, 3, 1);
        let mut b = Sampler::new(7, 3, 1);
        let mut c = Sampler::new(7, 4, 1);
        let xa: Vec<f32> = (0..16).map(|_| a.next_1d()).collect();
        let xb: Vec<f32> = (0..16).map(|_| b.next_1d()).collect();
        let xc: Vec<f32> = (0..16).map(|_| c.next_1d()).collect();
        assert_eq!(xa, xb);
        assert_ne!(xa, xc);
        assert!(xa.iter().all(|&x| (0.0..1.0).contains(&x)));
    }

    #[test]
    fn uniform_mean_and_variance() {
        let n = 200_000;
        let mut sum = 0.0f64;
        let mut sum2 = 0.0f64;
        for i in 0..n {
            let x = Sampler::new(i, 0, 9).next_1d() as f64;
            sum += x;
            sum2 += x * x;
        }
        let mean = sum / n as f64;
        let var = sum2 / n as f64 - mean * mean;
        // Standard error of the mean is 1/sqrt(12 n) ≈ 6.5e-4; 5 sigma.
        assert!((mean - 0.5).abs() < 3.3e-3, "mean {mean}");
        assert!((var - 1.0 / 12.0).abs() < 2e-3, "variance {var}");
    }
}
