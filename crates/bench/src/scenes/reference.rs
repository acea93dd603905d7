//! The reference of a scene (given, beside the scene file, or rendered by the bench) and
//! the noise floor it adds to every comparison (the [`super`] module docs, "Reference" and
//! "Noise floor").
//!
//! With `--component indirect` the reference beside the scene is `ref.exr` minus
//! `direct.exr` (Mitsuba's `max_depth` = 2 image of the same scene), written to
//! `OUT/<scene>/reference-indirect.exr`; with `--component direct` it is `direct.exr`.
//! Where `direct.exr`'s metadata records the same render settings as `ref.exr`'s (spp,
//! passes, seed: `tools/mitsuba/direct_references.sh` renders it so), the two share their
//! camera rays and first-vertex random numbers, and the difference is exactly the indirect
//! light of `ref.exr`'s own paths (source `beside_scene_minus_matched_direct`). Otherwise
//! both images' noise stays in it, which where a pixel is partly an emitter is far above
//! the indirect light there (`beside_scene_minus_direct`). The indirect floor is the same
//! estimate made on `spp256.exr` minus its own matched `spp256-direct.exr` where there is
//! one, else minus `direct.exr`; the latter holds `ref.exr`'s noise, not `direct.exr`'s,
//! which is left out (it is small beside it when `direct.exr` has more spp than `ref.exr`,
//! since direct light is one part of the full image's variance), and with a matched
//! `direct.exr` it overstates the floor by `spp256.exr`'s own emitter-edge noise.

use std::path::{Path, PathBuf};

use anyhow::Context;
use parallax_core::image::{self, metrics, Image};
use parallax_core::render::Component;
use serde_json::{json, Value};

use super::analysis::Metric;
use super::{write_text, SceneBenchArgs, FLOOR_FACTOR};
use parallax_core::integrator::CacheFiles;
use parallax_core::render::{Cancel, NoProgress};
use parallax_job::{JobSpec, LoadedScene, SceneSource};

use crate::results::FloorRecord;

/// The reference's own contribution to every relMSE against it.
#[derive(Clone, Debug)]
pub(super) struct NoiseFloor {
    pub(super) rel_mse: f64,
    pub(super) robust_rel_mse: f64,
    /// `estimate` (the reference's spp is known) or `upper_bound`.
    pub(super) kind: &'static str,
    /// How it was measured, for people.
    pub(super) source: String,
}

impl NoiseFloor {
    pub(super) fn of(&self, m: Metric) -> f64 {
        match m {
            Metric::RelMse => self.rel_mse,
            Metric::Robust => self.robust_rel_mse,
        }
    }

    pub(super) fn record(&self) -> FloorRecord {
        FloorRecord {
            rel_mse: self.rel_mse,
            robust_rel_mse: self.robust_rel_mse,
            kind: self.kind.to_string(),
            source: self.source.clone(),
            flag_below: FLOOR_FACTOR,
        }
    }
}

pub(super) struct Reference {
    pub(super) path: PathBuf,
    /// `given`, `beside_scene`, `beside_scene_minus_direct` (`ref.exr` − `direct.exr`) or
    /// `rendered`.
    pub(super) source: &'static str,
    pub(super) spp: Option<u64>,
    pub(super) image: Image,
    /// From an independent render beside the reference (fixed); `None` otherwise.
    pub(super) floor: Option<NoiseFloor>,
}

/// `<stem>.meta.json` beside an image (the shared references' metadata).
fn meta(image: &Path) -> Option<Value> {
    let text = std::fs::read_to_string(image.with_extension("meta.json")).ok()?;
    serde_json::from_str::<Value>(&text).ok()
}

/// `spp` of an image's metadata.
fn meta_spp(image: &Path) -> Option<u64> {
    meta(image)?["spp"].as_u64()
}

/// The spp, pass spp and seed of the one render an image's metadata records; `None` for a
/// merge of renders (`merged_from`) or metadata without them.
fn render_settings(image: &Path) -> Option<[u64; 3]> {
    let m = meta(image)?;
    if m.get("merged_from").is_some() {
        return None;
    }
    Some([m["spp"].as_u64()?, m["pass_spp"].as_u64()?, m["seed"].as_u64()?])
}

