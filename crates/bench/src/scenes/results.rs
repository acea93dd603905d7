//! `OUT/results.json` and `OUT/results.csv`, rewritten atomically after every run.

use std::path::Path;

use serde_json::{json, Map, Value};

use super::analysis::{analyse, Metric};
use super::execute::Run;
use super::reference::NoiseFloor;
use super::{write_text, SceneResult, FLOOR_FACTOR};

/// Counts copied into results.csv (empty when the method has none).
const CSV_COUNTS: [&str; 4] = ["far_samples", "records", "photons_stored", "mean_viable_triangles"];

// ---------------------------------------------------------------------------------------
// Results files

fn run_json(r: &Run, floor: Option<&NoiseFloor>) -> Value {
    let set: Map<String, Value> = r.step.set.iter().map(|(k, v)| (k.clone(), json!(v))).collect();
    json!({
        "run": r.name,
        "method": r.step.method,
        "variant": r.step.variant,
        "settings": r.step.settings(),
        "set": set,
        "spp": r.step.spp,
        "spp_done": r.spp_done,
        "image": r.image,
        "stats": r.stats,
        "seconds_total": r.seconds_total,
        "seconds_preprocess": r.seconds_preprocess,
        "seconds_render": r.seconds_render,
        "seconds_method": r.seconds(),
        "seconds_method_repeats": r.repeat_seconds(),
        "phases": r.phases,
        "rel_mse": r.cmp.rel_mse,
        "robust_rel_mse": r.cmp.robust_rel_mse,
        "mean_lum_ratio": r.cmp.mean_luminance_ratio,
        "mean_lum_error": r.cmp.mean_luminance_ratio - 1.0,
        "mean_lum_ratio_unlit": r.cmp.mean_luminance_ratio_unlit,
        "bright_pixels": r.cmp.bright_pixels,
        "nonfinite_pixels": r.cmp.nonfinite_pixels,
        "on_noise_floor": floor.map(|f| r.cmp.rel_mse < FLOOR_FACTOR * f.rel_mse),
        "robust_on_noise_floor": floor.map(|f| r.cmp.robust_rel_mse < FLOOR_FACTOR * f.robust_rel_mse),
        "counts": r.counts,
    })
}

pub(super) fn scene_json(s: &SceneResult) -> Value {
    let floor = s.noise_floor();
    let mut tte = Map::new();
    let mut eat = Map::new();
    let mut headline = Map::new();
    headline.insert("metric".into(), json!("rel_mse"));
    for metric in Metric::ALL {
        let (t, e, h) = analyse(s, metric);
        tte.insert(metric.key().into(), t);
        eat.insert(metric.key().into(), e);
        match metric {
            Metric::RelMse => headline.extend(h),
            Metric::Robust => {
                headline.insert(metric.key().into(), Value::Object(h));
            }
        }
    }
    headline.insert(
        "definition".into(),
        json!("geometric mean over decomp's own errors (its Pareto front) of method time / decomp time to reach them, \
               over the targets where both are exact or interpolated and the target is not on the noise floor; \
               method time = preprocess + render seconds"),
    );
    json!({
        "name": s.name,
        "scene": s.scene,
        "error": s.error,
        "reference": s.reference.as_ref().map(|r| json!({
            "path": r.path, "source": r.source, "spp": r.spp, "resolution": [r.image.width, r.image.height],
        })),
        "noise_floor": floor.as_ref().map(NoiseFloor::to_json),
        "runs": s.runs.iter().map(|r| run_json(r, floor.as_ref())).collect::<Vec<_>>(),
        "skipped": s.skipped,
        "failed": s.failed,
        "peers": s.peers,
        "time_to_error": tte,
        "error_at_equal_time": eat,
        "headline": headline,
    })
}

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
            fields.push(r.counts.get(c).and_then(Value::as_f64).map_or(String::new(), csv_number));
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
    let v = json!({
        "command": command,
        "scenes": scenes.iter().map(|s| scene_json(s)).collect::<Vec<_>>(),
    });
    let mut csv = format!("{CSV_HEADER}\n");
    for s in &scenes {
        csv_rows(s, &mut csv);
    }
    write_text(&out.join("results.json"), &serde_json::to_string_pretty(&v)?)?;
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
