//! `parallax bench SCENE...`: equal-error timing of `decomp` against `irrcache`, `photon`
//! and `path` on real scenes (results files, a text summary and the report).
//!
//! # Reference
//!
//! Per scene, in this order: the `--reference` given for it (one per scene, in order), else
//! `ref.exr` beside the scene file (the layout of `../shared/references/<name>/scene-mi3.xml`),
//! else a `path` render made by the bench (`--reference-spp`, seed `--seed` + 1 so it is
//! independent of the `path` ladder) into `OUT/<scene>/reference.exr`; that one is reused
//! by a later bench whose scene, defines, spp and seed are the same.
//!
//! `--component indirect` (`direct`) makes every run keep only those light paths
//! (`render --component`), and the reference beside the scene becomes `ref.exr` minus
//! `direct.exr` (`direct.exr`: the scene's direct light, Mitsuba's `max_depth` = 2), written
//! to `OUT/<scene>/reference-indirect.exr` (exact where `direct.exr` was rendered with
//! `ref.exr`'s own settings: `reference`); a bench-rendered reference is rendered with the
//! same component, a given `--reference` is used as it is. The Mitsuba peer does not take
//! part: its path tracer cannot leave out the short paths.
//!
//! # Ladders
//!
//! Each method runs a ladder of settings, cheapest first (`--quick`: two low-spp steps per
//! method with 20 000 photons, for tests):
//!
//! | method | steps |
//! |---|---|
//! | `path` | spp 16, 64, 256 |
//! | `decomp` | spp 4, 16; at spp 16 `rays` 64, 256 and `threshold` 0.5x, 2x of the default (1% of the scene's bounding-box diagonal, computed from the loaded scene); spp 64 |
//! | `irrcache` | spp 4; spp 4 with `boundary_correction`; `accuracy` 0.5, 0.25, 0.125 at spp 16; spp 16 with `boundary_correction`; spp 64 |
//! | `photon` | spp 4, 16, 64 |
//!
//! Everything else is the method's default (or the scene file's parameters for the scene's
//! own integrator). `--budget S` skips the rest of a method's ladder once one of its runs
//! took longer than S seconds (total seconds; the skipped steps are listed in results.json).
//! `-D name=value` defines reach every render (e.g. `-D res=16` for tests). Each scene is
//! loaded once ([`parallax_job::load`]) and each run is a render job over it
//! ([`parallax_job::run_loaded`]): the image goes to `OUT/<scene>/<method>-<k>.exr`, the
//! job's statistics to `OUT/<scene>/<method>-<k>.json` and are used as they are, and the
//! image is read back to be compared with the reference.
//!
//! # Repetitions
//!
//! `--repeat N` runs every finished step N times in all: after the whole ladder (every
//! method) has run once, it runs again, round after round, so a slow spell of a shared
//! machine falls on every method rather than on one. Each step's times are those of its
//! repetition with the median method time (the lower middle one for even N), and
//! results.json lists every repetition's method time (`seconds_method_repeats`). The same
//! seed gives the same image each time; a repetition whose image differs is reported and
//! not counted. `OUT/<scene>/<run>.json` holds the last repetition's stats. Budget skips
//! are decided in the first round; Mitsuba's runs are made once.
//!
//! # Metrics
//!
//! Per run: total seconds (the stats' `total_seconds`: load, acceleration structure, every
//! phase), preprocess seconds (every phase but `load`, `accel_build` and `render`: photons,
//! near field, far field, records, ...), render seconds, and the *method time* =
//! preprocess + render, which is what the comparisons below use (load and BVH build are the
//! same for every method). Errors against the reference (`parallax_core::image::metrics`):
//! relMSE, robust relMSE (4x box-downsampled, worst 0.1% of blocks dropped) and the
//! mean-luminance ratio; the method's `counts` from the stats.
//!
//! # Noise floor
//!
//! A reference with finite spp N adds its own noise to every comparison: relMSE(x, ref) ≈
//! err(x) + V/N. With an independent render of M spp beside the reference (`spp256.exr`;
//! M from `spp256.meta.json`, else 256), relMSE(spp256, ref) ≈ V/M + V/N, so the floor is
//! V/N = relMSE(spp256, ref) · M/(M + N) when N is known (`ref.meta.json`'s `spp`, or the
//! bench's own reference), else relMSE(spp256, ref) is reported as an upper bound. For a
//! reference the bench rendered (no independent image), the `path` ladder's highest-spp run
//! k plays that role (same renderer, independent seed): floor = relMSE(path_k, ref) ·
//! k/(k + N). The robust relMSE gets the same treatment. A run is *on the noise floor* when
//! its relMSE is below twice the floor: there the reference's noise dominates.
//!
//! # Interpolation
//!
//! A method's runs form points (method time, error); only the Pareto front is kept (runs
//! that no faster run beats). The time to reach error e interpolates linearly in
//! (log time, log error) between the two bracketing front points; it is `exact` at a
//! point, `at_most` the fastest run's time when even that run is below e, and `not_reached`
//! when no run gets to e. The error at equal time t is the same in the other direction
//! (`at_most` the best error when t is beyond the slowest run, `not_reached` when t is
//! below the fastest). Target errors are the errors of `decomp`'s own front; target times
//! are its front's times. Both are computed for relMSE and for robust relMSE. Each target
//! lists every method's ratio to decomp: `measured`, `at_most` (the method's fastest run is
//! already better) or `at_least` (not reached: its slowest run over decomp's time; for the
//! error at decomp's time, its fastest run's error over decomp's, since less time does not
//! lower it).
//!
//! The headline, per scene, is the geometric mean over those targets of
//! time(method) / time(decomp) for `irrcache`, `photon` (and `path`), over the targets where
//! both times are exact or interpolated and the target is not on the noise floor (bounds
//! are listed per target but not averaged); `null` when no target qualifies.
//!
//! It also checks the decomposition's two targets against `irrcache` ([`targets`]): the time ratio
//! against 10 (`irrcache_time_target_met`), its *ceiling* `irrcache_over_decomp_ceiling`
//! (the ratio if the decomposition took no time: its far-field, near-field and pixel
//! near-sum phases and its per-sample estimate in the render phase; below 10, speeding up
//! the decomposition cannot meet the target on that scene), and
//! `samples_over_records`, decomp's far-field samples over the records of irrcache's
//! cheapest run at decomp's error, against 1/10 (`samples_target_met`); each target lists
//! its values under `irrcache_targets`.
//!
//! # Peers
//!
//! `--compare-with mitsuba` adds Mitsuba 3's path tracer, run by
//! `../shared/tools/peers/mitsuba_render.py` at decomp's times on the same scene file
//! ([`mitsuba`]: how it is found, which variant, which time is counted). Its runs are
//! method `mitsuba` (method time = its whole wall time), measured with the same metrics
//! against the same reference, and take part in every comparison above. The headline adds
//! the target "given the same wall time, Mitsuba 3's path tracer ends with at
//! least 5x decomp's relMSE": `mitsuba_error_over_decomp`, the geometric mean over decomp's
//! front times of Mitsuba's relMSE at that time (log-log interpolated) over decomp's, over
//! the times where Mitsuba's value is interpolated or exact and decomp's error is not on
//! the noise floor; `mitsuba_error_at_least` also counts, as lower bounds, the times below
//! Mitsuba's fastest run (its fastest run's error over decomp's: more time only lowers it);
//! `mitsuba_error_target_met` is true when that bound reaches 5, false when the measured
//! mean stays below 5 and no bound was used, else null. When Mitsuba cannot run, the
//! scene's `peers` entry says why and the bench goes on.
//!
//! # Outputs
//!
//! `OUT/results.json` ({command, scenes: [{name, scene, reference, noise_floor, runs,
//! skipped, failed, peers, time_to_error, error_at_equal_time, headline}]}) and `OUT/results.csv`
//! (one row per finished run) are rewritten atomically after every run, so Ctrl-C (which
//! ends the bench at once) keeps every finished run. A plain-text summary goes to stdout
//! at the end. `OUT/report.html` ([`crate::report`]: images, error maps, sample
//! layers, error-versus-time curves) is rewritten with them; `parallax bench
//! --report-only OUT` rewrites it from an existing folder.

