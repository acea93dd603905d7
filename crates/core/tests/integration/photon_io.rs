//! Saving and loading photon maps (`photon_map::io`): a bitwise round trip that renders the
//! same image, and clear errors for a stale, damaged, truncated or foreign file.

use std::path::PathBuf;

use parallax_core::accel::AccelKind;
use parallax_core::integrator::common::PhotonMapParams;
use parallax_core::integrator::photon::PhotonIntegrator;
use parallax_core::integrator::Integrator;
use parallax_core::photon_map::io::{self, PhotonFileError};
use parallax_core::photon_map::{PhotonMap, PhotonSettings};
use parallax_core::render::{Cancel, NoProgress, RenderSettings};
use parallax_core::scene::Scene;

use crate::common::{furnace_box, little_room};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("parallax-photon-io-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn map_bits(scene: &Scene, m: &PhotonMap) -> (Vec<u32>, Vec<u32>) {
    let photons = m
        .photons()
        .iter()
        .flat_map(|ph| [ph.p, ph.wi, ph.power, ph.n])
        .flat_map(|v| v.to_array().map(f32::to_bits))
        .collect();
    let radiance = m
        .radiance_photons(scene)
        .iter()
        .flat_map(|rp| [rp.p, rp.n, rp.e])
        .flat_map(|v| v.to_array().map(f32::to_bits))
        .collect();
    (photons, radiance)
}

fn render_bits(scene: &Scene, integrator: &PhotonIntegrator) -> Vec<u32> {
    let settings = RenderSettings { spp: 2, seed: 4, ..Default::default() };
    let outcome = integrator.render(scene, &settings, &NoProgress, &Cancel::new()).expect("render");
    outcome.film.develop().beauty.pixels.iter().flat_map(|p| p.to_array().map(f32::to_bits)).collect()
}

/// A small saved map of the little room and its file.
fn saved(name: &str) -> (Scene, PhotonIntegrator, PhotonMap, PathBuf) {
    let scene = little_room(12, 12, AccelKind::Obvhs);
    let integrator = PhotonIntegrator {
        map: PhotonMapParams { photons: 6_000, ..Default::default() },
        fg_samples: 4,
        ..Default::default()
    };
    let settings = integrator.photon_settings(&scene, 4);
    let (map, _) = PhotonMap::build(&scene, &settings);
    let path = scratch(name);
    io::save(&path, &scene, &map, &settings, None).unwrap();
    (scene, integrator, map, path)
}

#[test]
fn a_saved_map_loads_bit_for_bit_and_renders_the_same_image() {
    let (scene, integrator, map, path) = saved("roundtrip.pxpm");
    let io::PhotonFile { map: loaded, settings, caustic } = io::load(&path, &scene).unwrap();
    assert!(caustic.is_none());
    assert!(map.len() > 1000 && !map.radiance_photons(&scene).is_empty());
    assert_eq!(map_bits(&scene, &map), map_bits(&scene, &loaded));
    assert_eq!((settings.photons, settings.seed, settings.lookup), (6_000, 4, integrator.map.lookup));
    assert_eq!(settings.radiance_photons, integrator.map.radiance_photons);
    // Rendering with the map as built and with the map as loaded gives the same image.
    let built = render_bits(&scene, &integrator.clone().with_map(map));
    let reused = render_bits(&scene, &integrator.clone().with_map(loaded));
    assert_eq!(built, reused);
    // Saving the loaded map again gives the same file.
    let again = scratch("roundtrip-again.pxpm");
    let reloaded = io::load(&path, &scene).unwrap().map;
    io::save(&again, &scene, &reloaded, &settings, None).unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), std::fs::read(&again).unwrap());
}

#[test]
fn a_map_without_radiance_photons_round_trips() {
    let scene = furnace_box(0.5, 0.5, 4, 4, AccelKind::Obvhs);
    let settings = PhotonSettings {
        photons: 2_000,
        lookup: 10,
        radius: 0.5,
        seed: 1,
        radiance_photons: 0.0,
        ..Default::default()
    };
    let (map, _) = PhotonMap::build(&scene, &settings);
    let path = scratch("furnace.pxpm");
    io::save(&path, &scene, &map, &settings, None).unwrap();
    let loaded = io::load(&path, &scene).unwrap().map;
    assert!(loaded.radiance_photons(&scene).is_empty());
    assert_eq!(map_bits(&scene, &map), map_bits(&scene, &loaded));
}

