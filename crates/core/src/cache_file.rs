//! The container of every view-independent cache Parallax saves (photon maps, the far-
//! field cache, irradiance-cache records): a typed header, the scene's hash, a payload and
//! a checksum, so that a stale or damaged file is a clear error and never a wrong image.
//!
//! Layout (all integers and floats little-endian):
//!
//! | bytes | content |
//! |---|---|
//! | 8 | magic (one per kind of file) |
//! | 4 | format version |
//! | 4 | reserved, 0 |
//! | 8 | scene hash ([`scene_hash`]) |
//! | 8 | payload length L |
//! | L | payload (the kind's own layout, written with [`Writer`], read with [`Reader`]) |
//! | 8 | FNV-1a 64 checksum of every byte before it (header and payload) |
//!
//! Reading checks, in order: magic, version, length (a truncated file or trailing bytes),
//! checksum, scene hash; payload readers then check every count against the bytes left
//! before allocating. Nothing here panics on a bad file.
//!
//! The scene hash is FNV-1a 64 (written here: std's hasher is randomly keyed) over what
//! light transport depends on: vertex positions, normals, uvs, triangles, per-triangle
//! materials and lights, and the `Debug` text of the materials and lights (their
//! parameters). The camera and film are left out: the caches do not depend on them.

use std::fmt;
use std::path::{Path, PathBuf};

use glam::Vec3;

use crate::image::{atomic_write, ImageError};
use crate::scene::Scene;

/// One kind of cache file.
#[derive(Clone, Copy, Debug)]
pub struct FileKind {
    pub magic: [u8; 8],
    /// The version written and the only one read.
    pub version: u32,
    /// What the file holds, for messages ("photon map").
    pub name: &'static str,
}

const HEADER: usize = 8 + 4 + 4 + 8 + 8;
const TRAILER: usize = 8;

