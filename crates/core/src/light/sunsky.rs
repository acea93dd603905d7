//! An analytic sun and sky around the scene, matching Mitsuba 3.9.1's `sunsky` emitter in
//! its RGB variants: the Hosek–Wilkie sky (L. Hosek & A. Wilkie, "An Analytic Model for
//! Full Spectral Sky-Dome Radiance", SIGGRAPH 2012) for a turbidity, a ground albedo and
//! the sun's elevation, plus the sun as a uniform disk (model and data: `sunsky_model.rs`).
//! Below the horizon it is black, as in Mitsuba (no ground); with the sun below the horizon
//! the whole emitter is black.
//!
//! | parameter | default | meaning |
//! |---|---|---|
//! | `turbidity` | 3 | haze, 1–10 |
//! | `albedo` | 0.3 | ground albedo (per channel, 0–1) |
//! | `sun_direction` | — | world direction toward the sun (instead of time and place) |
//! | `latitude`, `longitude`, `timezone` | 35.6894, 139.6917, 9 | Tokyo |
//! | `year`, `month`, `day` | 2010, 7, 10 | |
//! | `hour`, `minute`, `second` | 15, 0, 0 | local time |
//! | `sun_scale`, `sky_scale` | 1, 1 | multiply the sun's and the sky's radiance |
//! | `sun_aperture` | 0.5358 | sun's full angle in degrees; its irradiance is kept |
//! | `to_world` | identity | rotation; locally +z is up, +x south, +y west |
//!
//! Scene snippet: `<emitter type="sunsky"><float name="hour" value="17.5"/>
//! <float name="sun_scale" value="8"/></emitter>`
//!
//! Differences from Mitsuba: `complex_sun` (limb darkening, off by default) is not
//! implemented; sampling uses a tabulated sky (luminance × solid angle on a 256 × 64 grid
//! over azimuth and cos θ, built at load time) instead of Mitsuba's truncated Gaussian
//! mixtures, mixed with a uniform cone over the sun's disk in proportion to their powers.

use std::f32::consts::{PI, TAU};

use glam::{Mat3, Vec2, Vec3};

use super::sunsky_model::{self as model, SkyChannel};
use super::LightSample;
use crate::math::{luminance, Frame};
use crate::sampling::Distribution2D;
use crate::Color;

/// Sky sampling grid: columns over azimuth φ ∈ [0, 2π), rows over cos θ ∈ [0, 1].
const GRID_PHI: usize = 256;
const GRID_Z: usize = 64;

/// What a [`SunSkyLight`] is built from (Mitsuba's parameters, already resolved).
#[derive(Clone, Copy, Debug)]
pub struct SunSkyParams {
    pub turbidity: f32,
    pub albedo: Color,
    /// Toward the sun, in the local frame (+z up); normalised on use.
    pub sun_local: Vec3,
    pub sun_scale: f32,
    pub sky_scale: f32,
    /// Full angle of the sun's disk, degrees.
    pub sun_aperture_degrees: f32,
    /// Local to world; a rotation (possibly improper).
    pub to_world: Mat3,
}

impl Default for SunSkyParams {
    fn default() -> Self {
        SunSkyParams {
            turbidity: 3.0,
            albedo: Color::splat(0.3),
            sun_local: model::solar_direction(&model::SolarTime::default()),
            sun_scale: 1.0,
            sky_scale: 1.0,
            sun_aperture_degrees: model::DEFAULT_SUN_APERTURE_DEGREES,
            to_world: Mat3::IDENTITY,
        }
    }
}

#[derive(Clone, Debug)]
pub struct SunSkyLight {
    to_world: Mat3,
    to_local: Mat3,
    sun: Vec3,
    sun_frame: Frame,
    sky: [SkyChannel; 3],
    sky_scale: f32,
    /// Scaled disk radiance (zero when the sun is off or below the horizon).
    sun_radiance: Color,
    cos_sun: f32,
    /// False when the sun is below the horizon: everything is black.
    lit: bool,
    distribution: Distribution2D,
    /// Probability of sampling the sky rather than the sun.
    p_sky: f32,
    /// ∫ L dω over the sphere (sky, and sun).
    sky_integral: Color,
    sun_integral: Color,
}

