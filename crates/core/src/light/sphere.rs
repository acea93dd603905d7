//! A spherical area light (Mitsuba's `sphere` shape with an `area` emitter), sampled by
//! the cone of directions under which it is seen (PBR 3rd ed. §14.2.2): uniform in solid
//! angle within the cone, which is far better than sampling its tessellated triangles by
//! area for small, intense spheres (Veach's MIS scene). The scene still traces the
//! sphere's triangles; their vertices lie on the sphere and their faces just inside it, so
//! a shadow ray toward a point of the analytic sphere stops before the mesh, and BSDF-
//! sampled rays that hit the mesh are weighted with the cone's density.
//!
//! Emission is from the outside (the mesh's outward winding), radiance `radiance`.

use std::f32::consts::PI;

use glam::{Vec2, Vec3};

use super::LightSample;
use crate::math::Frame;
use crate::Color;

#[derive(Clone, Debug)]
pub struct SphereLight {
    pub center: Vec3,
    pub radius: f32,
    pub radiance: Color,
}

impl SphereLight {
    pub fn power(&self) -> Color {
        self.radiance * PI * 4.0 * PI * self.radius * self.radius
    }

    /// cos of the cone's half-angle as seen from `p`, or `None` inside the sphere.
    #[inline]
    fn cos_theta_max(&self, p: Vec3) -> Option<f32> {
        let d2 = (self.center - p).length_squared();
        let r2 = self.radius * self.radius;
        (d2 > r2 * 1.000_01).then(|| (1.0 - r2 / d2).max(0.0).sqrt())
    }

    pub fn sample(&self, p: Vec3, u: Vec2) -> Option<LightSample> {
        let cos_max = self.cos_theta_max(p)?;
        let to_center = self.center - p;
        let dc = to_center.length();
        let frame = Frame::from_normal(to_center / dc);
        let cos_theta = 1.0 - u.x * (1.0 - cos_max);
        let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
        let phi = 2.0 * PI * u.y;
        let wi = frame.to_world(Vec3::new(sin_theta * phi.cos(), sin_theta * phi.sin(), cos_theta));
        // Nearest intersection of p + t wi with the sphere; at the cone's rim the
        // discriminant may round below zero, then the tangent point is used.
        let b = wi.dot(to_center);
        let disc = b * b - (dc * dc - self.radius * self.radius);
        let t = if disc > 0.0 { b - disc.sqrt() } else { b };
        let q = p + wi * t;
        let n = (q - self.center).normalize_or_zero();
        let pdf = 1.0 / (2.0 * PI * (1.0 - cos_max));
        if !(pdf.is_finite() && t > 0.0) {
            return None;
        }
        Some(LightSample { p: q, n, le: self.radiance, pdf, wi, distance: t, is_delta: false })
    }

    /// Density of `sample` for any direction toward the sphere from `p`.
    pub fn pdf(&self, p: Vec3) -> f32 {
        match self.cos_theta_max(p) {
            Some(cos_max) => 1.0 / (2.0 * PI * (1.0 - cos_max)),
            None => 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_land_on_the_sphere_inside_the_cone() {
        let l = SphereLight { center: Vec3::new(0.0, 0.0, 5.0), radius: 0.5, radiance: Color::ONE };
        for i in 0..1000 {
            let u = Vec2::new((i as f32 + 0.5) / 1000.0, ((i * 7919) % 1000) as f32 / 1000.0);
            let s = l.sample(Vec3::ZERO, u).unwrap();
            assert!(((s.p - l.center).length() - 0.5).abs() < 1e-4);
            assert!(s.n.dot(-s.wi) >= -1e-3, "visible side");
            assert!((s.pdf - l.pdf(Vec3::ZERO)).abs() < 1e-3 * s.pdf);
        }
        // Solid angle of the cone: 2π(1 − cos θmax) = 1 / pdf.
        let cos_max = (1.0f32 - 0.25 / 25.0).sqrt();
        assert!((1.0 / l.pdf(Vec3::ZERO) - 2.0 * PI * (1.0 - cos_max)).abs() < 1e-5);
        assert_eq!(l.pdf(Vec3::new(0.0, 0.0, 5.1)), 0.0, "inside");
    }
}
