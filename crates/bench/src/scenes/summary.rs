//! The plain-text summary printed at the end of a bench.

use serde_json::Value;

use super::analysis::Metric;
use super::results::scene_json;
use super::{SceneResult, FLOOR_FACTOR, RUN_METHODS};

// ---------------------------------------------------------------------------------------
// Summary

fn fmt_estimate(e: &Value, key: &str, unit: &str) -> String {
    let v = e[key].as_f64();
    match (e["status"].as_str(), v) {
        (Some("exact" | "interpolated"), Some(v)) => format!("{v:.3}{unit}"),
        (Some("at_most"), Some(v)) => format!("<={v:.3}{unit}"),
        _ => "not reached".into(),
    }
}

fn fmt_ratio(v: &Value) -> String {
    v.as_f64().map_or("-".into(), |x| format!("{x:.2}"))
}

fn fmt_met(v: &Value) -> &'static str {
    match v.as_bool() {
        Some(true) => "met",
        Some(false) => "not met",
        None => "undecided",
    }
}

/// The text summary of `results`, one block per scene, as `parallax bench` prints it.
pub(super) fn summary(results: &[SceneResult]) -> String {
    let mut text = String::new();
    // Writing to a String cannot fail.
    macro_rules! outln {
        ($($arg:tt)*) => {{
            use std::fmt::Write as _;
            let _ = writeln!(text, $($arg)*);
        }};
    }
    macro_rules! out {
        ($($arg:tt)*) => {{
            use std::fmt::Write as _;
            let _ = write!(text, $($arg)*);
        }};
    }
    for s in results {
        outln!("== {} ({})", s.name, s.scene.display());
        if let Some(e) = &s.error {
            outln!("   error: {e}");
        }
        let floor = s.noise_floor();
        if let Some(r) = &s.reference {
            outln!(
                "   reference {} ({}{}, {}x{})",
                r.path.display(),
                r.source,
                r.spp.map_or(String::new(), |n| format!(", {n} spp")),
                r.image.width,
                r.image.height
            );
        }
        match &floor {
            Some(f) => outln!(
                "   noise floor relMSE {:.3e}, robust {:.3e} ({}: {}); '*' = relMSE below {FLOOR_FACTOR}x floor",
                f.rel_mse, f.robust_rel_mse, f.kind, f.source
            ),
            None => outln!("   noise floor unknown"),
        }
        if s.runs.is_empty() {
            continue;
        }
        let most = s.runs.iter().map(|r| r.repeats.len()).max().unwrap_or(0);
        if most > 1 {
            outln!(
                "   times: the median of up to {most} repetitions per run (every repetition in results.json)"
            );
        }
        let w = s.runs.iter().map(|r| r.step.settings().len()).max().unwrap_or(0).max(8);
        outln!(
            "   {:<12} {:<w$} {:>8} {:>8} {:>8} {:>11} {:>11} {:>8} {:>8}",
            "run",
            "settings",
            "time s",
            "pre s",
            "total s",
            "relMSE",
            "robust",
            "lum",
            "unlit"
        );
        for r in &s.runs {
            let mark = floor.as_ref().is_some_and(|f| r.cmp.rel_mse < FLOOR_FACTOR * f.rel_mse);
            outln!(
                "   {:<12} {:<w$} {:>8.2} {:>8.2} {:>8.2} {:>11.4e} {:>11.4e} {:>8.4} {:>8.4}{}",
                r.name,
                r.step.settings(),
                r.seconds(),
                r.seconds_preprocess,
                r.seconds_total,
                r.cmp.rel_mse,
                r.cmp.robust_rel_mse,
                r.cmp.mean_luminance_ratio,
                r.cmp.mean_luminance_ratio_unlit,
                if mark { " *" } else { "" }
            );
            if r.repeats.len() > 1 {
                let times: Vec<String> = r.repeat_seconds().iter().map(|t| format!("{t:.2}")).collect();
                outln!("   {:<12} repetitions: {} s", "", times.join(", "));
            }
        }
        for r in &s.skipped {
            outln!(
                "   skipped {} ({})",
                r["run"].as_str().unwrap_or("?"),
                r["reason"].as_str().unwrap_or("")
            );
        }
        for r in &s.failed {
            outln!("   failed  {}: {}", r["run"].as_str().unwrap_or("?"), r["error"].as_str().unwrap_or(""));
        }
        for p in &s.peers {
            outln!(
                "   peer {} ({}): {}",
                p["peer"].as_str().unwrap_or("?"),
                p["status"].as_str().unwrap_or("?"),
                p["note"].as_str().unwrap_or("")
            );
        }
        let json = scene_json(s);
        for metric in Metric::ALL {
            let rows = json["time_to_error"][metric.key()].as_array().cloned().unwrap_or_default();
            if rows.is_empty() {
                continue;
            }
            outln!(
                "   method seconds to reach decomp's {} (log-log interpolated; '<=' bound):",
                metric.key()
            );
            let methods: Vec<&str> =
                RUN_METHODS.iter().copied().filter(|m| rows[0]["seconds"].get(m).is_some()).collect();
            out!("   {:<12} {:>11}", "from run", "target");
            for m in &methods {
                out!(" {:>13}", m);
            }
            outln!();
            for row in &rows {
                out!(
                    "   {:<12} {:>11.4e}",
                    row["from_run"].as_str().unwrap_or(""),
                    row["target"].as_f64().unwrap_or(f64::NAN)
                );
                for m in &methods {
                    out!(" {:>13}", fmt_estimate(&row["seconds"][*m], "seconds", " s"));
                }
                outln!("{}", if row["on_noise_floor"] == true { "  (on the noise floor)" } else { "" });
            }
        }
        let rows = json["error_at_equal_time"]["rel_mse"].as_array().cloned().unwrap_or_default();
        if !rows.is_empty() {
            outln!("   relMSE at decomp's times:");
            let methods: Vec<&str> =
                RUN_METHODS.iter().copied().filter(|m| rows[0]["error"].get(m).is_some()).collect();
            for row in &rows {
                out!("   {:>8.3} s", row["seconds"].as_f64().unwrap_or(f64::NAN));
                for m in &methods {
                    out!("  {m} {}", fmt_estimate(&row["error"][*m], "error", ""));
                }
                outln!();
            }
        }
        let h = &json["headline"];
        for (label, h) in [("relMSE", h), ("robust relMSE", &h["robust_rel_mse"])] {
            outln!(
                "   headline ({label}, time / decomp time at equal error): irrcache {} ({} targets), photon {} ({} targets), path {} ({} targets)",
                fmt_ratio(&h["irrcache_over_decomp"]),
                h["irrcache_targets"],
                fmt_ratio(&h["photon_over_decomp"]),
                h["photon_targets"],
                fmt_ratio(&h["path_over_decomp"]),
                h["path_targets"],
            );
            if h.get("irrcache_over_decomp_ceiling").is_some() {
                outln!(
                    "   targets against irrcache ({label}): irrcache / decomp {} (target >= {}: {}); with the decomposition free (its phases and its share of the render) at most {} ({} targets); far-field samples / irrcache records at equal error {} ({} targets; target <= {}: {})",
                    fmt_ratio(&h["irrcache_over_decomp"]),
                    h["irrcache_time_target"],
                    fmt_met(&h["irrcache_time_target_met"]),
                    fmt_ratio(&h["irrcache_over_decomp_ceiling"]),
                    h["irrcache_ceiling_targets"],
                    fmt_ratio(&h["samples_over_records"]),
                    h["samples_over_records_targets"],
                    h["samples_over_records_target"],
                    fmt_met(&h["samples_target_met"]),
                );
            }
            if h.get("mitsuba_over_decomp").is_some() {
                outln!(
                    "   headline ({label}, time / decomp time at equal error): mitsuba {} ({} targets)",
                    fmt_ratio(&h["mitsuba_over_decomp"]),
                    h["mitsuba_targets"]
                );
            }
            if h.get("mitsuba_error_over_decomp").is_some() {
                outln!(
                    "   headline ({label} at equal time, target mitsuba >= {}x decomp): mitsuba / decomp {} ({} targets), at least {} ({} targets with bounds): {}",
                    h["mitsuba_error_target"],
                    fmt_ratio(&h["mitsuba_error_over_decomp"]),
                    h["mitsuba_error_targets"],
                    fmt_ratio(&h["mitsuba_error_at_least"]),
                    h["mitsuba_error_at_least_targets"],
                    fmt_met(&h["mitsuba_error_target_met"])
                );
            }
        }
    }
    text
}
