//! The plain-text summary printed at the end of a bench.

use super::analysis::Metric;
use super::results::scene_record;
use super::{SceneResult, FLOOR_FACTOR, RUN_METHODS};
use crate::results::{ErrorEstimate, EstimateStatus, TimeEstimate};

// ---------------------------------------------------------------------------------------
// Summary

fn fmt_estimate(value: Option<f64>, status: EstimateStatus, unit: &str) -> String {
    match (status, value) {
        (EstimateStatus::Exact | EstimateStatus::Interpolated, Some(v)) => format!("{v:.3}{unit}"),
        (EstimateStatus::AtMost, Some(v)) => format!("<={v:.3}{unit}"),
        _ => "not reached".into(),
    }
}

fn fmt_time(e: Option<&TimeEstimate>) -> String {
    e.map_or("not reached".into(), |e| fmt_estimate(e.seconds, e.status, " s"))
}

fn fmt_error(e: Option<&ErrorEstimate>) -> String {
    e.map_or("not reached".into(), |e| fmt_estimate(e.error, e.status, ""))
}

fn fmt_ratio(v: Option<f64>) -> String {
    v.map_or("-".into(), |x| format!("{x:.2}"))
}

fn fmt_met(v: Option<bool>) -> &'static str {
    match v {
        Some(true) => "met",
        Some(false) => "not met",
        None => "undecided",
    }
}

/// A target as results.json writes it (10.0, 0.1).
fn fmt_target(v: Option<f64>) -> String {
    v.map_or("null".into(), |x| serde_json::Value::from(x).to_string())
}

/// A count that may be absent, as results.json writes it.
fn fmt_count(v: Option<u64>) -> String {
    v.map_or("null".into(), |n| n.to_string())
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
            outln!("   skipped {} ({})", r.run, r.reason);
        }
        for r in &s.failed {
            outln!("   failed  {}: {}", r.run, r.error);
        }
        for p in &s.peers {
            outln!("   peer {} ({}): {}", p.peer, p.status, p.note);
        }
        let record = scene_record(s);
        for metric in Metric::ALL {
            let rows = record.time_to_error.get(metric.key()).cloned().unwrap_or_default();
            if rows.is_empty() {
                continue;
            }
            outln!(
                "   method seconds to reach decomp's {} (log-log interpolated; '<=' bound):",
                metric.key()
            );
            let methods: Vec<&str> =
                RUN_METHODS.iter().copied().filter(|m| rows[0].seconds.contains_key(*m)).collect();
            out!("   {:<12} {:>11}", "from run", "target");
            for m in &methods {
                out!(" {:>13}", m);
            }
            outln!();
            for row in &rows {
                out!("   {:<12} {:>11.4e}", row.from_run, row.target);
                for m in &methods {
                    out!(" {:>13}", fmt_time(row.seconds.get(*m)));
                }
                outln!("{}", if row.on_noise_floor == Some(true) { "  (on the noise floor)" } else { "" });
            }
        }
        let rows = record.error_at_equal_time.get("rel_mse").cloned().unwrap_or_default();
        if !rows.is_empty() {
            outln!("   relMSE at decomp's times:");
            let methods: Vec<&str> =
                RUN_METHODS.iter().copied().filter(|m| rows[0].error.contains_key(*m)).collect();
            for row in &rows {
                out!("   {:>8.3} s", row.seconds);
                for m in &methods {
                    out!("  {m} {}", fmt_error(row.error.get(*m)));
                }
                outln!();
            }
        }
        let h = &record.headline;
        for (label, h) in [("relMSE", &h.rel_mse), ("robust relMSE", &h.robust_rel_mse)] {
            outln!(
                "   headline ({label}, time / decomp time at equal error): irrcache {} ({} targets), photon {} ({} targets), path {} ({} targets)",
                fmt_ratio(h.irrcache_over_decomp),
                h.irrcache_targets,
                fmt_ratio(h.photon_over_decomp),
                h.photon_targets,
                fmt_ratio(h.path_over_decomp),
                h.path_targets,
            );
            if let Some(ceiling) = h.irrcache_over_decomp_ceiling {
                outln!(
                    "   targets against irrcache ({label}): irrcache / decomp {} (target >= {}: {}); with the decomposition free (its phases and its share of the render) at most {} ({} targets); far-field samples / irrcache records at equal error {} ({} targets; target <= {}: {})",
                    fmt_ratio(h.irrcache_over_decomp),
                    fmt_target(h.irrcache_time_target),
                    fmt_met(h.irrcache_time_target_met.flatten()),
                    fmt_ratio(ceiling),
                    fmt_count(h.irrcache_ceiling_targets),
                    fmt_ratio(h.samples_over_records.flatten()),
                    fmt_count(h.samples_over_records_targets),
                    fmt_target(h.samples_over_records_target),
                    fmt_met(h.samples_target_met.flatten()),
                );
            }
            if let Some(mitsuba) = h.mitsuba_over_decomp {
                outln!(
                    "   headline ({label}, time / decomp time at equal error): mitsuba {} ({} targets)",
                    fmt_ratio(mitsuba),
                    fmt_count(h.mitsuba_targets)
                );
            }
            if let Some(error) = h.mitsuba_error_over_decomp {
                outln!(
                    "   headline ({label} at equal time, target mitsuba >= {}x decomp): mitsuba / decomp {} ({} targets), at least {} ({} targets with bounds): {}",
                    fmt_target(h.mitsuba_error_target),
                    fmt_ratio(error),
                    fmt_count(h.mitsuba_error_targets),
                    fmt_ratio(h.mitsuba_error_at_least.flatten()),
                    fmt_count(h.mitsuba_error_at_least_targets),
                    fmt_met(h.mitsuba_error_target_met.flatten())
                );
            }
        }
    }
    text
}
