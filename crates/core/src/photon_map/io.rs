//! Saving and loading a photon map (`--save-photons` / `--load-photons`): the
//! maps are view-independent, so they can be built once and reused for other cameras.
//! The container (magic `PLXPHMAP`, version, scene hash, checksum, and the checks made on
//! reading) is [`crate::cache_file`]'s.
//!
//! Payload: the settings that made the map (photons u64, lookup u64, radius f32, seed u64,
//! radiance fraction f32, kernel u8: 0 box, 1 Epanechnikov, boundary correction u8: 0 or
//! 1), then the photon count n (u64), n photons (p, wi, power, n: 12 f32), their n
//! kd-tree split axes (u8), then a flag (u8: 1 = radiance photons follow), and if set
//! their count m (u64), m radiance photons (p, n, e: 9 f32) and m axes; then a flag (u8:
//! 1 = a caustic map follows) and if set the caustic map's settings (photons u64, lookup
//! u64, radius f32, seed u64), its count c (u64), c photons and c axes. The photons are
//! kept in tree order together with the split axes, so the loaded maps are the same maps
//! bit for bit (same lookups, same image).
//!
//! A loaded map is checked as it is read: counts against the bytes left, radius and k
//! in range, split axes valid. It never panics on a bad file.

use std::path::Path;

use super::caustic::{CausticMap, CausticSettings};
use super::kdtree::KdTree;
use super::{Kernel, Photon, PhotonMap, PhotonSettings, RadianceMap, RadiancePhoton, MAX_LOOKUP};
use crate::cache_file::{self, FileKind, Reader, Writer};
pub use crate::cache_file::{fnv1a64, scene_hash, CacheFileError as PhotonFileError, Fnv64};
use crate::scene::Scene;

/// The photon map's file kind.
pub const KIND: FileKind = FileKind { magic: *b"PLXPHMAP", version: 4, name: "photon map" };
/// First bytes of every photon map file.
pub const MAGIC: [u8; 8] = KIND.magic;
/// The format version written and the only one read.
pub const VERSION: u32 = KIND.version;
const SETTINGS_BYTES: usize = 8 + 8 + 4 + 8 + 4 + 1 + 1;
const PHOTON_BYTES: usize = 12 * 4 + 1;
const RADIANCE_BYTES: usize = 9 * 4 + 1;

/// What a photon map file holds: the global map with its settings and, if one was
/// built, the caustic map with its settings.
#[derive(Clone, Debug)]
pub struct PhotonFile {
    pub map: PhotonMap,
    pub settings: PhotonSettings,
    pub caustic: Option<(CausticMap, CausticSettings)>,
}

fn write_photons(w: &mut Writer, photons: &[Photon], tree: &KdTree) {
    w.u64(photons.len() as u64);
    for ph in photons {
        for v in [ph.p, ph.wi, ph.power, ph.n] {
            w.vec3(v);
        }
    }
    w.raw(tree.axes());
}

