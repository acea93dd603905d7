//! A Wavefront OBJ file (with its MTL material libraries) as a whole scene.
//!
//! Every `tobj` model (a run of faces under one `o`/`g` name and one `usemtl`) becomes one
//! shape named after the model. Materials:
//!
//! | MTL | becomes |
//! |---|---|
//! | `Kd` | diffuse reflectance (clamped to [0, 1]; 0.5 grey when absent) |
//! | `Ke` | area emission of every shape using the material, when non-zero |
//! | `Ks`, `map_*`, `bump`, `d`/`Tr` | not supported: one warning per kind, rendered as diffuse `Kd` |
//!
//! All OBJ materials are two-sided (OBJ has no notion of a back face). There is no camera
//! (`camera: None`: the builder frames the scene) and no integrator. A missing MTL file, or a
//! `usemtl` name no library defines, gives diffuse 0.5 grey and a warning naming it; an
//! `mtllib` path that does not exist relative to the OBJ is also tried as a bare file name
//! next to the OBJ (files copied out of their folder often keep the old path). Normals are
//! the file's (face normals when it has none); `v` texture coordinates are flipped
//! (v → 1 − v) as Mitsuba does.
//!
//! ```text
//! mtllib CornellBox-Original.mtl
//! g light
//! usemtl light          # newmtl light / Kd 0.78 0.78 0.78 / Ke 17 12 4
//! f -4 -3 -2 -1
//! ```

use std::cell::RefCell;
use std::path::Path;
use std::sync::Arc;

use glam::Vec3;

use crate::description::{
    MaterialDesc, MaterialKind, SceneDescription, SceneError, ShapeDesc, SourceLoc, TextureDesc,
};
use crate::mesh::{self, objfile};
use crate::source::{self, FileSource};
use crate::warnings::Warnings;

pub(crate) fn load(
    files: &dyn FileSource,
    path: &Path,
    _options: &crate::LoadOptions,
) -> Result<SceneDescription, SceneError> {
    let text = files
        .read_text(path)
        .map_err(|e| SceneError::file(path, format!("cannot read the OBJ file: {e}")))?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let mut warnings = Warnings::default();
    let renamed = RefCell::new(Vec::new());
    let load_mtl = |name: &str| -> objfile::MtlText {
        let found = source::resolve(files, name, &[&dir]).ok().or_else(|| {
            let base = Path::new(name).file_name()?.to_str()?;
            let p = source::resolve(files, base, &[&dir]).ok()?;
            renamed.borrow_mut().push((name.to_string(), p.clone()));
            Some(p)
        });
        match found.and_then(|p| files.read_text(&p).ok()) {
            Some(t) => objfile::MtlText::Found(t),
            None => objfile::MtlText::Missing,
        }
    };
    let file = objfile::parse_obj(&text, &load_mtl).map_err(|m| SceneError::file(path, m))?;
    if let Some((name, why)) = file.bad_mtl.first() {
        return Err(SceneError::file(path, format!("material library '{name}': {why}")));
    }
    for (name, used) in renamed.into_inner() {
        warnings.push(format!("{}: mtllib '{name}' not found; using '{}'", path.display(), used.display()));
    }
    for name in &file.missing_mtl {
        warnings.push(format!(
            "{}: material library '{name}' not found; its materials are rendered as diffuse 0.5 grey",
            path.display()
        ));
    }
    if file.missing_mtl.is_empty() {
        for used in &file.used_materials {
            if !file.materials.iter().any(|m| &m.name == used) {
                warnings.push(format!(
                    "{}: material '{used}' is not defined by any material library; rendered as diffuse 0.5 grey",
                    path.display()
                ));
            }
        }
    }
    if file.dropped_partial_uvs || file.dropped_partial_normals {
        warnings.push(format!(
            "{}: normals or texture coordinates are given for some vertices only; they are dropped",
            path.display()
        ));
    }

    let file_loc = SourceLoc::file_only(Arc::new(path.to_path_buf()));
    let mut materials: Vec<MaterialDesc> = Vec::new();
    let mut emission: Vec<Option<Vec3>> = Vec::new();
    for m in &file.materials {
        let (desc, ke) = convert_material(m, path, &file_loc, &mut warnings)?;
        materials.push(desc);
        emission.push(ke);
    }
    let mut default_material = None;
    let mut shapes = Vec::new();
    for model in file.models {
        if model.mesh.indices.is_empty() {
            continue;
        }
        let mut mesh = model.mesh;
        if mesh.normals.iter().any(|n| n.length_squared() < 1e-20) {
            warnings.once("obj-zero-normals", || {
                format!(
                    "{}: zero-length vertex normals; face normals are used for those models",
                    path.display()
                )
            });
            mesh.normals.clear();
        }
        for n in &mut mesh.normals {
            *n = n.normalize_or_zero();
        }
        mesh.uvs.iter_mut().for_each(|uv| uv.y = 1.0 - uv.y);
        mesh::validate(&mesh).map_err(|m| SceneError::file(path, format!("object '{}': {m}", model.name)))?;
        let (material, emitted) = match model.material.filter(|&i| i < materials.len()) {
            Some(i) => (i, emission[i]),
            None => {
                let i = *default_material.get_or_insert_with(|| {
                    materials.push(MaterialDesc {
                        name: Some("(default: diffuse 0.5)".into()),
                        kind: MaterialKind::Diffuse { reflectance: TextureDesc::Constant(Vec3::splat(0.5)) },
                        two_sided: true,
                        opacity: None,
                        loc: file_loc.clone(),
                    });
                    materials.len() - 1
                });
                (i, None)
            }
        };
        shapes.push(ShapeDesc {
            name: model.name,
            mesh,
            material: Some(material),
            emission: emitted,
            sphere: None,
            emission_texture: None,
            loc: file_loc.clone(),
        });
    }
    tracing::debug!(path = %path.display(), shapes = shapes.len(), materials = materials.len(), "loaded OBJ scene");
    Ok(SceneDescription {
        source: path.to_path_buf(),
        camera: None,
        integrator: None,
        materials,
        shapes,
        emitters: Vec::new(),
        warnings: warnings.finish(),
    })
}

