//! The size of a pixel in the world, by which screen-space caches (irradiance-cache
//! radii, the pixels' near sums) measure distances.

use glam::{Vec2, Vec3};

use crate::camera::Camera;

/// The world size of one pixel at a point: its distance to the eye times the angle
/// between the rays through two neighbouring pixels at the image centre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PixelFootprint {
    pub eye: Vec3,
    pub angle: f32,
}

impl PixelFootprint {
    pub fn from_camera(camera: &Camera) -> Self {
        let c = Vec2::new(camera.width as f32 * 0.5, camera.height as f32 * 0.5);
        let (a, b) = (camera.generate_ray(c).d, camera.generate_ray(c + Vec2::X).d);
        PixelFootprint { eye: camera.origin(), angle: (b - a).length() }
    }

    #[inline]
    pub fn at(&self, p: Vec3) -> f32 {
        (p - self.eye).length() * self.angle
    }
}
