//! A discrete distribution over indices, proportional to non-negative weights
//! (light selection by power, triangle selection by area).

/// Piecewise-constant discrete distribution with an inverted CDF.
#[derive(Clone, Debug, Default)]
pub struct Distribution1D {
    cdf: Vec<f32>,
    pmf: Vec<f32>,
    total: f64,
}

impl Distribution1D {
    /// Weights must be finite and non-negative; an all-zero (or empty) set gives an empty
    /// distribution that samples nothing.
    pub fn new(weights: &[f32]) -> Self {
        let mut total = 0.0f64;
        let mut cdf = Vec::with_capacity(weights.len());
        for &w in weights {
            let w = if w.is_finite() && w > 0.0 { w as f64 } else { 0.0 };
            total += w;
            cdf.push(total);
        }
        if total <= 0.0 {
            return Distribution1D::default();
        }
        let pmf = weights
            .iter()
            .map(|&w| if w.is_finite() && w > 0.0 { (w as f64 / total) as f32 } else { 0.0 })
            .collect();
        let cdf = cdf.into_iter().map(|c| (c / total) as f32).collect();
        Distribution1D { cdf, pmf, total }
    }

    pub fn is_empty(&self) -> bool {
        self.cdf.is_empty()
    }

    pub fn len(&self) -> usize {
        self.cdf.len()
    }

    /// Sum of the weights given at construction.
    pub fn total(&self) -> f64 {
        self.total
    }

    #[inline]
    pub fn pmf(&self, index: usize) -> f32 {
        self.pmf.get(index).copied().unwrap_or(0.0)
    }

    /// Picks an index for `u` in [0, 1); returns (index, probability, `u` rescaled to
    /// [0, 1) within the chosen bin, so it can be reused).
    #[inline]
    pub fn sample(&self, u: f32) -> Option<(usize, f32, f32)> {
        if self.cdf.is_empty() {
            return None;
        }
        let mut index = self.cdf.partition_point(|&c| c <= u).min(self.cdf.len() - 1);
        // Skip zero-weight bins that rounding could land on.
        while self.pmf[index] == 0.0 && index + 1 < self.cdf.len() {
            index += 1;
        }
        let lo = if index == 0 { 0.0 } else { self.cdf[index - 1] };
        let width = self.cdf[index] - lo;
        let u_rescaled = if width > 0.0 { ((u - lo) / width).clamp(0.0, 0.999_999_94) } else { 0.0 };
        Some((index, self.pmf[index], u_rescaled))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_in_proportion_to_weights() {
        let d = Distribution1D::new(&[1.0, 0.0, 3.0]);
        let mut counts = [0usize; 3];
        let n = 40_000;
        for i in 0..n {
            let (k, p, ur) = d.sample((i as f32 + 0.5) / n as f32).unwrap();
            assert!((0.0..1.0).contains(&ur));
            assert_eq!(p, d.pmf(k));
            counts[k] += 1;
        }
        assert_eq!(counts[1], 0);
        assert!((counts[0] as f32 / n as f32 - 0.25).abs() < 1e-3);
        assert!((d.pmf(2) - 0.75).abs() < 1e-6);
    }

    #[test]
    fn empty_and_zero_weights_sample_nothing() {
        assert!(Distribution1D::new(&[]).sample(0.3).is_none());
        assert!(Distribution1D::new(&[0.0, f32::NAN]).sample(0.3).is_none());
    }
}
