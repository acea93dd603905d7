//! One ladder step run in-process through `parallax render` ([`render::run`]) with
//! `--stats`, its image and stats read back and compared with the reference.

use std::path::{Path, PathBuf};

use anyhow::Context;
use parallax_core::image::{metrics, Image};
use serde_json::{Map, Value};

use super::ladder::Step;
use super::SceneBenchArgs;
use crate::render::{self, RenderArgs};
use crate::SceneArgs;

/// One finished run, as read back from its stats and image.
#[derive(Clone, Debug)]
pub(super) struct Run {
    pub(super) name: String,
    pub(super) step: Step,
    pub(super) image: PathBuf,
    pub(super) stats: PathBuf,
    pub(super) spp_done: u64,
    pub(super) seconds_total: f64,
    pub(super) seconds_preprocess: f64,
    pub(super) seconds_render: f64,
    pub(super) phases: Map<String, Value>,
    pub(super) counts: Map<String, Value>,
    pub(super) cmp: metrics::Comparison,
}

impl Run {
    /// Preprocess + render: the time the comparisons use.
    pub(super) fn seconds(&self) -> f64 {
        self.seconds_preprocess + self.seconds_render
    }
}

/// One ladder step through `render::run`, read back and compared with the reference.
pub(super) fn execute(
    step: &Step,
    run_name: &str,
    scene: &SceneArgs,
    args: &SceneBenchArgs,
    dir: &Path,
    reference: &Image,
) -> anyhow::Result<Run> {
    let image_path = dir.join(format!("{run_name}.exr"));
    let stats_path = dir.join(format!("{run_name}.json"));
    render::run(RenderArgs {
        scene: scene.clone(),
        output: Some(image_path.clone()),
        integrator: Some(step.method.to_string()),
        spp: Some(step.spp),
        seed: args.seed,
        threads: args.threads,
        time_limit: None,
        set: step.set.iter().map(|(k, v)| format!("{k}={v}")).collect(),
        stats: Some(stats_path.clone()),
        save_photons: None,
        load_photons: None,
        save_cache: None,
        load_cache: None,
        component: args.component,
    })?;
    let text =
        std::fs::read_to_string(&stats_path).with_context(|| format!("reading {}", stats_path.display()))?;
    let stats: Value =
        serde_json::from_str(&text).with_context(|| format!("parsing {}", stats_path.display()))?;
    let image = Image::read(&image_path)?;
    let cmp = metrics::compare(&image, reference).context("comparing with the reference")?;
    let phases = stats["seconds"].as_object().cloned().unwrap_or_default();
    let phase = |k: &str| phases.get(k).and_then(Value::as_f64).unwrap_or(0.0);
    let seconds_preprocess = phases
        .iter()
        .filter(|(k, _)| !["load", "accel_build", "render"].contains(&k.as_str()))
        .filter_map(|(_, v)| v.as_f64())
        .fold(0.0, |a, b| a + b);
    Ok(Run {
        name: run_name.to_string(),
        step: step.clone(),
        image: image_path,
        stats: stats_path,
        spp_done: stats["spp"].as_u64().unwrap_or(step.spp as u64),
        seconds_total: stats["total_seconds"].as_f64().unwrap_or(f64::NAN),
        seconds_preprocess,
        seconds_render: phase("render"),
        counts: stats["counts"].as_object().cloned().unwrap_or_default(),
        phases,
        cmp,
    })
}
