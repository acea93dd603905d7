//! Builds a renderable `parallax_core::scene::Scene` from a `SceneDescription`: materials,
//! meshes and area lights into a `SceneBuilder`, the camera from the sensor (or a framing
//! camera when the file has none), then the accelerator.

use std::time::Instant;

use glam::Vec3;
use parallax_core::accel::AccelKind;
use parallax_core::camera::{Camera, FovAxis as CoreFovAxis};
use parallax_core::filter::{CropWindow, PixelFilter};
use parallax_core::material::Material;
use parallax_core::scene::{FilmSettings, MeshInput, Scene, SceneBuilder};

use crate::description::{FilterDesc, FovAxis, SceneDescription, SceneError};

/// Image size of the framing camera used for files without one.
pub const DEFAULT_FRAMING_SIZE: (u32, u32) = (512, 512);

/// The scene plus what building it found out.
pub struct Instantiated {
    pub scene: Scene,
    /// Notes for the user (automatic framing, dropped degenerate triangles, ...).
    pub notes: Vec<String>,
    pub accel_build_seconds: f64,
    /// Samples per pixel the file asks for, if any.
    pub file_spp: Option<u32>,
}

pub fn instantiate(desc: &SceneDescription, accel: AccelKind) -> Result<Instantiated, SceneError> {
    let mut notes = Vec::new();
    let mut builder = SceneBuilder::new();
    let mut material_ids = Vec::with_capacity(desc.materials.len());
    for material in crate::materials::build_materials(&desc.materials)? {
        material_ids.push(builder.add_material(material));
    }
    let mut default_material = None;
    let mut input_triangles = 0usize;
    let emission_textures = crate::materials::build_textures(
        &desc.shapes.iter().map(|s| s.emission_texture.as_ref()).collect::<Vec<_>>(),
    )?;
    for (shape, emission_texture) in desc.shapes.iter().zip(emission_textures) {
        let material = match shape.material {
            Some(i) => *material_ids.get(i).ok_or_else(|| {
                SceneError::at(&shape.loc, format!("shape '{}' refers to a missing material", shape.name))
            })?,
            None => *default_material
                .get_or_insert_with(|| builder.add_material(Material::diffuse(Vec3::splat(0.5)))),
        };
        input_triangles += shape.mesh.indices.len();
        builder
            .add_mesh(&MeshInput {
                name: &shape.name,
                positions: &shape.mesh.positions,
                normals: &shape.mesh.normals,
                uvs: &shape.mesh.uvs,
                triangles: &shape.mesh.indices,
                material,
                emission: shape.emission,
                sphere: shape.sphere,
                emission_texture,
            })
            .map_err(|e| SceneError::at(&shape.loc, e.to_string()))?;
    }
    let dropped = input_triangles - builder.triangle_count();
    if dropped > 0 {
        notes.push(format!("{dropped} degenerate (zero-area) triangles were dropped"));
    }
    if builder.triangle_count() == 0 {
        return Err(SceneError::file(&desc.source, "the scene has no triangles to render"));
    }

    let (camera, file_spp) = match &desc.camera {
        Some(c) => {
            let axis = match c.fov_axis {
                FovAxis::X => CoreFovAxis::X,
                FovAxis::Y => CoreFovAxis::Y,
                FovAxis::Diagonal => CoreFovAxis::Diagonal,
                FovAxis::Smaller => CoreFovAxis::Smaller,
                FovAxis::Larger => CoreFovAxis::Larger,
            };
            let camera = Camera::new(
                c.to_world,
                c.fov_degrees,
                axis,
                c.film.width,
                c.film.height,
                c.near_clip,
                c.far_clip,
            )
            .map_err(|e| SceneError::at(&c.loc, format!("sensor: {e}")))?;
            (camera, c.sampler.sample_count)
        }
        None => {
            let (lo, hi) = builder.bounds();
            let (w, h) = DEFAULT_FRAMING_SIZE;
            let camera = Camera::framing(lo, hi, w, h)
                .map_err(|e| SceneError::file(&desc.source, format!("cannot frame the scene: {e}")))?;
            notes.push(format!(
                "the file has no camera: framed the scene's bounds ({lo} to {hi}) from +z with a 40° view at {w}x{h}"
            ));
            (camera, None)
        }
    };

    if let Some(c) = &desc.camera {
        let filter = match c.film.filter {
            FilterDesc::Box | FilterDesc::FallbackToBox => PixelFilter::Box,
            FilterDesc::Tent { radius } => PixelFilter::tent(radius),
            FilterDesc::Gaussian { stddev } => PixelFilter::gaussian(stddev),
        };
        let crop = c.film.crop.map(|[x, y, width, height]| CropWindow { x, y, width, height });
        builder.set_film(FilmSettings { filter, crop });
    }
    for e in &desc.emitters {
        builder.add_light(crate::lights::build_light(e)?);
    }

    let start = Instant::now();
    let scene = builder.build(camera, accel).map_err(|e| SceneError::file(&desc.source, e.to_string()))?;
    let accel_build_seconds = start.elapsed().as_secs_f64();
    if scene.lights.is_empty() {
        notes.push("the scene has no light sources: the image will be black".to_string());
    }
    Ok(Instantiated { scene, notes, accel_build_seconds, file_spp })
}
