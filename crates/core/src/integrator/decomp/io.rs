//! Saving and loading the far-field cache (`--save-cache` / `--load-cache` with
//! `decomp`): once built from a set of shading points the SH samples are view-
//! independent, so a fly-through can build them once and reuse them (points no sample
//! covers fall back to the nearest sample). The container (magic `PLXFARSH`, version,
//! scene hash, checksum) is [`crate::cache_file`]'s.
//!
//! Payload: the settings that built the cache (threshold f32, rays u32, far_rays u8 (0
//! discard, 1 skip, 2 keep, 3 shared; an unknown value is reported as written by a newer
//! build), normal_split u8, falloff f32, split_reach f32, ray_growth f32, gradients u8,
//! split_gradient f32, seed u64), the sample count n (u64) and n samples in build order
//! (p, n: 6 f32, radius f32, 27 SH coefficients channel-interleaved per coefficient: 34 f32; with
//! gradients, then the x, y and z derivatives of those 27: 81 f32 more). A loaded cache
//! interpolates as the file's settings say (its `falloff`, its `gradients`), whatever the
//! command line asks for the build it replaces. The index is rebuilt from the samples in
//! that order, so the loaded cache is the same cache bit for bit.

use std::path::Path;

use super::far_field::{FarField, FarRays, FarSample, FarSettings};
use super::gradient::ShGradient;
use super::sh::{Sh9, SH_COEFFICIENTS};
use crate::cache_file::{self, scene_hash, CacheFileError, FileKind, Reader, Writer};
use crate::scene::Scene;

/// The far-field cache's file kind.
pub const KIND: FileKind = FileKind { magic: *b"PLXFARSH", version: 4, name: "far-field cache" };
const SAMPLE_BYTES: usize = (7 + 3 * SH_COEFFICIENTS) * 4;
const GRADIENT_BYTES: usize = 3 * 3 * SH_COEFFICIENTS * 4;

/// The file's bytes for `far` for a scene of hash `scene_hash`; `None` for an empty
/// default cache (nothing built it).
pub fn encode(scene_hash: u64, far: &FarField) -> Option<Vec<u8>> {
    let s = far.settings()?;
    let mut w = Writer::default();
    w.f32(s.threshold);
    w.u32(s.rays);
    w.u8(match s.far_rays {
        FarRays::Discard => 0,
        FarRays::Skip => 1,
        FarRays::Keep => 2,
        FarRays::Shared => 3,
    });
    w.u8(s.normal_split as u8);
    w.f32(s.falloff);
    w.f32(s.split_reach);
    w.f32(s.ray_growth);
    w.u8(s.gradients as u8);
    w.f32(s.split_gradient);
    w.u64(s.seed);
    w.u64(far.samples().len() as u64);
    for sample in far.samples() {
        w.vec3(sample.p);
        w.vec3(sample.n);
        w.f32(sample.radius);
        for c in &sample.sh.c {
            w.vec3(*c);
        }
        if s.gradients {
            for axis in &sample.gradient.axes {
                for c in &axis.c {
                    w.vec3(*c);
                }
            }
        }
    }
    Some(cache_file::encode(&KIND, scene_hash, &w.bytes))
}

/// Writes `far` (built for `scene`) to `path` atomically.
pub fn save(path: &Path, scene: &Scene, far: &FarField) -> Result<(), CacheFileError> {
    let bytes = encode(scene_hash(scene), far).ok_or_else(|| CacheFileError::Io {
        path: path.to_path_buf(),
        message: "no far-field cache was built (mode = near?)".to_string(),
    })?;
    cache_file::save_bytes(path, &bytes)
}

/// Reads a cache saved by [`save`] for `scene`.
pub fn load(path: &Path, scene: &Scene) -> Result<FarField, CacheFileError> {
    let bytes = cache_file::read_bytes(path)?;
    decode(path, &bytes, scene_hash(scene))
}

