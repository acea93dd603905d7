//! Stanford PLY (ASCII, binary little and big endian) to a triangle mesh.
//!
//! What is read:
//!
//! | element | properties | meaning |
//! |---|---|---|
//! | `vertex` | `x`, `y`, `z` (required) | position |
//! | | `nx`, `ny`, `nz` | shading normal (all three, or none is used) |
//! | | `u`,`v` / `s`,`t` / `texture_u`,`texture_v` / `texture_s`,`texture_t` | texture coordinates (as written: PLY's v is not flipped, as in Mitsuba) |
//! | `face` | list `vertex_indices` or `vertex_index` | polygon, triangulated as a fan (0, i, i+1) |
//!
//! Any other element or property (colours, edges, materials) is read past and dropped.
//! Scalar types are `char`/`int8`, `uchar`/`uint8`, `short`/`int16`, `ushort`/`uint16`,
//! `int`/`int32`, `uint`/`uint32`, `float`/`float32`, `double`/`float64`; list counts and
//! indices may be any integer type. Faces with fewer than three vertices are skipped
//! (counted in [`PlyMesh::skipped_faces`]).
//!
//! A small in-house reader rather than the `ply-rs-bw` crate: that crate (4.0.1) needs
//! Rust 1.87 (the workspace promises 1.85), builds a key→value map per vertex (slow on
//! million-vertex meshes) and pulls in a parser generator; the format needs ~300 lines.
//! Every malformed or truncated input is an `Err` naming the element and index, never a
//! panic, and a header cannot make it allocate more than the file could hold.
//!
//! ```text
//! ply
//! format binary_little_endian 1.0
//! element vertex 3
//! property float x
//! property float y
//! property float z
//! element face 1
//! property list uchar int vertex_indices
//! end_header
//! ```

use glam::{Vec2, Vec3};

use crate::description::MeshDesc;

/// A parsed PLY file.
#[derive(Debug)]
pub(crate) struct PlyMesh {
    pub mesh: MeshDesc,
    /// Faces with fewer than three vertices, dropped.
    pub skipped_faces: usize,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(name: &str) -> Option<Scalar> {
        Some(match name {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    fn is_integer(self) -> bool {
        !matches!(self, Scalar::F32 | Scalar::F64)
    }
}

#[derive(Clone, Debug)]
enum PropKind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Clone, Debug)]
struct Property {
    name: String,
    kind: PropKind,
}

#[derive(Clone, Debug)]
struct Element {
    name: String,
    count: usize,
    props: Vec<Property>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Format {
    Ascii,
    Little,
    Big,
}

struct Header {
    format: Format,
    elements: Vec<Element>,
    /// Byte offset of the body.
    body: usize,
}

fn parse_header(bytes: &[u8]) -> Result<Header, String> {
    if !bytes.starts_with(b"ply") {
        return Err("not a PLY file (it does not start with 'ply')".into());
    }
    let mut pos = 0;
    let mut format = None;
    let mut elements: Vec<Element> = Vec::new();
    loop {
        let Some(len) = bytes[pos..].iter().position(|&b| b == b'\n') else {
            return Err("the header has no 'end_header' line (truncated file?)".into());
        };
        let line = std::str::from_utf8(&bytes[pos..pos + len])
            .map_err(|_| "the header is not text".to_string())?
            .trim();
        pos += len + 1;
        let words: Vec<&str> = line.split_whitespace().collect();
        match words.as_slice() {
            ["end_header"] => break,
            [] | ["ply"] => {}
            ["comment" | "obj_info", ..] => {}
            ["format", f, version] => {
                if *version != "1.0" {
                    return Err(format!("unsupported PLY version '{version}' (expected 1.0)"));
                }
                format = Some(match *f {
                    "ascii" => Format::Ascii,
                    "binary_little_endian" => Format::Little,
                    "binary_big_endian" => Format::Big,
                    other => return Err(format!("unknown PLY format '{other}'")),
                });
            }
            ["element", name, count] => {
                let count = count.parse().map_err(|_| format!("element '{name}': bad count '{count}'"))?;
                elements.push(Element { name: name.to_string(), count, props: Vec::new() });
            }
            ["property", "list", count, item, name] => {
                let el = elements.last_mut().ok_or("a 'property' line before any 'element'")?;
                let (Some(count), Some(item)) = (Scalar::parse(count), Scalar::parse(item)) else {
                    return Err(format!("property '{name}': unknown list types in '{line}'"));
                };
                if !count.is_integer() {
                    return Err(format!("property '{name}': a list count must be an integer type"));
                }
                el.props.push(Property { name: name.to_string(), kind: PropKind::List { count, item } });
            }
            ["property", ty, name] => {
                let el = elements.last_mut().ok_or("a 'property' line before any 'element'")?;
                let ty =
                    Scalar::parse(ty).ok_or_else(|| format!("property '{name}': unknown type '{ty}'"))?;
                el.props.push(Property { name: name.to_string(), kind: PropKind::Scalar(ty) });
            }
            _ => return Err(format!("malformed header line '{line}'")),
        }
    }
    let format = format.ok_or("the header has no 'format' line")?;
    Ok(Header { format, elements, body: pos })
}

/// Values of the body, one at a time, whatever the encoding.
trait Values {
    fn next(&mut self, ty: Scalar) -> Result<f64, String>;
}

struct Ascii<'a> {
    tokens: std::str::SplitAsciiWhitespace<'a>,
}

impl Values for Ascii<'_> {
    fn next(&mut self, ty: Scalar) -> Result<f64, String> {
        let t = self.tokens.next().ok_or("the file ends early (truncated?)")?;
        let v: f64 = t.parse().map_err(|_| format!("'{t}' is not a number"))?;
        if ty.is_integer() && v.fract() != 0.0 {
            return Err(format!("'{t}' is not an integer"));
        }
        Ok(v)
    }
}

