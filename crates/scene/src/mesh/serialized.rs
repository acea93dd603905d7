//! Mitsuba's `.serialized` meshes (file versions 3 and 4) to triangle meshes.
//!
//! The format (Mitsuba 3 `src/shapes/serialized.cpp`), little endian throughout: a file is
//! a sequence of shapes followed by a dictionary.
//!
//! | part | content |
//! |---|---|
//! | shape header | `u16` 0x041C, `u16` version (3 or 4), then one zlib stream: |
//! | | `u32` flags: 0x0001 normals, 0x0002 uvs, 0x0008 colours, 0x0010 face normals, 0x1000 single, 0x2000 double precision |
//! | | version 4 only: the shape's name, UTF-8, NUL-terminated |
//! | | `u64` vertex count, `u64` triangle count |
//! | | positions (3 per vertex), normals, uvs (2), colours (3): `f32`, or `f64` with 0x2000 |
//! | | indices: 3 `u32` per triangle |
//! | dictionary | one offset per shape (`u64`, version 3: `u32`), then the `u32` shape count |
//!
//! Shape 0 is read from the start of the file, others through the dictionary, as Mitsuba
//! does. Colours are read past. uvs are taken as stored (no v flip, as in Mitsuba). Meshes
//! with more than 2³² − 1 vertices (which would store `u64` indices) are refused.
//!
//! Decompression goes through `flate2` with its pure-Rust `miniz_oxide` backend. Counts
//! are never trusted for allocation: data is read as the stream yields it, so a corrupt
//! count ends in "the data ends early" rather than a huge allocation.
//!
//! ```xml
//! <shape type="serialized">
//!     <string name="filename" value="matpreview.serialized"/>
//!     <integer name="shape_index" value="1"/>
//! </shape>
//! ```

use std::io::Read;

use flate2::read::ZlibDecoder;
use glam::{Vec2, Vec3};

use crate::description::MeshDesc;

const MAGIC: u16 = 0x041C;
const HAS_NORMALS: u32 = 0x0001;
const HAS_UVS: u32 = 0x0002;
const HAS_COLORS: u32 = 0x0008;
const FACE_NORMALS: u32 = 0x0010;
const DOUBLE: u32 = 0x2000;

/// One shape of a `.serialized` file.
#[derive(Debug)]
pub(crate) struct SerializedMesh {
    pub mesh: MeshDesc,
    /// The name stored in the file (version 4), else empty.
    pub name: String,
    /// The file asks for face normals (flag 0x0010).
    pub face_normals: bool,
}

fn u16_at(bytes: &[u8], at: usize) -> Option<u16> {
    Some(u16::from_le_bytes(bytes.get(at..at + 2)?.try_into().ok()?))
}

fn u32_at(bytes: &[u8], at: usize) -> Option<u32> {
    Some(u32::from_le_bytes(bytes.get(at..at + 4)?.try_into().ok()?))
}

fn u64_at(bytes: &[u8], at: usize) -> Option<u64> {
    Some(u64::from_le_bytes(bytes.get(at..at + 8)?.try_into().ok()?))
}

/// The file's version, after checking the magic number at `at`.
fn header(bytes: &[u8], at: usize) -> Result<u16, String> {
    let (Some(magic), Some(version)) = (u16_at(bytes, at), u16_at(bytes, at + 2)) else {
        return Err(format!("no shape header at byte {at} (truncated file?)"));
    };
    if magic != MAGIC {
        return Err(format!(
            "not a Mitsuba serialized mesh at byte {at} (found 0x{magic:04X}, expected 0x{MAGIC:04X})"
        ));
    }
    if version != 3 && version != 4 {
        return Err(format!("unsupported serialized version {version} (Mitsuba writes 3 and 4)"));
    }
    Ok(version)
}

/// The number of shapes the end-of-file dictionary lists (`None` if it is unreadable).
pub(crate) fn shape_count(bytes: &[u8]) -> Option<u32> {
    u32_at(bytes, bytes.len().checked_sub(4)?)
}

/// The byte offset of shape `index`.
fn offset_of(bytes: &[u8], version: u16, index: u32) -> Result<usize, String> {
    if index == 0 {
        return Ok(0);
    }
    let count = shape_count(bytes).ok_or("the file is too short for its dictionary")?;
    if index >= count {
        return Err(format!("shape_index {index} is out of range: the file holds {count} shape(s)"));
    }
    let entry = if version == 4 { 8 } else { 4 };
    let table = (count as usize)
        .checked_mul(entry)
        .and_then(|t| bytes.len().checked_sub(4 + t))
        .ok_or_else(|| format!("the dictionary of {count} shapes does not fit in the file (corrupt?)"))?;
    let at = table + index as usize * entry;
    let offset =
        if version == 4 { u64_at(bytes, at) } else { u32_at(bytes, at).map(u64::from) }.unwrap_or(u64::MAX);
    usize::try_from(offset).ok().filter(|o| *o < table).ok_or_else(|| {
        format!("shape {index} has an offset ({offset}) outside the file (corrupt dictionary?)")
    })
}

