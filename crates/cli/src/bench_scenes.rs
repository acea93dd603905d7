//! `parallax bench SCENE...`: equal-error timing of `decomp` against `irrcache`, `photon`
//! and `path` on real scenes (issue 7, first step: results files and a text summary).
//!
//! # Reference
//!
//! Per scene, in this order: the `--reference` given for it (one per scene, in order), else
//! `ref.exr` beside the scene file (the layout of `../shared/references/<name>/scene-mi3.xml`),
//! else a `path` render made by the bench (`--reference-spp`, seed `--seed` + 1 so it is
//! independent of the `path` ladder) into `OUT/<scene>/reference.exr`; that one is reused
//! by a later bench whose scene, defines, spp and seed are the same.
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
//! | `irrcache` | `accuracy` 0.5, 0.25, 0.125 at spp 16; spp 64 |
//! | `photon` | spp 4, 16, 64 |
//!
//! Everything else is the method's default (or the scene file's parameters for the scene's
//! own integrator). `--budget S` skips the rest of a method's ladder once one of its runs
//! took longer than S seconds (total seconds; the skipped steps are listed in results.json).
//! `-D name=value` defines reach every render (e.g. `-D res=16` for tests). Each run is
//! `parallax render` in-process ([`render::run`]) with `--stats`: the image goes to
//! `OUT/<scene>/<method>-<k>.exr`, the stats to `OUT/<scene>/<method>-<k>.json`, and both
//! are read back.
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
//! already better) or `at_least` (not reached: its slowest run over decomp's time).
//!
//! The headline, per scene, is the geometric mean over those targets of
//! time(method) / time(decomp) for `irrcache`, `photon` (and `path`), over the targets where
//! both times are exact or interpolated and the target is not on the noise floor (bounds
//! are listed per target but not averaged); `null` when no target qualifies.
//!
//! # Outputs
//!
//! `OUT/results.json` ({command, scenes: [{name, scene, reference, noise_floor, runs,
//! skipped, failed, time_to_error, error_at_equal_time, headline}]}) and `OUT/results.csv`
//! (one row per finished run) are rewritten atomically after every run, so Ctrl-C (which
//! ends the bench at once) keeps every finished run. A plain-text summary goes to stdout
//! at the end. `OUT/report.html` ([`crate::bench_report`]: images, error maps, sample
//! layers, error-versus-time curves) is rewritten with them; `parallax bench
//! --report-only OUT` rewrites it from an existing folder.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Instant;

use anyhow::{bail, Context};
use clap::Args;
use parallax_core::image::{self, metrics, Image, ImageError};
use serde_json::{json, Map, Value};

use crate::render::{self, RenderArgs};
use crate::{AccelArg, SceneArgs};

/// The methods in the order they run (`path` first: it may set the noise floor).
pub const METHODS: [&str; 4] = ["path", "decomp", "irrcache", "photon"];

/// Counts copied into results.csv (empty when the method has none).
const CSV_COUNTS: [&str; 4] = ["far_samples", "records", "photons_stored", "mean_viable_triangles"];

/// Photons for every photon map in `--quick` ladders.
const QUICK_PHOTONS: &str = "20000";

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
    /// Ray-query backend.
    #[arg(long, value_enum)]
    pub accel: Option<AccelArg>,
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
}

/// One ladder step: a method with its spp and `--set` parameters.
#[derive(Clone, Debug)]
struct Step {
    method: &'static str,
    /// What the step varies, for people: "spp 16", "rays 64", "threshold 0.5x".
    variant: String,
    spp: u32,
    set: Vec<(String, String)>,
}

impl Step {
    fn new(method: &'static str, variant: impl Into<String>, spp: u32, set: &[(&str, String)]) -> Self {
        Step {
            method,
            variant: variant.into(),
            spp,
            set: set.iter().map(|(k, v)| (k.to_string(), v.clone())).collect(),
        }
    }