struct Binary<'a> {
    bytes: &'a [u8],
    pos: usize,
    big: bool,
}

impl Values for Binary<'_> {
    fn next(&mut self, ty: Scalar) -> Result<f64, String> {
        let n = ty.size();
        let b = self.bytes.get(self.pos..self.pos + n).ok_or("the file ends early (truncated?)")?;
        self.pos += n;
        let mut a = [0u8; 8];
        a[..n].copy_from_slice(b);
        if self.big {
            a[..n].reverse();
        }
        Ok(match ty {
            Scalar::I8 => a[0] as i8 as f64,
            Scalar::U8 => a[0] as f64,
            Scalar::I16 => i16::from_le_bytes([a[0], a[1]]) as f64,
            Scalar::U16 => u16::from_le_bytes([a[0], a[1]]) as f64,
            Scalar::I32 => i32::from_le_bytes([a[0], a[1], a[2], a[3]]) as f64,
            Scalar::U32 => u32::from_le_bytes([a[0], a[1], a[2], a[3]]) as f64,
            Scalar::F32 => f32::from_le_bytes([a[0], a[1], a[2], a[3]]) as f64,
            Scalar::F64 => f64::from_le_bytes(a),
        })
    }
}

/// Where each vertex property goes: 0–2 position, 3–5 normal, 6–7 uv.
fn vertex_slots(el: &Element) -> Result<(Vec<Option<usize>>, bool, bool), String> {
    const UV_NAMES: [(&str, &str); 4] =
        [("u", "v"), ("s", "t"), ("texture_u", "texture_v"), ("texture_s", "texture_t")];
    let find = |n: &str| el.props.iter().position(|p| p.name == n);
    let mut slots = vec![None; el.props.len()];
    for (slot, name) in ["x", "y", "z"].iter().enumerate() {
        let i = find(name).ok_or_else(|| format!("the vertex element has no '{name}' property"))?;
        slots[i] = Some(slot);
    }
    let normals = ["nx", "ny", "nz"].iter().all(|n| find(n).is_some());
    if normals {
        for (k, name) in ["nx", "ny", "nz"].iter().enumerate() {
            slots[find(name).unwrap_or_default()] = Some(3 + k);
        }
    }
    let uv = UV_NAMES.iter().find_map(|(u, v)| Some((find(u)?, find(v)?)));
    if let Some((u, v)) = uv {
        slots[u] = Some(6);
        slots[v] = Some(7);
    }
    for (i, p) in el.props.iter().enumerate() {
        if slots[i].is_some() && matches!(p.kind, PropKind::List { .. }) {
            return Err(format!("vertex property '{}' is a list (expected a number)", p.name));
        }
    }
    Ok((slots, normals, uv.is_some()))
}

