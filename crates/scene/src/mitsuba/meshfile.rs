//! Mesh files of Mitsuba shapes (`obj`, `ply`, `serialized`): found, parsed in parallel
//! ahead of the build, and handed to the shapes in document order.
//!
//! [`preload`] runs before the scene's objects are built: it collects the mesh file of
//! every file-based shape in the tree (at any depth, so shapes inside a `shapegroup` too),
//! parses each distinct (file, format, `shape_index`) once on rayon's pool, and keeps the
//! results in the [`MeshCache`]. The sequential build then [`load`]s them shape by shape,
//! so errors and warnings come out in document order exactly as without the cache, and the
//! output does not depend on the thread count. A shape the pre-pass did not see (a
//! parameter of the wrong type, say) is parsed on the spot.
//!
//! Files are looked up relative to the XML file that names them, then to the main scene's
//! folder. A missing file is an error naming the file and the `filename` parameter's place;
//! with `skip_missing` the shape is skipped and all such files are listed in one warning.
//!
//! | format | parser | notes |
//! |---|---|---|
//! | OBJ | [`crate::mesh::objfile`] (`tobj`) | groups merged; partial normals/uvs dropped with a warning |
//! | PLY | [`crate::mesh::ply`] | ASCII and binary; faces of < 3 vertices dropped with a warning |
//! | serialized | [`crate::mesh::serialized`] | `shape_index` picks the shape |
//!
//! Zero-length normals in any file make the shape fall back to computed smooth normals
//! (one warning).

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use rayon::prelude::*;

use crate::description::{MeshDesc, SceneError, SourceLoc};
use crate::mesh::{objfile, ply, serialized};
use crate::mitsuba::build::Ctx;
use crate::mitsuba::tree::{Category, Child, Ids, Object, PropValue};
use crate::source::{self, FileSource};

/// The file formats of mesh shapes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum MeshFormat {
    Obj,
    Ply,
    Serialized,
}

impl MeshFormat {
    pub fn of_plugin(plugin: &str) -> Option<MeshFormat> {
        match plugin {
            "obj" => Some(MeshFormat::Obj),
            "ply" => Some(MeshFormat::Ply),
            "serialized" => Some(MeshFormat::Serialized),
            _ => None,
        }
    }
}

