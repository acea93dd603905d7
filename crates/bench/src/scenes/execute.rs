//! One ladder step run in-process as a render job over the scene the bench loaded once
//! ([`parallax_job::run_loaded`]): its statistics taken as they are (and written beside the
//! image), its image compared with the reference.

use std::path::{Path, PathBuf};

use anyhow::Context;
use parallax_core::image::{metrics, Image};
use std::collections::BTreeMap;

use crate::results::CountValue;

use super::ladder::Step;
use super::SceneBenchArgs;
use parallax_core::integrator::{CacheFiles, ParamValue};
use parallax_core::render::{Cancel, NoProgress};
use parallax_job::{JobSpec, LoadedScene};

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
    pub(super) phases: BTreeMap<String, f64>,
    pub(super) counts: BTreeMap<String, CountValue>,
    pub(super) cmp: metrics::Comparison,
    /// With `--repeat`: the times of every repetition, in run order; the fields above hold
    /// the one with the median method time. Empty for a run made once.
    pub(super) repeats: Vec<Timing>,
}

/// The times of one repetition of a run.
#[derive(Clone, Debug)]
pub(super) struct Timing {
    pub(super) seconds_total: f64,
    pub(super) seconds_preprocess: f64,
    pub(super) seconds_render: f64,
    pub(super) phases: BTreeMap<String, f64>,
}

impl Timing {
    fn seconds(&self) -> f64 {
        self.seconds_preprocess + self.seconds_render
    }
}

impl Run {
    /// A numeric count of the run's statistics, if it has it.
    pub(super) fn count(&self, key: &str) -> Option<f64> {
        self.counts.get(key).and_then(CountValue::as_f64)
    }

    /// Preprocess + render: the time the comparisons use.
    pub(super) fn seconds(&self) -> f64 {
        self.seconds_preprocess + self.seconds_render
    }

    fn timing(&self) -> Timing {
        Timing {
            seconds_total: self.seconds_total,
            seconds_preprocess: self.seconds_preprocess,
            seconds_render: self.seconds_render,
            phases: self.phases.clone(),
        }
    }

    /// Method times of every repetition (one for a run made once).
    pub(super) fn repeat_seconds(&self) -> Vec<f64> {
        if self.repeats.is_empty() {
            vec![self.seconds()]
        } else {
            self.repeats.iter().map(Timing::seconds).collect()
        }
    }

    /// Adds `again`, the same step run once more (same seed, so the same image), and
    /// takes the repetition with the median method time (the lower of the two middle
    /// ones for an even count) as the run's times.
    pub(super) fn add_repeat(&mut self, again: &Run) {
        if self.repeats.is_empty() {
            self.repeats.push(self.timing());
        }
        self.repeats.push(again.timing());
        let mut order: Vec<usize> = (0..self.repeats.len()).collect();
        order.sort_by(|&a, &b| self.repeats[a].seconds().total_cmp(&self.repeats[b].seconds()));
        let median = self.repeats[order[(order.len() - 1) / 2]].clone();
        self.seconds_total = median.seconds_total;
        self.seconds_preprocess = median.seconds_preprocess;
        self.seconds_render = median.seconds_render;
        self.phases = median.phases;
    }
}

/// One ladder step rendered, timed and compared with the reference.
pub(super) fn execute(
    step: &Step,
    run_name: &str,
    scene: &LoadedScene,
    args: &SceneBenchArgs,
    dir: &Path,
    reference: &Image,
) -> anyhow::Result<Run> {
    let image_path = dir.join(format!("{run_name}.exr"));
    let stats_path = dir.join(format!("{run_name}.json"));
    let job = JobSpec {
        output: image_path.clone(),
        integrator: Some(step.method.to_string()),
        spp: Some(step.spp),
        seed: args.seed,
        threads: args.threads,
        time_limit: None,
        set: step.set.iter().map(|(k, v)| (k.clone(), ParamValue::parse_cli(v))).collect(),
        component: args.component,
        files: CacheFiles::default(),
    };
    let stats = parallax_job::run_loaded(scene, &job, &NoProgress, &Cancel::new())?;
    parallax_job::write_stats(&stats_path, &stats)?;
    let image = Image::read(&image_path)?;
    let cmp = metrics::compare(&image, reference).context("comparing with the reference")?;
    Ok(Run {
        name: run_name.to_string(),
        step: step.clone(),
        image: image_path,
        stats: stats_path,
        spp_done: stats.spp as u64,
        seconds_total: stats.total_seconds,
        seconds_preprocess: stats.preprocess_seconds(),
        seconds_render: stats.render_seconds(),
        counts: stats.counts.iter().map(|(k, v)| (k.clone(), CountValue::Number(*v))).collect(),
        phases: stats.seconds.clone(),
        cmp,
        repeats: Vec::new(),
    })
}

#[cfg(test)]
impl Run {
    /// Run `<method>-<k>` of the quick ladder's first step, with the given times and
    /// relMSE (robust relMSE a tenth of it), no phases and no counts.
    pub(super) fn for_tests(method: &'static str, k: usize, pre: f64, render: f64, rel_mse: f64) -> Run {
        Run {
            name: format!("{method}-{k}"),
            step: super::ladder::ladder(method, true, 0.1)[0].clone(),
            image: PathBuf::new(),
            stats: PathBuf::new(),
            spp_done: 1,
            seconds_total: pre + render + 0.5,
            seconds_preprocess: pre,
            seconds_render: render,
            phases: BTreeMap::new(),
            counts: BTreeMap::new(),
            cmp: metrics::Comparison {
                rmse: 0.1,
                rel_mse,
                robust_rel_mse: rel_mse / 10.0,
                mean_luminance_ratio: 1.0,
                mean_luminance_ratio_unlit: 1.0,
                bright_pixels: 0,
                nonfinite_pixels: 0,
            },
            repeats: Vec::new(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(pre: f64, render: f64) -> Run {
        Run::for_tests("decomp", 1, pre, render, 0.01)
    }

    #[test]
    fn repeats_take_the_median_repetition_whole() {
        let mut r = run(1.0, 2.0);
        assert_eq!(r.repeat_seconds(), [3.0]);
        r.add_repeat(&run(4.0, 5.0));
        // Two repetitions: the lower middle one, i.e. the faster.
        assert_eq!((r.seconds(), r.seconds_preprocess), (3.0, 1.0));
        r.add_repeat(&run(0.5, 4.0));
        // 3, 9, 4.5: the median is the third repetition, with its own split and total.
        assert_eq!((r.seconds(), r.seconds_preprocess, r.seconds_total), (4.5, 0.5, 5.0));
        assert_eq!(r.repeat_seconds(), [3.0, 9.0, 4.5]);
    }
}
