//! `OUT/results.json` as types: what the scene bench writes after every run and what the
//! report and the summary read. Field names are the file's keys; a field that older files
//! lack, or that only some benches have, is optional, so every committed results folder
//! still reads (a test reads each one and writes it back unchanged).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::Context;
use serde::{Deserialize, Deserializer, Serialize};

/// The whole file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Results {
    /// The command line that ran the bench.
    pub command: Vec<String>,
    pub scenes: Vec<SceneRecord>,
}

impl Results {
    pub fn read(path: &Path) -> anyhow::Result<Results> {
        let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneRecord {
    /// The scene's folder name in OUT.
    pub name: String,
    pub scene: PathBuf,
    /// Why the scene could not be benchmarked (or stopped early).
    pub error: Option<String>,
    pub reference: Option<ReferenceRecord>,
    pub noise_floor: Option<FloorRecord>,
    pub runs: Vec<RunRecord>,
    pub skipped: Vec<SkipRecord>,
    pub failed: Vec<FailRecord>,
    /// One entry per `--compare-with` peer.
    pub peers: Vec<PeerRecord>,
    /// Per metric key (`rel_mse`, `robust_rel_mse`): each method's time to reach decomp's
    /// errors.
    pub time_to_error: BTreeMap<String, Vec<TimeTarget>>,
    /// Per metric key: each method's error at decomp's times.
    pub error_at_equal_time: BTreeMap<String, Vec<TimeBudget>>,
    pub headline: Headline,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReferenceRecord {
    pub path: PathBuf,
    /// `given`, `beside the scene`, `rendered`, …
    pub source: String,
    pub spp: Option<u64>,
    pub resolution: [u32; 2],
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FloorRecord {
    #[serde(deserialize_with = "nan_if_null")]
    pub rel_mse: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub robust_rel_mse: f64,
    /// `measured` (an independent render) or `estimate`.
    pub kind: String,
    pub source: String,
    /// A run is on the floor below this multiple of it.
    pub flag_below: f64,
}

/// A count in a run's statistics: a number, or for a peer a word (its renderer).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum CountValue {
    Integer(i64),
    Number(f64),
    Text(String),
}

impl CountValue {
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            CountValue::Integer(i) => Some(*i as f64),
            CountValue::Number(x) => Some(*x),
            CountValue::Text(_) => None,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// `METHOD-K`, unique in the scene.
    pub run: String,
    pub method: String,
    /// What the step varies, for people ("spp 16").
    pub variant: String,
    /// The step's settings as one string ("spp=16 threshold=0.05").
    pub settings: String,
    pub set: BTreeMap<String, String>,
    pub spp: u32,
    pub spp_done: u64,
    pub image: PathBuf,
    pub stats: PathBuf,
    #[serde(deserialize_with = "nan_if_null")]
    pub seconds_total: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub seconds_preprocess: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub seconds_render: f64,
    /// Preprocess + render: the time the analysis uses.
    #[serde(deserialize_with = "nan_if_null")]
    pub seconds_method: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seconds_method_repeats: Option<Vec<f64>>,
    pub phases: BTreeMap<String, f64>,
    #[serde(deserialize_with = "nan_if_null")]
    pub rel_mse: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub robust_rel_mse: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub mean_lum_ratio: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub mean_lum_error: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean_lum_ratio_unlit: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bright_pixels: Option<u64>,
    pub nonfinite_pixels: u64,
    pub on_noise_floor: Option<bool>,
    pub robust_on_noise_floor: Option<bool>,
    pub counts: BTreeMap<String, CountValue>,
}

impl RunRecord {
    /// A numeric count, if the run has it.
    pub fn count(&self, key: &str) -> Option<f64> {
        self.counts.get(key).and_then(CountValue::as_f64)
    }

    /// The run's value of `metric` (`rel_mse` or `robust_rel_mse`).
    pub fn error(&self, metric: &str) -> f64 {
        match metric {
            "robust_rel_mse" => self.robust_rel_mse,
            _ => self.rel_mse,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SkipRecord {
    pub run: String,
    pub method: String,
    pub settings: String,
    pub reason: String,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FailRecord {
    pub run: String,
    pub method: String,
    pub settings: String,
    pub error: String,
}

/// A peer renderer's entry: whether it ran, and how.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PeerRecord {
    pub peer: String,
    /// `ran`, `absent`, `no_targets`, `failed`.
    pub status: String,
    pub note: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub version: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub variant: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub script: Option<PathBuf>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub python: Option<PathBuf>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pass_spp: Option<u32>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub import_seconds: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_counted: Option<String>,
}

impl PeerRecord {
    /// A peer that could not run, and why.
    pub fn absent(peer: &str, note: &str) -> Self {
        PeerRecord {
            peer: peer.to_string(),
            status: "absent".to_string(),
            note: note.to_string(),
            version: None,
            variant: None,
            script: None,
            python: None,
            pass_spp: None,
            import_seconds: None,
            time_counted: None,
        }
    }
}

/// How an estimate was reached.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EstimateStatus {
    /// A run sits exactly there.
    Exact,
    /// Log-log interpolation between two bracketing runs.
    Interpolated,
    /// Beyond the ladder on the good side: the value is a bound (at most).
    AtMost,
    /// Beyond the ladder on the bad side: unknown (the bound says how far the ladder got).
    NotReached,
}

impl EstimateStatus {
    pub fn measured(self) -> bool {
        matches!(self, EstimateStatus::Exact | EstimateStatus::Interpolated)
    }
}

/// A method's time to reach an error.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TimeEstimate {
    pub seconds: Option<f64>,
    pub status: EstimateStatus,
    /// With `not_reached`: the method's slowest run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slowest_run_seconds: Option<f64>,
}

/// A method's error at a time.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ErrorEstimate {
    pub error: Option<f64>,
    pub status: EstimateStatus,
    /// With `not_reached`: the method's fastest run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fastest_run_seconds: Option<f64>,
}

/// What a ratio over decomp's value means.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RatioStatus {
    Measured,
    AtMost,
    AtLeast,
    Unknown,
}

/// A method's value over decomp's.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Ratio {
    pub value: Option<f64>,
    pub status: RatioStatus,
}

impl Ratio {
    pub const UNKNOWN: Ratio = Ratio { value: None, status: RatioStatus::Unknown };
}

/// One of decomp's errors and every method's time to reach it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TimeTarget {
    pub target: f64,
    /// The decomp run that set it.
    pub from_run: String,
    pub on_noise_floor: Option<bool>,
    /// Per method.
    pub seconds: BTreeMap<String, TimeEstimate>,
    /// Per method but decomp.
    pub ratio_over_decomp: BTreeMap<String, Ratio>,
    /// The decomposition's targets against irrcache at this error, when irrcache ran.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub irrcache_targets: Option<IrrcacheTargets>,
}

