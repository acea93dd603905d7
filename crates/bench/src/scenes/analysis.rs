//! Equal-error analysis of one scene's runs: each method's Pareto front, time to reach
//! decomp's errors and error at decomp's times by log-log interpolation, and the headline
//! ratios (definitions in the [`super`] module docs, "Interpolation").

use parallax_core::image::metrics;
use std::collections::BTreeMap;

use crate::results::{
    ErrorEstimate, EstimateStatus, MetricHeadline, Ratio, RatioStatus, TimeBudget, TimeEstimate, TimeTarget,
};

use super::execute::Run;
use super::mitsuba::{MITSUBA, MITSUBA_ERROR_TARGET};
use super::targets;
use super::{SceneResult, FLOOR_FACTOR, RUN_METHODS};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Metric {
    RelMse,
    Robust,
}

impl Metric {
    pub(super) const ALL: [Metric; 2] = [Metric::RelMse, Metric::Robust];

    pub(super) fn key(self) -> &'static str {
        match self {
            Metric::RelMse => "rel_mse",
            Metric::Robust => "robust_rel_mse",
        }
    }

    pub(super) fn of(self, c: &metrics::Comparison) -> f64 {
        match self {
            Metric::RelMse => c.rel_mse,
            Metric::Robust => c.robust_rel_mse,
        }
    }
}

// ---------------------------------------------------------------------------------------
// Equal-error analysis

/// One run as a point of a method's time-error curve.
#[derive(Clone, Debug)]
struct Point {
    pub(super) seconds: f64,
    pub(super) error: f64,
    pub(super) run: String,
}

/// The Pareto front of `method`'s runs: by increasing time, each strictly better than every
/// faster run.
fn front(runs: &[Run], method: &str, metric: Metric) -> Vec<Point> {
    let mut points: Vec<Point> = runs
        .iter()
        .filter(|r| r.step.method == method)
        .map(|r| Point { seconds: r.seconds(), error: metric.of(&r.cmp), run: r.name.clone() })
        .filter(|p| p.seconds.is_finite() && p.error.is_finite())
        .collect();
    points.sort_by(|a, b| a.seconds.total_cmp(&b.seconds).then(a.error.total_cmp(&b.error)));
    let mut out: Vec<Point> = Vec::new();
    for p in points {
        if out.last().is_none_or(|best| p.error < best.error) {
            out.push(p);
        }
    }
    out
}

type Status = EstimateStatus;

#[derive(Clone, Copy, Debug)]
struct Estimate {
    pub(super) value: Option<f64>,
    pub(super) status: Status,
    /// For `NotReached`: the slowest run's time (time to error) or the fastest run's time
    /// (error at time).
    pub(super) bound: Option<f64>,
}

impl Estimate {
    /// As a time to an error; the bound is the slowest run's time.
    fn as_time(self) -> TimeEstimate {
        let bound = self.bound.filter(|_| self.status == Status::NotReached);
        TimeEstimate { seconds: self.value, status: self.status, slowest_run_seconds: bound }
    }

    /// As an error at a time; the bound is the fastest run's time.
    fn as_error(self) -> ErrorEstimate {
        let bound = self.bound.filter(|_| self.status == Status::NotReached);
        ErrorEstimate { error: self.value, status: self.status, fastest_run_seconds: bound }
    }
}

/// y at x on the line through (x0, y0) and (x1, y1) in log-log space.
fn log_lerp(x0: f64, y0: f64, x1: f64, y1: f64, x: f64) -> f64 {
    let l = |v: f64| v.max(f64::MIN_POSITIVE).ln();
    let t = (l(x) - l(x0)) / (l(x1) - l(x0));
    (l(y0) + t * (l(y1) - l(y0))).exp()
}

/// Method time to reach `error` along `front`.
fn time_to_error(front: &[Point], error: f64) -> Estimate {
    let Some(i) = front.iter().position(|p| p.error <= error) else {
        return Estimate { value: None, status: Status::NotReached, bound: front.last().map(|p| p.seconds) };
    };
    let p = &front[i];
    if p.error == error {
        Estimate { value: Some(p.seconds), status: Status::Exact, bound: None }
    } else if i == 0 {
        Estimate { value: Some(p.seconds), status: Status::AtMost, bound: None }
    } else {
        let q = &front[i - 1];
        let t = log_lerp(q.error, q.seconds, p.error, p.seconds, error);
        Estimate { value: Some(t), status: Status::Interpolated, bound: None }
    }
}

/// Error reached in `seconds` of method time along `front`.
fn error_at_time(front: &[Point], seconds: f64) -> Estimate {
    let Some(i) = front.iter().rposition(|p| p.seconds <= seconds) else {
        return Estimate { value: None, status: Status::NotReached, bound: front.first().map(|p| p.seconds) };
    };
    let p = &front[i];
    if p.seconds == seconds {
        Estimate { value: Some(p.error), status: Status::Exact, bound: None }
    } else if i + 1 == front.len() {
        Estimate { value: Some(p.error), status: Status::AtMost, bound: None }
    } else {
        let q = &front[i + 1];
        let e = log_lerp(p.seconds, p.error, q.seconds, q.error, seconds);
        Estimate { value: Some(e), status: Status::Interpolated, bound: None }
    }
}