/// Parses a whole PLY file.
pub(crate) fn parse_ply(bytes: &[u8]) -> Result<PlyMesh, String> {
    let header = parse_header(bytes)?;
    let body = &bytes[header.body..];
    let mut values: Box<dyn Values> = match header.format {
        Format::Ascii => {
            let text =
                std::str::from_utf8(body).map_err(|_| "an ASCII PLY body that is not text".to_string())?;
            Box::new(Ascii { tokens: text.split_ascii_whitespace() })
        }
        f => Box::new(Binary { bytes: body, pos: 0, big: f == Format::Big }),
    };
    // Every value takes at least one byte (ASCII: a digit and a separator), so no count can
    // ask for more room than this.
    let cap = |n: usize| n.min(body.len());

    let mut mesh = MeshDesc::default();
    let mut have_vertices = false;
    let mut skipped_faces = 0;
    let mut polygon: Vec<u32> = Vec::new();
    for el in &header.elements {
        let is_vertex = el.name == "vertex";
        let face_list = if el.name == "face" {
            el.props.iter().position(|p| p.name == "vertex_indices" || p.name == "vertex_index")
        } else {
            None
        };
        let (slots, has_normals, has_uvs) =
            if is_vertex { vertex_slots(el)? } else { (vec![None; el.props.len()], false, false) };
        if is_vertex {
            if have_vertices {
                return Err("more than one 'vertex' element".into());
            }
            have_vertices = true;
            mesh.positions.reserve(cap(el.count));
            if has_normals {
                mesh.normals.reserve(cap(el.count));
            }
            if has_uvs {
                mesh.uvs.reserve(cap(el.count));
            }
        }
        if face_list.is_some() {
            mesh.indices.reserve(cap(el.count));
        }
        for index in 0..el.count {
            let at = |e: String| format!("{} {index}: {e}", el.name);
            let mut v = [0.0f64; 8];
            for (k, p) in el.props.iter().enumerate() {
                match p.kind {
                    PropKind::Scalar(ty) => {
                        let x = values.next(ty).map_err(at)?;
                        if let Some(s) = slots[k] {
                            v[s] = x;
                        }
                    }
                    PropKind::List { count, item } => {
                        let n = values.next(count).map_err(at)?;
                        if n < 0.0 {
                            return Err(at(format!("negative list length {n}")));
                        }
                        let is_faces = face_list == Some(k);
                        polygon.clear();
                        for _ in 0..n as usize {
                            let x = values.next(item).map_err(at)?;
                            if is_faces {
                                if !item.is_integer() || x < 0.0 || x >= u32::MAX as f64 {
                                    return Err(at(format!("invalid vertex index {x}")));
                                }
                                polygon.push(x as u32);
                            }
                        }
                        if is_faces {
                            if polygon.len() < 3 {
                                skipped_faces += 1;
                            }
                            for i in 1..polygon.len().saturating_sub(1) {
                                mesh.indices.push([polygon[0], polygon[i], polygon[i + 1]]);
                            }
                        }
                    }
                }
            }
            if is_vertex {
                let f = |a: usize| Vec3::new(v[a] as f32, v[a + 1] as f32, v[a + 2] as f32);
                let p = f(0);
                if !p.is_finite() {
                    return Err(at(format!("non-finite position {p:?}")));
                }
                mesh.positions.push(p);
                if has_normals {
                    mesh.normals.push(f(3));
                }
                if has_uvs {
                    mesh.uvs.push(Vec2::new(v[6] as f32, v[7] as f32));
                }
            }
        }
    }
    if !have_vertices {
        return Err("the file has no 'vertex' element".into());
    }
    let n = mesh.positions.len();
    if let Some((t, tri)) = mesh.indices.iter().enumerate().find(|(_, t)| t.iter().any(|&i| i as usize >= n))
    {
        return Err(format!(
            "triangle {t} refers to vertex {} ({n} vertices)",
            tri.iter().max().unwrap_or(&0)
        ));
    }
    Ok(PlyMesh { mesh, skipped_faces })
}