mod analysis;
mod execute;
mod ladder;
mod mitsuba;
mod mitsuba_schedule;
mod reference;
mod results;
mod summary;
mod targets;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Instant;

use anyhow::{bail, Context};
use clap::{Args, ValueEnum};
use parallax_core::image::{self, ImageError};
use parallax_core::render::Component;

use crate::results::{FailRecord, PeerRecord, SkipRecord};
use execute::{execute, Run};
use ladder::{default_threshold, ladder, Step, METHODS};
use parallax_core::accel::AccelKind;
use parallax_job::SceneSource;
use reference::{find_reference, NoiseFloor, Reference};
use results::write_results;
use summary::summary;

/// A run is on the noise floor below this multiple of the floor.
const FLOOR_FACTOR: f64 = 2.0;

#[derive(Args, Clone)]
pub struct SceneBenchArgs {
    /// Scene files (.xml or .obj) to benchmark.
    #[arg(value_name = "SCENE")]
    pub scenes: Vec<PathBuf>,
    /// Reference image per scene, in the order of the scenes (default: `ref.exr` beside the
    /// scene file, else a `path` render of `--reference-spp`).
    #[arg(long, value_name = "REF.exr")]
    pub reference: Vec<PathBuf>,
    /// Samples per pixel of a reference the bench renders itself.
    #[arg(long, value_name = "N")]
    pub reference_spp: Option<u32>,
    /// Skip the rest of a method's ladder once one of its runs took longer than this.
    #[arg(long, value_name = "SECONDS")]
    pub budget: Option<f64>,
    /// Output folder: results.json, results.csv and one folder of images per scene.
    #[arg(long, value_name = "DIR", default_value = "bench")]
    pub out: PathBuf,
    /// Two low-spp steps per method with small photon maps (for tests).
    #[arg(long)]
    pub quick: bool,
    /// Methods to run (default: path, decomp, irrcache, photon).
    #[arg(long, value_delimiter = ',', value_name = "M,...")]
    pub methods: Vec<String>,
    /// Set a Mitsuba `<default>` / `$name` parameter in every render (e.g. `-D res=64`).
    #[arg(short = 'D', long = "define", value_name = "NAME=VALUE")]
    pub define: Vec<String>,
    /// Downgrade unsupported plugins and parameters to warnings (as `render`).
    #[arg(long)]
    pub allow_unsupported: bool,
    /// Skip shapes whose mesh file is missing (as `render`).
    #[arg(long)]
    pub skip_missing: bool,
    /// Ray-query backend (as `render --accel`).
    #[arg(long, value_name = "embree|bvh|obvhs|brute")]
    pub accel: Option<AccelKind>,
    /// Worker threads per render (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Seed of every run (the bench's own reference uses seed + 1).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Only (re)write OUT/report.html from an existing bench folder (its results.json and
    /// images); no scenes are run.
    #[arg(long, value_name = "OUT", conflicts_with = "scenes")]
    pub report_only: Option<PathBuf>,
    /// Also run a peer renderer at decomp's times on the same scene file and add it as a
    /// row: `mitsuba` (Mitsuba 3's path tracer, through the pip package).
    #[arg(long, value_enum, value_delimiter = ',', value_name = "PEER")]
    pub compare_with: Vec<Peer>,
    /// The peer script for `--compare-with mitsuba` (default:
    /// `tools/peers/mitsuba_render.py` in a folder above the scene, or in `shared/` beside one).
    #[arg(long, value_name = "PATH")]
    pub mitsuba_script: Option<PathBuf>,
    /// The Python that imports `mitsuba`.
    #[arg(long, value_name = "PATH", default_value = "python3")]
    pub mitsuba_python: PathBuf,
    /// Light paths every run keeps (`render --component`). `indirect` measures the methods
    /// on what they differ in: the reference is then `ref.exr` minus `direct.exr` beside
    /// the scene (a given `--reference` must already be an indirect image).
    #[arg(long, default_value = "all", value_name = "all|direct|indirect")]
    pub component: Component,
    /// Run every finished step this many times in all, round after round over the whole
    /// ladder, and time each by the median repetition (the images are the same each time).
    #[arg(long, default_value_t = 1, value_name = "N")]
    pub repeat: u32,
}