/// Reads exactly `n` bytes from the stream, growing the buffer only as data arrives.
fn read_n(z: &mut impl Read, n: u64, what: &str) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    z.take(n).read_to_end(&mut out).map_err(|e| format!("corrupt compressed data in the {what}: {e}"))?;
    if (out.len() as u64) < n {
        return Err(format!("the data ends early in the {what} (truncated or corrupt file)"));
    }
    Ok(out)
}

fn floats(z: &mut impl Read, n: u64, double: bool, what: &str) -> Result<Vec<f32>, String> {
    let size = if double { 8 } else { 4 };
    let bytes = read_n(z, n.checked_mul(size).ok_or("absurd vertex count")?, what)?;
    Ok(if double {
        bytes.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap_or_default()) as f32).collect()
    } else {
        bytes.chunks_exact(4).map(|c| f32::from_le_bytes(c.try_into().unwrap_or_default())).collect()
    })
}

/// Parses shape `index` of a `.serialized` file.
pub(crate) fn parse_serialized(bytes: &[u8], index: u32) -> Result<SerializedMesh, String> {
    let version = header(bytes, 0)?;
    let offset = offset_of(bytes, version, index)?;
    if header(bytes, offset)? != version {
        return Err(format!("shape {index} has a different file version than the file"));
    }
    let mut z = ZlibDecoder::new(&bytes[offset + 4..]);
    let head = read_n(&mut z, 4, "flags")?;
    let flags = u32::from_le_bytes([head[0], head[1], head[2], head[3]]);
    let mut name = Vec::new();
    if version == 4 {
        loop {
            let c = read_n(&mut z, 1, "shape name")?;
            if c[0] == 0 {
                break;
            }
            name.push(c[0]);
        }
    }
    let counts = read_n(&mut z, 16, "vertex and triangle counts")?;
    let vertices = u64::from_le_bytes(counts[..8].try_into().unwrap_or_default());
    let triangles = u64::from_le_bytes(counts[8..].try_into().unwrap_or_default());
    if vertices >= u32::MAX as u64 {
        return Err(format!("{vertices} vertices: meshes with 64-bit indices are not supported"));
    }
    let double = flags & DOUBLE != 0;
    let vec3s = |f: Vec<f32>| f.chunks_exact(3).map(|c| Vec3::new(c[0], c[1], c[2])).collect::<Vec<_>>();
    let positions = vec3s(floats(&mut z, vertices * 3, double, "positions")?);
    let normals = if flags & HAS_NORMALS != 0 {
        vec3s(floats(&mut z, vertices * 3, double, "normals")?)
    } else {
        vec![]
    };
    let uvs = if flags & HAS_UVS != 0 {
        floats(&mut z, vertices * 2, double, "texture coordinates")?
            .chunks_exact(2)
            .map(|c| Vec2::new(c[0], c[1]))
            .collect()
    } else {
        vec![]
    };
    if flags & HAS_COLORS != 0 {
        read_n(&mut z, vertices * 3 * if double { 8 } else { 4 }, "vertex colours")?;
    }
    let raw = read_n(&mut z, triangles.checked_mul(12).ok_or("absurd triangle count")?, "triangle indices")?;
    let indices: Vec<[u32; 3]> = raw
        .chunks_exact(12)
        .map(|c| {
            let i = |k: usize| u32::from_le_bytes([c[k], c[k + 1], c[k + 2], c[k + 3]]);
            [i(0), i(4), i(8)]
        })
        .collect();
    if let Some((t, tri)) = indices.iter().enumerate().find(|(_, t)| t.iter().any(|&i| i as u64 >= vertices))
    {
        return Err(format!("triangle {t} refers to a vertex out of range {tri:?} ({vertices} vertices)"));
    }
    if let Some(i) = positions.iter().position(|p| !p.is_finite()) {
        return Err(format!("vertex {i} has a non-finite position {:?}", positions[i]));
    }
    Ok(SerializedMesh {
        mesh: MeshDesc { positions, normals, uvs, indices },
        name: String::from_utf8_lossy(&name).into_owned(),
        face_normals: flags & FACE_NORMALS != 0,
    })
}