impl SunSkyLight {
    pub fn new(p: &SunSkyParams) -> Self {
        let sun = p.sun_local.try_normalize().unwrap_or(Vec3::Z);
        let elevation = sun.z.clamp(-1.0, 1.0).asin();
        let lit = sun.z >= 0.0;
        let half = model::sun_half_angle(p.sun_aperture_degrees);
        let sun_radiance = if lit && p.sun_scale > 0.0 {
            model::sun_radiance(p.turbidity, elevation) * (p.sun_scale * model::sun_area_ratio(half))
        } else {
            Color::ZERO
        };
        let mut light = SunSkyLight {
            to_world: p.to_world,
            to_local: p.to_world.inverse(),
            sun,
            sun_frame: Frame::from_normal(sun),
            sky: model::sky_channels(p.turbidity, p.albedo, elevation),
            sky_scale: if lit { p.sky_scale.max(0.0) } else { 0.0 },
            sun_radiance,
            cos_sun: half.cos(),
            lit,
            distribution: Distribution2D::default(),
            p_sky: 0.0,
            sky_integral: Color::ZERO,
            sun_integral: Color::ZERO,
        };
        light.build_sampling();
        light
    }

    fn build_sampling(&mut self) {
        if self.sky_scale <= 0.0 && self.sun_radiance == Color::ZERO {
            return;
        }
        let cell_solid_angle = TAU / (GRID_PHI * GRID_Z) as f32;
        let mut weights = Vec::with_capacity(GRID_PHI * GRID_Z);
        let mut integral = Color::ZERO;
        for row in 0..GRID_Z {
            let z = (row as f32 + 0.5) / GRID_Z as f32;
            let r = (1.0 - z * z).max(0.0).sqrt();
            for col in 0..GRID_PHI {
                let (s, c) = ((col as f32 + 0.5) / GRID_PHI as f32 * TAU).sin_cos();
                let l = self.sky_local(Vec3::new(r * c, r * s, z));
                integral += l * cell_solid_angle;
                weights.push(luminance(l).max(0.0));
            }
        }
        // A floor keeps every upper direction reachable.
        let mean = weights.iter().sum::<f32>() / weights.len() as f32;
        for w in &mut weights {
            *w += 1e-3 * mean;
        }
        self.sky_integral = integral;
        let sun_solid_angle = TAU * (1.0 - self.cos_sun);
        self.sun_integral = self.sun_radiance * sun_solid_angle;
        let (sky_w, sun_w) = (luminance(integral).max(0.0), luminance(self.sun_integral).max(0.0));
        if sky_w + sun_w > 0.0 {
            self.p_sky = sky_w / (sky_w + sun_w);
        }
        if self.p_sky > 0.0 {
            self.distribution = Distribution2D::new(&weights, GRID_PHI, GRID_Z);
        }
    }

    /// Sky radiance (scaled) toward local direction `v`, z ≥ 0.
    fn sky_local(&self, v: Vec3) -> Color {
        if self.sky_scale <= 0.0 {
            return Color::ZERO;
        }
        model::sky_radiance(&self.sky, v.z, model::unit_angle(self.sun, v)) * self.sky_scale
    }

    fn le_local(&self, v: Vec3) -> Color {
        if !self.lit || v.z < 0.0 {
            return Color::ZERO;
        }
        let mut l = self.sky_local(v);
        if self.sun.dot(v) >= self.cos_sun {
            l += self.sun_radiance;
        }
        l
    }

    fn local(&self, w: Vec3) -> Vec3 {
        (self.to_local * w).normalize_or_zero()
    }

    /// Sun direction in world space.
    pub fn sun_direction(&self) -> Vec3 {
        (self.to_world * self.sun).normalize_or_zero()
    }

    /// Radiance arriving along `-w`, i.e. seen looking in direction `w`.
    pub fn le(&self, w: Vec3) -> Color {
        self.le_local(self.local(w))
    }

    fn pdf_local(&self, v: Vec3) -> f32 {
        if v.z < 0.0 {
            return 0.0;
        }
        let mut pdf = 0.0;
        if self.p_sky > 0.0 {
            let mut phi = v.y.atan2(v.x);
            if phi < 0.0 {
                phi += TAU;
            }
            let uv = Vec2::new(phi / TAU, v.z);
            pdf += self.p_sky * self.distribution.pdf(uv) / TAU;
        }
        if self.p_sky < 1.0 && self.sun.dot(v) >= self.cos_sun {
            pdf += (1.0 - self.p_sky) / (TAU * (1.0 - self.cos_sun));
        }
        pdf
    }