/// Whether two images' metadata record renders with the same spp, passes and seed: the same
/// camera rays and the same random numbers where their paths agree, so that a full image
/// minus its direct light so rendered holds exactly its own paths' indirect light, without
/// either image's noise where a pixel is partly an emitter (`tools/mitsuba/direct_references.sh`).
fn same_render(a: &Path, b: &Path) -> bool {
    matches!((render_settings(a), render_settings(b)), (Some(x), Some(y)) if x == y)
}

pub(super) fn find_reference(
    args: &SceneBenchArgs,
    index: usize,
    scene: &LoadedScene,
    dir: &Path,
) -> anyhow::Result<Reference> {
    let beside = scene.source.path.parent().map(|d| d.join("ref.exr")).filter(|p| p.is_file());
    let read =
        |path: &Path| Image::read(path).with_context(|| format!("reading the reference {}", path.display()));
    match (args.reference.get(index), beside) {
        (Some(r), _) => {
            let image = read(r)?;
            let spp = meta_spp(r);
            let floor = independent_floor(r, &image, spp, None);
            Ok(Reference { path: r.clone(), source: "given", spp, image, floor })
        }
        (None, Some(r)) => match args.component {
            Component::All => {
                let image = read(&r)?;
                let spp = meta_spp(&r);
                let floor = independent_floor(&r, &image, spp, None);
                Ok(Reference { path: r, source: "beside_scene", spp, image, floor })
            }
            Component::Direct => {
                let direct = beside_direct(&r)?;
                let image = read(&direct)?;
                Ok(Reference {
                    spp: meta_spp(&direct),
                    path: direct,
                    source: "beside_scene",
                    image,
                    floor: None,
                })
            }
            Component::Indirect => {
                let direct_path = beside_direct(&r)?;
                let direct = read(&direct_path)?;
                let image = difference(&read(&r)?, &direct)
                    .with_context(|| format!("{} minus {}", r.display(), direct_path.display()))?;
                let path = dir.join("reference-indirect.exr");
                image::write(&path, &image, &Default::default())
                    .with_context(|| format!("writing {}", path.display()))?;
                let spp = meta_spp(&r);
                let floor = independent_floor(&r, &image, spp, Some(&direct));
                let source = if same_render(&r, &direct_path) {
                    "beside_scene_minus_matched_direct"
                } else {
                    "beside_scene_minus_direct"
                };
                Ok(Reference { path, source, spp, image, floor })
            }
        },
        (None, None) => {
            let (path, spp) = render_reference(args, scene, dir)?;
            let image = read(&path)?;
            Ok(Reference { path, source: "rendered", spp: Some(spp), image, floor: None })
        }
    }
}

/// `direct.exr` beside `ref.exr`, which `--component direct` and `indirect` need.
fn beside_direct(reference: &Path) -> anyhow::Result<PathBuf> {
    let direct = reference.with_file_name("direct.exr");
    if !direct.is_file() {
        anyhow::bail!(
            "--component needs {} (the scene's direct light, e.g. Mitsuba's path tracer with max_depth = 2; \
             tools/mitsuba/direct_references.sh renders it) beside {}, or a --reference of that component",
            direct.display(),
            reference.display()
        );
    }
    Ok(direct)
}

/// `a − b`, pixel by pixel.
fn difference(a: &Image, b: &Image) -> anyhow::Result<Image> {
    if (a.width, a.height) != (b.width, b.height) {
        anyhow::bail!("the images differ in size: {}x{} and {}x{}", a.width, a.height, b.width, b.height);
    }
    Ok(Image::from_pixels(a.width, a.height, a.pixels.iter().zip(&b.pixels).map(|(x, y)| *x - *y).collect()))
}