/// Renderers `--compare-with` can add.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Peer {
    /// Mitsuba 3's path tracer (pip package `mitsuba`).
    Mitsuba,
}

/// Every method a run can have: ours in their run order, then the peers.
const RUN_METHODS: [&str; 5] = [METHODS[0], METHODS[1], METHODS[2], METHODS[3], mitsuba::MITSUBA];

/// Everything known about one scene so far.
struct SceneResult {
    name: String,
    scene: PathBuf,
    reference: Option<Reference>,
    runs: Vec<Run>,
    skipped: Vec<SkipRecord>,
    failed: Vec<FailRecord>,
    /// One entry per `--compare-with` peer: whether it ran, and why not.
    peers: Vec<PeerRecord>,
    error: Option<String>,
}

impl SceneResult {
    /// The independent-render floor, else one from the `path` ladder against a reference
    /// the bench rendered.
    fn noise_floor(&self) -> Option<NoiseFloor> {
        let r = self.reference.as_ref()?;
        if r.floor.is_some() {
            return r.floor.clone();
        }
        let n = r.spp.filter(|_| r.source == "rendered")? as f64;
        let best = self.runs.iter().filter(|x| x.step.method == "path").max_by_key(|x| x.spp_done)?;
        let k = best.spp_done as f64;
        let scale = k / (k + n);
        Some(NoiseFloor {
            rel_mse: best.cmp.rel_mse * scale,
            robust_rel_mse: best.cmp.robust_rel_mse * scale,
            kind: "estimate",
            source: format!("{} ({} spp, independent seed) x {k}/({k} + {n})", best.name, best.spp_done),
        })
    }
}