fn read_photons(r: &mut Reader<'_>) -> Result<(Vec<Photon>, KdTree), &'static str> {
    let n = r.count(PHOTON_BYTES).ok_or("photon count exceeds the file")?;
    let mut list = Vec::with_capacity(n);
    for _ in 0..n {
        match (r.vec3(), r.vec3(), r.vec3(), r.vec3()) {
            // A forged photon (NaN position, infinite power) would poison every estimate
            // that gathers it.
            (Some(p), Some(wi), Some(power), Some(n)) => {
                let finite = p.is_finite() && wi.is_finite() && n.is_finite() && power.is_finite();
                if !(finite && power.min_element() >= 0.0) {
                    return Err("a photon is not finite or has negative power");
                }
                list.push(Photon { p, wi, power, n })
            }
            _ => return Err("photons cut short"),
        }
    }
    let axes = r.take(n).ok_or("photon tree cut short")?.to_vec();
    let points = list.iter().map(|ph| ph.p).collect();
    let tree = KdTree::from_parts(points, axes).ok_or("bad photon tree axis")?;
    Ok((list, tree))
}

/// The file's bytes for `map` built with `settings` (and the caustic map, if given) for
/// `scene` (its radiance photons not read yet are computed in it).
pub fn encode(
    scene: &Scene,
    map: &PhotonMap,
    settings: &PhotonSettings,
    caustic: Option<(&CausticMap, &CausticSettings)>,
) -> Vec<u8> {
    let mut w = Writer::default();
    w.u64(settings.photons);
    w.u64(settings.lookup as u64);
    w.f32(settings.radius);
    w.u64(settings.seed);
    w.f32(settings.radiance_photons);
    w.u8(match settings.kernel {
        Kernel::Box => 0,
        Kernel::Epanechnikov => 1,
    });
    w.u8(map.boundary_correction as u8);
    write_photons(&mut w, &map.photons, &map.tree);
    match &map.radiance {
        None => w.u8(0),
        Some(rm) => {
            w.u8(1);
            let photons = map.radiance_photons(scene);
            w.u64(photons.len() as u64);
            for rp in &photons {
                for v in [rp.p, rp.n, rp.e] {
                    w.vec3(v);
                }
            }
            w.raw(rm.axes());
        }
    }
    match caustic {
        None => w.u8(0),
        Some((c, cs)) => {
            w.u8(1);
            w.u64(cs.photons);
            w.u64(cs.lookup as u64);
            w.f32(cs.radius);
            w.u64(cs.seed);
            write_photons(&mut w, c.photons(), c.tree());
        }
    }
    cache_file::encode(&KIND, scene_hash(scene), &w.bytes)
}

/// Writes `map` (built for `scene` with `settings`) and the caustic map, if given, to
/// `path` atomically (temp + rename).
pub fn save(
    path: &Path,
    scene: &Scene,
    map: &PhotonMap,
    settings: &PhotonSettings,
    caustic: Option<(&CausticMap, &CausticSettings)>,
) -> Result<(), PhotonFileError> {
    cache_file::save_bytes(path, &encode(scene, map, settings, caustic))
}

/// Reads the maps saved by [`save`] for `scene`, with the settings that built them.
pub fn load(path: &Path, scene: &Scene) -> Result<PhotonFile, PhotonFileError> {
    let bytes = cache_file::read_bytes(path)?;
    decode(path, &bytes, scene_hash(scene))
}

/// Parses a file's bytes (`path` only names it in errors); `scene_hash` is the scene it
/// must have been built for.
pub fn decode(path: &Path, bytes: &[u8], scene_hash: u64) -> Result<PhotonFile, PhotonFileError> {
    let payload = cache_file::decode(&KIND, path, bytes, scene_hash)?;
    let malformed = |message: &str| PhotonFileError::malformed(&KIND, path, message);
    let mut r = Reader::new(payload);
    if r.remaining() < SETTINGS_BYTES {
        return Err(malformed("settings cut short"));
    }
    let photons = r.u64().ok_or_else(|| malformed("settings"))?;
    let lookup = r.u64().ok_or_else(|| malformed("settings"))?;
    let radius = r.f32().ok_or_else(|| malformed("settings"))?;
    let seed = r.u64().ok_or_else(|| malformed("settings"))?;
    let radiance_photons = r.f32().ok_or_else(|| malformed("settings"))?;
    let kernel = match r.u8() {
        Some(0) => Kernel::Box,
        Some(1) => Kernel::Epanechnikov,
        _ => return Err(malformed("bad kernel")),
    };
    let boundary_correction = match r.u8() {
        Some(0) => false,
        Some(1) => true,
        _ => return Err(malformed("bad boundary-correction flag")),
    };
    // A forged file with a valid checksum must not make a search allocate 2^62 slots.
    let lookup = usize::try_from(lookup)
        .ok()
        .filter(|k| (1..=MAX_LOOKUP).contains(k))
        .ok_or_else(|| malformed(&format!("lookup must be between 1 and {MAX_LOOKUP}")))?;
    if !(radius >= 0.0 && radius.is_finite()) {
        return Err(malformed("radius must be finite and non-negative"));
    }
    if !(0.0..=1.0).contains(&radiance_photons) {
        return Err(malformed("radiance_photons must be a fraction in [0, 1]"));
    }
    let settings =
        PhotonSettings { photons, lookup, radius, seed, radiance_photons, kernel, boundary_correction };

    let (list, tree) = read_photons(&mut r).map_err(malformed)?;

    let radiance = match r.take(1).map(|b| b[0]) {
        Some(0) => None,
        Some(1) => {
            let m =
                r.count(RADIANCE_BYTES).ok_or_else(|| malformed("radiance photon count exceeds the file"))?;
            let mut rps = Vec::with_capacity(m);
            for _ in 0..m {
                match (r.vec3(), r.vec3(), r.vec3()) {
                    (Some(p), Some(n), Some(e)) if !(p.is_finite() && n.is_finite() && e.is_finite()) => {
                        return Err(malformed("a radiance photon is not finite"));
                    }
                    (Some(p), Some(n), Some(e)) => rps.push(RadiancePhoton { p, n, e }),
                    _ => return Err(malformed("radiance photons cut short")),
                }
            }
            let axes = r.take(m).ok_or_else(|| malformed("radiance tree cut short"))?.to_vec();
            let points = rps.iter().map(|rp| rp.p).collect();
            let tree = KdTree::from_parts(points, axes).ok_or_else(|| malformed("bad radiance tree axis"))?;
            Some(RadianceMap::from_parts(rps, tree))
        }
        _ => return Err(malformed("bad radiance flag")),
    };
    let caustic = match r.u8() {
        Some(0) => None,
        Some(1) => {
            let read = (|| Some((r.u64()?, r.u64()?, r.f32()?, r.u64()?)))();
            let (photons, lookup, radius, seed) =
                read.ok_or_else(|| malformed("caustic settings cut short"))?;
            let lookup = usize::try_from(lookup)
                .ok()
                .filter(|k| (2..=MAX_LOOKUP).contains(k))
                .ok_or_else(|| malformed(&format!("caustic lookup must be between 2 and {MAX_LOOKUP}")))?;
            if !(radius >= 0.0 && radius.is_finite()) {
                return Err(malformed("caustic radius must be finite and non-negative"));
            }
            let (list, tree) = read_photons(&mut r).map_err(malformed)?;
            let settings = CausticSettings { photons, lookup, radius, seed };
            Some((CausticMap::from_parts(list, tree, lookup, radius), settings))
        }
        _ => return Err(malformed("bad caustic flag")),
    };
    if r.remaining() != 0 {
        return Err(malformed("unexpected bytes after the caustic map"));
    }
    // Start from an empty map so fields added later keep their defaults.
    let mut map = PhotonMap::from_photons(Vec::new(), lookup, radius).with_kernel(kernel);
    map.photons = list;
    map.tree = tree;
    map.radiance = radiance;
    map.boundary_correction = boundary_correction;
    Ok(PhotonFile { map, settings, caustic })
}