/// One of decomp's times and every method's error at it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TimeBudget {
    pub seconds: f64,
    pub from_run: String,
    pub on_noise_floor: Option<bool>,
    /// Per method.
    pub error: BTreeMap<String, ErrorEstimate>,
    pub ratio_over_decomp: BTreeMap<String, Ratio>,
}

/// The targets against irrcache at one of decomp's errors.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IrrcacheTargets {
    /// decomp's method seconds without its decomposition (phases and render share).
    pub decomp_seconds_outside_decomposition: f64,
    /// irrcache's time over that: the ratio a free decomposition would have.
    pub irrcache_over_decomp_ceiling: Option<f64>,
    pub far_samples: Option<f64>,
    /// Records of irrcache's cheapest run at or below the error.
    pub irrcache_records: Option<f64>,
    pub records_from_run: Option<String>,
    pub samples_over_records: Option<f64>,
}

/// Reads a number written as null (NaN or infinity, which JSON cannot hold) as NaN.
fn nan_if_null<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Option::<f64>::deserialize(d).map(|v| v.unwrap_or(f64::NAN))
}

/// Reads a field that may be absent (`None`), null (`Some(None)`) or a value.
fn present<'de, D: Deserializer<'de>, T: Deserialize<'de>>(d: D) -> Result<Option<Option<T>>, D::Error> {
    Option::<T>::deserialize(d).map(Some)
}