/// Writes meshes as a `.serialized` file (tests).
#[cfg(test)]
pub(crate) fn write_serialized(meshes: &[(&str, &MeshDesc)], version: u16, double: bool) -> Vec<u8> {
    use flate2::write::ZlibEncoder;
    use std::io::Write;
    let mut out = Vec::new();
    let mut offsets = Vec::new();
    for (name, m) in meshes {
        offsets.push(out.len() as u64);
        out.extend(MAGIC.to_le_bytes());
        out.extend(version.to_le_bytes());
        let mut flags = if double { DOUBLE } else { 0x1000 };
        flags |= if m.normals.is_empty() { 0 } else { HAS_NORMALS };
        flags |= if m.uvs.is_empty() { 0 } else { HAS_UVS } | HAS_COLORS;
        let mut d = Vec::new();
        d.extend(flags.to_le_bytes());
        if version == 4 {
            d.extend(name.as_bytes());
            d.push(0);
        }
        d.extend((m.positions.len() as u64).to_le_bytes());
        d.extend((m.indices.len() as u64).to_le_bytes());
        let mut put = |v: f32| {
            if double {
                d.extend((v as f64).to_le_bytes())
            } else {
                d.extend(v.to_le_bytes())
            }
        };
        m.positions.iter().flat_map(|p| p.to_array()).for_each(&mut put);
        m.normals.iter().flat_map(|p| p.to_array()).for_each(&mut put);
        m.uvs.iter().flat_map(|p| p.to_array()).for_each(&mut put);
        m.positions.iter().flat_map(|_| [0.5; 3]).for_each(&mut put);
        d.extend(m.indices.iter().flatten().flat_map(|i| i.to_le_bytes()));
        let mut z = ZlibEncoder::new(Vec::new(), flate2::Compression::default());
        z.write_all(&d).unwrap_or_default();
        out.extend(z.finish().unwrap_or_default());
    }
    for o in &offsets {
        if version == 4 {
            out.extend(o.to_le_bytes());
        } else {
            out.extend((*o as u32).to_le_bytes());
        }
    }
    out.extend((offsets.len() as u32).to_le_bytes());
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri(shift: f32, with_attributes: bool) -> MeshDesc {
        MeshDesc {
            positions: vec![Vec3::splat(shift), Vec3::X, Vec3::new(0.25, 1.0, -3.0)],
            normals: if with_attributes { vec![Vec3::Z, Vec3::Y, Vec3::X] } else { vec![] },
            uvs: if with_attributes { vec![Vec2::ZERO, Vec2::X, Vec2::new(0.5, 0.75)] } else { vec![] },
            indices: vec![[0, 1, 2], [2, 1, 0]],
        }
    }

    #[test]
    fn round_trips_versions_precisions_and_shape_indices() {
        let (a, b, c) = (tri(0.0, true), tri(7.0, false), tri(-1.5, true));
        for version in [3, 4] {
            for double in [false, true] {
                let file = write_serialized(&[("a", &a), ("b", &b), ("c", &c)], version, double);
                assert_eq!(shape_count(&file), Some(3));
                for (i, want) in [&a, &b, &c].into_iter().enumerate() {
                    let got = parse_serialized(&file, i as u32).unwrap();
                    assert_eq!(got.mesh.positions, want.positions);
                    assert_eq!(got.mesh.normals, want.normals);
                    assert_eq!(got.mesh.uvs, want.uvs);
                    assert_eq!(got.mesh.indices, want.indices);
                    assert_eq!(got.name, if version == 4 { ["a", "b", "c"][i] } else { "" });
                    assert!(!got.face_normals);
                }
                let err = parse_serialized(&file, 3).err().unwrap_or_default();
                assert!(err.contains("out of range: the file holds 3"), "{err}");
            }
        }
    }

    #[test]
    fn corruption_is_an_error_not_a_panic() {
        let file = write_serialized(&[("a", &tri(0.0, true)), ("b", &tri(1.0, true))], 4, false);
        // Every truncation, for both shapes.
        for cut in 0..file.len() {
            for index in [0, 1] {
                let _ = parse_serialized(&file[..cut], index);
            }
        }
        let second = u64_at(&file, file.len() - 12).unwrap_or_default() as usize;
        for cut in [20, second / 2, second + 20] {
            assert!(parse_serialized(&file[..cut], 0).is_err() || cut > second, "cut at {cut}");
            assert!(parse_serialized(&file[..cut], 1).is_err(), "cut at {cut}");
        }
        // Every single-byte corruption (flipped bits in header, stream and dictionary).
        for at in 0..file.len() {
            let mut bad = file.clone();
            bad[at] ^= 0xA5;
            for index in [0, 1] {
                let _ = parse_serialized(&bad, index);
            }
        }
        let mut bad = file.clone();
        bad[0] = 0x1D;
        assert!(parse_serialized(&bad, 0).unwrap_err().contains("not a Mitsuba serialized mesh"));
        let mut bad = file.clone();
        bad[2] = 9;
        assert!(parse_serialized(&bad, 0).unwrap_err().contains("version 9"));
        let mut bad = file.clone();
        let n = bad.len();
        bad[n - 12..n - 4].copy_from_slice(&u64::MAX.to_le_bytes());
        assert!(parse_serialized(&bad, 1).unwrap_err().contains("outside the file"));
        let mut bad = file.clone();
        bad[n - 4..].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(parse_serialized(&bad, 1).unwrap_err().contains("does not fit"));
        // A stream whose counts promise more than it holds.
        let mut big = tri(0.0, false);
        big.indices.push([0, 1, 5]);
        let file = write_serialized(&[("x", &big)], 4, false);
        assert!(parse_serialized(&file, 0).unwrap_err().contains("out of range"));
    }
}
