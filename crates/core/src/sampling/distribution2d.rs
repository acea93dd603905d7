//! A piecewise-constant distribution on the unit square over a grid of cells (an
//! environment map's pixels), sampled by its marginal over rows and each row's
//! conditional (Pharr, Jakob & Humphreys, PBR 3rd ed. §13.6.7).

use glam::Vec2;

use super::Distribution1D;

#[derive(Clone, Debug, Default)]
pub struct Distribution2D {
    width: usize,
    height: usize,
    rows: Vec<Distribution1D>,
    marginal: Distribution1D,
}

impl Distribution2D {
    /// `weights` are row-major, `width * height` non-negative values.
    pub fn new(weights: &[f32], width: usize, height: usize) -> Self {
        assert_eq!(weights.len(), width * height, "weights must cover the grid");
        let rows: Vec<Distribution1D> = weights.chunks_exact(width.max(1)).map(Distribution1D::new).collect();
        let row_sums: Vec<f32> = rows.iter().map(|r| r.total() as f32).collect();
        Distribution2D { width, height, marginal: Distribution1D::new(&row_sums), rows }
    }

    pub fn is_empty(&self) -> bool {
        self.marginal.is_empty()
    }

    /// A point in [0,1)² and its density with respect to area on the square.
    pub fn sample(&self, u: Vec2) -> Option<(Vec2, f32)> {
        let (row, p_row, v_in) = self.marginal.sample(u.y)?;
        let (col, p_col, u_in) = self.rows[row].sample(u.x)?;
        let point =
            Vec2::new((col as f32 + u_in) / self.width as f32, (row as f32 + v_in) / self.height as f32);
        Some((point, p_row * p_col * (self.width * self.height) as f32))
    }

    /// Density at a point of the square (area measure).
    pub fn pdf(&self, p: Vec2) -> f32 {
        if self.is_empty() {
            return 0.0;
        }
        let col = ((p.x * self.width as f32) as usize).min(self.width - 1);
        let row = ((p.y * self.height as f32) as usize).min(self.height - 1);
        self.marginal.pmf(row) * self.rows[row].pmf(col) * (self.width * self.height) as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sample_density_matches_pdf_and_integrates_to_one() {
        let w = [1.0, 2.0, 0.0, 4.0, 1.0, 1.0];
        let d = Distribution2D::new(&w, 3, 2);
        let mut integral = 0.0;
        for j in 0..2 {
            for i in 0..3 {
                integral += d.pdf(Vec2::new((i as f32 + 0.5) / 3.0, (j as f32 + 0.5) / 2.0)) / 6.0;
            }
        }
        assert!((integral - 1.0).abs() < 1e-5);
        let (p, pdf) = d.sample(Vec2::new(0.3, 0.7)).unwrap();
        assert!((pdf - d.pdf(p)).abs() < 1e-4 * pdf);
        assert_eq!(d.pdf(Vec2::new(0.8, 0.2)), 0.0, "zero-weight cell");
    }
}
