//! Saving and loading a photon map (issue 4, `--save-photons` / `--load-photons`): the
//! maps are view-independent, so they can be built once and reused for other cameras.
//!
//! File layout (all integers and floats little-endian):
//!
//! | bytes | content |
//! |---|---|
//! | 8 | magic `PLXPHMAP` |
//! | 4 | format version (`VERSION`) |
//! | 4 | reserved, 0 |
//! | 8 | scene hash ([`scene_hash`]) |
//! | 8 | payload length L |
//! | L | payload |
//! | 8 | FNV-1a 64 checksum of every byte before it (header and payload) |
//!
//! Payload: the settings that made the map (photons u64, lookup u64, radius f32, seed u64,
//! radiance fraction f32), then the photon count n (u64), n photons (p, wi, power, n: 12
//! f32), their n kd-tree split axes (u8), then a flag (u8: 1 = radiance photons follow),
//! and if set their count m (u64), m radiance photons (p, n, e: 9 f32) and m axes. The
//! photons are kept in tree order together with the split axes, so the loaded map is the
//! same map bit for bit (same lookups, same image).
//!
//! Reading checks, in order: magic, version, length (a truncated file or trailing bytes),
//! checksum, scene hash, then the payload's counts against its length before allocating.
//! It never panics on a bad file.
//!
//! The scene hash is FNV-1a 64 (written here: std's hasher is randomly keyed) over what
//! photons depend on: vertex positions, normals, uvs, triangles, per-triangle materials
//! and lights, and the `Debug` text of the materials and lights (their parameters). The
//! camera and film are left out: they do not change the map.

use std::fmt;
use std::path::{Path, PathBuf};

use glam::Vec3;

use super::kdtree::KdTree;
use super::{Photon, PhotonMap, PhotonSettings, RadianceMap, RadiancePhoton};
use crate::image::{atomic_write, ImageError};
use crate::scene::Scene;

/// First bytes of every photon map file.
pub const MAGIC: [u8; 8] = *b"PLXPHMAP";
/// The format version written and the only one read.
pub const VERSION: u32 = 1;
const HEADER: usize = 8 + 4 + 4 + 8 + 8;
const TRAILER: usize = 8;
const SETTINGS_BYTES: usize = 8 + 8 + 4 + 8 + 4;
const PHOTON_BYTES: usize = 12 * 4 + 1;
const RADIANCE_BYTES: usize = 9 * 4 + 1;