#[test]
fn a_map_of_another_scene_is_a_clear_error() {
    let (_, _, _, path) = saved("stale.pxpm");
    // Another scene (the furnace box); the camera alone would not matter.
    let other = furnace_box(0.5, 0.5, 12, 12, AccelKind::Obvhs);
    let err = io::load(&path, &other).unwrap_err();
    assert!(matches!(err, PhotonFileError::SceneMismatch { .. }), "{err}");
    let msg = err.to_string();
    assert!(msg.contains("photon map was built for another scene (hash"), "{msg}");
    assert!(msg.contains("this scene"), "{msg}");
    // Another camera resolution is the same scene for the map.
    let same = little_room(20, 8, AccelKind::Obvhs);
    assert!(io::load(&path, &same).is_ok());
    assert_eq!(io::scene_hash(&same), io::scene_hash(&little_room(12, 12, AccelKind::Obvhs)));
    assert_ne!(io::scene_hash(&same), io::scene_hash(&other));
}

/// A file whose checksum is valid but whose settings are not: a hostile file, not a damaged
/// one. A `lookup` of 2^62 must not reach the search, which allocates `lookup` slots.
#[test]
fn forged_settings_with_a_valid_checksum_are_clear_errors() {
    let (scene, integrator, map, path) = saved("forged.pxpm");
    let settings = integrator.photon_settings(&scene, 4);
    let hash = io::scene_hash(&scene);
    let forged = |s: PhotonSettings| io::decode(&path, &io::encode(&scene, &map, &s, None), hash);
    assert!(forged(settings.clone()).is_ok());
    for (what, bad) in [
        ("lookup", PhotonSettings { lookup: 1 << 62, ..settings.clone() }),
        ("lookup", PhotonSettings { lookup: 1 << 34, ..settings.clone() }),
        ("lookup", PhotonSettings { lookup: 0, ..settings.clone() }),
        ("radius", PhotonSettings { radius: f32::NAN, ..settings.clone() }),
        ("radiance_photons", PhotonSettings { radiance_photons: 7.0, ..settings.clone() }),
        ("radiance_photons", PhotonSettings { radiance_photons: f32::NAN, ..settings.clone() }),
    ] {
        let err = forged(bad).expect_err(what).to_string();
        assert!(err.contains(what) && err.contains("malformed"), "{what}: {err}");
    }
}

/// Photons with a NaN position or infinite or negative power, in a file whose checksum is
/// valid, are refused: loaded, they would poison every estimate that gathers them.
#[test]
fn forged_photons_with_a_valid_checksum_are_clear_errors() {
    use parallax_core::cache_file;
    let (scene, _, _, path) = saved("forged-photons.pxpm");
    let hash = io::scene_hash(&scene);
    let good = std::fs::read(&path).unwrap();
    let payload = cache_file::decode(&io::KIND, &path, &good, hash).unwrap().to_vec();
    // The settings (34 bytes), the photon count (8), then the first photon: p, wi, power, n.
    let first = 34 + 8;
    for (offset, value) in [(first, f32::NAN), (first + 24, f32::INFINITY), (first + 24, -1.0)] {
        let mut forged = payload.clone();
        forged[offset..offset + 4].copy_from_slice(&value.to_le_bytes());
        let bytes = cache_file::encode(&io::KIND, hash, &forged);
        let err = io::decode(&path, &bytes, hash).expect_err("a forged photon").to_string();
        assert!(err.contains("photon is not finite or has negative power"), "{value} at {offset}: {err}");
    }
}

