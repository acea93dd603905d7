//! The pinhole perspective camera, in Mitsuba's conventions so scene files mean the same
//! thing here: camera space looks down +z with +y up and +x to the image's left;
//! `to_world` may mirror. The field of view is measured along `fov_axis`.
//!
//! | parameter | default | meaning |
//! |---|---|---|
//! | `fov` | — | full field of view, degrees |
//! | `fov_axis` | `x` | `x`, `y`, `diagonal`, `smaller` or `larger` |
//! | `near_clip`, `far_clip` | 0.01, 10000 | distances along the view axis |

use glam::{Mat4, Vec2, Vec3};

use crate::geometry::Ray;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FovAxis {
    X,
    Y,
    Diagonal,
    Smaller,
    Larger,
}

#[derive(Clone, Debug)]
pub struct Camera {
    pub to_world: Mat4,
    pub width: u32,
    pub height: u32,
    /// tan of the half field of view along x and y.
    tan_half: Vec2,
    near_clip: f32,
    far_clip: f32,
    origin: Vec3,
}

#[derive(Debug, thiserror::Error)]
pub enum CameraError {
    #[error("field of view {0}° is outside (0°, 180°)")]
    BadFov(f32),
    #[error("image size {0}x{1} is invalid")]
    BadSize(u32, u32),
    #[error("near_clip {0} and far_clip {1} must satisfy 0 < near < far")]
    BadClip(f32, f32),
    #[error("the camera transform is not invertible or not finite")]
    BadTransform,
}

impl Camera {
    pub fn new(
        to_world: Mat4,
        fov_degrees: f32,
        fov_axis: FovAxis,
        width: u32,
        height: u32,
        near_clip: f32,
        far_clip: f32,
    ) -> Result<Self, CameraError> {
        if !(fov_degrees > 0.0 && fov_degrees < 180.0) {
            return Err(CameraError::BadFov(fov_degrees));
        }
        if width == 0 || height == 0 {
            return Err(CameraError::BadSize(width, height));
        }
        if !(near_clip > 0.0 && far_clip > near_clip) {
            return Err(CameraError::BadClip(near_clip, far_clip));
        }
        if !to_world.is_finite() || to_world.determinant().abs() < 1e-12 {
            return Err(CameraError::BadTransform);
        }
        let aspect = width as f32 / height as f32;
        let t = (fov_degrees.to_radians() * 0.5).tan();
        let axis = match fov_axis {
            FovAxis::Smaller if width <= height => FovAxis::X,
            FovAxis::Smaller => FovAxis::Y,
            FovAxis::Larger if width >= height => FovAxis::X,
            FovAxis::Larger => FovAxis::Y,
            a => a,
        };
        let tan_half = match axis {
            FovAxis::X => Vec2::new(t, t / aspect),
            FovAxis::Y => Vec2::new(t * aspect, t),
            _ => {
                // The diagonal half-extent is t; split it in proportion to the sides.
                let diag = (aspect * aspect + 1.0).sqrt();
                Vec2::new(t * aspect / diag, t / diag)
            }
        };
        let origin = to_world.transform_point3(Vec3::ZERO);
        Ok(Camera { to_world, width, height, tan_half, near_clip, far_clip, origin })
    }

    /// The primary ray through film position `film` (pixels; (0,0) is the top-left corner
    /// of the top-left pixel).
    #[inline]
    pub fn generate_ray(&self, film: Vec2) -> Ray {
        let u = film.x / self.width as f32;
        let v = film.y / self.height as f32;
        let local = Vec3::new((1.0 - 2.0 * u) * self.tan_half.x, (1.0 - 2.0 * v) * self.tan_half.y, 1.0);
        // Clip planes are depths along the view axis; local.z = 1, so depth z is at
        // distance z·|local| along the normalised ray.
        let len = local.length();
        let d = self.to_world.transform_vector3(local).normalize();
        Ray { o: self.origin, d, t_min: self.near_clip * len, t_max: self.far_clip * len }
    }

    pub fn origin(&self) -> Vec3 {
        self.origin
    }

