//! Saving and loading a photon map (issue 4, `--save-photons` / `--load-photons`): the
//! maps are view-independent, so they can be built once and reused for other cameras.
//! The container (magic `PLXPHMAP`, version, scene hash, checksum, and the checks made on
//! reading) is [`crate::cache_file`]'s.
//!
//! Payload: the settings that made the map (photons u64, lookup u64, radius f32, seed u64,
//! radiance fraction f32), then the photon count n (u64), n photons (p, wi, power, n: 12
//! f32), their n kd-tree split axes (u8), then a flag (u8: 1 = radiance photons follow),
//! and if set their count m (u64), m radiance photons (p, n, e: 9 f32) and m axes. The
//! photons are kept in tree order together with the split axes, so the loaded map is the
//! same map bit for bit (same lookups, same image).
//!
//! A loaded map is checked as it is read: counts against the bytes left, radius and k
//! in range, split axes valid. It never panics on a bad file.

use std::path::Path;

use super::kdtree::KdTree;
use super::{Photon, PhotonMap, PhotonSettings, RadianceMap, RadiancePhoton};
use crate::cache_file::{self, FileKind, Reader, Writer};
pub use crate::cache_file::{fnv1a64, scene_hash, CacheFileError as PhotonFileError, Fnv64};
use crate::scene::Scene;

/// The photon map's file kind.
pub const KIND: FileKind = FileKind { magic: *b"PLXPHMAP", version: 1, name: "photon map" };
/// First bytes of every photon map file.
pub const MAGIC: [u8; 8] = KIND.magic;
/// The format version written and the only one read.
pub const VERSION: u32 = KIND.version;
const SETTINGS_BYTES: usize = 8 + 8 + 4 + 8 + 4;
const PHOTON_BYTES: usize = 12 * 4 + 1;
const RADIANCE_BYTES: usize = 9 * 4 + 1;

/// The file's bytes for `map` built with `settings` for a scene of hash `scene_hash`.
pub fn encode(scene_hash: u64, map: &PhotonMap, settings: &PhotonSettings) -> Vec<u8> {
    let mut w = Writer::default();
    w.u64(settings.photons);
    w.u64(settings.lookup as u64);
    w.f32(settings.radius);
    w.u64(settings.seed);
    w.f32(settings.radiance_photons);
    w.u64(map.photons.len() as u64);
    for ph in &map.photons {
        for v in [ph.p, ph.wi, ph.power, ph.n] {
            w.vec3(v);
        }
    }
    w.raw(map.tree.axes());
    match &map.radiance {
        None => w.u8(0),
        Some(rm) => {
            w.u8(1);
            w.u64(rm.photons.len() as u64);
            for rp in &rm.photons {
                for v in [rp.p, rp.n, rp.e] {
                    w.vec3(v);
                }
            }
            w.raw(rm.tree.axes());
        }
    }
    cache_file::encode(&KIND, scene_hash, &w.bytes)
}

/// Writes `map` (built for `scene` with `settings`) to `path` atomically (temp + rename).
pub fn save(
    path: &Path,
    scene: &Scene,
    map: &PhotonMap,
    settings: &PhotonSettings,
) -> Result<(), PhotonFileError> {
    cache_file::save_bytes(path, &encode(scene_hash(scene), map, settings))
}

/// Reads a map saved by [`save`] for `scene`, with the settings that built it.
pub fn load(path: &Path, scene: &Scene) -> Result<(PhotonMap, PhotonSettings), PhotonFileError> {
    let bytes = cache_file::read_bytes(path)?;
    decode(path, &bytes, scene_hash(scene))
}

/// Parses a file's bytes (`path` only names it in errors); `scene_hash` is the scene it
/// must have been built for.
pub fn decode(
    path: &Path,
    bytes: &[u8],
    scene_hash: u64,
) -> Result<(PhotonMap, PhotonSettings), PhotonFileError> {
    let payload = cache_file::decode(&KIND, path, bytes, scene_hash)?;
    let malformed = |message: &str| PhotonFileError::Malformed {
        path: path.to_path_buf(),
        kind: KIND.name,
        message: message.to_string(),
    };
    let mut r = Reader::new(payload);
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
