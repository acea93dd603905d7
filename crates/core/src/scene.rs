//! A renderable scene: world-space triangles with a material and optionally an area light
//! each, the light set, the camera and a built accelerator. Scene files never reach here;
//! `parallax-scene` parses them and feeds a `SceneBuilder`.

use std::sync::Arc;

use glam::{Vec2, Vec3};

use crate::accel::{self, AccelError, AccelKind, Accelerator};
use crate::camera::Camera;
use crate::filter::{CropWindow, PixelFilter};
use crate::geometry::{Geometry, Hit, Ray};
use crate::light::{AreaLight, Light, LightSet, SphereLight};
use crate::material::Material;
use crate::texture::Texture;
use crate::Color;

pub const NO_LIGHT: u32 = u32::MAX;

pub struct Scene {
    pub geometry: Geometry,
    pub materials: Vec<Material>,
    pub triangle_material: Vec<u32>,
    /// Light index per triangle, or `NO_LIGHT`.
    pub triangle_light: Vec<u32>,
    pub lights: LightSet,
    pub camera: Camera,
    pub accel: Box<dyn Accelerator>,
    pub film: FilmSettings,
}

/// How camera samples become pixels.
#[derive(Clone, Debug)]
pub struct FilmSettings {
    pub filter: PixelFilter,
    /// Render only this part of the image (the output has the window's size).
    pub crop: Option<CropWindow>,
}