/// A parsed mesh file.
#[derive(Clone, Debug)]
pub(crate) struct LoadedMesh {
    pub mesh: MeshDesc,
    /// The file that was read.
    pub path: PathBuf,
    /// The file asks for face normals (the `.serialized` flag 0x0010).
    pub file_face_normals: bool,
    /// The shape's name stored in the file (`.serialized` version 4), or empty.
    pub stored_name: String,
    /// Warnings about the file, as (kind, message); the loader adds the location.
    pub notes: Vec<(&'static str, String)>,
}

type Key = (PathBuf, MeshFormat, u32);

/// Parsed mesh files waiting for their shapes, with the number of shapes that will ask.
#[derive(Default)]
pub(crate) struct MeshCache {
    entries: HashMap<Key, (Result<LoadedMesh, String>, usize)>,
}

impl MeshCache {
    fn take(&mut self, key: &Key) -> Option<Result<LoadedMesh, String>> {
        let (result, uses) = self.entries.get_mut(key)?;
        if *uses > 1 {
            *uses -= 1;
            return Some(result.clone());
        }
        self.entries.remove(key).map(|(r, _)| r)
    }
}

/// Reads and parses one mesh file.
fn parse_file(
    files: &dyn FileSource,
    path: &Path,
    format: MeshFormat,
    index: u32,
) -> Result<LoadedMesh, String> {
    let mut notes = Vec::new();
    let mut file_face_normals = false;
    let mut stored_name = String::new();
    let read_error = |e: std::io::Error| format!("cannot read it: {e}");
    let mut mesh = match format {
        MeshFormat::Obj => {
            let text = files.read_text(path).map_err(read_error)?;
            let file = objfile::parse_obj(&text, &objfile::no_materials)?;
            if file.dropped_partial_uvs || file.dropped_partial_normals {
                notes.push((
                    "partial-attributes",
                    "gives normals or texture coordinates for some vertices only; they are dropped".into(),
                ));
            }
            file.merged()
        }
        MeshFormat::Ply => {
            let p = ply::parse_ply(&files.read_bytes(path).map_err(read_error)?)?;
            if p.skipped_faces > 0 {
                notes.push((
                    "ply-short-faces",
                    format!("has {} face(s) with fewer than 3 vertices; they are dropped", p.skipped_faces),
                ));
            }
            p.mesh
        }
        MeshFormat::Serialized => {
            let s = serialized::parse_serialized(&files.read_bytes(path).map_err(read_error)?, index)?;
            file_face_normals = s.face_normals;
            stored_name = s.name;
            s.mesh
        }
    };
    if mesh.normals.iter().any(|n| n.length_squared() < 1e-20) {
        notes.push((
            "zero-normals",
            "has zero-length vertex normals; smooth normals are computed instead".into(),
        ));
        mesh.normals.clear();
    }
    if let Some(i) = mesh.positions.iter().position(|p| !p.is_finite()) {
        return Err(format!("vertex {} has a non-finite position {:?}", i + 1, mesh.positions[i]));
    }
    Ok(LoadedMesh { mesh, path: path.to_path_buf(), file_face_normals, stored_name, notes })
}

/// The folders a shape's mesh file is looked up in.
fn search_dirs(obj: &Object, cx: &Ctx) -> [PathBuf; 2] {
    [obj.loc.file.parent().map(Path::to_path_buf).unwrap_or_default(), cx.main_dir.clone()]
}

/// The shape's `shape_index`, when it is a non-negative integer (or absent: 0).
fn shape_index_prop(obj: &Object) -> Option<u32> {
    match obj.props.iter().find(|p| p.name == "shape_index").map(|p| &p.value) {
        None => Some(0),
        Some(PropValue::Integer(i)) => u32::try_from(*i).ok(),
        Some(_) => None,
    }
}

/// The cache key of a file-based shape, when its parameters are readable and its file exists.
fn key_of(obj: &Object, cx: &Ctx) -> Option<Key> {
    let format = MeshFormat::of_plugin(&obj.plugin).filter(|_| obj.category == Category::Shape)?;
    let Some(PropValue::String(filename)) = obj.props.iter().find(|p| p.name == "filename").map(|p| &p.value)
    else {
        return None;
    };
    let index = if format == MeshFormat::Serialized { shape_index_prop(obj)? } else { 0 };
    let dirs = search_dirs(obj, cx);
    let path = source::resolve(cx.files, filename, &[&dirs[0], &dirs[1]]).ok()?;
    Some((path, format, index))
}

/// Parses, in parallel, the mesh file of every file-based shape in the scene.
///
/// Each shape in the tree counts one use, except inside a `shapegroup`, whose shapes count
/// one use per `<ref>` to the group (an `instance`); a shape referenced by `<ref>` counts
/// again. Miscounts only cost time: a shape that finds no entry parses its file itself.
pub(crate) fn preload(root: &Object, ids: &Ids, cx: &mut Ctx) {
    let mut uses: HashMap<Key, usize> = HashMap::new();
    let mut order: Vec<Key> = Vec::new();
    let mut count = |obj: &Object, cx: &Ctx| {
        if let Some(key) = key_of(obj, cx) {
            let n = uses.entry(key.clone()).or_insert(0);
            if *n == 0 {
                order.push(key);
            }
            *n += 1;
        }
    };
    let mut stack = vec![root];
    while let Some(obj) = stack.pop() {
        count(obj, cx);
        for child in &obj.children {
            match child {
                Child::Object(o) if o.plugin == "shapegroup" => {}
                Child::Object(o) => stack.push(o),
                Child::Ref(r) => match ids.get(&r.id) {
                    Some(g) if g.category == Category::Shape && g.plugin == "shapegroup" => {
                        for c in &g.children {
                            let target = match c {
                                Child::Object(o) => Some(o),
                                Child::Ref(r) => ids.get(&r.id).copied(),
                            };
                            if let Some(t) = target {
                                count(t, cx);
                            }
                        }
                    }
                    Some(o) if o.category == Category::Shape => count(o, cx),
                    _ => {}
                },
            }
        }
    }
    let files = cx.files;
    let parsed: Vec<Result<LoadedMesh, String>> =
        order.par_iter().map(|(path, format, index)| parse_file(files, path, *format, *index)).collect();
    for (key, result) in order.into_iter().zip(parsed) {
        let n = uses[&key];
        cx.meshes.entries.insert(key, (result, n));
    }
}

/// The mesh file of a shape, parsed (from the cache when [`preload`] saw it); `None` when
/// the file is missing and `skip_missing` is set. `loc` is the `filename` parameter's.
pub(crate) fn load(
    format: MeshFormat,
    filename: &str,
    shape_index: u32,
    loc: &SourceLoc,
    obj: &Object,
    cx: &mut Ctx,
) -> Result<Option<LoadedMesh>, SceneError> {
    let dirs = search_dirs(obj, cx);
    let path = match source::resolve(cx.files, filename, &[&dirs[0], &dirs[1]]) {
        Ok(p) => p,
        Err(tried) => {
            if cx.options.skip_missing {
                cx.missing.push(format!("{filename} (at {loc})"));
                return Ok(None);
            }
            let tried: Vec<String> = tried.iter().map(|p| p.display().to_string()).collect();
            return Err(SceneError::at(
                loc,
                format!(
                    "mesh file '{filename}' not found (looked for {}); with --skip-missing such shapes are skipped",
                    tried.join(", ")
                ),
            ));
        }
    };
    let key = (path, format, if format == MeshFormat::Serialized { shape_index } else { 0 });
    let result = match cx.meshes.take(&key) {
        Some(r) => r,
        None => parse_file(cx.files, &key.0, format, key.2),
    };
    let loaded = result.map_err(|m| SceneError::at(loc, format!("mesh file '{}': {m}", key.0.display())))?;
    for (kind, message) in &loaded.notes {
        cx.warnings.once(kind, || format!("{loc}: '{}' {message}", loaded.path.display()));
    }
    Ok(Some(loaded))
}
