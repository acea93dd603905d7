//! The decomposition's two targets against `irrcache`, per decomp target error, and how far the
//! decomposition itself could move the first one.
//!
//! * **Time:** decomp takes at most 1/[`IRRCACHE_TIME_TARGET`] of irrcache's time to reach
//!   the same error (`irrcache_over_decomp` ≥ 10).
//! * **Ceiling:** the ratio decomp would have if the decomposition took no time at all:
//!   its phases ([`DECOMPOSITION_PHASES`]: far-field build, near-field mesh, the pixels'
//!   near sums) and its per-sample estimate inside the render phase (the far-field lookups
//!   and the near sums no pixel served, the count [`RENDER_DECOMPOSITION_COUNT`]). That is
//!   irrcache's time over what is left of decomp's: its photon map, shading points, and the
//!   render pass's camera paths with their direct light. A ceiling below the target says
//!   that no speed-up of the far and near fields can meet it on that scene: the rest of
//!   decomp's time, which irrcache spends too, already exceeds a tenth of irrcache's.
//! * **Samples:** decomp's far-field samples over the records of irrcache's cheapest run
//!   that reaches decomp's error (its first front point at or below it), at most
//!   [`SAMPLES_OVER_RECORDS_TARGET`].
//!
//! Headline values are geometric means over the targets where irrcache's time is measured
//! (exact or interpolated) and the target is not on the noise floor, as for the other
//! headline ratios.

use super::analysis::geometric_mean;
use super::execute::Run;
use crate::results::{IrrcacheTargets, MetricHeadline};

/// The time target: irrcache's time over decomp's at equal error, at least.
pub(super) const IRRCACHE_TIME_TARGET: f64 = 10.0;

/// The samples target: decomp's far-field samples over irrcache's records at equal error, at most.
pub(super) const SAMPLES_OVER_RECORDS_TARGET: f64 = 0.1;

/// The `--stats` phases that only the decomposition has.
pub(super) const DECOMPOSITION_PHASES: [&str; 3] = ["far_field", "near_field", "pixel_near"];

/// The `--stats` count of the decomposition's time inside the render phase (wall-time
/// equivalent).
pub(super) const RENDER_DECOMPOSITION_COUNT: &str = "render_decomposition_seconds";

/// Method seconds of `run` outside [`DECOMPOSITION_PHASES`] and outside the
/// decomposition's share of the render phase.
fn seconds_outside_decomposition(run: &Run) -> f64 {
    let own: f64 = DECOMPOSITION_PHASES.iter().filter_map(|k| run.phases.get(*k)).sum();
    let in_render = run.count(RENDER_DECOMPOSITION_COUNT).unwrap_or(0.0);
    run.seconds() - own - in_render
}

/// One decomp target's checks, with the logs the headline averages.
pub(super) struct TargetChecks {
    pub(super) ceiling_log: Option<f64>,
    pub(super) samples_log: Option<f64>,
}

/// The checks of the target set by `decomp_run`: `irrcache_seconds` is irrcache's time to
/// its error when measured, `irrcache_reaching` the cheapest irrcache run at or below it.
/// Returns the per-target record and the logs to average.
pub(super) fn check(
    decomp_run: &Run,
    irrcache_seconds: Option<f64>,
    irrcache_reaching: Option<&Run>,
) -> (IrrcacheTargets, TargetChecks) {
    let outside = seconds_outside_decomposition(decomp_run);
    let ceiling = irrcache_seconds.filter(|_| outside > 0.0).map(|ic| ic / outside);

    let count = |run: &Run, key: &str| run.count(key).filter(|v| *v > 0.0);
    let samples = count(decomp_run, "far_samples");
    let records = irrcache_reaching.and_then(|r| count(r, "records"));
    let samples_over_records = samples.zip(records).map(|(s, r)| s / r);
    let checks = TargetChecks {
        ceiling_log: ceiling.filter(|c| *c > 0.0).map(f64::ln),
        samples_log: samples_over_records.map(f64::ln),
    };

    let value = IrrcacheTargets {
        decomp_seconds_outside_decomposition: outside,
        irrcache_over_decomp_ceiling: ceiling,
        far_samples: samples,
        irrcache_records: records,
        records_from_run: irrcache_reaching.map(|r| r.name.clone()),
        samples_over_records,
    };
    (value, checks)
}