    /// `spp=16 accuracy=0.5`: every setting that differs from the method's defaults.
    fn settings(&self) -> String {
        std::iter::once(format!("spp={}", self.spp))
            .chain(self.set.iter().map(|(k, v)| format!("{k}={v}")))
            .collect::<Vec<_>>()
            .join(" ")
    }
}

/// The ladder of `method`; `threshold` is decomp's default near/far distance for the scene.
fn ladder(method: &'static str, quick: bool, threshold: f32) -> Vec<Step> {
    let q = || ("photons", QUICK_PHOTONS.to_string());
    let spp = |spps: &[u32], extra: &[(&str, String)]| -> Vec<Step> {
        spps.iter().map(|&s| Step::new(method, format!("spp {s}"), s, extra)).collect()
    };
    match (method, quick) {
        ("path", false) => spp(&[16, 64, 256], &[]),
        ("path", true) => spp(&[2, 8], &[]),
        ("photon", false) => spp(&[4, 16, 64], &[]),
        ("photon", true) => spp(&[1, 4], &[q()]),
        ("irrcache", false) => {
            let mut steps: Vec<Step> = ["0.5", "0.25", "0.125"]
                .iter()
                .map(|a| Step::new(method, format!("accuracy {a}"), 16, &[("accuracy", a.to_string())]))
                .collect();
            // Below 16 spp's direct-light noise only more samples help.
            steps.extend(spp(&[64], &[]));
            steps
        }
        ("irrcache", true) => ["0.5", "0.25"]
            .iter()
            .map(|a| {
                Step::new(
                    method,
                    format!("accuracy {a}"),
                    2,
                    &[("accuracy", a.to_string()), q(), ("rays", "128".into())],
                )
            })
            .collect(),
        ("decomp", false) => {
            let mut steps = spp(&[4, 16], &[]);
            for r in ["64", "256"] {
                steps.push(Step::new(method, format!("rays {r}"), 16, &[("rays", r.to_string())]));
            }
            for (label, f) in [("0.5x", 0.5f32), ("2x", 2.0)] {
                steps.push(Step::new(
                    method,
                    format!("threshold {label}"),
                    16,
                    &[("threshold", format!("{}", threshold * f))],
                ));
            }
            steps.extend(spp(&[64], &[]));
            steps
        }
        ("decomp", true) => spp(&[1, 4], &[q(), ("rays", "32".into())]),
        _ => Vec::new(),
    }
}

/// One finished run, as read back from its stats and image.
#[derive(Clone, Debug)]
struct Run {
    name: String,
    step: Step,
    image: PathBuf,
    stats: PathBuf,
    spp_done: u64,
    seconds_total: f64,
    seconds_preprocess: f64,
    seconds_render: f64,
    phases: Map<String, Value>,
    counts: Map<String, Value>,
    cmp: metrics::Comparison,
}

impl Run {
    /// Preprocess + render: the time the comparisons use.
    fn seconds(&self) -> f64 {
        self.seconds_preprocess + self.seconds_render
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Metric {
    RelMse,
    Robust,
}

impl Metric {
    const ALL: [Metric; 2] = [Metric::RelMse, Metric::Robust];

    fn key(self) -> &'static str {
        match self {
            Metric::RelMse => "rel_mse",
            Metric::Robust => "robust_rel_mse",
        }
    }

    fn of(self, c: &metrics::Comparison) -> f64 {
        match self {
            Metric::RelMse => c.rel_mse,
            Metric::Robust => c.robust_rel_mse,
        }
    }
}

/// The reference's own contribution to every relMSE against it.
#[derive(Clone, Debug)]
struct NoiseFloor {
    rel_mse: f64,
    robust_rel_mse: f64,
    /// `estimate` (the reference's spp is known) or `upper_bound`.
    kind: &'static str,
    /// How it was measured, for people.
    source: String,
}

impl NoiseFloor {
    fn of(&self, m: Metric) -> f64 {
        match m {
            Metric::RelMse => self.rel_mse,
            Metric::Robust => self.robust_rel_mse,
        }
    }