#[test]
fn damaged_truncated_and_foreign_files_are_errors() {
    let (scene, _, _, path) = saved("damaged.pxpm");
    let good = std::fs::read(&path).unwrap();
    let hash = io::scene_hash(&scene);
    let decode = |bytes: &[u8]| io::decode(&path, bytes, hash);
    assert!(decode(&good).is_ok());

    // A flipped bit anywhere after the magic and version: the checksum catches it.
    for at in [20, 40, good.len() / 2, good.len() - 20, good.len() - 1] {
        let mut bad = good.clone();
        bad[at] ^= 0x10;
        let err = decode(&bad).unwrap_err();
        assert!(matches!(err, PhotonFileError::Checksum { .. }), "byte {at}: {err}");
        assert!(err.to_string().contains("checksum"), "{err}");
    }
    // Truncated at every kind of place, and trailing bytes.
    for len in [0, 5, 8, 20, 40, good.len() / 2, good.len() - 1] {
        let err = decode(&good[..len]).unwrap_err();
        assert!(matches!(err, PhotonFileError::Truncated { .. }), "length {len}: {err}");
        assert!(err.to_string().contains("truncated"), "{err}");
    }
    let mut long = good.clone();
    long.push(0);
    assert!(matches!(decode(&long).unwrap_err(), PhotonFileError::TrailingBytes { .. }));
    // Wrong magic (e.g. an image) and a future version.
    let mut foreign = good.clone();
    foreign[..8].copy_from_slice(b"\x89PNG\r\n\x1a\n");
    let err = decode(&foreign).unwrap_err();
    assert!(matches!(err, PhotonFileError::BadMagic { .. }), "{err}");
    assert!(err.to_string().contains("not a photon map file"), "{err}");
    assert!(matches!(decode(b"hello").unwrap_err(), PhotonFileError::BadMagic { .. }));
    let mut future = good.clone();
    future[8] = io::VERSION as u8 + 1;
    let err = decode(&future).unwrap_err();
    assert!(matches!(err, PhotonFileError::Version { found, .. } if found == io::VERSION + 1), "{err}");
    // A huge payload length does not allocate: it is a truncation.
    let mut huge = good.clone();
    huge[24..32].copy_from_slice(&u64::MAX.to_le_bytes());
    assert!(matches!(decode(&huge).unwrap_err(), PhotonFileError::Truncated { .. }));
    // Through the file system: a missing file names the path.
    let err = io::load(&scratch("missing.pxpm"), &scene).unwrap_err();
    assert!(err.to_string().contains("missing.pxpm"), "{err}");
}

#[test]
fn a_huge_photon_count_with_a_valid_checksum_is_malformed_not_an_allocation() {
    let (scene, _, _, path) = saved("counts.pxpm");
    let mut bytes = std::fs::read(&path).unwrap();
    // Photon count sits after the 32-byte header and the 32 bytes of settings.
    bytes[64..72].copy_from_slice(&(u64::MAX / 2).to_le_bytes());
    let n = bytes.len() - 8;
    let sum = io::fnv1a64(&bytes[..n]);
    bytes[n..].copy_from_slice(&sum.to_le_bytes());
    let err = io::decode(&path, &bytes, io::scene_hash(&scene)).unwrap_err();
    assert!(matches!(err, PhotonFileError::Malformed { .. }), "{err}");
}

#[test]
fn a_caustic_map_round_trips_with_the_global_map() {
    use parallax_core::photon_map::caustic::CausticMap;
    let scene = crate::caustic::glass_sphere_scene(8, 8);
    let integrator = PhotonIntegrator {
        map: PhotonMapParams { photons: 4_000, ..Default::default() },
        caustic_photons: 20_000,
        ..Default::default()
    };
    assert!(integrator.wants_caustic_map(&scene));
    let settings = integrator.photon_settings(&scene, 2);
    let (map, _) = PhotonMap::build(&scene, &settings);
    let caustic_settings = integrator.caustic_settings(&scene, 2);
    let (caustic, _) = CausticMap::build(&scene, &caustic_settings);
    assert!(caustic.len() > 100, "{} caustic photons", caustic.len());
    let path = scratch("caustic.pxpm");
    io::save(&path, &scene, &map, &settings, Some((&caustic, &caustic_settings))).unwrap();
    let file = io::load(&path, &scene).unwrap();
    let (loaded, loaded_settings) = file.caustic.expect("the caustic map is in the file");
    assert_eq!(loaded.photons(), caustic.photons());
    assert_eq!(
        (loaded_settings.photons, loaded_settings.lookup),
        (caustic_settings.photons, caustic_settings.lookup)
    );
    let with = |c: CausticMap| integrator.clone().with_map(map.clone()).with_caustic_map(c);
    assert_eq!(render_bits(&scene, &with(caustic)), render_bits(&scene, &with(loaded)));
}