/// `parallax bench SCENE...`; `print` takes the text summary for stdout.
pub fn run(args: SceneBenchArgs, print: &dyn Fn(&str)) -> anyhow::Result<()> {
    if let Some(out) = &args.report_only {
        let path = crate::report::write(out)?;
        eprintln!("bench: report in {}", path.display());
        return Ok(());
    }
    if args.scenes.is_empty() {
        bail!("bench: give scene files (`parallax bench SCENE...`) or a subcommand (`parallax bench rays`)");
    }
    if !args.reference.is_empty() && args.reference.len() != args.scenes.len() {
        bail!(
            "--reference: give one reference per scene ({} scenes, {} references)",
            args.scenes.len(),
            args.reference.len()
        );
    }
    if let Some(b) = args.budget {
        if !(b.is_finite() && b > 0.0) {
            bail!("--budget must be a positive number of seconds");
        }
    }
    if args.reference_spp == Some(0) {
        bail!("--reference-spp must be at least 1");
    }
    if args.threads == Some(0) {
        bail!("--threads must be at least 1");
    }
    if args.repeat == 0 {
        bail!("--repeat must be at least 1");
    }
    let methods: Vec<&'static str> = if args.methods.is_empty() {
        METHODS.to_vec()
    } else {
        let mut wanted = Vec::new();
        for name in &args.methods {
            match METHODS.iter().find(|k| **k == name.trim()) {
                Some(k) => wanted.push(*k),
                None => bail!("--methods: unknown method `{name}` (use {})", METHODS.join(", ")),
            }
        }
        // The run order of METHODS whatever the order given.
        METHODS.iter().copied().filter(|k| wanted.contains(k)).collect()
    };
    std::fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;

    // Ctrl-C ends the bench at once: results.json and results.csv already hold every finished
    // run (they are rewritten atomically after each). The bench's renders take a cancel flag
    // that nothing sets: the bench, not one render, is what Ctrl-C stops.
    let finished = Arc::new(AtomicUsize::new(0));
    let peer_child = mitsuba::ChildSlot::default();
    {
        let finished = finished.clone();
        let out = args.out.clone();
        let peer_child = peer_child.clone();
        let _ = ctrlc::set_handler(move || {
            // A running Mitsuba would outlive us (and keep a core busy).
            mitsuba::kill_running(&peer_child);
            eprintln!(
                "\ninterrupted: the {} finished runs are in {} and {}",
                finished.load(Ordering::SeqCst),
                out.join("results.json").display(),
                out.join("results.csv").display()
            );
            std::process::exit(130);
        });
    }

    let per_scene: usize = methods.iter().map(|m| ladder(m, args.quick, 1.0).len()).sum();
    let mut bench = Bench {
        args: &args,
        methods,
        command: std::env::args().collect(),
        start: Instant::now(),
        finished,
        planned: per_scene * args.scenes.len() * args.repeat as usize,
        done: 0,
        results: Vec::new(),
        mitsuba: None,
        peer_child,
    };
    let names = scene_names(&args.scenes);
    for (i, (scene, name)) in args.scenes.iter().zip(&names).enumerate() {
        bench.scene(i, scene, name)?;
    }
    bench.write(None)?;
    print(&summary(&bench.results));
    eprintln!(
        "bench: {} runs in {:.1} s; results in {} and {}",
        bench.finished.load(Ordering::SeqCst),
        bench.start.elapsed().as_secs_f64(),
        args.out.join("results.json").display(),
        args.out.join("results.csv").display()
    );
    let failed = bench.results.iter().filter(|r| r.error.is_some()).count();
    if failed > 0 {
        bail!(
            "{failed} of {} scenes could not be benchmarked (see above and results.json)",
            bench.results.len()
        );
    }
    Ok(())
}