    fn to_json(&self) -> Value {
        json!({
            "rel_mse": self.rel_mse,
            "robust_rel_mse": self.robust_rel_mse,
            "kind": self.kind,
            "source": self.source,
            "flag_below": FLOOR_FACTOR,
        })
    }
}

struct Reference {
    path: PathBuf,
    /// `given`, `beside_scene` or `rendered`.
    source: &'static str,
    spp: Option<u64>,
    image: Image,
    /// From an independent render beside the reference (fixed); `None` otherwise.
    floor: Option<NoiseFloor>,
}

/// Everything known about one scene so far.
struct SceneResult {
    name: String,
    scene: PathBuf,
    reference: Option<Reference>,
    runs: Vec<Run>,
    skipped: Vec<Value>,
    failed: Vec<Value>,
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

/// `parallax bench SCENE...`.
pub fn run(args: SceneBenchArgs) -> anyhow::Result<()> {
    if let Some(out) = &args.report_only {
        let path = crate::bench_report::write(out)?;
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
    // run (they are rewritten atomically after each). Installed before any render, so the
    // handler `render::run` would install (which only stops its own render) is not.
    let finished = Arc::new(AtomicUsize::new(0));
    {
        let finished = finished.clone();
        let out = args.out.clone();
        let _ = ctrlc::set_handler(move || {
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
        planned: per_scene * args.scenes.len(),
        done: 0,
        results: Vec::new(),
    };
    let names = scene_names(&args.scenes);
    for (i, (scene, name)) in args.scenes.iter().zip(&names).enumerate() {
        bench.scene(i, scene, name)?;
    }
    bench.write(None)?;
    print_summary(&bench.results);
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
}

impl Bench<'_> {
    fn write(&self, current: Option<&SceneResult>) -> anyhow::Result<()> {
        write_results(&self.args.out, &self.command, self.results.iter().chain(current))?;
        // The report is a view of results.json: a failure is a warning, not a lost bench.
        if let Err(e) = crate::bench_report::write(&self.args.out) {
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
            error: None,
        };
        let scene_args = SceneArgs {
            scene: scene.to_path_buf(),
            define: args.define.clone(),
            allow_unsupported: args.allow_unsupported,
            skip_missing: args.skip_missing,
            accel: args.accel,
        };
        let dir = args.out.join(name);
        eprintln!("bench: scene {}/{} {name} ({})", index + 1, args.scenes.len(), scene.display());
        let steps: Vec<Step> = std::fs::create_dir_all(&dir)
            .with_context(|| format!("creating {}", dir.display()))
            .and_then(|()| default_threshold(&scene_args))
            .and_then(|threshold| {
                result.reference = Some(find_reference(args, index, &scene_args, &dir)?);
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
            self.planned -= self.methods.iter().map(|m| ladder(m, args.quick, 1.0).len()).sum::<usize>();
        }

        // Index of each step within its method's ladder, and the method's slow run if any.
        let mut over_budget: Vec<(&str, f64)> = Vec::new();
        let mut k_in_method = 0;
        for (i, step) in steps.iter().enumerate() {
            k_in_method = if i > 0 && steps[i - 1].method == step.method { k_in_method + 1 } else { 1 };
            let run_name = format!("{}-{k_in_method}", step.method);
            if result.error.is_some() {
                break;
            }
            if let Some((_, slow)) = over_budget.iter().find(|(m, _)| *m == step.method) {
                let budget = args.budget.unwrap_or(0.0);
                let reason = format!("--budget {budget}: an earlier {} run took {slow:.1} s", step.method);
                result.skipped.push(json!({
                    "run": run_name, "method": step.method, "settings": step.settings(), "reason": reason,
                }));
                self.planned -= 1;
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
            match execute(step, &run_name, &scene_args, args, &dir, reference) {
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
                    result.failed.push(json!({
                        "run": run_name, "method": step.method, "settings": step.settings(),
                        "error": format!("{e:#}"),
                    }));
                    // Every run is compared with the same reference: a size mismatch would
                    // fail them all, so it ends the scene.
                    if e.chain()
                        .any(|c| matches!(c.downcast_ref::<ImageError>(), Some(ImageError::SizeMismatch(..))))
                    {
                        result.error = Some(format!("{run_name}: {e:#}"));
                        self.planned -= steps.len() - i - 1;
                    }
                }
            }
            self.write(Some(&result))?;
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

/// decomp's default `threshold` for the scene: 1.5% of its bounding-box diagonal, as
/// `DecompIntegrator::threshold_for` computes it (the scene is loaded once, without a BVH).
fn default_threshold(scene: &SceneArgs) -> anyhow::Result<f32> {
    use parallax_core::integrator::decomp::DEFAULT_THRESHOLD_FRACTION;
    let desc = parallax_scene::load(&scene.scene, &scene.load_options()?)?;
    let built = parallax_scene::instantiate(&desc, parallax_core::accel::AccelKind::Brute)?;
    let (lo, hi) = built.scene.bounds();
    let diagonal = (hi - lo).length();
    Ok(if diagonal.is_finite() && diagonal > 0.0 { diagonal * DEFAULT_THRESHOLD_FRACTION } else { 1.0 })
}

/// `spp` of `<stem>.meta.json` beside an image (the shared references' metadata).
fn meta_spp(image: &Path) -> Option<u64> {
    let text = std::fs::read_to_string(image.with_extension("meta.json")).ok()?;
    serde_json::from_str::<Value>(&text).ok()?["spp"].as_u64()
}

fn find_reference(
    args: &SceneBenchArgs,
    index: usize,
    scene: &SceneArgs,
    dir: &Path,
) -> anyhow::Result<Reference> {
    let beside = scene.scene.parent().map(|d| d.join("ref.exr")).filter(|p| p.is_file());
    let (path, source, spp) = match (args.reference.get(index), beside) {
        (Some(r), _) => (r.clone(), "given", meta_spp(r)),
        (None, Some(r)) => {
            let spp = meta_spp(&r);
            (r, "beside_scene", spp)
        }
        (None, None) => {
            let (path, spp) = render_reference(args, scene, dir)?;
            (path, "rendered", Some(spp))
        }
    };
    let image = Image::read(&path).with_context(|| format!("reading the reference {}", path.display()))?;
    let floor = if source == "rendered" { None } else { independent_floor(&path, &image, spp) };
    Ok(Reference { path, source, spp, image, floor })
}

/// The floor from `spp256.exr` beside the reference (see the module docs).
fn independent_floor(reference: &Path, image: &Image, ref_spp: Option<u64>) -> Option<NoiseFloor> {
    let other = reference.with_file_name("spp256.exr");
    if !other.is_file() || other.canonicalize().ok() == reference.canonicalize().ok() {
        return None;
    }
    let m = meta_spp(&other).unwrap_or(256) as f64;
    let c =
        match Image::read(&other).map_err(anyhow::Error::from).and_then(|o| Ok(metrics::compare(&o, image)?))
        {
            Ok(c) => c,
            Err(e) => {
                tracing::warn!("{}: no noise floor from it: {e:#}", other.display());
                return None;
            }
        };
    Some(match ref_spp {
        Some(n) => {
            let n = n as f64;
            NoiseFloor {
                rel_mse: c.rel_mse * m / (m + n),
                robust_rel_mse: c.robust_rel_mse * m / (m + n),
                kind: "estimate",
                source: format!("relMSE({}, reference) x {m}/({m} + {n})", other.display()),
            }
        }
        None => NoiseFloor {
            rel_mse: c.rel_mse,
            robust_rel_mse: c.robust_rel_mse,
            kind: "upper_bound",
            source: format!("relMSE({}, reference); the reference's spp is unknown", other.display()),
        },
    })
}

/// Renders (or reuses) `DIR/reference.exr`: `path` at `--reference-spp`, seed + 1.
fn render_reference(args: &SceneBenchArgs, scene: &SceneArgs, dir: &Path) -> anyhow::Result<(PathBuf, u64)> {
    let spp = args.reference_spp.unwrap_or(if args.quick { 64 } else { 1024 });
    let seed = args.seed.wrapping_add(1);
    let path = dir.join("reference.exr");
    let key_path = dir.join("reference.bench.json");
    let key = json!({
        "scene": scene.scene.canonicalize().unwrap_or_else(|_| scene.scene.clone()),
        "define": scene.define,
        "allow_unsupported": scene.allow_unsupported,
        "skip_missing": scene.skip_missing,
        "integrator": "path",
        "spp": spp,
        "seed": seed,
    });
    let old = std::fs::read_to_string(&key_path).ok().and_then(|t| serde_json::from_str::<Value>(&t).ok());
    if path.is_file() && old.as_ref() == Some(&key) {
        eprintln!("bench: reusing {} (same scene, defines, spp and seed)", path.display());
        return Ok((path, spp as u64));
    }
    eprintln!("bench: rendering a reference: path, {spp} spp, seed {seed} -> {}", path.display());
    render::run(RenderArgs {
        scene: scene.clone(),
        output: Some(path.clone()),
        integrator: Some("path".into()),
        spp: Some(spp),
        seed,
        threads: args.threads,
        time_limit: None,
        set: Vec::new(),
        stats: Some(dir.join("reference.json")),
        save_photons: None,
        load_photons: None,
        save_cache: None,
        load_cache: None,
    })
    .context("rendering the reference")?;
    write_text(&key_path, &serde_json::to_string_pretty(&key)?)?;
    Ok((path, spp as u64))
}

/// One ladder step through `render::run`, read back and compared with the reference.
fn execute(
    step: &Step,
    run_name: &str,
    scene: &SceneArgs,
    args: &SceneBenchArgs,
    dir: &Path,
    reference: &Image,
) -> anyhow::Result<Run> {
    let image_path = dir.join(format!("{run_name}.exr"));
    let stats_path = dir.join(format!("{run_name}.json"));
    render::run(RenderArgs {
        scene: scene.clone(),
        output: Some(image_path.clone()),
        integrator: Some(step.method.to_string()),
        spp: Some(step.spp),
        seed: args.seed,
        threads: args.threads,
        time_limit: None,
        set: step.set.iter().map(|(k, v)| format!("{k}={v}")).collect(),
        stats: Some(stats_path.clone()),
        save_photons: None,
        load_photons: None,
        save_cache: None,
        load_cache: None,
    })?;
    let text =
        std::fs::read_to_string(&stats_path).with_context(|| format!("reading {}", stats_path.display()))?;
    let stats: Value =
        serde_json::from_str(&text).with_context(|| format!("parsing {}", stats_path.display()))?;
    let image = Image::read(&image_path)?;
    let cmp = metrics::compare(&image, reference).context("comparing with the reference")?;
    let phases = stats["seconds"].as_object().cloned().unwrap_or_default();
    let phase = |k: &str| phases.get(k).and_then(Value::as_f64).unwrap_or(0.0);
    let seconds_preprocess = phases
        .iter()
        .filter(|(k, _)| !["load", "accel_build", "render"].contains(&k.as_str()))
        .filter_map(|(_, v)| v.as_f64())
        .fold(0.0, |a, b| a + b);
    Ok(Run {
        name: run_name.to_string(),
        step: step.clone(),
        image: image_path,
        stats: stats_path,
        spp_done: stats["spp"].as_u64().unwrap_or(step.spp as u64),
        seconds_total: stats["total_seconds"].as_f64().unwrap_or(f64::NAN),
        seconds_preprocess,
        seconds_render: phase("render"),
        counts: stats["counts"].as_object().cloned().unwrap_or_default(),
        phases,
        cmp,
    })
}

fn write_text(path: &Path, text: &str) -> anyhow::Result<()> {
    image::atomic_write(path, |tmp| {
        std::fs::write(tmp, text)
            .map_err(|e| ImageError::Io { path: tmp.to_path_buf(), message: e.to_string() })
    })
    .with_context(|| format!("writing {}", path.display()))
}

// ---------------------------------------------------------------------------------------
// Equal-error analysis

/// One run as a point of a method's time-error curve.
#[derive(Clone, Debug)]
struct Point {
    seconds: f64,
    error: f64,
    run: String,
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

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Status {
    /// A run sits exactly there.
    Exact,
    /// Log-log interpolation between two bracketing runs.
    Interpolated,
    /// Beyond the ladder on the good side: the value is a bound (at most).
    AtMost,
    /// Beyond the ladder on the bad side: unknown (`bound` says how far the ladder got).
    NotReached,
}

impl Status {
    fn key(self) -> &'static str {
        match self {
            Status::Exact => "exact",
            Status::Interpolated => "interpolated",
            Status::AtMost => "at_most",
            Status::NotReached => "not_reached",
        }
    }

    fn measured(self) -> bool {
        matches!(self, Status::Exact | Status::Interpolated)
    }
}

#[derive(Clone, Copy, Debug)]
struct Estimate {
    value: Option<f64>,
    status: Status,
    /// For `NotReached`: the slowest run's time (time to error) or the fastest run's time
    /// (error at time).
    bound: Option<f64>,
}

impl Estimate {
    fn to_json(self, key: &str, bound_key: &str) -> Value {
        let mut m = Map::new();
        m.insert(key.into(), json!(self.value));
        m.insert("status".into(), json!(self.status.key()));
        if self.status == Status::NotReached {
            m.insert(bound_key.into(), json!(self.bound));
        }
        Value::Object(m)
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
fn ratio(m: Estimate, d: Estimate) -> Value {
    let Some(dv) = d.value.filter(|v| *v > 0.0 && d.status.measured()) else {
        return json!({ "value": null, "status": "unknown" });
    };
    match (m.status, m.value, m.bound) {
        (s, Some(v), _) if s.measured() => json!({ "value": v / dv, "status": "measured" }),
        (Status::AtMost, Some(v), _) => json!({ "value": v / dv, "status": "at_most" }),
        (Status::NotReached, _, Some(b)) => json!({ "value": b / dv, "status": "at_least" }),
        _ => json!({ "value": null, "status": "unknown" }),
    }
}

/// The comparisons of one scene for one metric: (time_to_error, error_at_equal_time,
/// headline ratios per method with the number of targets used).
fn analyse(scene: &SceneResult, metric: Metric) -> (Value, Value, Map<String, Value>) {
    let floor = scene.noise_floor();
    let fronts: Vec<(&str, Vec<Point>)> =
        METHODS.iter().map(|m| (*m, front(&scene.runs, m, metric))).collect();
    let decomp = &fronts.iter().find(|(m, _)| *m == "decomp").expect("decomp is a method").1;
    let others: Vec<&(&str, Vec<Point>)> =
        fronts.iter().filter(|(m, f)| *m != "decomp" && !f.is_empty()).collect();

    let mut log_ratios: Vec<(&str, Vec<f64>)> = others.iter().map(|(m, _)| (*m, Vec::new())).collect();
    let mut tte = Vec::new();
    for target in decomp {
        let on_floor = floor.as_ref().map(|f| target.error < FLOOR_FACTOR * f.of(metric));
        let d = time_to_error(decomp, target.error);
        let mut methods = Map::new();
        let mut ratios = Map::new();
        methods.insert("decomp".into(), d.to_json("seconds", "slowest_run_seconds"));
        for (m, f) in &others {
            let e = time_to_error(f, target.error);
            methods.insert(m.to_string(), e.to_json("seconds", "slowest_run_seconds"));
            let r = ratio(e, d);
            if r["status"] == "measured" && on_floor != Some(true) {
                if let Some(v) = r["value"].as_f64().filter(|v| *v > 0.0) {
                    log_ratios.iter_mut().find(|(k, _)| k == m).expect("listed").1.push(v.ln());
                }
            }
            ratios.insert(m.to_string(), r);
        }
        tte.push(json!({
            "target": target.error, "from_run": target.run, "on_noise_floor": on_floor,
            "seconds": methods, "ratio_over_decomp": ratios,
        }));
    }

    let mut eat = Vec::new();
    for at in decomp {
        let d = error_at_time(decomp, at.seconds);
        let mut methods = Map::new();
        let mut ratios = Map::new();
        methods.insert("decomp".into(), d.to_json("error", "fastest_run_seconds"));
        for (m, f) in &others {
            let e = error_at_time(f, at.seconds);
            methods.insert(m.to_string(), e.to_json("error", "fastest_run_seconds"));
            let r = match (e.status, e.value, d.value) {
                (s, Some(v), Some(dv)) if s.measured() && dv > 0.0 => {
                    json!({ "value": v / dv, "status": "measured" })
                }
                (Status::AtMost, Some(v), Some(dv)) if dv > 0.0 => {
                    json!({ "value": v / dv, "status": "at_most" })
                }
                _ => json!({ "value": null, "status": "unknown" }),
            };
            ratios.insert(m.to_string(), r);
        }
        eat.push(json!({
            "seconds": at.seconds, "from_run": at.run, "error": methods, "ratio_over_decomp": ratios,
        }));
    }

    let mut headline = Map::new();
    for m in ["irrcache", "photon", "path"] {
        let logs = log_ratios.iter().find(|(k, _)| *k == m).map(|(_, v)| v.as_slice()).unwrap_or(&[]);
        let g = (!logs.is_empty()).then(|| (logs.iter().sum::<f64>() / logs.len() as f64).exp());
        headline.insert(format!("{m}_over_decomp"), json!(g));
        headline.insert(format!("{m}_targets"), json!(logs.len()));
    }
    (Value::Array(tte), Value::Array(eat), headline)
}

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
        "phases": r.phases,
        "rel_mse": r.cmp.rel_mse,
        "robust_rel_mse": r.cmp.robust_rel_mse,
        "mean_lum_ratio": r.cmp.mean_luminance_ratio,
        "mean_lum_error": r.cmp.mean_luminance_ratio - 1.0,
        "nonfinite_pixels": r.cmp.nonfinite_pixels,
        "on_noise_floor": floor.map(|f| r.cmp.rel_mse < FLOOR_FACTOR * f.rel_mse),
        "robust_on_noise_floor": floor.map(|f| r.cmp.robust_rel_mse < FLOOR_FACTOR * f.robust_rel_mse),
        "counts": r.counts,
    })
}

fn scene_json(s: &SceneResult) -> Value {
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
        "time_to_error": tte,
        "error_at_equal_time": eat,
        "headline": headline,
    })
}

const CSV_HEADER: &str = "scene,method,settings,spp,seconds_total,seconds_preprocess,seconds_render,rel_mse,\
robust_rel_mse,mean_lum_ratio,on_noise_floor,far_samples,records,photons_stored,mean_viable_triangles,run";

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

fn write_results<'a>(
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

fn print_summary(results: &[SceneResult]) {
    for s in results {
        println!("== {} ({})", s.name, s.scene.display());
        if let Some(e) = &s.error {
            println!("   error: {e}");
        }
        let floor = s.noise_floor();
        if let Some(r) = &s.reference {
            println!(
                "   reference {} ({}{}, {}x{})",
                r.path.display(),
                r.source,
                r.spp.map_or(String::new(), |n| format!(", {n} spp")),
                r.image.width,
                r.image.height
            );
        }
        match &floor {
            Some(f) => println!(
                "   noise floor relMSE {:.3e}, robust {:.3e} ({}: {}); '*' = relMSE below {FLOOR_FACTOR}x floor",
                f.rel_mse, f.robust_rel_mse, f.kind, f.source
            ),
            None => println!("   noise floor unknown"),
        }
        if s.runs.is_empty() {
            continue;
        }
        let w = s.runs.iter().map(|r| r.step.settings().len()).max().unwrap_or(0).max(8);
        println!(
            "   {:<12} {:<w$} {:>8} {:>8} {:>8} {:>11} {:>11} {:>8}",
            "run", "settings", "time s", "pre s", "total s", "relMSE", "robust", "lum"
        );
        for r in &s.runs {
            let mark = floor.as_ref().is_some_and(|f| r.cmp.rel_mse < FLOOR_FACTOR * f.rel_mse);
            println!(
                "   {:<12} {:<w$} {:>8.2} {:>8.2} {:>8.2} {:>11.4e} {:>11.4e} {:>8.4}{}",
                r.name,
                r.step.settings(),
                r.seconds(),
                r.seconds_preprocess,
                r.seconds_total,
                r.cmp.rel_mse,
                r.cmp.robust_rel_mse,
                r.cmp.mean_luminance_ratio,
                if mark { " *" } else { "" }
            );
        }
        for r in &s.skipped {
            println!(
                "   skipped {} ({})",
                r["run"].as_str().unwrap_or("?"),
                r["reason"].as_str().unwrap_or("")
            );
        }
        for r in &s.failed {
            println!(
                "   failed  {}: {}",
                r["run"].as_str().unwrap_or("?"),
                r["error"].as_str().unwrap_or("")
            );
        }
        let json = scene_json(s);
        for metric in Metric::ALL {
            let rows = json["time_to_error"][metric.key()].as_array().cloned().unwrap_or_default();
            if rows.is_empty() {
                continue;
            }
            println!(
                "   method seconds to reach decomp's {} (log-log interpolated; '<=' bound):",
                metric.key()
            );
            let methods: Vec<&str> =
                METHODS.iter().copied().filter(|m| rows[0]["seconds"].get(m).is_some()).collect();
            print!("   {:<12} {:>11}", "from run", "target");
            for m in &methods {
                print!(" {:>13}", m);
            }
            println!();
            for row in &rows {
                print!(
                    "   {:<12} {:>11.4e}",
                    row["from_run"].as_str().unwrap_or(""),
                    row["target"].as_f64().unwrap_or(f64::NAN)
                );
                for m in &methods {
                    print!(" {:>13}", fmt_estimate(&row["seconds"][*m], "seconds", " s"));
                }
                println!("{}", if row["on_noise_floor"] == true { "  (on the noise floor)" } else { "" });
            }
        }
        let rows = json["error_at_equal_time"]["rel_mse"].as_array().cloned().unwrap_or_default();
        if !rows.is_empty() {
            println!("   relMSE at decomp's times:");
            let methods: Vec<&str> =
                METHODS.iter().copied().filter(|m| rows[0]["error"].get(m).is_some()).collect();
            for row in &rows {
                print!("   {:>8.3} s", row["seconds"].as_f64().unwrap_or(f64::NAN));
                for m in &methods {
                    print!("  {m} {}", fmt_estimate(&row["error"][*m], "error", ""));
                }
                println!();
            }
        }
        let h = &json["headline"];
        for (label, h) in [("relMSE", h), ("robust relMSE", &h["robust_rel_mse"])] {
            println!(
                "   headline ({label}, time / decomp time at equal error): irrcache {} ({} targets), photon {} ({} targets), path {} ({} targets)",
                fmt_ratio(&h["irrcache_over_decomp"]),
                h["irrcache_targets"],
                fmt_ratio(&h["photon_over_decomp"]),
                h["photon_targets"],
                fmt_ratio(&h["path_over_decomp"]),
                h["path_targets"],
            );
        }
    }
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

    #[test]
    fn ladders_have_the_documented_steps() {
        let d = ladder("decomp", false, 0.1);
        assert_eq!(d.len(), 7);
        assert!(d.iter().any(|s| s.settings() == "spp=16 threshold=0.05"));
        assert!(d.iter().any(|s| s.settings() == "spp=16 threshold=0.2"));
        assert_eq!(ladder("path", false, 0.1).iter().map(|s| s.spp).collect::<Vec<_>>(), [16, 64, 256]);
        for m in METHODS {
            assert_eq!(ladder(m, true, 0.1).len(), 2, "{m}");
        }
    }

    #[test]
    fn csv_fields_are_quoted_when_needed() {
        assert_eq!(csv_field("a b"), "a b");
        assert_eq!(csv_field("a,\"b\""), "\"a,\"\"b\"\"\"");
    }
}
