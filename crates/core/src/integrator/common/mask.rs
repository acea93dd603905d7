//! Mitsuba's `mask` (an opacity texture α over a surface) as the integrators' paths see
//! it: at a hit on a masked surface the path passes straight through with probability
//! 1 − α(uv), as Mitsuba's `mask` plugin does by stochastic selection, drawing one sampler
//! dimension. Shadow rays see masked surfaces as opaque, so what lies behind a cut-out is
//! reached only by such a pass, which therefore counts as a delta event (no MIS).
//!
//! A path passes at most `MAX_PASS_THROUGHS` times; after that masked surfaces are
//! opaque to it, which only guards against rays caught in stacks of coplanar cut-outs.
//! Photon paths (`crate::photon_map`) pass through masks too, counted against their bounce
//! limit instead.

use crate::geometry::ray::offset_origin;
use crate::geometry::{Ray, SurfaceHit};
use crate::material::Material;
use crate::sampling::Sampler;

/// Most mask pass-throughs along one path.
pub const MAX_PASS_THROUGHS: u32 = 256;

/// The pass-throughs of one path so far.
#[derive(Clone, Copy, Debug, Default)]
pub struct MaskPassThroughs {
    passed: u32,
}

impl MaskPassThroughs {
    /// The ray that continues past `si` if the path passes through `material` there,
    /// else `None` (always `None` without a mask or once the cap is reached, and then no
    /// sampler dimension is drawn).
    pub fn pass(
        &mut self,
        material: &Material,
        si: &SurfaceHit,
        ray: &Ray,
        sampler: &mut Sampler,
    ) -> Option<Ray> {
        if material.opacity.is_none() || self.passed >= MAX_PASS_THROUGHS {
            return None;
        }
        if sampler.next_1d() >= material.opacity_at(si.uv) {
            self.passed += 1;
            Some(Ray::new(offset_origin(si.p, si.ng, ray.d), ray.d))
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use glam::{Vec2, Vec3};

    use super::*;
    use crate::texture::Texture;
    use crate::Color;

    fn hit() -> SurfaceHit {
        SurfaceHit { p: Vec3::ZERO, t: 1.0, ng: Vec3::Z, ns: Vec3::Z, uv: Vec2::splat(0.5), prim: 0 }
    }

    #[test]
    fn passes_with_probability_one_minus_opacity_and_stops_at_the_cap() {
        let ray = Ray::new(Vec3::new(0.0, 0.0, 1.0), -Vec3::Z);
        let mut masked = Material::diffuse(Color::splat(0.5));
        masked.opacity = Some(Texture::Constant(Color::splat(0.3)));
        let n = 20_000;
        let passed = (0..n)
            .filter(|&i| {
                let mut sampler = Sampler::for_domain(i, 0, 9);
                MaskPassThroughs::default().pass(&masked, &hit(), &ray, &mut sampler).is_some()
            })
            .count();
        // Binomial: sd = sqrt(0.21 / n) = 0.0032; 5 sd.
        let rate = passed as f64 / n as f64;
        assert!((rate - 0.7).abs() < 0.017, "pass rate {rate}");
        // A pass continues along the ray from just beyond the surface.
        let mut sampler = Sampler::for_domain(0, 0, 9);
        let mut opaque_nowhere = masked.clone();
        opaque_nowhere.opacity = Some(Texture::Constant(Color::ZERO));
        let beyond = MaskPassThroughs::default().pass(&opaque_nowhere, &hit(), &ray, &mut sampler).unwrap();
        assert_eq!(beyond.d, ray.d);
        assert!(beyond.o.z < 0.0 && beyond.o.z > -1e-3);
        // After MAX_PASS_THROUGHS passes the surface is opaque, and no dimension is drawn.
        let mut masks = MaskPassThroughs::default();
        assert!(
            (0..MAX_PASS_THROUGHS).all(|_| masks.pass(&opaque_nowhere, &hit(), &ray, &mut sampler).is_some())
        );
        let mut probe = sampler.clone();
        assert!(masks.pass(&opaque_nowhere, &hit(), &ray, &mut sampler).is_none());
        assert_eq!(sampler.next_1d(), probe.next_1d(), "the capped test drew a dimension");
        // Without a mask: never passes, draws nothing.
        let plain = Material::diffuse(Color::splat(0.5));
        let mut probe = sampler.clone();
        assert!(MaskPassThroughs::default().pass(&plain, &hit(), &ray, &mut sampler).is_none());
        assert_eq!(sampler.next_1d(), probe.next_1d());
    }
}
