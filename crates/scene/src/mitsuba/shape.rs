//! Shape plugins (and the area emitters inside them) to world-space meshes.
//!
//! | plugin | parameter | default | meaning |
//! |---|---|---|---|
//! | `obj` | `filename` | — | Wavefront OBJ, relative to the XML file's folder, then the main scene's |
//! | | `face_normals` | false | drop the file's normals (flat shading) |
//! | | `flip_tex_coords` | true | v → 1 − v, as Mitsuba |
//! | `rectangle` | | | [-1, 1]² in the z = 0 plane, facing +z |
//! | `cube` | | | [-1, 1]³, faces outward |
//! | all | `to_world` | identity | object to world |
//! | | `flip_normals` | false | turn the shape inside out (normals and winding) |
//! | emitter `area` | `radiance` | 1 | W m⁻² sr⁻¹, emitted on the front side (`sampling_weight` ignored) |
//!
//! An OBJ without normals gets Mitsuba's smooth angle-weighted vertex normals, computed in
//! world space (unless `face_normals`). A shape may hold one `<bsdf>` and one `<emitter>`
//! (inline or `<ref>`); without a BSDF its material is `None` (Mitsuba's diffuse 0.5),
//! except emitters, which get a black diffuse material as in Mitsuba 3.
//!
//! A missing mesh file is an error naming the file and the `filename` parameter's place;
//! with `skip_missing` the shape is skipped and all such files are listed in one warning.
//! With `allow_unsupported`, other shape plugins (`sphere`, `ply`, `serialized`, ...) and
//! non-area emitters inside shapes are skipped with one warning per kind.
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

use crate::description::{MaterialDesc, MaterialKind, MeshDesc, SceneError, ShapeDesc, SourceLoc};
use crate::mesh::{self, objfile, primitives};
use crate::mitsuba::bsdf;
use crate::mitsuba::build::Ctx;
use crate::mitsuba::params::{ColorValue, Params};
use crate::mitsuba::tree::{Category, Ids, Object};
use crate::source;
use crate::spectrum::ColorRole;

