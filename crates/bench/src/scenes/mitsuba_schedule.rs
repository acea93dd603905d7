//! The equal-time schedule of `--compare-with mitsuba` for one scene (the [`super::mitsuba`]
//! module docs, "Equal time"): one pass, decomp's times, one longer run; each result joins
//! the scene's runs and the results files are rewritten after it.

use std::path::Path;

use crate::results::{FailRecord, PeerRecord, SkipRecord};
use parallax_core::image::ImageError;
use parallax_core::render::Component;

use super::execute::Run;
use super::mitsuba::{absent_entry, execute, find_script, probe, Job, Setup, LLVM_19, MITSUBA, PASS_SPP};
use super::{Bench, SceneResult};
use parallax_job::SceneSource;

/// decomp times closer than this factor share one Mitsuba run.
pub(super) const MERGE_FACTOR: f64 = 1.1;

/// The last Mitsuba run aims at this multiple of the longest target.
pub(super) const LONGER_FACTOR: f64 = 2.0;

/// The times Mitsuba runs at: decomp's run times, sorted, those within [`MERGE_FACTOR`]
/// of the previous kept one dropped. The longer run is added by the caller once it knows
/// Mitsuba's shortest run.
pub(super) fn targets(decomp_seconds: &[f64]) -> Vec<f64> {
    let mut t: Vec<f64> = decomp_seconds.iter().copied().filter(|s| s.is_finite() && *s > 0.0).collect();
    t.sort_by(f64::total_cmp);
    let mut out: Vec<f64> = Vec::new();
    for s in t {
        if out.last().is_none_or(|last| s > last * MERGE_FACTOR) {
            out.push(s);
        }
    }
    out
}

/// What a scene's Mitsuba runs share.
struct PeerScene<'a> {
    setup: &'a Setup,
    script: &'a Path,
    scene: &'a SceneSource,
    dir: &'a Path,
    /// Runs so far (the next is `mitsuba-<k + 1>`).
    k: usize,
    /// Runs still planned (taken off the bench's count when one fails).
    planned: usize,
}

