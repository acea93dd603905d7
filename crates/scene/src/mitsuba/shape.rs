//! Shape plugins (and the area emitters inside them) to world-space meshes.
//!
//! | plugin | parameter | default | meaning |
//! |---|---|---|---|
//! | `obj`, `ply`, `serialized` | `filename` | — | mesh file, relative to the XML file's folder, then the main scene's |
//! | | `face_normals` | false | drop the file's normals (flat shading) |
//! | `obj` | `flip_tex_coords` | true | v → 1 − v, as Mitsuba (PLY and serialized uvs are kept as stored) |
//! | `serialized` | `shape_index` | 0 | which shape of the file |
//! | `rectangle` | | | [-1, 1]² in the z = 0 plane, facing +z |
//! | `cube` | | | [-1, 1]³, faces outward |
//! | `sphere` | `center`, `radius` | 0, 1 | outward normals (exact per vertex); an icosphere, see [`quadrics`] |
//! | `disk` | | | unit disk in z = 0 facing +z |
//! | `cylinder` | `p0`, `p1`, `radius` | (0,0,0), (0,0,1), 1 | open tube, normals outward |
//! | `shapegroup` | shapes | | not drawn itself; its shapes are drawn by each `instance` |
//! | `instance` | `<ref>` to a group, `to_world` | | world-space copies of the group's shapes (see [`instance`](super::instance)) |
//! | all | `to_world` | identity | object to world |
//! | | `flip_normals` | false | turn the shape inside out (normals and winding) |
//! | emitter `area` | `radiance` | 1 | W m⁻² sr⁻¹, emitted on the front side (`sampling_weight` ignored) |
//!
//! Mesh files without normals get Mitsuba's smooth angle-weighted vertex normals, computed
//! in world space (unless `face_normals`; a Mitsuba 0.x scene also honours the face-normal
//! flag of a `.serialized` file, as Mitsuba 0.6 does and Mitsuba 3 does not). A shape may
//! hold one `<bsdf>` and one `<emitter>` (inline or `<ref>`); without a BSDF its material is
//! `None` (Mitsuba's diffuse 0.5), except emitters, which get a black diffuse material as
//! in Mitsuba 3. Mesh files are found and parsed by [`meshfile`] (in parallel, ahead).
//!
//! With `allow_unsupported`, other shape plugins and non-area emitters inside shapes are
//! skipped with one warning per kind.
//!
//! ```xml
//! <shape type="obj">
//!     <string name="filename" value="meshes/cbox_luminaire.obj"/>
//!     <transform name="to_world"><translate y="-0.5"/></transform>
//!     <ref id="light"/>
//!     <emitter type="area"><rgb name="radiance" value="18.4, 10.9, 2.7"/></emitter>
//! </shape>
//! ```

use std::path::Path;

use glam::{DMat4, DVec3, Vec3};

use crate::description::{
    MaterialDesc, MaterialKind, MeshDesc, SceneError, ShapeDesc, SourceLoc, TextureDesc,
};
use crate::mesh::{self, primitives, quadrics};
use crate::mitsuba::bsdf;
use crate::mitsuba::build::Ctx;
use crate::mitsuba::instance;
use crate::mitsuba::meshfile::{self, MeshFormat};
use crate::mitsuba::params::Params;
use crate::mitsuba::texture;
use crate::mitsuba::tree::{Category, Ids, Object};
use crate::spectrum::ColorRole;

const SUPPORTED: &[&str] = &[
    "obj",
    "ply",
    "serialized",
    "rectangle",
    "cube",
    "sphere",
    "disk",
    "cylinder",
    "shapegroup",
    "instance",
];

/// A `<shape>` to the shapes it draws: none (a `shapegroup`, a skipped shape), one, or the
/// copies an `instance` makes.
pub(crate) fn build_shapes(obj: &Object, ids: &Ids, cx: &mut Ctx) -> Result<Vec<ShapeDesc>, SceneError> {
    match obj.plugin.as_str() {
        "shapegroup" => instance::check_group(obj, ids, cx).map(|_| Vec::new()),
        "instance" => instance::build_instance(obj, ids, cx),
        _ => Ok(build_shape(obj, ids, cx, &DMat4::IDENTITY)?.into_iter().collect()),
    }
}