pub(crate) fn build_shape(obj: &Object, ids: &Ids, cx: &mut Ctx) -> Result<Option<ShapeDesc>, SceneError> {
    if !matches!(obj.plugin.as_str(), "obj" | "rectangle" | "cube") {
        cx.unsupported(
            &obj.loc,
            &format!("shape:{}", obj.plugin),
            || format!("unsupported shape {} (Parallax supports obj, rectangle and cube)", obj.describe()),
            "the shape is skipped",
        )?;
        return Ok(None);
    }
    let mut p = Params::new(obj, ids);
    let to_world = p.transform("to_world")?.unwrap_or(DMat4::IDENTITY);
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

    let (mut mesh, name, mesh_loc, face_normals) = match obj.plugin.as_str() {
        "obj" => {
            let filename = p.string("filename")?.ok_or_else(|| {
                SceneError::at(&obj.loc, "an obj shape needs <string name=\"filename\" value=\"...\"/>")
            })?;
            let file_loc = p.loc_of("filename");
            let face_normals = p.boolean("face_normals")?.unwrap_or(false);
            let flip_tex_coords = p.boolean("flip_tex_coords")?.unwrap_or(true);
            let Some(mesh) = load_obj(&filename, &file_loc, obj, cx)? else {
                p.ignore(&["filename"]);
                p.finish(cx)?;
                return Ok(None);
            };
            let mut mesh = mesh;
            if flip_tex_coords {
                mesh.uvs.iter_mut().for_each(|uv| uv.y = 1.0 - uv.y);
            }
            if face_normals {
                mesh.normals.clear();
            }
            let name = obj.id.clone().unwrap_or_else(|| {
                Path::new(&filename)
                    .file_name()
                    .map(|f| f.to_string_lossy().into_owned())
                    .unwrap_or(filename.clone())
            });
            (mesh, name, file_loc, face_normals)
        }
        "rectangle" => (
            primitives::rectangle(),
            obj.id.clone().unwrap_or_else(|| "rectangle".into()),
            obj.loc.clone(),
            true,
        ),
        _ => (primitives::cube(), obj.id.clone().unwrap_or_else(|| "cube".into()), obj.loc.clone(), true),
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

    let emission = match emitters.first() {
        Some(e) => build_area_emitter(e.obj, ids, cx)?,
        None => None,
    };
    let material = match bsdfs.first() {
        Some(b) => Some(bsdf::material_for(b.obj, ids, cx, 0)?),
        None if emission.is_some() => Some(black_material(cx, &obj.loc)),
        None => None,
    };
    p.finish(cx)?;
    Ok(Some(ShapeDesc { name, mesh, material, emission, loc: obj.loc.clone() }))
}

/// Reads and parses an OBJ for a shape; `None` when it is missing and `skip_missing` is set.
fn load_obj(
    filename: &str,
    loc: &SourceLoc,
    obj: &Object,
    cx: &mut Ctx,
) -> Result<Option<MeshDesc>, SceneError> {
    let xml_dir = obj.loc.file.parent().map(Path::to_path_buf).unwrap_or_default();
    let main_dir = cx.main_dir.clone();
    let path = match source::resolve(cx.files, filename, &[&xml_dir, &main_dir]) {
        Ok(p) => p,
        Err(tried) => {
            if cx.options.skip_missing {
                cx.missing.push(format!("{filename} (at {loc})"));
                return Ok(None);
            }
            let tried: Vec<String> = tried.iter().map(|p| p.display().to_string()).collect();
            return Err(SceneError::at(
                loc,
                format!("mesh file '{filename}' not found (looked for {}); with --skip-missing such shapes are skipped", tried.join(", ")),
            ));
        }
    };
    let text = cx
        .files
        .read_text(&path)
        .map_err(|e| SceneError::at(loc, format!("cannot read mesh file '{}': {e}", path.display())))?;
    let file = objfile::parse_obj(&text, &objfile::no_materials)
        .map_err(|m| SceneError::at(loc, format!("mesh file '{}': {m}", path.display())))?;
    if file.dropped_partial_uvs || file.dropped_partial_normals {
        cx.warnings.once("partial-attributes", || {
            format!(
                "{loc}: '{}' gives normals or texture coordinates for some vertices only; they are dropped",
                path.display()
            )
        });
    }
    let mut mesh = file.merged();
    if mesh.normals.iter().any(|n| n.length_squared() < 1e-20) {
        cx.warnings.once("zero-normals", || {
            format!(
                "{loc}: '{}' has zero-length vertex normals; smooth normals are computed instead",
                path.display()
            )
        });
        mesh.normals.clear();
    }
    if let Some(i) = mesh.positions.iter().position(|p| !p.is_finite()) {
        return Err(SceneError::at(
            loc,
            format!(
                "mesh file '{}': vertex {} has a non-finite position {:?}",
                path.display(),
                i + 1,
                mesh.positions[i]
            ),
        ));
    }
    Ok(Some(mesh))
}

fn black_material(cx: &mut Ctx, loc: &SourceLoc) -> usize {
    if let Some(m) = cx.black_material {
        return m;
    }
    cx.materials.push(MaterialDesc {
        name: Some("(emitter without bsdf: black, as in Mitsuba)".into()),
        kind: MaterialKind::Diffuse { reflectance: Vec3::ZERO },
        two_sided: false,
        loc: loc.clone(),
    });
    let m = cx.materials.len() - 1;
    cx.black_material = Some(m);
    m
}

/// An emitter inside a shape: its radiance, or `None` if it emits nothing or was skipped.
fn build_area_emitter(obj: &Object, ids: &Ids, cx: &mut Ctx) -> Result<Option<Vec3>, SceneError> {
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
    let radiance = match p.color("radiance", ColorRole::Emission, cx)? {
        None => DVec3::ONE,
        Some(ColorValue::Rgb(c)) => c,
        Some(ColorValue::Unsupported { what, loc }) => {
            cx.unsupported(
                &loc,
                "radiance-texture",
                || format!("{what} are not supported as an emitter's radiance"),
                "the emitter is skipped",
            )?;
            p.finish(cx)?;
            return Ok(None);
        }
    };
    p.ignore(&["sampling_weight"]);
    p.finish(cx)?;
    Ok((radiance != DVec3::ZERO).then(|| radiance.as_vec3()))
}
