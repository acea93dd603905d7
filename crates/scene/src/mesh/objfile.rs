//! Wavefront OBJ (and MTL) text to meshes, through `tobj`, made safe for any input.
//!
//! `tobj` (triangulate, single index, points and lines dropped) does the parsing. Before it
//! sees the text, a pre-pass checks every face index against the vertex counts (so
//! out-of-range or absurd indices are a located error, never an overflow) and rewrites
//! the one-value colour form of MTL (`Kd 0.5` means `Kd 0.5 0.5 0.5`). The result keeps
//! `tobj`'s models (one per `o`/`g`/`usemtl` run) with their material index.
//!
//! ```text
//! mtllib box.mtl
//! v 0 0 0
//! v 1 0 0
//! v 1 1 0
//! usemtl white
//! f 1 2 3
//! ```

use std::cell::RefCell;
use std::io::Cursor;
use std::path::Path;

use glam::{Vec2, Vec3};

use crate::description::MeshDesc;

/// One `tobj` model: a named run of faces with one material.
pub(crate) struct ObjModel {
    pub name: String,
    pub mesh: MeshDesc,
    /// Index into [`ObjFile::materials`].
    pub material: Option<usize>,
}

/// What an MTL loader returns for an `mtllib` name.
pub(crate) enum MtlText {
    Found(String),
    Missing,
}

pub(crate) struct ObjFile {
    pub models: Vec<ObjModel>,
    /// Materials of all `mtllib`s that loaded, in order.
    pub materials: Vec<tobj::Material>,
    /// `mtllib` names the loader could not find.
    pub missing_mtl: Vec<String>,
    /// `mtllib` names that failed to parse, with the reason.
    pub bad_mtl: Vec<(String, String)>,
    /// `usemtl` names, in order of first use.
    pub used_materials: Vec<String>,
    /// Some vertices had texture coordinates and others not: uvs were dropped.
    pub dropped_partial_uvs: bool,
    /// Some vertices had normals and others not: normals were dropped.
    pub dropped_partial_normals: bool,
}

impl ObjFile {
    /// All models as one mesh (Mitsuba's `obj` shape ignores groups and materials).
    pub fn merged(&self) -> MeshDesc {
        let mut out = MeshDesc::default();
        let all_normals =
            self.models.iter().all(|m| !m.mesh.normals.is_empty() || m.mesh.positions.is_empty());
        let all_uvs = self.models.iter().all(|m| !m.mesh.uvs.is_empty() || m.mesh.positions.is_empty());
        for m in &self.models {
            let base = out.positions.len() as u32;
            out.positions.extend_from_slice(&m.mesh.positions);
            if all_normals {
                out.normals.extend_from_slice(&m.mesh.normals);
            }
            if all_uvs {
                out.uvs.extend_from_slice(&m.mesh.uvs);
            }
            // Saturating: an absurd vertex count turns into an index error in `validate`.
            out.indices.extend(m.mesh.indices.iter().map(|t| t.map(|i| i.saturating_add(base))));
        }
        out
    }

    #[cfg(test)]
    pub fn triangle_count(&self) -> usize {
        self.models.iter().map(|m| m.mesh.indices.len()).sum()
    }
}