struct Bench<'a> {
    args: &'a SceneBenchArgs,
    methods: Vec<&'static str>,
    command: Vec<String>,
    start: Instant,
    finished: Arc<AtomicUsize>,
    /// Runs planned over the whole bench (budget skips and failed scenes lower it).
    planned: usize,
    /// Runs attempted so far.
    done: usize,
    /// Finished scenes.
    results: Vec<SceneResult>,
    /// Whether (and how) Mitsuba runs, probed at its first use.
    mitsuba: Option<Result<mitsuba::Setup, String>>,
    /// The running Mitsuba process, for the Ctrl-C handler.
    peer_child: mitsuba::ChildSlot,
}

impl Bench<'_> {
    fn write(&self, current: Option<&SceneResult>) -> anyhow::Result<()> {
        write_results(&self.args.out, &self.command, self.results.iter().chain(current))?;
        // The report is a view of results.json: a failure is a warning, not a lost bench.
        if let Err(e) = crate::report::write(&self.args.out) {
            eprintln!("bench: report.html not written: {e:#}");
        }
        Ok(())
    }

    fn scene(&mut self, index: usize, scene: &Path, name: &str) -> anyhow::Result<()> {
        let args = self.args;
        let mut result = SceneResult {
            name: name.to_string(),
            scene: scene.to_path_buf(),
            reference: None,
            runs: Vec::new(),
            skipped: Vec::new(),
            failed: Vec::new(),
            peers: Vec::new(),
            error: None,
        };
        let accel = args.accel.unwrap_or_else(AccelKind::best_available);
        let dir = args.out.join(name);
        eprintln!("bench: scene {}/{} {name} ({})", index + 1, args.scenes.len(), scene.display());
        // The scene is loaded once; every run and the reference render it.
        let mut loaded = None;
        let steps: Vec<Step> = std::fs::create_dir_all(&dir)
            .with_context(|| format!("creating {}", dir.display()))
            .and_then(|()| {
                let source = SceneSource::new(
                    scene.to_path_buf(),
                    &args.define,
                    args.allow_unsupported,
                    args.skip_missing,
                    accel,
                )?;
                Ok(loaded.insert(parallax_job::load(&source)?))
            })
            .and_then(|scene| {
                let threshold = default_threshold(scene);
                result.reference = Some(find_reference(args, index, scene, &dir)?);
                Ok(self.methods.iter().flat_map(|m| ladder(m, args.quick, threshold)).collect())
            })
            .unwrap_or_else(|e| {
                eprintln!("bench: {name}: skipped: {e:#}");
                result.error = Some(format!("{e:#}"));
                Vec::new()
            });
        if let Some(r) = &result.reference {
            eprintln!(
                "bench: {name}: reference {} ({}{}); noise floor {}",
                r.path.display(),
                r.source,
                r.spp.map_or(String::new(), |s| format!(", {s} spp")),
                r.floor.as_ref().map_or_else(
                    || "from the path ladder (rendered reference) or unknown".to_string(),
                    |f| format!("relMSE {:.3e} ({}: {})", f.rel_mse, f.kind, f.source)
                )
            );
        }
        if result.error.is_some() {
            self.planned -= self.methods.iter().map(|m| ladder(m, args.quick, 1.0).len()).sum::<usize>()
                * args.repeat as usize;
        }

        // Index of each step within its method's ladder, and the method's slow run if any.
        let mut over_budget: Vec<(&str, f64)> = Vec::new();
        let run_names: Vec<String> = steps
            .iter()
            .enumerate()
            .scan(0, |k, (i, step)| {
                *k = if i > 0 && steps[i - 1].method == step.method { *k + 1 } else { 1 };
                Some(format!("{}-{k}", step.method))
            })
            .collect();
        for (i, step) in steps.iter().enumerate() {
            let run_name = &run_names[i];
            if result.error.is_some() {
                break;
            }
            if let Some((_, slow)) = over_budget.iter().find(|(m, _)| *m == step.method) {
                let budget = args.budget.unwrap_or(0.0);
                let reason = format!("--budget {budget}: an earlier {} run took {slow:.1} s", step.method);
                result.skipped.push(SkipRecord {
                    run: run_name.clone(),
                    method: step.method.to_string(),
                    settings: step.settings(),
                    reason,
                });
                self.planned -= args.repeat as usize;
                continue;
            }
            self.done += 1;
            eprintln!(
                "bench [{}/{}, {:.0} s] {name} {run_name}: {}",
                self.done,
                self.planned,
                self.start.elapsed().as_secs_f64(),
                step.settings()
            );
            let reference = &result.reference.as_ref().expect("steps need a reference").image;
            let scene = loaded.as_ref().expect("steps need their scene");
            match execute(step, run_name, scene, args, &dir, reference) {
                Ok(r) => {
                    eprintln!(
                        "bench [{}/{}] {name} {run_name}: {:.2} s (preprocess {:.2} s, render {:.2} s; total {:.2} s), relMSE {:.4e}, robust {:.4e}, mean luminance x{:.4}",
                        self.done,
                        self.planned,
                        r.seconds(),
                        r.seconds_preprocess,
                        r.seconds_render,
                        r.seconds_total,
                        r.cmp.rel_mse,
                        r.cmp.robust_rel_mse,
                        r.cmp.mean_luminance_ratio
                    );
                    if args.budget.is_some_and(|b| r.seconds_total > b) {
                        over_budget.push((step.method, r.seconds_total));
                    }
                    result.runs.push(r);
                    self.finished.fetch_add(1, Ordering::SeqCst);
                }
                Err(e) => {
                    eprintln!("bench: {name} {run_name} failed: {e:#}");
                    self.planned -= args.repeat as usize - 1;
                    result.failed.push(FailRecord {
                        run: run_name.clone(),
                        method: step.method.to_string(),
                        settings: step.settings(),
                        error: format!("{e:#}"),
                    });
                    // Every run is compared with the same reference: a size mismatch would
                    // fail them all, so it ends the scene.
                    if e.chain()
                        .any(|c| matches!(c.downcast_ref::<ImageError>(), Some(ImageError::SizeMismatch(..))))
                    {
                        result.error = Some(format!("{run_name}: {e:#}"));
                        self.planned -= (steps.len() - i - 1) * args.repeat as usize;
                    }
                }
            }
            self.write(Some(&result))?;
        }
        // `--repeat`: the finished steps again, all of them per round, so that every method
        // meets the machine's slow and fast spells alike.
        // A scene that failed is not repeated.
        let last_round = if result.error.is_none() { args.repeat } else { 1 };
        for round in 2..=last_round {
            for (step, run_name) in steps.iter().zip(&run_names) {
                let Some(k) = result.runs.iter().position(|r| &r.name == run_name) else { continue };
                self.done += 1;
                eprintln!(
                    "bench [{}/{}, {:.0} s] {name} {run_name} (repetition {round}/{}): {}",
                    self.done,
                    self.planned,
                    self.start.elapsed().as_secs_f64(),
                    args.repeat,
                    step.settings()
                );
                let reference = &result.reference.as_ref().expect("steps need a reference").image;
                let scene = loaded.as_ref().expect("steps need their scene");
                match execute(step, run_name, scene, args, &dir, reference) {
                    Ok(again) => {
                        let first = &result.runs[k];
                        if again.cmp.rel_mse.to_bits() != first.cmp.rel_mse.to_bits() {
                            // Same seed, same settings: a different image is a bug, not noise.
                            eprintln!(
                                "bench: {name} {run_name}: repetition {round} made a different image \
                                 (relMSE {:.6e} against {:.6e}); its time is not counted",
                                again.cmp.rel_mse, first.cmp.rel_mse
                            );
                        } else {
                            result.runs[k].add_repeat(&again);
                            eprintln!(
                                "bench [{}/{}] {name} {run_name}: {:.2} s; median of {} so far {:.2} s",
                                self.done,
                                self.planned,
                                again.seconds(),
                                result.runs[k].repeats.len(),
                                result.runs[k].seconds()
                            );
                        }
                    }
                    Err(e) => eprintln!("bench: {name} {run_name} (repetition {round}) failed: {e:#}"),
                }
                self.write(Some(&result))?;
            }
        }
        if result.error.is_none() && args.compare_with.contains(&Peer::Mitsuba) {
            let source = loaded.as_ref().map(|l| l.source.clone()).expect("a scene without error was loaded");
            self.mitsuba_runs(&mut result, &source, &dir)?;
        }
        self.results.push(result);
        self.write(None)
    }
}

/// Folder names for the scenes: the file stem, or the parent folder's name for files
/// called `scene*` (`../shared/references/<name>/scene-mi3.xml`); repeats get `-2`, `-3`.
fn scene_names(scenes: &[PathBuf]) -> Vec<String> {
    let mut names: Vec<String> = Vec::new();
    for s in scenes {
        let stem = s.file_stem().map(|x| x.to_string_lossy().into_owned()).unwrap_or_else(|| "scene".into());
        let base = if stem.starts_with("scene") {
            s.canonicalize()
                .ok()
                .and_then(|p| {
                    p.parent().and_then(|d| d.file_name()).map(|d| d.to_string_lossy().into_owned())
                })
                .unwrap_or(stem)
        } else {
            stem
        };
        let mut name = base.clone();
        let mut n = 2;
        while names.contains(&name) {
            name = format!("{base}-{n}");
            n += 1;
        }
        names.push(name);
    }
    names
}

fn write_text(path: &Path, text: &str) -> anyhow::Result<()> {
    image::atomic_write(path, |tmp| {
        std::fs::write(tmp, text)
            .map_err(|e| ImageError::Io { path: tmp.to_path_buf(), message: e.to_string() })
    })
    .with_context(|| format!("writing {}", path.display()))
}