/// A method's value over decomp's, as a number with what it means.
fn ratio(m: Estimate, d: Estimate) -> Ratio {
    let Some(dv) = d.value.filter(|v| *v > 0.0 && d.status.measured()) else {
        return Ratio::UNKNOWN;
    };
    match (m.status, m.value, m.bound) {
        (s, Some(v), _) if s.measured() => Ratio { value: Some(v / dv), status: RatioStatus::Measured },
        (Status::AtMost, Some(v), _) => Ratio { value: Some(v / dv), status: RatioStatus::AtMost },
        (Status::NotReached, _, Some(b)) => Ratio { value: Some(b / dv), status: RatioStatus::AtLeast },
        _ => Ratio::UNKNOWN,
    }
}

/// The comparisons of one scene for one metric: (time_to_error, error_at_equal_time,
/// headline ratios per method with the number of targets used).
pub(super) fn analyse(
    scene: &SceneResult,
    metric: Metric,
) -> (Vec<TimeTarget>, Vec<TimeBudget>, MetricHeadline) {
    let floor = scene.noise_floor();
    let fronts: Vec<(&str, Vec<Point>)> =
        RUN_METHODS.iter().map(|m| (*m, front(&scene.runs, m, metric))).collect();
    let decomp = &fronts.iter().find(|(m, _)| *m == "decomp").expect("decomp is a method").1;
    let others: Vec<&(&str, Vec<Point>)> =
        fronts.iter().filter(|(m, f)| *m != "decomp" && !f.is_empty()).collect();

    let irrcache_front =
        fronts.iter().find(|(m, _)| *m == "irrcache").map(|(_, f)| f.as_slice()).unwrap_or(&[]);
    let run_named = |name: &str| scene.runs.iter().find(|r| r.name == name);

    let mut log_ratios: Vec<(&str, Vec<f64>)> = others.iter().map(|(m, _)| (*m, Vec::new())).collect();
    let (mut ceiling_logs, mut samples_logs) = (Vec::new(), Vec::new());
    let mut tte = Vec::new();
    for target in decomp {
        let on_floor = floor.as_ref().map(|f| target.error < FLOOR_FACTOR * f.of(metric));
        let d = time_to_error(decomp, target.error);
        let mut methods = BTreeMap::new();
        let mut ratios = BTreeMap::new();
        methods.insert("decomp".to_string(), d.as_time());
        for (m, f) in &others {
            let e = time_to_error(f, target.error);
            methods.insert(m.to_string(), e.as_time());
            let r = ratio(e, d);
            if r.status == RatioStatus::Measured && on_floor != Some(true) {
                if let Some(v) = r.value.filter(|v| *v > 0.0) {
                    log_ratios.iter_mut().find(|(k, _)| k == m).expect("listed").1.push(v.ln());
                }
            }
            ratios.insert(m.to_string(), r);
        }
        let mut entry = TimeTarget {
            target: target.error,
            from_run: target.run.clone(),
            on_noise_floor: on_floor,
            seconds: methods,
            ratio_over_decomp: ratios,
            irrcache_targets: None,
        };
        if let Some(run) = run_named(&target.run).filter(|_| !irrcache_front.is_empty()) {
            let irrcache = time_to_error(irrcache_front, target.error);
            let seconds = irrcache.value.filter(|_| irrcache.status.measured());
            let reaching =
                irrcache_front.iter().find(|p| p.error <= target.error).and_then(|p| run_named(&p.run));
            let (value, checks) = targets::check(run, seconds, reaching);
            if on_floor != Some(true) && seconds.is_some() {
                ceiling_logs.extend(checks.ceiling_log);
                samples_logs.extend(checks.samples_log);
            }
            entry.irrcache_targets = Some(value);
        }
        tte.push(entry);
    }

    // Logs of Mitsuba's error over decomp's at decomp's times: measured, and measured or a
    // lower bound.
    let mut peer_measured = Vec::new();
    let mut peer_at_least = Vec::new();
    let mut eat = Vec::new();
    for at in decomp {
        let d = error_at_time(decomp, at.seconds);
        let on_floor = floor.as_ref().is_some_and(|f| at.error < FLOOR_FACTOR * f.of(metric));
        let mut methods = BTreeMap::new();
        let mut ratios = BTreeMap::new();
        methods.insert("decomp".to_string(), d.as_error());
        for (m, f) in &others {
            let e = error_at_time(f, at.seconds);
            methods.insert(m.to_string(), e.as_error());
            let r = match (e.status, e.value, d.value) {
                (s, Some(v), Some(dv)) if s.measured() && dv > 0.0 => {
                    Ratio { value: Some(v / dv), status: RatioStatus::Measured }
                }
                (Status::AtMost, Some(v), Some(dv)) if dv > 0.0 => {
                    Ratio { value: Some(v / dv), status: RatioStatus::AtMost }
                }
                // Faster than the method's fastest run: with less time its error is no lower.
                (Status::NotReached, _, Some(dv)) if dv > 0.0 && !f.is_empty() => {
                    Ratio { value: Some(f[0].error / dv), status: RatioStatus::AtLeast }
                }
                _ => Ratio::UNKNOWN,
            };
            if *m == MITSUBA && !on_floor {
                if let Some(v) = r.value.filter(|v| *v > 0.0) {
                    match r.status {
                        RatioStatus::Measured => {
                            peer_measured.push(v.ln());
                            peer_at_least.push(v.ln());
                        }
                        RatioStatus::AtLeast => peer_at_least.push(v.ln()),
                        _ => {}
                    }
                }
            }
            ratios.insert(m.to_string(), r);
        }
        eat.push(TimeBudget {
            seconds: at.seconds,
            from_run: at.run.clone(),
            on_noise_floor: floor.as_ref().map(|_| on_floor),
            error: methods,
            ratio_over_decomp: ratios,
        });
    }

    let mean = |m: &str| {
        let logs = log_ratios.iter().find(|(k, _)| *k == m).map(|(_, v)| v.as_slice()).unwrap_or(&[]);
        (geometric_mean(logs), logs.len() as u64)
    };
    let (irrcache, irrcache_targets) = mean("irrcache");
    let (photon, photon_targets) = mean("photon");
    let (path, path_targets) = mean("path");
    let mut headline = MetricHeadline {
        irrcache_over_decomp: irrcache,
        irrcache_targets,
        photon_over_decomp: photon,
        photon_targets,
        path_over_decomp: path,
        path_targets,
        mitsuba_over_decomp: None,
        mitsuba_targets: None,
        irrcache_time_target: None,
        irrcache_time_target_met: None,
        irrcache_over_decomp_ceiling: None,
        irrcache_ceiling_targets: None,
        samples_over_records: None,
        samples_over_records_targets: None,
        samples_over_records_target: None,
        samples_target_met: None,
        mitsuba_error_over_decomp: None,
        mitsuba_error_targets: None,
        mitsuba_error_at_least: None,
        mitsuba_error_at_least_targets: None,
        mitsuba_error_target: None,
        mitsuba_error_target_met: None,
    };
    let peers = !scene.peers.is_empty();
    if peers {
        let (mitsuba, targets) = mean(MITSUBA);
        headline.mitsuba_over_decomp = Some(mitsuba);
        headline.mitsuba_targets = Some(targets);
    }
    if !irrcache_front.is_empty() {
        targets::headline(&mut headline, &ceiling_logs, &samples_logs);
    }
    if peers {
        let measured = geometric_mean(&peer_measured);
        let at_least = geometric_mean(&peer_at_least);
        let met = match (at_least, measured) {
            (Some(b), _) if b >= MITSUBA_ERROR_TARGET => Some(true),
            (_, Some(m)) if peer_at_least.len() == peer_measured.len() => Some(m >= MITSUBA_ERROR_TARGET),
            _ => None,
        };
        headline.mitsuba_error_over_decomp = Some(measured);
        headline.mitsuba_error_targets = Some(peer_measured.len() as u64);
        headline.mitsuba_error_at_least = Some(at_least);
        headline.mitsuba_error_at_least_targets = Some(peer_at_least.len() as u64);
        headline.mitsuba_error_target = Some(MITSUBA_ERROR_TARGET);
        headline.mitsuba_error_target_met = Some(met);
    }
    (tte, eat, headline)
}

