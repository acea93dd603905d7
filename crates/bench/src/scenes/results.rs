//! `OUT/results.json` and `OUT/results.csv`, rewritten atomically after every run.

use std::path::Path;

use std::collections::BTreeMap;

use crate::results::{Headline, ReferenceRecord, Results, RunRecord, SceneRecord};

use super::analysis::{analyse, Metric};
use super::execute::Run;
use super::reference::NoiseFloor;
use super::{write_text, SceneResult, FLOOR_FACTOR};

/// Counts copied into results.csv (empty when the method has none).
const CSV_COUNTS: [&str; 4] = ["far_samples", "records", "photons_stored", "mean_viable_triangles"];

// ---------------------------------------------------------------------------------------
// Results files

fn run_record(r: &Run, floor: Option<&NoiseFloor>) -> RunRecord {
    RunRecord {
        run: r.name.clone(),
        method: r.step.method.to_string(),
        variant: r.step.variant.clone(),
        settings: r.step.settings(),
        set: r.step.set.iter().cloned().collect(),
        spp: r.step.spp,
        spp_done: r.spp_done,
        image: r.image.clone(),
        stats: r.stats.clone(),
        seconds_total: r.seconds_total,
        seconds_preprocess: r.seconds_preprocess,
        seconds_render: r.seconds_render,
        seconds_method: r.seconds(),
        seconds_method_repeats: Some(r.repeat_seconds()),
        phases: r.phases.clone(),
        rel_mse: r.cmp.rel_mse,
        robust_rel_mse: r.cmp.robust_rel_mse,
        mean_lum_ratio: r.cmp.mean_luminance_ratio,
        mean_lum_error: r.cmp.mean_luminance_ratio - 1.0,
        mean_lum_ratio_unlit: Some(r.cmp.mean_luminance_ratio_unlit),
        bright_pixels: Some(r.cmp.bright_pixels as u64),
        nonfinite_pixels: r.cmp.nonfinite_pixels as u64,
        on_noise_floor: floor.map(|f| r.cmp.rel_mse < FLOOR_FACTOR * f.rel_mse),
        robust_on_noise_floor: floor.map(|f| r.cmp.robust_rel_mse < FLOOR_FACTOR * f.robust_rel_mse),
        counts: r.counts.clone(),
    }
}

/// The scene as results.json holds it, its analysis included.
pub(super) fn scene_record(s: &SceneResult) -> SceneRecord {
    let floor = s.noise_floor();
    let mut time_to_error = BTreeMap::new();
    let mut error_at_equal_time = BTreeMap::new();
    let mut headlines = Vec::new();
    for metric in Metric::ALL {
        let (t, e, h) = analyse(s, metric);
        time_to_error.insert(metric.key().to_string(), t);
        error_at_equal_time.insert(metric.key().to_string(), e);
        headlines.push(h);
    }
    let robust = headlines.pop().expect("two metrics");
    let rel = headlines.pop().expect("two metrics");
    SceneRecord {
        name: s.name.clone(),
        scene: s.scene.clone(),
        error: s.error.clone(),
        reference: s.reference.as_ref().map(|r| ReferenceRecord {
            path: r.path.clone(),
            source: r.source.to_string(),
            spp: r.spp,
            resolution: [r.image.width, r.image.height],
        }),
        noise_floor: floor.as_ref().map(NoiseFloor::record),
        runs: s.runs.iter().map(|r| run_record(r, floor.as_ref())).collect(),
        skipped: s.skipped.clone(),
        failed: s.failed.clone(),
        peers: s.peers.clone(),
        time_to_error,
        error_at_equal_time,
        headline: Headline {
            metric: Metric::RelMse.key().to_string(),
            rel_mse: rel,
            robust_rel_mse: robust,
            definition: HEADLINE_DEFINITION.to_string(),
        },
    }
}

/// What the headline ratios are.
const HEADLINE_DEFINITION: &str = "geometric mean over decomp's own errors (its Pareto front) of method time / \
    decomp time to reach them, over the targets where both are exact or interpolated and the target is not on the \
    noise floor; method time = preprocess + render seconds";

const CSV_HEADER: &str = "scene,method,settings,spp,seconds_total,seconds_preprocess,seconds_render,rel_mse,\
robust_rel_mse,mean_lum_ratio,mean_lum_ratio_unlit,on_noise_floor,far_samples,records,photons_stored,mean_viable_triangles,run";

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn csv_number(x: f64) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        String::new()
    }
}

fn csv_rows(s: &SceneResult, out: &mut String) {
    let floor = s.noise_floor();
    for r in &s.runs {
        let mut fields = vec![
            csv_field(&s.name),
            r.step.method.to_string(),
            csv_field(&r.step.settings()),
            r.step.spp.to_string(),
            csv_number(r.seconds_total),
            csv_number(r.seconds_preprocess),
            csv_number(r.seconds_render),
            csv_number(r.cmp.rel_mse),
            csv_number(r.cmp.robust_rel_mse),
            csv_number(r.cmp.mean_luminance_ratio),
            csv_number(r.cmp.mean_luminance_ratio_unlit),
            floor.as_ref().map_or(String::new(), |f| (r.cmp.rel_mse < FLOOR_FACTOR * f.rel_mse).to_string()),
        ];
        for c in CSV_COUNTS {
            fields.push(r.count(c).map_or(String::new(), csv_number));
        }
        fields.push(csv_field(&r.name));
        out.push_str(&fields.join(","));
        out.push('\n');
    }
}

pub(super) fn write_results<'a>(
    out: &Path,
    command: &[String],
    scenes: impl Iterator<Item = &'a SceneResult>,
) -> anyhow::Result<()> {
    let scenes: Vec<&SceneResult> = scenes.collect();
    let results =
        Results { command: command.to_vec(), scenes: scenes.iter().map(|s| scene_record(s)).collect() };
    let mut csv = format!("{CSV_HEADER}\n");
    for s in &scenes {
        csv_rows(s, &mut csv);
    }
    write_text(&out.join("results.json"), &serde_json::to_string_pretty(&results)?)?;
    write_text(&out.join("results.csv"), &csv)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_fields_are_quoted_when_needed() {
        assert_eq!(csv_field("a b"), "a b");
        assert_eq!(csv_field("a,\"b\""), "\"a,\"\"b\"\"\"");
    }
}