/// The headline numbers of one metric: geometric means over decomp's targets. The
/// `Option<Option<_>>` fields are absent when the bench had no such runs (no peer, no
/// irrcache) and null when it had them but no target to average.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MetricHeadline {
    pub irrcache_over_decomp: Option<f64>,
    pub irrcache_targets: u64,
    pub photon_over_decomp: Option<f64>,
    pub photon_targets: u64,
    pub path_over_decomp: Option<f64>,
    pub path_targets: u64,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "present")]
    pub mitsuba_over_decomp: Option<Option<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mitsuba_targets: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub irrcache_time_target: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "present")]
    pub irrcache_time_target_met: Option<Option<bool>>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "present")]
    pub irrcache_over_decomp_ceiling: Option<Option<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub irrcache_ceiling_targets: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "present")]
    pub samples_over_records: Option<Option<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub samples_over_records_targets: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub samples_over_records_target: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "present")]
    pub samples_target_met: Option<Option<bool>>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "present")]
    pub mitsuba_error_over_decomp: Option<Option<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mitsuba_error_targets: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "present")]
    pub mitsuba_error_at_least: Option<Option<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mitsuba_error_at_least_targets: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mitsuba_error_target: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "present")]
    pub mitsuba_error_target_met: Option<Option<bool>>,
}

impl MetricHeadline {
    /// `method`'s time over decomp's and the number of targets it averages.
    pub fn over_decomp(&self, method: &str) -> (Option<f64>, Option<u64>) {
        match method {
            "irrcache" => (self.irrcache_over_decomp, Some(self.irrcache_targets)),
            "photon" => (self.photon_over_decomp, Some(self.photon_targets)),
            "path" => (self.path_over_decomp, Some(self.path_targets)),
            "mitsuba" => (self.mitsuba_over_decomp.flatten(), self.mitsuba_targets),
            _ => (None, None),
        }
    }
}

/// A scene's headline: relMSE's numbers at the top level, robust relMSE's nested.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Headline {
    /// The metric of the top-level numbers: `rel_mse`.
    pub metric: String,
    #[serde(flatten)]
    pub rel_mse: MetricHeadline,
    pub robust_rel_mse: MetricHeadline,
    pub definition: String,
}

impl Headline {
    /// The numbers of `metric` (`rel_mse` or `robust_rel_mse`).
    pub fn of(&self, metric: &str) -> &MetricHeadline {
        match metric {
            "robust_rel_mse" => &self.robust_rel_mse,
            _ => &self.rel_mse,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every results folder committed under docs/results reads into the types and writes
    /// back as the same JSON: no key is lost, renamed or invented.
    #[test]
    fn committed_results_round_trip() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/results");
        let mut files = Vec::new();
        let mut stack = vec![root.clone()];
        while let Some(dir) = stack.pop() {
            for entry in std::fs::read_dir(&dir).into_iter().flatten().flatten() {
                let path = entry.path();
                if path.is_dir() {
                    stack.push(path);
                } else if path.file_name().is_some_and(|n| n == "results.json") {
                    files.push(path);
                }
            }
        }
        if files.is_empty() {
            eprintln!("skipped: no results.json under {}", root.display());
            return;
        }
        for path in files {
            let text = std::fs::read_to_string(&path).unwrap();
            let raw: serde_json::Value = serde_json::from_str(&text).unwrap();
            let typed: Results =
                serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            let back = serde_json::to_value(&typed).unwrap();
            assert!(raw == back, "{} does not round-trip", path.display());
        }
    }
}