/// One shape, placed by `outer * to_world` (`outer` is an instance's transform).
pub(crate) fn build_shape(
    obj: &Object,
    ids: &Ids,
    cx: &mut Ctx,
    outer: &DMat4,
) -> Result<Option<ShapeDesc>, SceneError> {
    if !SUPPORTED.contains(&obj.plugin.as_str()) {
        cx.unsupported(
            &obj.loc,
            &format!("shape:{}", obj.plugin),
            || format!("unsupported shape {} (Parallax supports {})", obj.describe(), SUPPORTED.join(", ")),
            "the shape is skipped",
        )?;
        return Ok(None);
    }
    if matches!(obj.plugin.as_str(), "shapegroup" | "instance") {
        return Err(SceneError::at(&obj.loc, format!("{} cannot be nested in a shapegroup", obj.describe())));
    }
    let mut p = Params::new(obj, ids);
    let mut to_world = *outer * p.transform("to_world")?.unwrap_or(DMat4::IDENTITY);
    let to_world_loc = p.loc_of("to_world");
    let flip_normals = p.boolean("flip_normals")?.unwrap_or(false);
    let bsdfs = p.objects(Category::Bsdf)?;
    if bsdfs.len() > 1 {
        return Err(SceneError::at(bsdfs[1].loc, format!("{} can have only one BSDF", obj.describe())));
    }
    let emitters = p.objects(Category::Emitter)?;
    if emitters.len() > 1 {
        return Err(SceneError::at(emitters[1].loc, format!("{} can have only one emitter", obj.describe())));
    }

    let named = |default: &str| obj.id.clone().unwrap_or_else(|| default.to_string());
    let mut is_sphere = false;
    let (mut mesh, name, mesh_loc, face_normals) = match obj.plugin.as_str() {
        "obj" | "ply" | "serialized" => {
            let Some(m) = file_mesh(obj, &mut p, cx)? else {
                p.finish(cx)?;
                return Ok(None);
            };
            m
        }
        "rectangle" => (primitives::rectangle(), named("rectangle"), obj.loc.clone(), true),
        "cube" => (primitives::cube(), named("cube"), obj.loc.clone(), true),
        "disk" => (quadrics::disk(quadrics::DISK_SEGMENTS), named("disk"), obj.loc.clone(), true),
        "sphere" => {
            let center = p.point("center")?.unwrap_or(DVec3::ZERO);
            let radius = positive(&mut p, "radius")?;
            to_world = to_world * DMat4::from_translation(center) * DMat4::from_scale(DVec3::splat(radius));
            let mesh = quadrics::sphere(quadrics::SPHERE_SUBDIVISIONS);
            is_sphere = true;
            (mesh, named("sphere"), obj.loc.clone(), false)
        }
        _ => {
            let p0 = p.point("p0")?.unwrap_or(DVec3::ZERO);
            let p1 = p.point("p1")?.unwrap_or(DVec3::Z);
            let radius = positive(&mut p, "radius")?;
            let axis = p1 - p0;
            if axis.length() == 0.0 || !axis.is_finite() {
                return Err(SceneError::at(&p.loc_of("p1"), "the cylinder's p0 and p1 must differ"));
            }
            to_world = to_world
                * DMat4::from_translation(p0)
                * frame(axis / axis.length())
                * DMat4::from_scale(DVec3::new(radius, radius, axis.length()));
            let mesh = quadrics::cylinder(quadrics::CYLINDER_SEGMENTS);
            (mesh, named("cylinder"), obj.loc.clone(), false)
        }
    };

    if mesh.indices.is_empty() {
        cx.warnings
            .once("empty-mesh", || format!("{mesh_loc}: '{name}' has no triangles; the shape is skipped"));
        p.finish(cx)?;
        return Ok(None);
    }
    mesh::transform(&mut mesh, &to_world).map_err(|m| SceneError::at(&to_world_loc, m))?;
    if mesh.normals.is_empty() && !face_normals {
        mesh::compute_vertex_normals(&mut mesh);
    }
    if flip_normals {
        mesh::flip(&mut mesh);
    }
    mesh::validate(&mesh).map_err(|m| SceneError::at(&mesh_loc, format!("'{name}': {m}")))?;

    let (emission, emission_texture) = match emitters.first() {
        Some(e) => match build_area_emitter(e.obj, ids, cx)? {
            Some((radiance, texture)) => (Some(radiance), texture),
            None => (None, None),
        },
        None => (None, None),
    };
    let material = match bsdfs.first() {
        Some(b) => Some(bsdf::material_for(b.obj, ids, cx, 0)?),
        None if emission.is_some() => Some(black_material(cx, &obj.loc)),
        None => None,
    };
    p.finish(cx)?;
    let sphere = if is_sphere && !flip_normals { analytic_sphere(&to_world) } else { None };
    Ok(Some(ShapeDesc { name, mesh, material, emission, sphere, emission_texture, loc: obj.loc.clone() }))
}

/// Centre and radius of the unit sphere under `to_world`, when that is a similarity
/// (uniform scale, rotation, translation): otherwise the shape is an ellipsoid.
fn analytic_sphere(to_world: &DMat4) -> Option<(glam::Vec3, f32)> {
    let cols = [to_world.x_axis.truncate(), to_world.y_axis.truncate(), to_world.z_axis.truncate()];
    let r = cols[0].length();
    let uniform = cols.iter().all(|c| (c.length() - r).abs() <= 1e-6 * r)
        && cols[0].dot(cols[1]).abs() <= 1e-6 * r * r
        && cols[0].dot(cols[2]).abs() <= 1e-6 * r * r
        && cols[1].dot(cols[2]).abs() <= 1e-6 * r * r;
    (uniform && r > 0.0 && to_world.determinant() > 0.0)
        .then(|| (to_world.w_axis.truncate().as_vec3(), r as f32))
}