/// Checks face indices (the part of OBJ that `tobj` trusts), line by line; returns the
/// `usemtl` names in order of first use.
fn check_faces(text: &str) -> Result<Vec<String>, String> {
    let mut totals = [0usize; 3];
    for line in text.lines() {
        match line.split_whitespace().next() {
            Some("v") => totals[0] += 1,
            Some("vt") => totals[1] += 1,
            Some("vn") => totals[2] += 1,
            _ => {}
        }
    }
    let mut counts = [0usize; 3];
    let mut used_materials: Vec<String> = Vec::new();
    const WHAT: [&str; 3] = ["vertex", "texture coordinate", "normal"];
    for (number, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        let Some(keyword) = words.next() else {
            continue;
        };
        match keyword {
            "v" | "vt" | "vn" => {
                let k = match keyword {
                    "v" => 0,
                    "vt" => 1,
                    _ => 2,
                };
                counts[k] += 1;
                let mut n = 0;
                for word in words.take_while(|w| !w.starts_with('#')) {
                    let v: f32 = word.parse().map_err(|_| {
                        format!("line {}: '{word}' is not a number (in a {} line)", number + 1, WHAT[k])
                    })?;
                    if !v.is_finite() {
                        return Err(format!("line {}: non-finite {} value '{word}'", number + 1, WHAT[k]));
                    }
                    n += 1;
                }
                // What tobj accepts: v x y z [w | r g b], vt u v (w ignored), vn x y z.
                let ok = match k {
                    0 => matches!(n, 3 | 4 | 6),
                    1 => (2..=3).contains(&n),
                    _ => n == 3,
                };
                if !ok {
                    return Err(format!(
                        "line {}: a '{keyword}' line with {n} numbers (truncated file?)",
                        number + 1
                    ));
                }
            }
            "usemtl" => {
                let name = line.trim_start().trim_start_matches("usemtl").trim();
                if !name.is_empty() && !used_materials.iter().any(|m| m == name) {
                    used_materials.push(name.to_string());
                }
            }
            "f" | "l" | "p" => {
                let refs: Vec<&str> = words.collect();
                if refs.is_empty() {
                    return Err(format!("line {}: '{keyword}' without vertices", number + 1));
                }
                for r in refs {
                    let parts: Vec<&str> = r.split('/').collect();
                    if parts.len() > 3 || parts[0].is_empty() {
                        return Err(format!("line {}: malformed face vertex '{r}'", number + 1));
                    }
                    for (k, part) in parts.iter().enumerate() {
                        if part.is_empty() {
                            continue;
                        }
                        let i: i64 = part.parse().map_err(|_| {
                            format!("line {}: '{part}' is not a {} index", number + 1, WHAT[k])
                        })?;
                        let ok = if i > 0 {
                            i as u64 <= totals[k] as u64
                        } else {
                            i != 0 && i.unsigned_abs() <= counts[k] as u64
                        };
                        if !ok {
                            return Err(format!(
                                "line {}: {} index {i} out of range ({} defined)",
                                number + 1,
                                WHAT[k],
                                if i > 0 { totals[k] } else { counts[k] }
                            ));
                        }
                    }
                }
            }
            _ => {}
        }
    }
    Ok(used_materials)
}

/// Rewrites `Ka`/`Kd`/`Ks`/`Ke` lines with a single value to three values (`tobj` would
/// panic on fewer than three) and rejects two-value ones.
fn sanitize_mtl(text: &str) -> Result<String, String> {
    let mut out = String::with_capacity(text.len() + 64);
    for (number, line) in text.lines().enumerate() {
        let words: Vec<&str> = line.split_whitespace().collect();
        let is_colour = matches!(words.first(), Some(&("Ka" | "Kd" | "Ks" | "Ke")));
        if is_colour {
            let values: Vec<&str> = words[1..].iter().take_while(|w| !w.starts_with('#')).copied().collect();
            match values.len() {
                1 => {
                    out.push_str(&format!("{} {v} {v} {v}\n", words[0], v = values[0]));
                    continue;
                }
                0 | 2 => return Err(format!("line {}: '{}' needs 1 or 3 values", number + 1, words[0])),
                _ => {}
            }
        }
        out.push_str(line);
        out.push('\n');
    }
    Ok(out)
}

