//! One irradiance-cache record (Ward, Rubinstein & Clear 1988; gradients from Ward &
//! Heckbert 1992) and its first-order extrapolation to a nearby point.

use glam::Vec3;

use crate::Color;

/// A cached irradiance sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Record {
    pub p: Vec3,
    /// Unit shading normal on the side that was gathered.
    pub n: Vec3,
    /// Indirect irradiance E (W/m²) on that side.
    pub e: Color,
    /// Influence radius (world units; `weight` module docs).
    pub radius: f32,
    /// Rotational gradient of each channel (r, g, b): dE/dα for a rotation of the normal
    /// by α about a unit axis a is a·grad_r.
    pub grad_r: [Vec3; 3],
    /// Translational gradient of each channel, in the record's tangent plane.
    pub grad_t: [Vec3; 3],
}

impl Record {
    /// E at `x` with unit normal `n` by Ward & Heckbert's first-order extrapolation,
    /// E_i + (n_i × n)·∇_r E_i + (x − x_i)·∇_t E_i, each channel clamped at 0; just E_i
    /// without `gradients`.
    #[inline]
    pub fn extrapolate(&self, x: Vec3, n: Vec3, gradients: bool) -> Color {
        if !gradients {
            return self.e;
        }
        let axis = self.n.cross(n);
        let dx = x - self.p;
        let c = |k: usize| (self.e[k] + axis.dot(self.grad_r[k]) + dx.dot(self.grad_t[k])).max(0.0);
        Color::new(c(0), c(1), c(2))
    }

    /// The luminance-weighted translational gradient (for the gradient limit).
    pub fn luminance_grad_t(grad_t: &[Vec3; 3]) -> Vec3 {
        grad_t[0] * 0.2126 + grad_t[1] * 0.7152 + grad_t[2] * 0.0722
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extrapolation_is_first_order_and_clamped() {
        let r = Record {
            p: Vec3::ZERO,
            n: Vec3::Y,
            e: Color::new(1.0, 2.0, 0.1),
            radius: 1.0,
            grad_r: [Vec3::Z, Vec3::ZERO, Vec3::ZERO],
            grad_t: [Vec3::X, Vec3::new(-1.0, 0.0, 0.0), Vec3::new(-1.0, 0.0, 0.0)],
        };
        let x = Vec3::new(0.5, 0.0, 0.0);
        let e = r.extrapolate(x, Vec3::Y, true);
        assert!((e - Color::new(1.5, 1.5, 0.0)).length() < 1e-6, "{e}");
        assert_eq!(r.extrapolate(x, Vec3::Y, false), r.e);
        // Tilting the normal toward +x: axis Y × n points along −z, so the red channel
        // (grad_r = +z) falls by sin of the angle.
        let n = Vec3::new(0.1f32.sin(), 0.1f32.cos(), 0.0);
        let e = r.extrapolate(Vec3::ZERO, n, true);
        assert!((e.x - (1.0 - 0.1f32.sin())).abs() < 1e-6, "{e}");
    }
}