/// Writes a mesh as PLY (tests: round trips through every encoding).
#[cfg(test)]
pub(crate) fn write_ply(mesh: &MeshDesc, format: &str) -> Vec<u8> {
    let mut out = format!("ply\nformat {format} 1.0\ncomment written by a Parallax test\n");
    out += &format!(
        "element vertex {}\nproperty float x\nproperty float y\nproperty float z\n",
        mesh.positions.len()
    );
    if !mesh.normals.is_empty() {
        out += "property float nx\nproperty float ny\nproperty float nz\n";
    }
    if !mesh.uvs.is_empty() {
        out += "property double s\nproperty double t\n";
    }
    out += "property uchar red\n";
    out +=
        &format!("element face {}\nproperty list uchar int vertex_indices\nend_header\n", mesh.indices.len());
    let mut bytes = out.into_bytes();
    let big = format == "binary_big_endian";
    let put = |b: &mut Vec<u8>, le: &[u8]| {
        if big {
            b.extend(le.iter().rev());
        } else {
            b.extend_from_slice(le);
        }
    };
    for i in 0..mesh.positions.len() {
        let mut row: Vec<f32> = mesh.positions[i].to_array().to_vec();
        if !mesh.normals.is_empty() {
            row.extend(mesh.normals[i].to_array());
        }
        if format == "ascii" {
            let mut line: Vec<String> = row.iter().map(|x| format!("{x:?}")).collect();
            line.extend(mesh.uvs.get(i).map(|uv| format!("{:?} {:?}", uv.x as f64, uv.y as f64)));
            line.push("255".into());
            bytes.extend(format!("{}\n", line.join(" ")).into_bytes());
        } else {
            for x in row {
                put(&mut bytes, &x.to_le_bytes());
            }
            if let Some(uv) = mesh.uvs.get(i) {
                put(&mut bytes, &(uv.x as f64).to_le_bytes());
                put(&mut bytes, &(uv.y as f64).to_le_bytes());
            }
            bytes.push(255);
        }
    }
    for t in &mesh.indices {
        if format == "ascii" {
            bytes.extend(format!("3 {} {} {}\n", t[0], t[1], t[2]).into_bytes());
        } else {
            bytes.push(3);
            for i in t {
                put(&mut bytes, &(*i as i32).to_le_bytes());
            }
        }
    }
    bytes
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quad() -> MeshDesc {
        MeshDesc {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::new(0.1, 0.7, -2.5e-3)],
            normals: vec![Vec3::Z, Vec3::Z, Vec3::new(0.0, 0.6, 0.8), Vec3::Z],
            uvs: vec![Vec2::ZERO, Vec2::X, Vec2::ONE, Vec2::new(0.25, 0.125)],
            indices: vec![[0, 1, 2], [0, 2, 3]],
        }
    }

    #[test]
    fn round_trips_in_every_encoding() {
        for format in ["ascii", "binary_little_endian", "binary_big_endian"] {
            let m = quad();
            let got = parse_ply(&write_ply(&m, format)).unwrap();
            assert_eq!(got.mesh.positions, m.positions, "{format}");
            assert_eq!(got.mesh.normals, m.normals, "{format}");
            assert_eq!(got.mesh.uvs, m.uvs, "{format}");
            assert_eq!(got.mesh.indices, m.indices, "{format}");
            let bare = MeshDesc { normals: vec![], uvs: vec![], ..quad() };
            let got = parse_ply(&write_ply(&bare, format)).unwrap();
            assert!(got.mesh.normals.is_empty() && got.mesh.uvs.is_empty());
        }
    }

    #[test]
    fn polygons_become_fans_and_short_faces_are_skipped() {
        let text = "ply\r\nformat ascii 1.0\r\nelement vertex 5\r\nproperty float x\r\nproperty float y\r\n\
                    property float z\r\nproperty float u\r\nproperty float v\r\nelement face 3\r\n\
                    property list uchar uint vertex_index\r\nend_header\r\n\
                    0 0 0 0 0\n1 0 0 1 0\n1 1 0 1 1\n0 1 0 0 1\n0.5 1.5 0 0.5 1.5\n5 0 1 2 4 3\n2 0 1\n3 0 1 2\n";
        let got = parse_ply(text.as_bytes()).unwrap();
        assert_eq!(got.mesh.indices, vec![[0, 1, 2], [0, 2, 4], [0, 4, 3], [0, 1, 2]]);
        assert_eq!(got.skipped_faces, 1);
        assert_eq!(got.mesh.uvs[4], Vec2::new(0.5, 1.5));
    }

    #[test]
    fn corrupt_and_truncated_files_are_errors() {
        let good = write_ply(&quad(), "binary_little_endian");
        for cut in [3, 20, good.len() / 2, good.len() - 1] {
            assert!(parse_ply(&good[..cut]).is_err(), "cut at {cut}");
        }
        let ascii = String::from_utf8(write_ply(&quad(), "ascii")).unwrap();
        let bad = [
            ascii.replace("element vertex 4", "element vertex 400"),
            ascii.replace("element vertex 4", "element vertex 99999999999999999999"),
            ascii.replace("element vertex 4", "element vertex 18446744073709551615"),
            ascii.replace("3 0 2 3", "3 0 2 9"),
            ascii.replace("3 0 2 3", "3 0 2 -1"),
            ascii.replace("3 0 2 3", "3 0 2 1.5"),
            ascii.replace("3 0 2 3", "-3 0 2 1"),
            ascii.replace("format ascii 1.0", "format ascii 2.0"),
            ascii.replace("format ascii 1.0", "format utf16 1.0"),
            ascii.replace("property float x", "property quad x"),
            ascii.replace("property float x", "property float w"),
            ascii.replace("property float x", "property list uchar float x"),
            ascii.replace("end_header", "end_headr"),
            ascii.replace("0.0 0.0 0.0", "nan 0.0 0.0"),
            ascii.replace("0.0 0.0 0.0", "zero 0.0 0.0"),
            ascii.replace("ply\n", "plx\n"),
            ascii.replace("format ascii 1.0\n", ""),
            ascii.replace("element vertex", "element vertices"),
        ];
        for b in &bad {
            assert!(parse_ply(b.as_bytes()).is_err(), "{b}");
        }
        let huge = "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty double x\n\
                    property double y\nproperty double z\nend_header\n";
        let err = parse_ply(huge.as_bytes()).err().unwrap_or_default();
        assert!(err.contains("vertex 0: the file ends early"), "{err}");
    }
}