/// A `radius`-like parameter: default 1, must be positive.
fn positive(p: &mut Params, name: &str) -> Result<f64, SceneError> {
    let v = p.float(name)?.unwrap_or(1.0);
    if v > 0.0 {
        Ok(v)
    } else {
        Err(SceneError::at(&p.loc_of(name), format!("'{name}' must be positive (found {v})")))
    }
}

/// Object to world for a frame whose z axis is `n` (unit), with Mitsuba's tangents
/// (`coordinate_system`, Duff et al. 2017), so cylinder uvs start where Mitsuba's do.
fn frame(n: DVec3) -> DMat4 {
    let sign = 1f64.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    let s = DVec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
    let t = DVec3::new(b, sign + n.y * n.y * a, -n.y);
    DMat4::from_cols(s.extend(0.0), t.extend(0.0), n.extend(0.0), glam::DVec4::W)
}

/// The mesh of a file-based shape: (mesh, name, location for messages, face normals), or
/// `None` when the file is missing and skipped.
fn file_mesh(
    obj: &Object,
    p: &mut Params,
    cx: &mut Ctx,
) -> Result<Option<(MeshDesc, String, SourceLoc, bool)>, SceneError> {
    let format = MeshFormat::of_plugin(&obj.plugin).unwrap_or(MeshFormat::Obj);
    let filename = p.string("filename")?.ok_or_else(|| {
        SceneError::at(
            &obj.loc,
            format!("{} needs <string name=\"filename\" value=\"...\"/>", obj.describe()),
        )
    })?;
    let file_loc = p.loc_of("filename");
    let face_normals = p.boolean("face_normals")?.unwrap_or(false);
    let flip_tex_coords = format == MeshFormat::Obj && p.boolean("flip_tex_coords")?.unwrap_or(true);
    let shape_index = if format == MeshFormat::Serialized {
        let i = p.integer("shape_index")?.unwrap_or(0);
        u32::try_from(i).map_err(|_| {
            SceneError::at(&p.loc_of("shape_index"), format!("shape_index must be non-negative (found {i})"))
        })?
    } else {
        0
    };
    let Some(loaded) = meshfile::load(format, &filename, shape_index, &file_loc, obj, cx)? else {
        return Ok(None);
    };
    let face_normals = face_normals || (obj.legacy && loaded.file_face_normals);
    let stored_name = loaded.stored_name;
    let mut mesh = loaded.mesh;
    if flip_tex_coords {
        mesh.uvs.iter_mut().for_each(|uv| uv.y = 1.0 - uv.y);
    }
    if face_normals {
        mesh.normals.clear();
    }
    let file = Path::new(&filename).file_name().map(|f| f.to_string_lossy().into_owned()).unwrap_or(filename);
    let name = obj.id.clone().unwrap_or_else(|| match format {
        MeshFormat::Serialized if !stored_name.is_empty() => stored_name,
        MeshFormat::Serialized => format!("{file}@{shape_index}"),
        _ => file,
    });
    Ok(Some((mesh, name, file_loc, face_normals)))
}

fn black_material(cx: &mut Ctx, loc: &SourceLoc) -> usize {
    if let Some(m) = cx.black_material {
        return m;
    }
    cx.materials.push(MaterialDesc {
        name: Some("(emitter without bsdf: black, as in Mitsuba)".into()),
        kind: MaterialKind::Diffuse { reflectance: crate::description::TextureDesc::Constant(Vec3::ZERO) },
        two_sided: false,
        opacity: None,
        loc: loc.clone(),
    });
    let m = cx.materials.len() - 1;
    cx.black_material = Some(m);
    m
}

/// An emitter inside a shape: its radiance, or `None` if it emits nothing or was skipped.
/// An area emitter: its radiance and, if the radiance is a texture, that texture (the
/// radiance is then 1 times the texture).
fn build_area_emitter(
    obj: &Object,
    ids: &Ids,
    cx: &mut Ctx,
) -> Result<Option<(Vec3, Option<TextureDesc>)>, SceneError> {
    if obj.plugin != "area" {
        cx.unsupported(
            &obj.loc,
            &format!("shape-emitter:{}", obj.plugin),
            || format!("{} inside a shape is not supported (expected an area emitter)", obj.describe()),
            "the emitter is skipped",
        )?;
        return Ok(None);
    }
    let mut p = Params::new(obj, ids);
    let (radiance, texture) = match texture::texture_param(&mut p, "radiance", ColorRole::Emission, ids, cx)?
    {
        None => (DVec3::ONE, None),
        Some(TextureDesc::Constant(c)) => (c.as_dvec3(), None),
        Some(t) => (DVec3::ONE, Some(t)),
    };
    p.ignore(&["sampling_weight"]);
    p.finish(cx)?;
    Ok((radiance != DVec3::ZERO).then(|| (radiance.as_vec3(), texture)))
}

#[cfg(test)]
#[path = "shape_tests.rs"]
mod tests;