/// Adds the targets' headline values: `irrcache_over_decomp` (already in `headline`)
/// against the time target, the mean ceiling, and the mean samples over records.
pub(super) fn headline(headline: &mut MetricHeadline, ceiling_logs: &[f64], samples_logs: &[f64]) {
    let ratio = headline.irrcache_over_decomp;
    headline.irrcache_time_target = Some(IRRCACHE_TIME_TARGET);
    headline.irrcache_time_target_met = Some(ratio.map(|r| r >= IRRCACHE_TIME_TARGET));
    headline.irrcache_over_decomp_ceiling = Some(geometric_mean(ceiling_logs));
    headline.irrcache_ceiling_targets = Some(ceiling_logs.len() as u64);
    let samples = geometric_mean(samples_logs);
    headline.samples_over_records = Some(samples);
    headline.samples_over_records_targets = Some(samples_logs.len() as u64);
    headline.samples_over_records_target = Some(SAMPLES_OVER_RECORDS_TARGET);
    headline.samples_target_met = Some(samples.map(|s| s <= SAMPLES_OVER_RECORDS_TARGET));
}

#[cfg(test)]
mod tests {
    use std::path::PathBuf;

    use super::super::analysis::{analyse, Metric};
    use super::super::execute::Run;
    use super::super::SceneResult;
    use crate::results::CountValue;

    fn with(mut run: Run, phases: &[(&str, f64)], counts: &[(&str, f64)]) -> Run {
        run.phases = phases.iter().map(|(k, v)| (k.to_string(), *v)).collect();
        run.counts = counts.iter().map(|(k, v)| (k.to_string(), CountValue::Number(*v))).collect();
        run
    }

    #[test]
    fn targets_take_irrcache_at_decomps_error_and_decomp_without_its_own_phases() {
        // decomp: relMSE 0.01 in 1 s, 0.7 s of it in the decomposition's phases and 0.05 s
        // in its share of the render phase.
        let decomp = with(
            Run::for_tests("decomp", 1, 0.8, 0.2, 0.01),
            &[
                ("photons", 0.1),
                ("far_field", 0.5),
                ("near_field", 0.1),
                ("pixel_near", 0.1),
                ("render", 0.2),
            ],
            &[("far_samples", 400.0), ("render_decomposition_seconds", 0.05)],
        );
        // irrcache: 0.02 in 1 s with 1000 records, 0.005 in 4 s with 3000: it reaches 0.01
        // halfway in log-log, at 2 s, and its first run at or below 0.01 is the second.
        let fast = with(Run::for_tests("irrcache", 1, 0.5, 0.5, 0.02), &[], &[("records", 1000.0)]);
        let slow = with(Run::for_tests("irrcache", 2, 1.0, 3.0, 0.005), &[], &[("records", 3000.0)]);
        let scene = SceneResult {
            name: "box".into(),
            scene: PathBuf::new(),
            reference: None,
            runs: vec![decomp, fast, slow],
            skipped: Vec::new(),
            failed: Vec::new(),
            peers: Vec::new(),
            error: None,
        };
        let (tte, _, headline) = analyse(&scene, Metric::RelMse);
        let t = tte[0].irrcache_targets.as_ref().expect("irrcache ran");
        let close = |v: Option<f64>, want: f64| (v.unwrap() - want).abs() < 1e-9;
        assert!(close(Some(t.decomp_seconds_outside_decomposition), 0.25), "{t:?}");
        assert!(close(t.irrcache_over_decomp_ceiling, 2.0 / 0.25), "{t:?}");
        assert_eq!(t.records_from_run.as_deref(), Some("irrcache-2"));
        assert!(close(t.samples_over_records, 400.0 / 3000.0), "{t:?}");
        assert!(close(headline.irrcache_over_decomp, 2.0));
        assert_eq!(headline.irrcache_time_target_met, Some(Some(false)));
        assert!(close(headline.irrcache_over_decomp_ceiling.flatten(), 2.0 / 0.25));
        assert!(close(headline.samples_over_records.flatten(), 400.0 / 3000.0));
        assert_eq!(headline.samples_target_met, Some(Some(false)));
    }
}