    /// The film position (pixels) a world point projects to, the inverse of
    /// `generate_ray`; `None` behind the camera or outside the film.
    pub fn project(&self, p: Vec3) -> Option<Vec2> {
        let local = self.to_world.inverse().transform_point3(p);
        if !(local.z > 0.0) {
            return None;
        }
        let u = 0.5 * (1.0 - local.x / (local.z * self.tan_half.x));
        let v = 0.5 * (1.0 - local.y / (local.z * self.tan_half.y));
        let film = Vec2::new(u * self.width as f32, v * self.height as f32);
        let inside =
            (0.0..self.width as f32).contains(&film.x) && (0.0..self.height as f32).contains(&film.y);
        inside.then_some(film)
    }

    /// A camera that looks at a bounding box from outside (for files without a camera):
    /// from the box's centre, back along -z by enough to fit the box in a 40° view.
    pub fn framing(lo: Vec3, hi: Vec3, width: u32, height: u32) -> Result<Self, CameraError> {
        let center = (lo + hi) * 0.5;
        let radius = ((hi - lo).length() * 0.5).max(1e-3);
        let fov: f32 = 40.0;
        let distance = radius / (fov.to_radians() * 0.5).sin();
        let eye = center + Vec3::new(0.0, 0.0, distance);
        // Mitsuba's look-at: columns (left, up, forward, origin).
        let forward = (center - eye).normalize();
        let left = Vec3::Y.cross(forward).normalize();
        let up = forward.cross(left);
        let to_world =
            Mat4::from_cols(left.extend(0.0), up.extend(0.0), forward.extend(0.0), eye.extend(1.0));
        let near = (distance - radius).max(distance * 1e-4);
        Camera::new(to_world, fov, FovAxis::Smaller, width, height, near, distance + 2.0 * radius)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn look_at(origin: Vec3, target: Vec3, up: Vec3) -> Mat4 {
        let forward = (target - origin).normalize();
        let left = up.cross(forward).normalize();
        let up = forward.cross(left);
        Mat4::from_cols(left.extend(0.0), up.extend(0.0), forward.extend(0.0), origin.extend(1.0))
    }

    #[test]
    fn centre_ray_looks_at_target_and_corners_match_the_fov() {
        let m = look_at(Vec3::new(0.0, 0.0, -5.0), Vec3::ZERO, Vec3::Y);
        let cam = Camera::new(m, 90.0, FovAxis::X, 200, 100, 0.1, 100.0).unwrap();
        let r = cam.generate_ray(Vec2::new(100.0, 50.0));
        assert!((r.d - Vec3::Z).length() < 1e-6);
        // Left edge of the image: 45° to the camera's left, up × forward = +x here.
        let left = cam.generate_ray(Vec2::new(0.0, 50.0));
        assert!((left.d.x - std::f32::consts::FRAC_1_SQRT_2).abs() < 1e-5, "{}", left.d);
        let top = cam.generate_ray(Vec2::new(100.0, 0.0));
        assert!(top.d.y > 0.0, "top of the image looks up");
        assert!((top.d.y / top.d.z - 0.5).abs() < 1e-5);
    }

    #[test]
    fn project_inverts_generate_ray() {
        let m = look_at(Vec3::new(1.0, 2.0, -5.0), Vec3::new(0.2, 0.0, 0.0), Vec3::Y);
        let cam = Camera::new(m, 60.0, FovAxis::Y, 160, 90, 0.1, 100.0).unwrap();
        for film in [Vec2::new(3.5, 7.25), Vec2::new(80.0, 45.0), Vec2::new(150.0, 88.0)] {
            let r = cam.generate_ray(film);
            let back = cam.project(r.at(3.7)).unwrap();
            assert!((back - film).length() < 1e-3, "{film} -> {back}");
        }
        assert!(cam.project(cam.origin() - (cam.generate_ray(Vec2::new(80.0, 45.0)).d)).is_none());
    }

    #[test]
    fn rejects_bad_parameters() {
        assert!(Camera::new(Mat4::IDENTITY, 0.0, FovAxis::X, 10, 10, 0.1, 1.0).is_err());
        assert!(Camera::new(Mat4::IDENTITY, 45.0, FovAxis::X, 0, 10, 0.1, 1.0).is_err());
        assert!(Camera::new(Mat4::ZERO, 45.0, FovAxis::X, 10, 10, 0.1, 1.0).is_err());
    }
}