/// Parses a file's bytes (`path` only names it in errors).
pub fn decode(path: &Path, bytes: &[u8], scene_hash: u64) -> Result<FarField, CacheFileError> {
    let payload = cache_file::decode(&KIND, path, bytes, scene_hash)?;
    let malformed = |message: &str| CacheFileError::malformed(&KIND, path, message);
    let mut r = Reader::new(payload);
    let settings = (|| {
        let threshold = r.f32()?;
        let rays = r.u32()?;
        let far_rays_code = r.u8()?;
        let normal_split = match r.u8()? {
            0 => false,
            1 => true,
            _ => return None,
        };
        let falloff = r.f32()?;
        let split_reach = r.f32()?;
        let ray_growth = r.f32()?;
        let gradients = match r.u8()? {
            0 => false,
            1 => true,
            _ => return None,
        };
        let split_gradient = r.f32()?;
        let seed = r.u64()?;
        let settings = FarSettings {
            threshold,
            rays,
            far_rays: FarRays::Discard,
            normal_split,
            falloff,
            split_reach,
            ray_growth,
            gradients,
            split_gradient,
            seed,
        };
        Some((settings, far_rays_code))
    })()
    .ok_or_else(|| malformed("bad settings"))?;
    let (mut settings, far_rays_code) = settings;
    settings.far_rays = match far_rays_code {
        0 => FarRays::Discard,
        1 => FarRays::Skip,
        2 => FarRays::Keep,
        3 => FarRays::Shared,
        n => return Err(malformed(&format!("unknown far_rays value {n} (written by a newer build?)"))),
    };
    if !(settings.threshold > 0.0 && settings.threshold.is_finite()) {
        return Err(malformed("threshold must be positive and finite"));
    }
    if !(settings.falloff > 0.0 && settings.falloff.is_finite()) {
        return Err(malformed("falloff must be positive and finite"));
    }
    let sample_bytes = SAMPLE_BYTES + if settings.gradients { GRADIENT_BYTES } else { 0 };
    let n = r.count(sample_bytes).ok_or_else(|| malformed("sample count exceeds the file"))?;
    let mut samples = Vec::with_capacity(n);
    for _ in 0..n {
        let sample = (|| {
            let p = r.vec3()?;
            let normal = r.vec3()?;
            let radius = r.f32()?;
            let mut sh = Sh9::ZERO;
            for c in &mut sh.c {
                *c = r.vec3()?;
            }
            let mut gradient = ShGradient::ZERO;
            if settings.gradients {
                for axis in &mut gradient.axes {
                    for c in &mut axis.c {
                        *c = r.vec3()?;
                    }
                }
            }
            Some(FarSample { p, n: normal, radius, sh, gradient })
        })()
        .ok_or_else(|| malformed("samples cut short"))?;
        let finite = sample.p.is_finite()
            && sample.n.is_finite()
            && sample.sh.is_finite()
            && sample.gradient.is_finite();
        if !(finite && sample.radius > 0.0 && sample.radius.is_finite()) {
            return Err(malformed("a sample is not finite or has a non-positive radius"));
        }
        samples.push(sample);
    }
    if r.remaining() != 0 {
        return Err(malformed("unexpected bytes after the samples"));
    }
    Ok(FarField::from_samples(samples, settings))
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn an_unknown_far_rays_value_is_named() {
        let settings = FarSettings::for_tests();
        let sample =
            FarSample { p: Vec3::ZERO, n: Vec3::Y, radius: 1.0, sh: Sh9::ZERO, gradient: ShGradient::ZERO };
        let far = FarField::from_samples(vec![sample], settings);
        let path = Path::new("test.farsh");
        let bytes = encode(7, &far).unwrap();
        assert_eq!(decode(path, &bytes, 7).unwrap().settings().unwrap().far_rays, FarRays::Shared);
        let mut payload = cache_file::decode(&KIND, path, &bytes, 7).unwrap().to_vec();
        assert_eq!(payload[8], 3, "far_rays follows threshold and rays");
        payload[8] = 9;
        let err = decode(path, &cache_file::encode(&KIND, 7, &payload), 7).err().unwrap().to_string();
        assert!(err.contains("unknown far_rays value 9"), "{err}");
    }
}