/// Parses OBJ text; `load_mtl` is asked for each `mtllib` (pass one returning `Missing`
/// when materials do not matter).
pub(crate) fn parse_obj(text: &str, load_mtl: &dyn Fn(&str) -> MtlText) -> Result<ObjFile, String> {
    let used_materials = check_faces(text)?;
    let missing = RefCell::new(Vec::new());
    let bad = RefCell::new(Vec::new());
    let loader = |p: &Path| -> tobj::MTLLoadResult {
        let name = p.to_string_lossy().into_owned();
        match load_mtl(&name) {
            MtlText::Missing => {
                missing.borrow_mut().push(name);
                Err(tobj::LoadError::OpenFileFailed)
            }
            MtlText::Found(mtl) => match sanitize_mtl(&mtl) {
                Ok(clean) => tobj::load_mtl_buf(&mut Cursor::new(clean)).inspect_err(|e| {
                    bad.borrow_mut().push((name.clone(), e.to_string()));
                }),
                Err(e) => {
                    bad.borrow_mut().push((name, e));
                    Err(tobj::LoadError::MaterialParseError)
                }
            },
        }
    };
    let options =
        tobj::LoadOptions { triangulate: true, single_index: true, ignore_points: true, ignore_lines: true };
    let (models, materials) = tobj::load_obj_buf(&mut Cursor::new(text), &options, loader)
        .map_err(|e| format!("malformed OBJ: {e}"))?;
    let materials = materials.unwrap_or_default();

    let mut out = ObjFile {
        models: Vec::with_capacity(models.len()),
        materials,
        missing_mtl: missing.into_inner(),
        bad_mtl: bad.into_inner(),
        used_materials,
        dropped_partial_uvs: false,
        dropped_partial_normals: false,
    };
    for model in models {
        let m = model.mesh;
        if m.positions.len() % 3 != 0 || m.indices.len() % 3 != 0 {
            return Err("malformed OBJ: inconsistent vertex data".into());
        }
        let n = m.positions.len() / 3;
        let positions: Vec<Vec3> = m.positions.chunks_exact(3).map(|c| Vec3::new(c[0], c[1], c[2])).collect();
        let mut normals: Vec<Vec3> = m.normals.chunks_exact(3).map(|c| Vec3::new(c[0], c[1], c[2])).collect();
        let mut uvs: Vec<Vec2> = m.texcoords.chunks_exact(2).map(|c| Vec2::new(c[0], c[1])).collect();
        if !normals.is_empty() && normals.len() != n {
            normals.clear();
            out.dropped_partial_normals = true;
        }
        if !uvs.is_empty() && uvs.len() != n {
            uvs.clear();
            out.dropped_partial_uvs = true;
        }
        let indices: Vec<[u32; 3]> = m.indices.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        if indices.iter().flatten().any(|&i| i as usize >= n) {
            return Err("malformed OBJ: face index out of range".into());
        }
        out.models.push(ObjModel {
            name: model.name,
            mesh: MeshDesc { positions, normals, uvs, indices },
            material: m.material_id,
        });
    }
    Ok(out)
}

/// An MTL loader for when materials are not wanted.
pub(crate) fn no_materials(_: &str) -> MtlText {
    MtlText::Missing
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quads_are_triangulated_and_groups_kept() {
        let obj = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\ng a\nf 1 2 3 4\ng b\nf -4 -2 -1\n";
        let f = parse_obj(obj, &no_materials).unwrap();
        assert_eq!(f.models.len(), 2);
        assert_eq!(f.models[0].name, "a");
        assert_eq!(f.triangle_count(), 3);
        let m = f.merged();
        assert_eq!(m.indices.len(), 3);
        crate::mesh::validate(&m).unwrap();
    }

    #[test]
    fn bad_indices_are_errors_not_panics() {
        for obj in [
            "v 0 0 0\nf 1 2 3\n",
            "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 0 1 2\n",
            "v 0 0 0\nv 1 0 0\nv 1 1 0\nf -9223372036854775808 1 2\n",
            "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1/99999999999999 2 3\n",
            "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1/1/1/1 2 3\n",
            "v 0 0 0\nv 1 0 0\nv 1 1 0\nf\n",
            "v 0 0 0\nv 1 0 0\nv 1 1 0\nf a b c\n",
            "v 0 0\n",
            "v 0 0 0 0\n",
            "\u{0}\u{1}garbage\nf 1 2 3\n",
        ] {
            assert!(parse_obj(obj, &no_materials).is_err(), "{obj:?}");
        }
    }

    #[test]
    fn mtl_single_value_colours_and_garbage() {
        let obj = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nusemtl a\nf 1 2 3\n";
        let load = |_: &str| MtlText::Found("newmtl a\nKd 0.25\nKe 1 2 3 # comment\n".into());
        let f = parse_obj(obj, &load).unwrap();
        assert_eq!(f.materials[0].diffuse, Some([0.25; 3]));
        assert_eq!(f.materials[0].emissive, Some([1.0, 2.0, 3.0]));
        assert_eq!(f.models[0].material, Some(0));
        let load = |_: &str| MtlText::Found("newmtl a\nKd 0.25 0.5\n".into());
        let f = parse_obj(obj, &load).unwrap();
        assert_eq!(f.bad_mtl.len(), 1);
        let f = parse_obj(obj, &no_materials).unwrap();
        assert_eq!(f.missing_mtl, vec!["m.mtl".to_string()]);
        assert_eq!(f.used_materials, vec!["a".to_string()]);
    }
}