#[derive(Debug, thiserror::Error)]
pub enum PhotonFileError {
    #[error("{path}: {message}")]
    Io { path: PathBuf, message: String },
    #[error("{path}: not a photon map file (bad magic)")]
    BadMagic { path: PathBuf },
    #[error("{path}: photon map format version {found}, this build reads version {expected}")]
    Version { path: PathBuf, found: u32, expected: u32 },
    #[error("{path}: photon map file is truncated ({actual} bytes, expected {expected})")]
    Truncated { path: PathBuf, actual: u64, expected: u64 },
    #[error("{path}: photon map file has {extra} unexpected trailing bytes")]
    TrailingBytes { path: PathBuf, extra: u64 },
    #[error("{path}: photon map checksum mismatch (stored {stored:016x}, computed {computed:016x}): the file is damaged")]
    Checksum { path: PathBuf, stored: u64, computed: u64 },
    #[error("{path}: photon map was built for another scene (hash {file:016x}, this scene {scene:016x})")]
    SceneMismatch { path: PathBuf, file: u64, scene: u64 },
    #[error("{path}: malformed photon map payload: {message}")]
    Malformed { path: PathBuf, message: String },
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

/// A stable hash of what a photon map depends on (module docs).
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

/// The file's bytes for `map` built with `settings` for a scene of hash `scene_hash`.
pub fn encode(scene_hash: u64, map: &PhotonMap, settings: &PhotonSettings) -> Vec<u8> {
    let mut p = Vec::new();
    p.extend_from_slice(&settings.photons.to_le_bytes());
    p.extend_from_slice(&(settings.lookup as u64).to_le_bytes());
    p.extend_from_slice(&settings.radius.to_le_bytes());
    p.extend_from_slice(&settings.seed.to_le_bytes());
    p.extend_from_slice(&settings.radiance_photons.to_le_bytes());
    let vec3 = |p: &mut Vec<u8>, v: Vec3| {
        for x in v.to_array() {
            p.extend_from_slice(&x.to_le_bytes());
        }
    };
    p.extend_from_slice(&(map.photons.len() as u64).to_le_bytes());
    for ph in &map.photons {
        for v in [ph.p, ph.wi, ph.power, ph.n] {
            vec3(&mut p, v);
        }
    }
    p.extend_from_slice(map.tree.axes());
    match &map.radiance {
        None => p.push(0),
        Some(rm) => {
            p.push(1);
            p.extend_from_slice(&(rm.photons.len() as u64).to_le_bytes());
            for rp in &rm.photons {
                for v in [rp.p, rp.n, rp.e] {
                    vec3(&mut p, v);
                }
            }
            p.extend_from_slice(rm.tree.axes());
        }
    }
    let mut out = Vec::with_capacity(HEADER + p.len() + TRAILER);
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.extend_from_slice(&0u32.to_le_bytes());
    out.extend_from_slice(&scene_hash.to_le_bytes());
    out.extend_from_slice(&(p.len() as u64).to_le_bytes());
    out.extend_from_slice(&p);
    let checksum = fnv1a64(&out);
    out.extend_from_slice(&checksum.to_le_bytes());
    out
}

/// Writes `map` (built for `scene` with `settings`) to `path` atomically (temp + rename).
pub fn save(
    path: &Path,
    scene: &Scene,
    map: &PhotonMap,
    settings: &PhotonSettings,
) -> Result<(), PhotonFileError> {
    let bytes = encode(scene_hash(scene), map, settings);
    atomic_write(path, |tmp| {
        std::fs::write(tmp, &bytes)
            .map_err(|e| ImageError::Io { path: tmp.to_path_buf(), message: e.to_string() })
    })
    .map_err(|e| match e {
        ImageError::Io { path, message } => PhotonFileError::Io { path, message },
        other => PhotonFileError::Io { path: path.to_path_buf(), message: other.to_string() },
    })
}

/// Reads a map saved by [`save`] for `scene`, with the settings that built it.
pub fn load(path: &Path, scene: &Scene) -> Result<(PhotonMap, PhotonSettings), PhotonFileError> {
    let bytes = std::fs::read(path)
        .map_err(|e| PhotonFileError::Io { path: path.to_path_buf(), message: e.to_string() })?;
    decode(path, &bytes, scene_hash(scene))
}

/// Parses a file's bytes (`path` only names it in errors); `scene_hash` is the scene it
/// must have been built for.
pub fn decode(
    path: &Path,
    bytes: &[u8],
    scene_hash: u64,
) -> Result<(PhotonMap, PhotonSettings), PhotonFileError> {
    let path_buf = || path.to_path_buf();
    let truncated =
        |expected: u64| PhotonFileError::Truncated { path: path_buf(), actual: bytes.len() as u64, expected };
    if bytes.len() < MAGIC.len() {
        return Err(if MAGIC.starts_with(bytes) {
            truncated(HEADER as u64)
        } else {
            PhotonFileError::BadMagic { path: path_buf() }
        });
    }
    if bytes[..8] != MAGIC {
        return Err(PhotonFileError::BadMagic { path: path_buf() });
    }
    if bytes.len() < HEADER {
        return Err(truncated((HEADER + TRAILER) as u64));
    }
    let u32_at = |i: usize| u32::from_le_bytes(bytes[i..i + 4].try_into().unwrap_or([0; 4]));
    let u64_at = |i: usize| u64::from_le_bytes(bytes[i..i + 8].try_into().unwrap_or([0; 8]));
    let version = u32_at(8);
    if version != VERSION {
        return Err(PhotonFileError::Version { path: path_buf(), found: version, expected: VERSION });
    }
    let file_hash = u64_at(16);
    let payload_len = u64_at(24);
    let expected = payload_len.saturating_add((HEADER + TRAILER) as u64);
    let actual = bytes.len() as u64;
    if actual < expected {
        return Err(truncated(expected));
    }
    if actual > expected {
        return Err(PhotonFileError::TrailingBytes { path: path_buf(), extra: actual - expected });
    }
    let body_end = bytes.len() - TRAILER;
    let stored = u64_at(body_end);
    let computed = fnv1a64(&bytes[..body_end]);
    if stored != computed {
        return Err(PhotonFileError::Checksum { path: path_buf(), stored, computed });
    }
    if file_hash != scene_hash {
        return Err(PhotonFileError::SceneMismatch { path: path_buf(), file: file_hash, scene: scene_hash });
    }
    let malformed =
        |message: &str| PhotonFileError::Malformed { path: path_buf(), message: message.to_string() };
    let mut r = Reader { bytes: &bytes[HEADER..body_end], pos: 0 };
    if r.remaining() < SETTINGS_BYTES {
        return Err(malformed("settings cut short"));
    }
    let photons = r.u64().ok_or_else(|| malformed("settings"))?;
    let lookup = r.u64().ok_or_else(|| malformed("settings"))?;
    let radius = r.f32().ok_or_else(|| malformed("settings"))?;
    let seed = r.u64().ok_or_else(|| malformed("settings"))?;
    let radiance_photons = r.f32().ok_or_else(|| malformed("settings"))?;
    let lookup = usize::try_from(lookup)
        .ok()
        .filter(|&k| k >= 1)
        .ok_or_else(|| malformed("lookup must be at least 1"))?;
    if !(radius >= 0.0 && radius.is_finite()) {
        return Err(malformed("radius must be finite and non-negative"));
    }
    let settings = PhotonSettings { photons, lookup, radius, seed, radiance_photons };

    let n = r.count(PHOTON_BYTES).ok_or_else(|| malformed("photon count exceeds the file"))?;
    let mut list = Vec::with_capacity(n);
    for _ in 0..n {
        let (p, wi, power, nrm) = (r.vec3(), r.vec3(), r.vec3(), r.vec3());
        match (p, wi, power, nrm) {
            (Some(p), Some(wi), Some(power), Some(n)) => list.push(Photon { p, wi, power, n }),
            _ => return Err(malformed("photons cut short")),
        }
    }
    let axes = r.take(n).ok_or_else(|| malformed("photon tree cut short"))?.to_vec();
    let points = list.iter().map(|ph| ph.p).collect();
    let tree = KdTree::from_parts(points, axes).ok_or_else(|| malformed("bad photon tree axis"))?;

    let radiance = match r.take(1).map(|b| b[0]) {
        Some(0) => None,
        Some(1) => {
            let m =
                r.count(RADIANCE_BYTES).ok_or_else(|| malformed("radiance photon count exceeds the file"))?;
            let mut rps = Vec::with_capacity(m);
            for _ in 0..m {
                match (r.vec3(), r.vec3(), r.vec3()) {
                    (Some(p), Some(n), Some(e)) => rps.push(RadiancePhoton { p, n, e }),
                    _ => return Err(malformed("radiance photons cut short")),
                }
            }
            let axes = r.take(m).ok_or_else(|| malformed("radiance tree cut short"))?.to_vec();
            let points = rps.iter().map(|rp| rp.p).collect();
            let tree = KdTree::from_parts(points, axes).ok_or_else(|| malformed("bad radiance tree axis"))?;
            Some(RadianceMap { photons: rps, tree })
        }
        _ => return Err(malformed("bad radiance flag")),
    };
    if r.remaining() != 0 {
        return Err(malformed("unexpected bytes after the radiance photons"));
    }
    // Start from an empty map so fields added later keep their defaults.
    let mut map = PhotonMap::from_photons(Vec::new(), lookup, radius);
    map.photons = list;
    map.tree = tree;
    map.radiance = radiance;
    Ok((map, settings))
}

struct Reader<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    fn remaining(&self) -> usize {
        self.bytes.len() - self.pos
    }

    fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        if n > self.remaining() {
            return None;
        }
        let s = &self.bytes[self.pos..self.pos + n];
        self.pos += n;
        Some(s)
    }

    fn u64(&mut self) -> Option<u64> {
        self.take(8).and_then(|b| b.try_into().ok()).map(u64::from_le_bytes)
    }

    fn f32(&mut self) -> Option<f32> {
        self.take(4).and_then(|b| b.try_into().ok()).map(f32::from_le_bytes)
    }

    fn vec3(&mut self) -> Option<Vec3> {
        Some(Vec3::new(self.f32()?, self.f32()?, self.f32()?))
    }

    /// A u64 count of records of `record` bytes each, checked against what is left.
    fn count(&mut self, record: usize) -> Option<usize> {
        let n = usize::try_from(self.u64()?).ok()?;
        (n.checked_mul(record)? <= self.remaining()).then_some(n)
    }
}
