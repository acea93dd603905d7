//! Photon emission (Jensen 2001, §5.1): a light is chosen with the scene's light-selection
//! distribution (`LightSet::select`, the same as next-event estimation uses), then a ray
//! leaving it with power Φ = Le cos θ / (p_select · p_area · p_dir), so that the mean of Φ
//! over emitted photons is the total power of the scene's lights.
//!
//! | light | origin | direction | Φ (before 1/p_select) |
//! |---|---|---|---|
//! | area (triangle) | uniform by area | cosine about the front normal | Le π A |
//! | sphere | uniform on the sphere | cosine about the outward normal | Le π 4πR² |
//! | point | the point | uniform sphere | 4π I |
//! | spot | the point | uniform in the cutoff cone | I falloff(ω) 2π(1 − cos θ_cutoff) |
//! | directional | uniform on a disc of the scene's bounding radius R, facing the light, behind the scene | the light's | E π R² |
//! | constant, envmap, sunsky | as directional, for a direction sampled by the light | −ω_light | Le(ω) π R² / p(ω) |
//!
//! Every emission uses exactly 5 sampler dimensions (selection, 2 for the position, 2 for
//! the direction), so the rest of a photon's stream does not depend on the light it left.

use std::f32::consts::PI;

use glam::{Vec2, Vec3};

use crate::geometry::ray::offset_origin;
use crate::geometry::Ray;
use crate::light::{Light, LightSample};
use crate::math::Frame;
use crate::sampling::warp::{
    square_to_cosine_hemisphere, square_to_disk_concentric, square_to_triangle_barycentric,
    square_to_uniform_sphere,
};
use crate::sampling::Sampler;
use crate::scene::Scene;
use crate::Color;

/// A photon leaving a light: its ray (unit direction) and its power Φ (W, per channel).
#[derive(Clone, Copy, Debug)]
pub struct EmittedPhoton {
    pub ray: Ray,
    pub power: Color,
}

/// The sphere bounding the scene, through which lights at infinity send their photons.
#[derive(Clone, Copy, Debug)]
pub struct BoundingSphere {
    pub center: Vec3,
    pub radius: f32,
}

impl BoundingSphere {
    pub fn of_scene(scene: &Scene) -> Self {
        let (lo, hi) = scene.bounds();
        if lo.is_finite() && hi.is_finite() {
            BoundingSphere { center: 0.5 * (lo + hi), radius: (0.5 * (hi - lo).length()).max(1e-6) }
        } else {
            BoundingSphere { center: Vec3::ZERO, radius: 1.0 }
        }
    }

    /// A ray travelling along `d` from a uniform point of the disc facing `-d` at distance
    /// R behind the centre; returns the ray and the disc's area πR².
    fn disc_ray(&self, d: Vec3, u: Vec2) -> (Ray, f32) {
        let frame = Frame::from_normal(d);
        let disc = square_to_disk_concentric(u) * self.radius;
        let o = self.center + frame.to_world(Vec3::new(disc.x, disc.y, 0.0)) - d * self.radius * 1.001;
        (Ray::new(o, d), PI * self.radius * self.radius)
    }
}

/// Emits one photon from the scene's lights, or `None` (no light, or a zero-power sample).
pub fn emit(scene: &Scene, bounds: &BoundingSphere, sampler: &mut Sampler) -> Option<EmittedPhoton> {
    let u_select = sampler.next_1d();
    let u_pos = sampler.next_2d();
    let u_dir = sampler.next_2d();
    let (index, pmf) = scene.lights.select(u_select)?;
    if !(pmf > 0.0) {
        return None;
    }
    let (ray, power) = match &scene.lights.lights[index] {
        Light::Area(l) => {
            let [a, b, c] = scene.geometry.vertices(l.prim);
            let cross = (b - a).cross(c - a);
            let area = 0.5 * cross.length();
            if !(area > 0.0) {
                return None;
            }
            let n = cross / (2.0 * area);
            let bary = square_to_triangle_barycentric(u_pos);
            let q = a * (1.0 - bary.x - bary.y) + b * bary.x + c * bary.y;
            let d = Frame::from_normal(n).to_world(square_to_cosine_hemisphere(u_dir));
            let [ia, ib, ic] = scene.geometry.triangles[l.prim as usize].map(|i| i as usize);
            let uvs = &scene.geometry.uvs;
            let uv = uvs[ia] * (1.0 - bary.x - bary.y) + uvs[ib] * bary.x + uvs[ic] * bary.y;
            (Ray::new(offset_origin(q, n, d), d), l.le(n, d, uv) * (PI * area))
        }
        Light::Sphere(l) => {
            let n = square_to_uniform_sphere(u_pos);
            let q = l.center + n * l.radius;
            let d = Frame::from_normal(n).to_world(square_to_cosine_hemisphere(u_dir));
            (Ray::new(offset_origin(q, n, d), d), l.radiance * (PI * 4.0 * PI * l.radius * l.radius))
        }
        Light::Point(l) => {
            let d = square_to_uniform_sphere(u_dir);
            (Ray::new(l.position, d), l.intensity * (4.0 * PI))
        }
        Light::Spot(l) => {
            let cos_max = l.cutoff.cos();
            let cos_theta = 1.0 - u_dir.x * (1.0 - cos_max);
            let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
            let phi = 2.0 * PI * u_dir.y;
            let d = Frame::from_normal(l.axis).to_world(Vec3::new(
                sin_theta * phi.cos(),
                sin_theta * phi.sin(),
                cos_theta,
            ));
            let solid_angle = 2.0 * PI * (1.0 - cos_max);
            (Ray::new(l.position, d), l.intensity * (l.falloff(d) * solid_angle))
        }
        Light::Directional(l) => {
            let (ray, area) = bounds.disc_ray(l.direction, u_pos);
            (ray, l.irradiance * area)
        }
        Light::Constant(l) => infinite(bounds, l.sample(u_dir), u_pos)?,
        Light::Envmap(l) => infinite(bounds, l.sample(u_dir), u_pos)?,
        Light::SunSky(l) => infinite(bounds, l.sample(u_dir), u_pos)?,
    };
    let power = power / pmf;
    (power.is_finite() && power.max_element() > 0.0 && ray.d.is_finite())
        .then_some(EmittedPhoton { ray, power })
}

/// A photon of a light at infinity that sampled the direction `s.wi` toward itself.
fn infinite(bounds: &BoundingSphere, s: Option<LightSample>, u_pos: Vec2) -> Option<(Ray, Color)> {
    let s = s?;
    if !(s.pdf > 0.0) {
        return None;
    }
    let (ray, area) = bounds.disc_ray(-s.wi, u_pos);
    Some((ray, s.le * (area / s.pdf)))
}
