//! The reference of a scene (given, beside the scene file, or rendered by the bench) and
//! the noise floor it adds to every comparison (the [`super`] module docs, "Reference" and
//! "Noise floor").

use std::path::{Path, PathBuf};

use anyhow::Context;
use parallax_core::image::{metrics, Image};
use serde_json::{json, Value};

use super::analysis::Metric;
use super::{write_text, SceneBenchArgs, FLOOR_FACTOR};
use crate::render::{self, RenderArgs};
use crate::SceneArgs;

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

    pub(super) fn to_json(&self) -> Value {
        json!({
            "rel_mse": self.rel_mse,
            "robust_rel_mse": self.robust_rel_mse,
            "kind": self.kind,
            "source": self.source,
            "flag_below": FLOOR_FACTOR,
        })
    }
}

pub(super) struct Reference {
    pub(super) path: PathBuf,
    /// `given`, `beside_scene` or `rendered`.
    pub(super) source: &'static str,
    pub(super) spp: Option<u64>,
    pub(super) image: Image,
    /// From an independent render beside the reference (fixed); `None` otherwise.
    pub(super) floor: Option<NoiseFloor>,
}

/// `spp` of `<stem>.meta.json` beside an image (the shared references' metadata).
fn meta_spp(image: &Path) -> Option<u64> {
    let text = std::fs::read_to_string(image.with_extension("meta.json")).ok()?;
    serde_json::from_str::<Value>(&text).ok()?["spp"].as_u64()
}

pub(super) fn find_reference(
    args: &SceneBenchArgs,
    index: usize,
    scene: &SceneArgs,
    dir: &Path,
) -> anyhow::Result<Reference> {
    let beside = scene.scene.parent().map(|d| d.join("ref.exr")).filter(|p| p.is_file());
    let (path, source, spp) = match (args.reference.get(index), beside) {
        (Some(r), _) => (r.clone(), "given", meta_spp(r)),
        (None, Some(r)) => {
            let spp = meta_spp(&r);
            (r, "beside_scene", spp)
        }
        (None, None) => {
            let (path, spp) = render_reference(args, scene, dir)?;
            (path, "rendered", Some(spp))
        }
    };
    let image = Image::read(&path).with_context(|| format!("reading the reference {}", path.display()))?;
    let floor = if source == "rendered" { None } else { independent_floor(&path, &image, spp) };
    Ok(Reference { path, source, spp, image, floor })
}

/// The floor from `spp256.exr` beside the reference (see the module docs).
fn independent_floor(reference: &Path, image: &Image, ref_spp: Option<u64>) -> Option<NoiseFloor> {
    let other = reference.with_file_name("spp256.exr");
    if !other.is_file() || other.canonicalize().ok() == reference.canonicalize().ok() {
        return None;
    }
    let m = meta_spp(&other).unwrap_or(256) as f64;
    let c =
        match Image::read(&other).map_err(anyhow::Error::from).and_then(|o| Ok(metrics::compare(&o, image)?))
        {
            Ok(c) => c,
            Err(e) => {
                tracing::warn!("{}: no noise floor from it: {e:#}", other.display());
                return None;
            }
        };
    Some(match ref_spp {
        Some(n) => {
            let n = n as f64;
            NoiseFloor {
                rel_mse: c.rel_mse * m / (m + n),
                robust_rel_mse: c.robust_rel_mse * m / (m + n),
                kind: "estimate",
                source: format!("relMSE({}, reference) x {m}/({m} + {n})", other.display()),
            }
        }
        None => NoiseFloor {
            rel_mse: c.rel_mse,
            robust_rel_mse: c.robust_rel_mse,
            kind: "upper_bound",
            source: format!("relMSE({}, reference); the reference's spp is unknown", other.display()),
        },
    })
}

/// Renders (or reuses) `DIR/reference.exr`: `path` at `--reference-spp`, seed + 1.
fn render_reference(args: &SceneBenchArgs, scene: &SceneArgs, dir: &Path) -> anyhow::Result<(PathBuf, u64)> {
    let spp = args.reference_spp.unwrap_or(if args.quick { 64 } else { 1024 });
    let seed = args.seed.wrapping_add(1);
    let path = dir.join("reference.exr");
    let key_path = dir.join("reference.bench.json");
    let key = json!({
        "scene": scene.scene.canonicalize().unwrap_or_else(|_| scene.scene.clone()),
        "define": scene.define,
        "allow_unsupported": scene.allow_unsupported,
        "skip_missing": scene.skip_missing,
        "integrator": "path",
        "spp": spp,
        "seed": seed,
    });
    let old = std::fs::read_to_string(&key_path).ok().and_then(|t| serde_json::from_str::<Value>(&t).ok());
    if path.is_file() && old.as_ref() == Some(&key) {
        eprintln!("bench: reusing {} (same scene, defines, spp and seed)", path.display());
        return Ok((path, spp as u64));
    }
    eprintln!("bench: rendering a reference: path, {spp} spp, seed {seed} -> {}", path.display());
    render::run(RenderArgs {
        scene: scene.clone(),
        output: Some(path.clone()),
        integrator: Some("path".into()),
        spp: Some(spp),
        seed,
        threads: args.threads,
        time_limit: None,
        set: Vec::new(),
        stats: Some(dir.join("reference.json")),
        save_photons: None,
        load_photons: None,
        save_cache: None,
        load_cache: None,
    })
    .context("rendering the reference")?;
    write_text(&key_path, &serde_json::to_string_pretty(&key)?)?;
    Ok((path, spp as u64))
}