#[derive(Debug, thiserror::Error)]
pub enum CacheFileError {
    #[error("{path}: {message}")]
    Io { path: PathBuf, message: String },
    #[error("{path}: not a {kind} file (bad magic)")]
    BadMagic { path: PathBuf, kind: &'static str },
    #[error("{path}: {kind} format version {found}, this build reads version {expected}")]
    Version { path: PathBuf, kind: &'static str, found: u32, expected: u32 },
    #[error("{path}: {kind} file is truncated ({actual} bytes, expected {expected})")]
    Truncated { path: PathBuf, kind: &'static str, actual: u64, expected: u64 },
    #[error("{path}: {kind} file has {extra} unexpected trailing bytes")]
    TrailingBytes { path: PathBuf, kind: &'static str, extra: u64 },
    #[error(
        "{path}: {kind} checksum mismatch (stored {stored:016x}, computed {computed:016x}): the file is damaged"
    )]
    Checksum { path: PathBuf, kind: &'static str, stored: u64, computed: u64 },
    #[error("{path}: {kind} was built for another scene (hash {file:016x}, this scene {scene:016x})")]
    SceneMismatch { path: PathBuf, kind: &'static str, file: u64, scene: u64 },
    #[error("{path}: malformed {kind} payload: {message}")]
    Malformed { path: PathBuf, kind: &'static str, message: String },
}

impl CacheFileError {
    /// A payload of `kind` at `path` that does not parse, and why.
    pub fn malformed(kind: &FileKind, path: &Path, message: &str) -> Self {
        CacheFileError::Malformed { path: path.to_path_buf(), kind: kind.name, message: message.to_string() }
    }
}

/// FNV-1a 64 (Fowler, Noll, Vo): a stable, unkeyed hash.
#[derive(Clone, Copy, Debug)]
pub struct Fnv64(u64);

impl Default for Fnv64 {
    fn default() -> Self {
        Fnv64(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv64 {
    pub fn new() -> Self {
        Self::default()
    }

    pub fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    pub fn write_u64(&mut self, v: u64) {
        self.write(&v.to_le_bytes());
    }

    pub fn finish(&self) -> u64 {
        self.0
    }
}

impl fmt::Write for Fnv64 {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        self.write(s.as_bytes());
        Ok(())
    }
}

/// FNV-1a 64 of `bytes`.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h = Fnv64::new();
    h.write(bytes);
    h.finish()
}

/// A stable hash of what the caches depend on (module docs).
pub fn scene_hash(scene: &Scene) -> u64 {
    use fmt::Write as _;
    let mut h = Fnv64::new();
    let g = &scene.geometry;
    let vecs = |h: &mut Fnv64, tag: &str, vs: &mut dyn Iterator<Item = f32>, len: usize| {
        h.write(tag.as_bytes());
        h.write_u64(len as u64);
        for x in vs {
            h.write(&x.to_bits().to_le_bytes());
        }
    };
    vecs(&mut h, "positions", &mut g.positions.iter().flat_map(|v| v.to_array()), g.positions.len());
    vecs(&mut h, "normals", &mut g.normals.iter().flat_map(|v| v.to_array()), g.normals.len());
    vecs(&mut h, "uvs", &mut g.uvs.iter().flat_map(|v| v.to_array()), g.uvs.len());
    let ints = |h: &mut Fnv64, tag: &str, xs: &mut dyn Iterator<Item = u32>, len: usize| {
        h.write(tag.as_bytes());
        h.write_u64(len as u64);
        for x in xs {
            h.write(&x.to_le_bytes());
        }
    };
    ints(&mut h, "triangles", &mut g.triangles.iter().flatten().copied(), g.triangles.len());
    ints(
        &mut h,
        "triangle_material",
        &mut scene.triangle_material.iter().copied(),
        scene.triangle_material.len(),
    );
    ints(&mut h, "triangle_light", &mut scene.triangle_light.iter().copied(), scene.triangle_light.len());
    // Writing into the hasher never fails; `Debug` streams without building a string.
    let _ = write!(h, "materials{:?}", scene.materials);
    let _ = write!(h, "lights{:?}environment{:?}", scene.lights.lights, scene.lights.environment);
    h.finish()
}

/// The file's bytes: header, `payload`, checksum.
pub fn encode(kind: &FileKind, scene_hash: u64, payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(HEADER + payload.len() + TRAILER);
    out.extend_from_slice(&kind.magic);
    out.extend_from_slice(&kind.version.to_le_bytes());
    out.extend_from_slice(&0u32.to_le_bytes());
    out.extend_from_slice(&scene_hash.to_le_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(payload);
    let checksum = fnv1a64(&out);
    out.extend_from_slice(&checksum.to_le_bytes());
    out
}

/// Checks a file's container (`path` only names it in errors) and returns its payload;
/// `scene_hash` is the scene it must have been built for.
pub fn decode<'a>(
    kind: &FileKind,
    path: &Path,
    bytes: &'a [u8],
    scene_hash: u64,
) -> Result<&'a [u8], CacheFileError> {
    let path_buf = || path.to_path_buf();
    let name = kind.name;
    let truncated = |expected: u64| CacheFileError::Truncated {
        path: path_buf(),
        kind: name,
        actual: bytes.len() as u64,
        expected,
    };
    if bytes.len() < kind.magic.len() {
        return Err(if kind.magic.starts_with(bytes) {
            truncated(HEADER as u64)
        } else {
            CacheFileError::BadMagic { path: path_buf(), kind: name }
        });
    }
    if bytes[..8] != kind.magic {
        return Err(CacheFileError::BadMagic { path: path_buf(), kind: name });
    }
    if bytes.len() < HEADER {
        return Err(truncated((HEADER + TRAILER) as u64));
    }
    let u32_at = |i: usize| u32::from_le_bytes(bytes[i..i + 4].try_into().unwrap_or([0; 4]));
    let u64_at = |i: usize| u64::from_le_bytes(bytes[i..i + 8].try_into().unwrap_or([0; 8]));
    let version = u32_at(8);
    if version != kind.version {
        return Err(CacheFileError::Version {
            path: path_buf(),
            kind: name,
            found: version,
            expected: kind.version,
        });
    }
    let file_hash = u64_at(16);
    let payload_len = u64_at(24);
    let expected = payload_len.saturating_add((HEADER + TRAILER) as u64);
    let actual = bytes.len() as u64;
    if actual < expected {
        return Err(truncated(expected));
    }
    if actual > expected {
        return Err(CacheFileError::TrailingBytes { path: path_buf(), kind: name, extra: actual - expected });
    }
    let body_end = bytes.len() - TRAILER;
    let stored = u64_at(body_end);
    let computed = fnv1a64(&bytes[..body_end]);
    if stored != computed {
        return Err(CacheFileError::Checksum { path: path_buf(), kind: name, stored, computed });
    }
    if file_hash != scene_hash {
        return Err(CacheFileError::SceneMismatch {
            path: path_buf(),
            kind: name,
            file: file_hash,
            scene: scene_hash,
        });
    }
    Ok(&bytes[HEADER..body_end])
}

/// Writes `bytes` to `path` atomically (temporary file, then rename).
pub fn save_bytes(path: &Path, bytes: &[u8]) -> Result<(), CacheFileError> {
    atomic_write(path, |tmp| {
        std::fs::write(tmp, bytes)
            .map_err(|e| ImageError::Io { path: tmp.to_path_buf(), message: e.to_string() })
    })
    .map_err(|e| match e {
        ImageError::Io { path, message } => CacheFileError::Io { path, message },
        other => CacheFileError::Io { path: path.to_path_buf(), message: other.to_string() },
    })
}

/// Reads a whole file.
pub fn read_bytes(path: &Path) -> Result<Vec<u8>, CacheFileError> {
    std::fs::read(path).map_err(|e| CacheFileError::Io { path: path.to_path_buf(), message: e.to_string() })
}

/// A payload being written.
#[derive(Debug, Default)]
pub struct Writer {
    pub bytes: Vec<u8>,
}

impl Writer {
    pub fn u8(&mut self, v: u8) {
        self.bytes.push(v);
    }
    pub fn u32(&mut self, v: u32) {
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }
    pub fn u64(&mut self, v: u64) {
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }
    pub fn f32(&mut self, v: f32) {
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }
    pub fn vec3(&mut self, v: Vec3) {
        for x in v.to_array() {
            self.f32(x);
        }
    }
    pub fn raw(&mut self, bytes: &[u8]) {
        self.bytes.extend_from_slice(bytes);
    }
}

/// A payload being read; every accessor returns `None` past the end.
#[derive(Debug)]
pub struct Reader<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    pub fn new(bytes: &'a [u8]) -> Self {
        Reader { bytes, pos: 0 }
    }

    pub fn remaining(&self) -> usize {
        self.bytes.len() - self.pos
    }

    pub fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        if n > self.remaining() {
            return None;
        }
        let s = &self.bytes[self.pos..self.pos + n];
        self.pos += n;
        Some(s)
    }

    pub fn u8(&mut self) -> Option<u8> {
        self.take(1).map(|b| b[0])
    }

    pub fn u32(&mut self) -> Option<u32> {
        self.take(4).and_then(|b| b.try_into().ok()).map(u32::from_le_bytes)
    }

    pub fn u64(&mut self) -> Option<u64> {
        self.take(8).and_then(|b| b.try_into().ok()).map(u64::from_le_bytes)
    }

    pub fn f32(&mut self) -> Option<f32> {
        self.take(4).and_then(|b| b.try_into().ok()).map(f32::from_le_bytes)
    }

    pub fn vec3(&mut self) -> Option<Vec3> {
        Some(Vec3::new(self.f32()?, self.f32()?, self.f32()?))
    }

    /// A u64 count of records of `record` bytes each, checked against what is left.
    pub fn count(&mut self, record: usize) -> Option<usize> {
        let n = usize::try_from(self.u64()?).ok()?;
        (n.checked_mul(record)? <= self.remaining()).then_some(n)
    }
}