/// exp of the mean of `logs`; `None` when empty.
pub(super) fn geometric_mean(logs: &[f64]) -> Option<f64> {
    (!logs.is_empty()).then(|| (logs.iter().sum::<f64>() / logs.len() as f64).exp())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pts(v: &[(f64, f64)]) -> Vec<Point> {
        v.iter().map(|&(seconds, error)| Point { seconds, error, run: String::new() }).collect()
    }

    #[test]
    fn time_to_error_interpolates_in_log_log_space() {
        // error ∝ 1/time: halfway in log error is halfway in log time.
        let f = pts(&[(1.0, 0.1), (4.0, 0.025)]);
        let e = time_to_error(&f, 0.05);
        assert_eq!(e.status, Status::Interpolated);
        assert!((e.value.unwrap() - 2.0).abs() < 1e-12);
        assert_eq!(time_to_error(&f, 0.1).status, Status::Exact);
        assert_eq!(time_to_error(&f, 0.5).status, Status::AtMost);
        let n = time_to_error(&f, 0.01);
        assert_eq!((n.status, n.bound), (Status::NotReached, Some(4.0)));
        let e = error_at_time(&f, 2.0);
        assert_eq!(e.status, Status::Interpolated);
        assert!((e.value.unwrap() - 0.05).abs() < 1e-12);
        assert_eq!(error_at_time(&f, 8.0).status, Status::AtMost);
        assert_eq!(error_at_time(&f, 0.5).status, Status::NotReached);
    }
}
