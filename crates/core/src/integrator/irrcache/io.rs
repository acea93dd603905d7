//! Saving and loading an irradiance cache: its records are view-independent (each holds
//! the irradiance at a surface point), so a cache built for one camera serves others of
//! the same scene. The container (magic `PLXIRCCH`, version, scene hash, checksum, and
//! the checks made on reading) is [`crate::cache_file`]'s.
//!
//! Payload: the settings that made the cache (weight u8: 0 ward, 1 tabellion; gather
//! u8: 0 photon, 1 path; accuracy f32; rays u32; min_spacing f32; max_spacing f32; seed
//! u64), the record count n (u64), then n records in cache order, each p, n, E (3 f32
//! each), radius (f32), the rotational and the translational gradient (r, g, b: 9 f32
//! each). The index is rebuilt from the records in that order, so the loaded cache
//! interpolates bit for bit as the saved one did.
//!
//! Every value is checked as it is read (finite, unit normals, positive radii, known
//! flags, settings in range); a bad file is an error, never a panic or a wrong image.

use std::path::Path;

use super::record::Record;
use super::{CacheSettings, GatherKind, IrrCache, WeightKind};
use crate::cache_file::{self, FileKind, Reader, Writer};
pub use crate::cache_file::{scene_hash, CacheFileError};
use crate::scene::Scene;

/// The irradiance cache's file kind.
pub const KIND: FileKind = FileKind { magic: *b"PLXIRCCH", version: 1, name: "irradiance cache" };
const SETTINGS_BYTES: usize = 1 + 1 + 4 + 4 + 4 + 4 + 8;
const RECORD_BYTES: usize = 28 * 4;

/// The file's bytes for `cache` of a scene of hash `scene_hash`.
pub fn encode(scene_hash: u64, cache: &IrrCache) -> Vec<u8> {
    let s = cache.settings();
    let mut w = Writer::default();
    w.u8(match s.weight {
        WeightKind::Ward => 0,
        WeightKind::Tabellion => 1,
    });
    w.u8(match s.gather {
        GatherKind::Photon => 0,
        GatherKind::Path => 1,
    });
    w.f32(s.accuracy);
    w.u32(s.rays);
    w.f32(s.min_spacing);
    w.f32(s.max_spacing);
    w.u64(s.seed);
    w.u64(cache.len() as u64);
    for r in cache.records() {
        w.vec3(r.p);
        w.vec3(r.n);
        w.vec3(r.e);
        w.f32(r.radius);
        for g in r.grad_r.iter().chain(&r.grad_t) {
            w.vec3(*g);
        }
    }
    cache_file::encode(&KIND, scene_hash, &w.bytes)
}

/// Writes `cache` (built for `scene`) to `path` atomically (temporary file, then rename).
pub fn save(path: &Path, scene: &Scene, cache: &IrrCache) -> Result<(), CacheFileError> {
    cache_file::save_bytes(path, &encode(scene_hash(scene), cache))
}

/// Reads a cache saved by [`save`] for `scene`.
pub fn load(path: &Path, scene: &Scene) -> Result<IrrCache, CacheFileError> {
    let bytes = cache_file::read_bytes(path)?;
    decode(path, &bytes, scene_hash(scene))
}

/// Parses a file's bytes (`path` only names it in errors); `scene_hash` is the scene it
/// must have been built for.
pub fn decode(path: &Path, bytes: &[u8], scene_hash: u64) -> Result<IrrCache, CacheFileError> {
    let payload = cache_file::decode(&KIND, path, bytes, scene_hash)?;
    let malformed = |message: &str| CacheFileError::malformed(&KIND, path, message);
    let mut r = Reader::new(payload);
    if r.remaining() < SETTINGS_BYTES {
        return Err(malformed("settings cut short"));
    }
    let cut = || malformed("settings cut short");
    let weight = match r.u8().ok_or_else(cut)? {
        0 => WeightKind::Ward,
        1 => WeightKind::Tabellion,
        _ => return Err(malformed("unknown weight")),
    };
    let gather = match r.u8().ok_or_else(cut)? {
        0 => GatherKind::Photon,
        1 => GatherKind::Path,
        _ => return Err(malformed("unknown gather")),
    };
    let accuracy = r.f32().ok_or_else(cut)?;
    let rays = r.u32().ok_or_else(cut)?;
    let min_spacing = r.f32().ok_or_else(cut)?;
    let max_spacing = r.f32().ok_or_else(cut)?;
    let seed = r.u64().ok_or_else(cut)?;
    let settings = CacheSettings { weight, accuracy, rays, gather, min_spacing, max_spacing, seed };
    settings.validate().map_err(|why| malformed(&why))?;

    let n = r.count(RECORD_BYTES).ok_or_else(|| malformed("record count exceeds the file"))?;
    let mut records = Vec::with_capacity(n);
    for i in 0..n {
        let bad = |what: &str| malformed(&format!("record {i}: {what}"));
        let mut v = || r.vec3().ok_or_else(|| bad("cut short"));
        let (p, nrm, e) = (v()?, v()?, v()?);
        let radius = r.f32().ok_or_else(|| bad("cut short"))?;
        let mut grads = [glam::Vec3::ZERO; 6];
        for g in &mut grads {
            *g = r.vec3().ok_or_else(|| bad("cut short"))?;
        }
        if !(p.is_finite() && e.is_finite() && grads.iter().all(|g| g.is_finite())) {
            return Err(bad("not finite"));
        }
        if !((nrm.length() - 1.0).abs() < 1e-3) {
            return Err(bad("normal is not a unit vector"));
        }
        if !(radius > 0.0 && radius.is_finite()) {
            return Err(bad("radius must be positive and finite"));
        }
        if !e.cmpge(glam::Vec3::ZERO).all() {
            return Err(bad("negative irradiance"));
        }
        let grad_r = [grads[0], grads[1], grads[2]];
        let grad_t = [grads[3], grads[4], grads[5]];
        records.push(Record { p, n: nrm, e, radius, grad_r, grad_t });
    }
    if r.remaining() != 0 {
        return Err(malformed("unexpected bytes after the records"));
    }
    Ok(IrrCache::from_records(settings, records))
}