    /// Solid-angle density of `sample` toward world direction `w`.
    pub fn pdf(&self, w: Vec3) -> f32 {
        self.pdf_local(self.local(w))
    }

    pub fn sample(&self, u: Vec2) -> Option<LightSample> {
        if !(self.p_sky > 0.0 || self.sun_radiance != Color::ZERO) {
            return None;
        }
        let local = if u.x < self.p_sky {
            let u = Vec2::new(u.x / self.p_sky, u.y);
            let (uv, _) = self.distribution.sample(u)?;
            let z = uv.y.clamp(0.0, 1.0);
            let r = (1.0 - z * z).max(0.0).sqrt();
            let (s, c) = (uv.x * TAU).sin_cos();
            Vec3::new(r * c, r * s, z)
        } else {
            let u = Vec2::new(((u.x - self.p_sky) / (1.0 - self.p_sky)).min(1.0), u.y);
            let cos_t = 1.0 - u.x * (1.0 - self.cos_sun);
            let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
            let (s, c) = (u.y * TAU).sin_cos();
            self.sun_frame.to_world(Vec3::new(sin_t * c, sin_t * s, cos_t)).normalize()
        };
        if local.z < 0.0 {
            return None;
        }
        let pdf = self.pdf_local(local);
        if !(pdf > 0.0) {
            return None;
        }
        let wi = (self.to_world * local).normalize();
        let le = self.le_local(local);
        Some(LightSample {
            p: Vec3::ZERO,
            n: Vec3::ZERO,
            le,
            pdf,
            wi,
            distance: f32::INFINITY,
            is_delta: false,
        })
    }

    /// Power through the scene's bounding sphere: π r² ∫ L dω (channels clamped at zero;
    /// Mitsuba's RGB sun can be slightly negative in blue when it is low).
    pub fn power(&self, scene_radius: f32) -> Color {
        ((self.sky_integral + self.sun_integral) * (PI * scene_radius * scene_radius)).max(Color::ZERO)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn light(elevation_deg: f32, to_world: Mat3) -> SunSkyLight {
        let e = elevation_deg.to_radians();
        SunSkyLight::new(&SunSkyParams {
            sun_local: Vec3::new(e.cos() * 0.6, e.cos() * 0.8, e.sin()),
            to_world,
            ..Default::default()
        })
    }

    #[test]
    fn black_below_the_horizon_and_bright_in_the_sun() {
        let rot = Mat3::from_rotation_x(-std::f32::consts::FRAC_PI_2);
        let l = light(20.0, rot);
        assert_eq!(l.le(rot * Vec3::new(0.0, 0.3, -1.0).normalize()), Color::ZERO);
        let sun = l.sun_direction();
        assert!(luminance(l.le(sun)) > 1000.0 * luminance(l.le(rot * Vec3::Z)));
        assert!(l.pdf(sun) > 100.0 && l.pdf(rot * -Vec3::Z) == 0.0);
    }

    #[test]
    fn sample_pdf_and_radiance_agree_with_le_and_pdf() {
        let l = light(1.7, Mat3::from_rotation_z(0.4));
        for k in 0..64 {
            let u = Vec2::new((k as f32 + 0.5) / 64.0, ((k * 37) % 64) as f32 / 64.0 + 0.004);
            let Some(s) = l.sample(u) else { continue };
            assert!((s.pdf - l.pdf(s.wi)).abs() <= 1e-3 * s.pdf, "{} vs {}", s.pdf, l.pdf(s.wi));
            assert!((s.le - l.le(s.wi)).abs().max_element() <= 1e-3 * s.le.abs().max_element().max(1e-6));
        }
    }

    #[test]
    fn sun_below_the_horizon_is_dark() {
        let l = light(-5.0, Mat3::IDENTITY);
        assert_eq!(l.le(Vec3::Z), Color::ZERO);
        assert!(l.sample(Vec2::new(0.3, 0.3)).is_none());
        assert_eq!(l.power(1.0), Color::ZERO);
    }
}