/// One MTL material: the description and its emission. A `Ke` that is not finite is an
/// error (a light that would silently vanish); a negative one is clamped with a warning.
fn convert_material(
    m: &tobj::Material,
    path: &Path,
    loc: &SourceLoc,
    w: &mut Warnings,
) -> Result<(MaterialDesc, Option<Vec3>), SceneError> {
    let p = path.display();
    let name = &m.name;
    let kd = match m.diffuse {
        Some(kd) => Vec3::from_array(kd),
        None => {
            w.once("mtl-no-kd", || format!("{p}: material '{name}' has no Kd; diffuse 0.5 grey is used"));
            Vec3::splat(0.5)
        }
    };
    let clamped = kd.clamp(Vec3::ZERO, Vec3::ONE);
    if !kd.is_finite() || clamped != kd {
        w.once("mtl-kd-range", || format!("{p}: material '{name}': Kd {kd:?} is clamped to [0, 1]"));
    }
    let clamped = if clamped.is_finite() { clamped } else { Vec3::splat(0.5) };
    let ke = match m.emissive.map(Vec3::from_array) {
        Some(e) if !e.is_finite() => {
            return Err(SceneError::file(
                path,
                format!("material '{name}' (its MTL library): Ke {e:?} must be finite"),
            ));
        }
        Some(e) if e.min_element() < 0.0 => {
            w.once("mtl-ke-negative", || {
                format!("{p}: material '{name}': negative Ke {e:?} is clamped to 0")
            });
            Some(e.max(Vec3::ZERO))
        }
        e => e,
    };
    let ke = ke.filter(|e| *e != Vec3::ZERO);

    let textures = [
        &m.ambient_texture,
        &m.diffuse_texture,
        &m.specular_texture,
        &m.normal_texture,
        &m.shininess_texture,
        &m.dissolve_texture,
    ];
    let unknown_maps = m
        .unknown_param
        .keys()
        .any(|k| k.starts_with("map_") || matches!(k.as_str(), "bump" | "disp" | "decal" | "refl" | "norm"));
    if textures.iter().any(|t| t.is_some()) || unknown_maps {
        w.once("mtl-textures", || {
            format!("{p}: material '{name}': MTL textures (map_Kd, bump, ...) are not supported; the plain Kd colour is used")
        });
    }
    if m.specular.is_some_and(|ks| ks.iter().any(|&c| c > 0.0)) {
        w.once("mtl-specular", || {
            format!("{p}: material '{name}': specular Ks is not supported; rendered as diffuse Kd")
        });
    }
    let tr = m.unknown_param.get("Tr").and_then(|t| t.split_whitespace().next()?.parse::<f32>().ok());
    if m.dissolve.is_some_and(|d| d < 1.0) || tr.is_some_and(|t| t > 0.0) {
        w.once("mtl-transparency", || {
            format!("{p}: material '{name}': transparency (d, Tr) is not supported; rendered opaque")
        });
    }
    let desc = MaterialDesc {
        name: Some(name.clone()),
        kind: MaterialKind::Diffuse { reflectance: TextureDesc::Constant(clamped) },
        two_sided: true,
        opacity: None,
        loc: loc.clone(),
    };
    Ok((desc, ke))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::source::MemFiles;

    const OBJ: &str = "mtllib sub/box.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n\
                       g floor\nusemtl white\nf 1 2 3 4\ng lamp\nusemtl lamp\nf 1 3 4\ng other\nusemtl nope\nf 1 2 3\n";
    const MTL: &str = "newmtl white\nKd 0.8 0.7 0.6\nKs 0 0 0\nnewmtl lamp\nKd 0.5 0.5 0.5\nKe 10 5 1\nKs 0.5 0.5 0.5\nmap_Kd t.png\n";

    #[test]
    fn models_materials_and_emission() {
        let files = MemFiles::default().with("/o/a.obj", OBJ).with("/o/box.mtl", MTL);
        let d = load(&files, Path::new("/o/a.obj"), &Default::default()).unwrap();
        assert!(d.camera.is_none() && d.integrator.is_none());
        let names: Vec<&str> = d.shapes.iter().map(|s| s.name.as_str()).collect();
        assert_eq!(names, ["floor", "lamp", "other"]);
        assert_eq!(d.shapes[0].mesh.indices.len(), 2);
        let white = &d.materials[d.shapes[0].material.unwrap()];
        let MaterialKind::Diffuse { reflectance } = &white.kind else { panic!("not diffuse") };
        assert_eq!(reflectance.constant(), Some(Vec3::new(0.8, 0.7, 0.6)));
        assert!(white.two_sided);
        assert_eq!(d.shapes[1].emission, Some(Vec3::new(10.0, 5.0, 1.0)));
        assert_eq!(d.shapes[0].emission, None);
        // unknown material: default grey, two-sided
        let other = &d.materials[d.shapes[2].material.unwrap()];
        assert!(other.two_sided);
        let all = d.warnings.join("\n");
        assert!(all.contains("mtllib 'sub/box.mtl' not found; using '/o/box.mtl'"), "{all}");
        assert!(all.contains("material 'nope'"), "{all}");
        assert!(all.contains("specular Ks"), "{all}");
        assert!(all.contains("textures"), "{all}");
    }

    #[test]
    fn missing_mtl_and_garbage() {
        let files = MemFiles::default().with("/o/a.obj", OBJ);
        let d = load(&files, Path::new("/o/a.obj"), &Default::default()).unwrap();
        assert_eq!(d.materials.len(), 1);
        assert!(
            d.warnings.iter().any(|w| w.contains("material library 'sub/box.mtl' not found")),
            "{:?}",
            d.warnings
        );
        let files = MemFiles::default().with("/o/a.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n");
        let err = load(&files, Path::new("/o/a.obj"), &Default::default()).unwrap_err().to_string();
        assert!(err.contains("non-finite"), "{err}");
        let files = MemFiles::default().with("/o/a.obj", "v 0 0 0\nf 1 2 7\n");
        let err = load(&files, Path::new("/o/a.obj"), &Default::default()).unwrap_err().to_string();
        assert!(err.starts_with("/o/a.obj: line 2"), "{err}");
    }

    /// A lamp whose `Ke` is inf or NaN is an error, not a light that renders black.
    #[test]
    fn non_finite_emission_is_an_error_and_negative_is_clamped_with_a_warning() {
        for ke in ["inf inf inf", "nan 1 1", "1 -inf 1"] {
            let mtl = MTL.replace("Ke 10 5 1", &format!("Ke {ke}"));
            let files = MemFiles::default().with("/o/a.obj", OBJ).with("/o/box.mtl", &mtl);
            let err = load(&files, Path::new("/o/a.obj"), &Default::default()).unwrap_err().to_string();
            assert!(err.contains("/o/a.obj") && err.contains("'lamp'") && err.contains("Ke"), "{ke}: {err}");
        }
        let mtl = MTL.replace("Ke 10 5 1", "Ke 10 -5 1");
        let files = MemFiles::default().with("/o/a.obj", OBJ).with("/o/box.mtl", &mtl);
        let d = load(&files, Path::new("/o/a.obj"), &Default::default()).unwrap();
        assert_eq!(d.shapes[1].emission, Some(Vec3::new(10.0, 0.0, 1.0)));
        assert!(d.warnings.iter().any(|w| w.contains("negative Ke")), "{:?}", d.warnings);
    }

    #[test]
    fn mutated_obj_and_mtl_never_panic() {
        let mut seed: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut next = move |n: usize| {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed % n.max(1) as u64) as usize
        };
        const INSERTS: [&str; 8] = [" ", "\n", "/", "-", "9999999999", "nan", "#", "Kd"];
        for round in 0..ROUNDS {
            let mut texts = [OBJ.as_bytes().to_vec(), MTL.as_bytes().to_vec()];
            let t = &mut texts[round % 2];
            for _ in 0..1 + next(3) {
                if t.is_empty() {
                    break;
                }
                let at = next(t.len());
                match next(3) {
                    0 => {
                        t.remove(at);
                    }
                    1 => t.splice(at..at, INSERTS[next(INSERTS.len())].bytes()).for_each(drop),
                    _ => t.truncate(at),
                }
            }
            let [o, m] = texts.map(|b| String::from_utf8_lossy(&b).into_owned());
            let files = MemFiles::default().with("/o/a.obj", &o).with("/o/box.mtl", &m);
            let r = std::panic::catch_unwind(|| {
                load(&files, Path::new("/o/a.obj"), &Default::default()).map(|_| ())
            });
            assert!(r.is_ok(), "panic on\n{o}\n---\n{m}");
        }
    }

    const ROUNDS: usize = 300;
}