impl Default for FilmSettings {
    fn default() -> Self {
        FilmSettings { filter: PixelFilter::Box, crop: None }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum BuildError {
    #[error("mesh '{name}': {message}")]
    BadMesh { name: String, message: String },
    #[error("mesh '{name}' refers to material {material}, but only {count} materials exist")]
    BadMaterial { name: String, material: u32, count: usize },
    #[error(transparent)]
    Accel(#[from] AccelError),
}

#[derive(Default)]
pub struct SceneBuilder {
    geometry: Geometry,
    materials: Vec<Material>,
    triangle_material: Vec<u32>,
    /// Radiance and emitting-mesh index of each triangle that emits.
    triangle_emission: Vec<Option<(Color, u32)>>,
    /// Radiance texture of each emitting mesh that has one, by mesh index.
    emission_textures: std::collections::HashMap<u32, Arc<Texture>>,
    meshes: u32,
    /// Emitting meshes that are spheres: (mesh index, centre, radius).
    sphere_emitters: Vec<(u32, Vec3, f32)>,
    other_lights: Vec<Light>,
    film: FilmSettings,
}

/// One mesh as handed to the builder (world space).
pub struct MeshInput<'a> {
    pub name: &'a str,
    pub positions: &'a [Vec3],
    /// Empty, or one per position.
    pub normals: &'a [Vec3],
    /// Empty, or one per position.
    pub uvs: &'a [Vec2],
    pub triangles: &'a [[u32; 3]],
    pub material: u32,
    /// Front-side radiance of an area light on every triangle of the mesh.
    pub emission: Option<Color>,
    /// The mesh tessellates this sphere (centre, radius; vertices on it, outward winding):
    /// as an emitter it is sampled as a sphere.
    pub sphere: Option<(Vec3, f32)>,
    /// Multiplies `emission` at the surface's texture coordinates.
    pub emission_texture: Option<Texture>,
}

impl SceneBuilder {
    pub fn new() -> Self {
        Self::default()
    }

    pub fn add_material(&mut self, material: Material) -> u32 {
        self.materials.push(material);
        (self.materials.len() - 1) as u32
    }

    /// Validates and appends a mesh. Degenerate (zero-area) triangles are kept out.
    pub fn add_mesh(&mut self, mesh: &MeshInput<'_>) -> Result<(), BuildError> {
        let bad = |message: String| BuildError::BadMesh { name: mesh.name.to_string(), message };
        if mesh.material as usize >= self.materials.len() {
            return Err(BuildError::BadMaterial {
                name: mesh.name.to_string(),
                material: mesh.material,
                count: self.materials.len(),
            });
        }
        if let Some(i) = mesh.positions.iter().position(|p| !p.is_finite()) {
            return Err(bad(format!("vertex {i} is not finite ({})", mesh.positions[i])));
        }
        if !mesh.normals.is_empty() && mesh.normals.len() != mesh.positions.len() {
            return Err(bad(format!("{} normals for {} vertices", mesh.normals.len(), mesh.positions.len())));
        }
        if !mesh.uvs.is_empty() && mesh.uvs.len() != mesh.positions.len() {
            return Err(bad(format!("{} uvs for {} vertices", mesh.uvs.len(), mesh.positions.len())));
        }
        let n = mesh.positions.len() as u32;
        if let Some(t) = mesh.triangles.iter().find(|t| t.iter().any(|&i| i >= n)) {
            return Err(bad(format!("triangle {t:?} indexes past the {n} vertices")));
        }
        if let Some(e) = mesh.emission.filter(|e| !e.is_finite() || e.min_element() < 0.0) {
            return Err(bad(format!("emission {e} must be finite and non-negative")));
        }
        let normals: Vec<Vec3> = mesh
            .normals
            .iter()
            .map(|v| if v.is_finite() { v.normalize_or_zero() } else { Vec3::ZERO })
            .collect();
        let kept: Vec<[u32; 3]> = mesh
            .triangles
            .iter()
            .copied()
            .filter(|t| {
                let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
                (b - a).cross(c - a).length_squared() > 0.0
            })
            .collect();
        let range = self.geometry.append(mesh.positions, &normals, mesh.uvs, &kept);
        self.triangle_material.extend(std::iter::repeat_n(mesh.material, range.len()));
        let emission = mesh.emission.filter(|e| e.max_element() > 0.0).map(|e| (e, self.meshes));
        self.triangle_emission.extend(std::iter::repeat_n(emission, range.len()));
        if let (Some(_), Some(t)) = (emission, &mesh.emission_texture) {
            self.emission_textures.insert(self.meshes, Arc::new(t.clone()));
        }
        if let (Some(_), Some((c, r))) = (emission, mesh.sphere) {
            if c.is_finite() && r.is_finite() && r > 0.0 {
                self.sphere_emitters.push((self.meshes, c, r));
            }
        }
        self.meshes += 1;
        Ok(())
    }

    pub fn set_film(&mut self, film: FilmSettings) {
        self.film = film;
    }

    /// Adds a light that is not an emitting surface (point, spot, directional, environment).
    pub fn add_light(&mut self, light: Light) {
        self.other_lights.push(light);
    }

    pub fn triangle_count(&self) -> usize {
        self.geometry.triangle_count()
    }

    pub fn bounds(&self) -> (Vec3, Vec3) {
        self.geometry.bounds()
    }

    pub fn build(self, camera: Camera, accel: AccelKind) -> Result<Scene, BuildError> {
        let mut lights = Vec::new();
        let mut emitter_of = Vec::new();
        let mut triangle_light = vec![NO_LIGHT; self.geometry.triangle_count()];
        let mut sphere_light_of_mesh = std::collections::HashMap::new();
        for (prim, e) in self.triangle_emission.iter().enumerate() {
            let Some((radiance, mesh)) = e else { continue };
            let texture = self.emission_textures.get(mesh).cloned();
            if let (Some(&(_, center, radius)), None) =
                (self.sphere_emitters.iter().find(|s| s.0 == *mesh), &texture)
            {
                let index = *sphere_light_of_mesh.entry(*mesh).or_insert_with(|| {
                    lights.push(Light::Sphere(SphereLight { center, radius, radiance: *radiance }));
                    emitter_of.push(*mesh);
                    lights.len() as u32 - 1
                });
                triangle_light[prim] = index;
            } else {
                triangle_light[prim] = lights.len() as u32;
                lights.push(Light::Area(AreaLight { prim: prim as u32, radiance: *radiance, texture }));
                emitter_of.push(*mesh);
            }
        }
        // Each other light is an emitter of its own, numbered after the meshes.
        for (k, l) in self.other_lights.into_iter().enumerate() {
            lights.push(l);
            emitter_of.push(self.meshes + k as u32);
        }
        // Renumber emitter ids densely so the uniform share is spread over real emitters.
        let mut dense = std::collections::HashMap::new();
        let emitter_of: Vec<u32> = emitter_of
            .iter()
            .map(|e| {
                let n = dense.len() as u32;
                *dense.entry(*e).or_insert(n)
            })
            .collect();
        let lights = LightSet::with_emitters(lights, emitter_of, &self.geometry);
        let accel = accel::build(accel, &self.geometry)?;
        Ok(Scene {
            geometry: self.geometry,
            materials: self.materials,
            triangle_material: self.triangle_material,
            triangle_light,
            lights,
            camera,
            accel,
            film: self.film,
        })
    }
}

impl Scene {
    #[inline]
    /// The part of the image a render fills: the crop window, or the whole film.
    pub fn film_window(&self) -> CropWindow {
        self.film.crop.unwrap_or(CropWindow {
            x: 0,
            y: 0,
            width: self.camera.width,
            height: self.camera.height,
        })
    }

    pub fn intersect(&self, ray: &Ray) -> Option<Hit> {
        self.accel.intersect(ray)
    }

    #[inline]
    pub fn occluded(&self, ray: &Ray) -> bool {
        self.accel.occluded(ray)
    }

    #[inline]
    pub fn material(&self, prim: u32) -> &Material {
        &self.materials[self.triangle_material[prim as usize] as usize]
    }

    /// The light a triangle belongs to and the radiance it emits toward `wo` from a point
    /// with geometric normal `ng` (front side only), if the triangle emits.
    #[inline]
    pub fn emitted(&self, prim: u32, ng: Vec3, wo: Vec3, uv: Vec2) -> Option<(usize, Color)> {
        let index = self.triangle_light[prim as usize];
        if index == NO_LIGHT {
            return None;
        }
        let le = match &self.lights.lights[index as usize] {
            Light::Area(l) => l.le(ng, wo, uv),
            Light::Sphere(l) if ng.dot(wo) > 0.0 => l.radiance,
            _ => Color::ZERO,
        };
        Some((index as usize, le))
    }

    pub fn bounds(&self) -> (Vec3, Vec3) {
        self.geometry.bounds()
    }
}