impl Bench<'_> {
    /// Mitsuba's runs for one scene, after its ladders (see the module docs): one pass,
    /// then decomp's times, then the longer run. Writes the results after every run.
    pub(super) fn mitsuba_runs(
        &mut self,
        result: &mut SceneResult,
        scene: &SceneSource,
        dir: &Path,
    ) -> anyhow::Result<()> {
        if self.args.component != Component::All {
            let reason = format!(
                "--component {}: Mitsuba 3's path tracer renders every path length or none \
                 beyond a maximum, so it has no {} image to time",
                self.args.component, self.args.component
            );
            return self.mitsuba_absent(result, &reason);
        }
        let setup = match self.mitsuba_setup() {
            Ok(s) => s,
            Err(reason) => return self.mitsuba_absent(result, &reason),
        };
        let script = match find_script(self.args.mitsuba_script.as_deref(), &scene.path) {
            Ok(s) => s,
            Err(reason) => return self.mitsuba_absent(result, &reason),
        };
        let decomp: Vec<f64> =
            result.runs.iter().filter(|r| r.step.method == "decomp").map(Run::seconds).collect();
        let targets = targets(&decomp);
        let mut entry = PeerRecord {
            peer: MITSUBA.to_string(),
            status: "ran".to_string(),
            note: setup.note.clone(),
            version: Some(setup.version.clone()),
            variant: Some(setup.variant.to_string()),
            script: Some(script.clone()),
            python: Some(setup.python.clone()),
            pass_spp: Some(PASS_SPP),
            import_seconds: Some(setup.startup_seconds),
            time_counted: Some(
                "whole wall time: interpreter start, import, scene load, JIT, passes, EXR writing"
                    .to_string(),
            ),
        };
        if targets.is_empty() {
            entry.status = "no_targets".to_string();
            entry.note = "no finished decomp run: no equal-time targets".to_string();
            eprintln!("bench: {}: mitsuba: no finished decomp run, nothing to match", result.name);
            result.peers.push(entry);
            return self.write(Some(result));
        }
        eprintln!(
            "bench: {}: mitsuba {} ({}), script {}",
            result.name,
            setup.version,
            setup.note,
            script.display()
        );
        result.peers.push(entry);
        // The one-pass run, decomp's times, the longer run.
        self.planned += targets.len() + 2;
        let mut peer =
            PeerScene { setup: &setup, script: &script, scene, dir, k: 0, planned: targets.len() + 2 };

        // One pass: the shortest Mitsuba run, which also measures its overhead.
        let Some(one_pass) = self.mitsuba_run(result, &mut peer, None, 0.0)? else { return Ok(()) };
        let one_pass_wall = one_pass.seconds();
        let overhead = one_pass.seconds_preprocess;
        for &target in &targets {
            if target <= one_pass_wall * MERGE_FACTOR {
                let reason = format!(
                    "decomp's {target:.3} s is within {MERGE_FACTOR}x of Mitsuba's one-pass run or below it \
                     ({one_pass_wall:.3} s: startup, load, JIT, {PASS_SPP} spp)"
                );
                result.skipped.push(SkipRecord {
                    run: format!("{MITSUBA}@{target:.3}s"),
                    method: MITSUBA.to_string(),
                    settings: format!("target_s={target:.3}"),
                    reason,
                });
                self.planned -= 1;
                peer.planned -= 1;
                continue;
            }
            if self.mitsuba_run(result, &mut peer, Some(target), target - overhead)?.is_none() {
                return Ok(());
            }
        }
        // Beyond decomp's slowest and Mitsuba's shortest: the front brackets decomp's times.
        let longer = LONGER_FACTOR * targets.last().copied().unwrap_or(0.0).max(one_pass_wall);
        self.mitsuba_run(result, &mut peer, Some(longer), longer - overhead)?;
        Ok(())
    }

    /// One Mitsuba run (`target` `None`: a single pass); `None` when it failed, which ends
    /// the peer's runs for the scene (the same failure would repeat).
    fn mitsuba_run(
        &mut self,
        result: &mut SceneResult,
        peer: &mut PeerScene,
        target: Option<f64>,
        render_budget: f64,
    ) -> anyhow::Result<Option<Run>> {
        peer.k += 1;
        peer.planned -= 1;
        let run_name = format!("{MITSUBA}-{}", peer.k);
        self.done += 1;
        eprintln!(
            "bench [{}/{}, {:.0} s] {} {run_name}: mitsuba {}",
            self.done,
            self.planned,
            self.start.elapsed().as_secs_f64(),
            result.name,
            target.map_or("one pass".to_string(), |t| format!("at {t:.3} s"))
        );
        let job = Job {
            setup: peer.setup,
            script: peer.script,
            scene: peer.scene,
            name: &run_name,
            dir: peer.dir,
            target,
            render_budget,
            seed: self.args.seed,
            threads: self.args.threads,
        };
        let reference = &result.reference.as_ref().expect("peers need a reference").image;
        let outcome = execute(&job, reference, &self.peer_child);
        let run = match outcome {
            Ok(r) => {
                eprintln!(
                    "bench [{}/{}] {} {run_name}: {:.2} s (render {:.2} s), {} spp, relMSE {:.4e}, robust {:.4e}, mean luminance x{:.4}",
                    self.done,
                    self.planned,
                    result.name,
                    r.seconds(),
                    r.seconds_render,
                    r.spp_done,
                    r.cmp.rel_mse,
                    r.cmp.robust_rel_mse,
                    r.cmp.mean_luminance_ratio
                );
                result.runs.push(r.clone());
                self.finished.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                Some(r)
            }
            Err(e) => {
                eprintln!("bench: {} {run_name} failed: {e:#}", result.name);
                let size_mismatch = e
                    .chain()
                    .any(|c| matches!(c.downcast_ref::<ImageError>(), Some(ImageError::SizeMismatch(..))));
                result.failed.push(FailRecord {
                    run: run_name.to_string(),
                    method: MITSUBA.to_string(),
                    settings: job.settings_label(),
                    error: format!("{e:#}"),
                });
                let peer_entry = result.peers.last_mut().expect("pushed before the runs");
                peer_entry.status = "failed".to_string();
                peer_entry.note = format!(
                    "{}; {run_name} failed: {e:#}{}",
                    peer.setup.note,
                    if size_mismatch { " (the reference has another size)" } else { "" }
                );
                // Nothing else of this scene's Mitsuba plan runs.
                self.planned -= peer.planned;
                peer.planned = 0;
                None
            }
        };
        self.write(Some(result))?;
        Ok(run)
    }

    /// The probe's result, run once per bench.
    fn mitsuba_setup(&mut self) -> Result<Setup, String> {
        if self.mitsuba.is_none() {
            let python = self.args.mitsuba_python.clone();
            let probed = probe(&python, std::env::var_os("DRJIT_LIBLLVM_PATH"), Path::new(LLVM_19));
            match &probed {
                Ok(s) => eprintln!("bench: mitsuba {} importable ({})", s.version, s.note),
                Err(e) => eprintln!("bench: {e}: no mitsuba row"),
            }
            self.mitsuba = Some(probed);
        }
        self.mitsuba.clone().expect("probed above")
    }

    fn mitsuba_absent(&mut self, result: &mut SceneResult, reason: &str) -> anyhow::Result<()> {
        eprintln!("bench: {}: no mitsuba row: {reason}", result.name);
        result.peers.push(absent_entry(reason));
        self.write(Some(result))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn targets_merge_close_times() {
        assert_eq!(targets(&[3.0, 1.0, 1.05, f64::NAN, 2.0, 0.0]), [1.0, 2.0, 3.0]);
        assert!(targets(&[]).is_empty());
    }
}
