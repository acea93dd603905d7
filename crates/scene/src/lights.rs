//! Emitter descriptions to core lights (the non-shape ones; area lights come with their
//! meshes). Environment maps are read here: EXR or PFM, linear RGB.

use std::sync::Arc;

use glam::{Mat3, Vec3};
use parallax_core::image::Image;
use parallax_core::light::{
    ConstantLight, DirectionalLight, EnvmapLight, Light, PointLight, SpotLight, SunSkyLight, SunSkyParams,
};
use parallax_core::texture::Bitmap;

use crate::description::{EmitterDesc, EmitterKind, SceneError};

pub(crate) fn build_light(e: &EmitterDesc) -> Result<Light, SceneError> {
    Ok(match &e.kind {
        EmitterKind::Point { position, intensity } => {
            Light::Point(PointLight { position: *position, intensity: *intensity })
        }
        EmitterKind::Spot { to_world, intensity, cutoff_degrees, beam_width_degrees } => {
            Light::Spot(SpotLight {
                position: to_world.transform_point3(Vec3::ZERO),
                axis: to_world.transform_vector3(Vec3::Z).normalize(),
                intensity: *intensity,
                cutoff: cutoff_degrees.to_radians(),
                beam_width: beam_width_degrees.to_radians(),
            })
        }
        EmitterKind::Directional { direction, irradiance } => {
            Light::Directional(DirectionalLight { direction: *direction, irradiance: *irradiance })
        }
        EmitterKind::Constant { radiance } => Light::Constant(ConstantLight { radiance: *radiance }),
        EmitterKind::Envmap { path, scale, to_world } => {
            let image =
                Image::read(path).map_err(|err| SceneError::at(&e.loc, format!("environment map: {err}")))?;
            if image.width < 2 || image.height < 1 {
                return Err(SceneError::at(
                    &e.loc,
                    format!("environment map '{}' is too small", path.display()),
                ));
            }
            if let Some(i) = image.pixels.iter().position(|p| !p.is_finite()) {
                let (x, y) = (i as u32 % image.width, i as u32 / image.width);
                return Err(SceneError::at(
                    &e.loc,
                    format!("environment map '{}' has a non-finite pixel at ({x}, {y})", path.display()),
                ));
            }
            let bitmap = Bitmap { width: image.width, height: image.height, pixels: image.pixels };
            Light::Envmap(EnvmapLight::new(Arc::new(bitmap), *scale, Mat3::from_mat4(*to_world)))
        }
        EmitterKind::SunSky {
            turbidity,
            albedo,
            sun_local,
            sun_scale,
            sky_scale,
            sun_aperture_degrees,
            to_world,
        } => Light::SunSky(SunSkyLight::new(&SunSkyParams {
            turbidity: *turbidity,
            albedo: *albedo,
            sun_local: *sun_local,
            sun_scale: *sun_scale,
            sky_scale: *sky_scale,
            sun_aperture_degrees: *sun_aperture_degrees,
            to_world: *to_world,
        })),
    })
}