/// The floor from `spp256.exr` beside the reference `image` read from `reference` (see the
/// module docs); for an indirect reference `image` = `reference` − `minus`, and the
/// independent render gets the same subtraction.
fn independent_floor(
    reference: &Path,
    image: &Image,
    ref_spp: Option<u64>,
    minus: Option<&Image>,
) -> Option<NoiseFloor> {
    let other = reference.with_file_name("spp256.exr");
    if !other.is_file() || other.canonicalize().ok() == reference.canonicalize().ok() {
        return None;
    }
    let m = meta_spp(&other).unwrap_or(256) as f64;
    // The independent render's own direct light, rendered with it, where there is one.
    let other_direct = reference.with_file_name("spp256-direct.exr");
    let other_direct = (minus.is_some() && other_direct.is_file() && same_render(&other, &other_direct))
        .then_some(other_direct);
    let c = match Image::read(&other).map_err(anyhow::Error::from).and_then(|o| {
        let o = match (&other_direct, minus) {
            (Some(d), Some(_)) => difference(&o, &Image::read(d)?)?,
            (None, Some(m)) => difference(&o, m)?,
            (_, None) => o,
        };
        Ok(metrics::compare(&o, image)?)
    }) {
        Ok(c) => c,
        Err(e) => {
            tracing::warn!("{}: no noise floor from it: {e:#}", other.display());
            return None;
        }
    };
    let other = match &other_direct {
        Some(d) => format!("{} - {}", other.display(), d.display()),
        None => other.display().to_string(),
    };
    Some(match ref_spp {
        Some(n) => {
            let n = n as f64;
            NoiseFloor {
                rel_mse: c.rel_mse * m / (m + n),
                robust_rel_mse: c.robust_rel_mse * m / (m + n),
                kind: "estimate",
                source: format!("relMSE({other}, reference) x {m}/({m} + {n})"),
            }
        }
        None => NoiseFloor {
            rel_mse: c.rel_mse,
            robust_rel_mse: c.robust_rel_mse,
            kind: "upper_bound",
            source: format!("relMSE({other}, reference); the reference's spp is unknown"),
        },
    })
}

/// Renders (or reuses) `DIR/reference.exr`: `path` at `--reference-spp`, seed + 1.
fn render_reference(
    args: &SceneBenchArgs,
    scene: &LoadedScene,
    dir: &Path,
) -> anyhow::Result<(PathBuf, u64)> {
    let spp = args.reference_spp.unwrap_or(if args.quick { 64 } else { 1024 });
    let seed = args.seed.wrapping_add(1);
    let path = dir.join("reference.exr");
    let key_path = dir.join("reference.bench.json");
    let source = &scene.source;
    let key = json!({
        "scene": source.path.canonicalize().unwrap_or_else(|_| source.path.clone()),
        "define": defines(source),
        "allow_unsupported": source.load.allow_unsupported,
        "skip_missing": source.load.skip_missing,
        "integrator": "path",
        "component": args.component.name(),
        "spp": spp,
        "seed": seed,
    });
    let old = std::fs::read_to_string(&key_path).ok().and_then(|t| serde_json::from_str::<Value>(&t).ok());
    if path.is_file() && old.as_ref() == Some(&key) {
        eprintln!("bench: reusing {} (same scene, defines, spp and seed)", path.display());
        return Ok((path, spp as u64));
    }
    eprintln!("bench: rendering a reference: path, {spp} spp, seed {seed} -> {}", path.display());
    let job = JobSpec {
        output: path.clone(),
        integrator: Some("path".into()),
        spp: Some(spp),
        seed,
        threads: args.threads,
        time_limit: None,
        set: Vec::new(),
        component: args.component,
        files: CacheFiles::default(),
    };
    let stats = parallax_job::run_loaded(scene, &job, &NoProgress, &Cancel::new())
        .context("rendering the reference")?;
    parallax_job::write_stats(&dir.join("reference.json"), &stats)?;
    write_text(&key_path, &serde_json::to_string_pretty(&key)?)?;
    Ok((path, spp as u64))
}

/// The scene's `-D` settings as `NAME=VALUE`, as the command line gave them.
pub(super) fn defines(source: &SceneSource) -> Vec<String> {
    source.load.defines.iter().map(|(k, v)| format!("{k}={v}")).collect()
}
