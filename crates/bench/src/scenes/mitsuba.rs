//! `--compare-with mitsuba`: Mitsuba 3's path tracer as a peer row, run at decomp's times on
//! the same scene file and measured with our own metrics against the same
//! reference.
//!
//! # Finding Mitsuba
//!
//! Once per bench, `PYTHON -c 'import numpy, mitsuba'` (`--mitsuba-python`, default `python3`)
//! says whether the pip package is importable and which variant works:
//!
//! - `llvm_ad_rgb` (JIT-compiled, the fast one) when `DRJIT_LIBLLVM_PATH` is set, or when it
//!   is unset and [`LLVM_19`] exists (the bench then sets it for Mitsuba: LLVM 14 and 15 can
//!   crash with "Cannot select fminimum", see the script's docstring);
//! - else `scalar_rgb` (no JIT, several times slower), and the peer row says why.
//!
//! The runs go through `../shared/tools/peers/mitsuba_render.py` (`--mitsuba-script`, else
//! [`SCRIPT`] in the scene's folder or any folder above it, or in a `shared/` folder beside
//! one of them). When the script or the package is missing the scene's `peers` entry (and
//! the summary and report) says why, e.g. "mitsuba not importable: ModuleNotFoundError: ...",
//! and the bench goes on without the row.
//!
//! # Equal time
//!
//! After a scene's ladders Mitsuba runs first one pass of [`PASS_SPP`] spp (its shortest
//! possible run, which also measures its overhead: startup, import, scene load, EXR
//! writing), then once per distinct time of decomp's runs (method time; times within 10%
//! of each other merged; times below or within 10% of the one-pass run are skipped and
//! listed with the reason: Mitsuba cannot end an image that fast), then once more at twice
//! the slowest of decomp's times (or of the one-pass run), so that its front has two points
//! at least and brackets decomp's times ([`super::mitsuba_schedule`]). Each timed run is
//! the script's equal-time mode (`--time` = target minus the one-pass run's overhead;
//! passes of [`PASS_SPP`] spp so short budgets still end on whole passes), seed `--seed`,
//! `-D` defines as `--param`, `--threads` as given.
//!
//! *Which time is counted:* Mitsuba's **whole wall time**, from starting Python to its exit:
//! interpreter start, `import mitsuba`, scene load with its BVH, JIT compilation in the
//! first pass, every pass and writing the EXR. Ours (the method time) counts preprocessing
//! and rendering but not scene load and BVH build, so the comparison leans towards us by
//! Mitsuba's startup and load (its results.json row keeps `load` and `render` apart:
//! `seconds_render` is the passes alone, JIT included).
//!
//! Runs are `OUT/<scene>/mitsuba-<k>.exr` with the script's JSON as `mitsuba-<k>.json` and
//! its output as `mitsuba-<k>.log`; they join the scene's runs as method `mitsuba`, so they
//! are in results.json/csv, the fronts, the curves and the report. Ctrl-C kills a running
//! Mitsuba and keeps the finished runs.

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use parallax_core::image::{metrics, Image};
use serde_json::Value;
use std::collections::BTreeMap;

use crate::results::{CountValue, PeerRecord};

use super::execute::Run;
use super::ladder::Step;
use parallax_job::SceneSource;

/// The method name of Mitsuba's runs.
pub(super) const MITSUBA: &str = "mitsuba";

/// The LLVM the script's docstring asks for; used when `DRJIT_LIBLLVM_PATH` is unset.
pub(super) const LLVM_19: &str = "/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1";

/// The peer script, relative to the shared folder.
pub(super) const SCRIPT: &str = "tools/peers/mitsuba_render.py";

/// The target against Mitsuba: at equal wall time Mitsuba ends with at least this multiple of
/// decomp's relMSE.
pub(super) const MITSUBA_ERROR_TARGET: f64 = 5.0;

/// Samples per pass: small, so that a short budget still ends on a whole pass.
pub(super) const PASS_SPP: u32 = 4;

/// The smallest `--time` passed: the script then does one pass.
const MIN_BUDGET: f64 = 0.001;

/// A run is killed after this multiple of its target plus [`KILL_AFTER_SLACK`] seconds.
const KILL_AFTER_FACTOR: f64 = 10.0;
const KILL_AFTER_SLACK: f64 = 300.0;

/// The Mitsuba process being waited for, so that Ctrl-C can kill it.
pub(super) type ChildSlot = Arc<Mutex<Option<Child>>>;

/// Kills the process in `slot`, if any (the Ctrl-C handler).
pub(super) fn kill_running(slot: &ChildSlot) {
    let mut guard = slot.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(child) = guard.as_mut() {
        let _ = child.kill();
        let _ = child.wait();
    }
}

/// How to run Mitsuba, found once per bench by [`probe`].
#[derive(Clone, Debug)]
pub(super) struct Setup {
    pub(super) python: PathBuf,
    pub(super) version: String,
    pub(super) variant: &'static str,
    /// `DRJIT_LIBLLVM_PATH` for the child, when the bench sets it.
    pub(super) llvm_path: Option<PathBuf>,
    /// Why this variant, for people.
    pub(super) note: String,
    /// Interpreter start and `import mitsuba`, as the probe measured it (for people).
    pub(super) startup_seconds: f64,
}

/// The probe, run as `PYTHON -c PROBE VARIANT`: imports NumPy (the render script needs it)
/// and Mitsuba, tries the variant (if any), prints one JSON line.
const PROBE: &str = r#"
import json, sys, time
t0 = time.time()
try:
    import numpy
    import mitsuba as mi
except Exception as e:
    print(json.dumps({"error": "%s: %s" % (type(e).__name__, e)}))
    sys.exit(0)
out = {"version": mi.__version__, "variants": list(mi.variants())}
if len(sys.argv) > 1 and sys.argv[1]:
    try:
        mi.set_variant(sys.argv[1])
        out["variant_ok"] = True
    except Exception as e:
        out["variant_ok"] = False
        out["variant_error"] = "%s: %s" % (type(e).__name__, e)
out["seconds"] = time.time() - t0
print(json.dumps(out))
"#;

/// Whether Mitsuba is importable with `python`, and with which variant. `llvm_env` is
/// `DRJIT_LIBLLVM_PATH` as the bench found it and `llvm_19` the library to use when it is
/// unset. The error is the peer row's text: "mitsuba not importable: ...".
pub(super) fn probe(python: &Path, llvm_env: Option<OsString>, llvm_19: &Path) -> Result<Setup, String> {
    let (llvm_path, llvm_why) = match llvm_env {
        Some(p) => (None, Ok(format!("DRJIT_LIBLLVM_PATH={}", Path::new(&p).display()))),
        None if llvm_19.is_file() => (
            Some(llvm_19.to_path_buf()),
            Ok(format!("DRJIT_LIBLLVM_PATH={} (set by the bench)", llvm_19.display())),
        ),
        None => (None, Err(format!("DRJIT_LIBLLVM_PATH is unset and {} is absent", llvm_19.display()))),
    };
    let want = if llvm_why.is_ok() { "llvm_ad_rgb" } else { "" };
    let mut cmd = Command::new(python);
    cmd.arg("-c").arg(PROBE).arg(want).stdin(Stdio::null());
    if let Some(p) = &llvm_path {
        cmd.env("DRJIT_LIBLLVM_PATH", p);
    }
    let out = cmd
        .output()
        .map_err(|e| format!("mitsuba not importable: cannot run `{}`: {e}", python.display()))?;
    let stdout = String::from_utf8_lossy(&out.stdout);
    let line = stdout.lines().rev().find(|l| l.trim_start().starts_with('{'));
    let Some(info) = line.and_then(|l| serde_json::from_str::<Value>(l).ok()) else {
        return Err(format!(
            "mitsuba not importable: `{} -c 'import numpy, mitsuba'` {}: {}",
            python.display(),
            out.status,
            last_line(&String::from_utf8_lossy(&out.stderr))
        ));
    };
    parse_probe(&info, python, llvm_path, llvm_why)
}

/// The variant choice from the probe's JSON line.
fn parse_probe(
    info: &Value,
    python: &Path,
    llvm_path: Option<PathBuf>,
    llvm_why: Result<String, String>,
) -> Result<Setup, String> {
    if let Some(e) = info["error"].as_str() {
        return Err(format!("mitsuba not importable: {e}"));
    }
    let version = info["version"].as_str().unwrap_or("?").to_string();
    let has = |v: &str| info["variants"].as_array().is_some_and(|a| a.iter().any(|x| x == v));
    let startup_seconds = info["seconds"].as_f64().unwrap_or(0.0);
    let setup = |variant, llvm_path, note| Setup {
        python: python.to_path_buf(),
        version: version.clone(),
        variant,
        llvm_path,
        note,
        startup_seconds,
    };
    match llvm_why {
        Ok(why) if info["variant_ok"] == true => {
            Ok(setup("llvm_ad_rgb", llvm_path, format!("llvm_ad_rgb, {why}")))
        }
        _ if !has("scalar_rgb") => Err(format!("mitsuba {version} has no usable rgb variant")),
        Ok(why) => Ok(setup(
            "scalar_rgb",
            None,
            format!(
                "scalar_rgb (no JIT, slower): llvm_ad_rgb failed with {why}: {}",
                info["variant_error"].as_str().unwrap_or("not built")
            ),
        )),
        Err(why) => Ok(setup("scalar_rgb", None, format!("scalar_rgb (no JIT, slower): {why}"))),
    }
}

fn last_line(text: &str) -> String {
    text.lines().rev().find(|l| !l.trim().is_empty()).unwrap_or("no output").trim().to_string()
}

/// `--mitsuba-script` if given (it must exist), else [`SCRIPT`] in a folder above the
/// scene or in a `shared/` folder beside one of them.
pub(super) fn find_script(given: Option<&Path>, scene: &Path) -> Result<PathBuf, String> {
    if let Some(p) = given {
        return if p.is_file() {
            Ok(p.to_path_buf())
        } else {
            Err(format!("mitsuba peer script not found: --mitsuba-script {}", p.display()))
        };
    }
    let scene = scene.canonicalize().unwrap_or_else(|_| scene.to_path_buf());
    for dir in scene.ancestors().skip(1) {
        for candidate in [dir.join(SCRIPT), dir.join("shared").join(SCRIPT)] {
            if candidate.is_file() {
                return Ok(candidate);
            }
        }
    }
    Err(format!(
        "mitsuba peer script not found: no {SCRIPT} above {} (give --mitsuba-script PATH)",
        scene.display()
    ))
}

/// What the script's JSON says about a run (the fields the bench uses).
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Meta {
    pub(super) renderer: String,
    pub(super) variant: String,
    pub(super) integrator: String,
    pub(super) spp: u64,
    pub(super) passes: u64,
    pub(super) pass_spp: u64,
    pub(super) threads: Option<u64>,
    pub(super) load_seconds: f64,
    pub(super) render_seconds: f64,
    pub(super) first_pass_seconds: Option<f64>,
    /// The script's own wall time (from its first line, after the interpreter started).
    pub(super) script_seconds: Option<f64>,
}

/// Parses the JSON the script writes (`--meta`) and prints.
pub(super) fn parse_meta(text: &str) -> anyhow::Result<Meta> {
    let v: Value = serde_json::from_str(text.trim()).context("not JSON")?;
    let num = |k: &str| v[k].as_f64().with_context(|| format!("no number `{k}`"));
    let count = |k: &str| v[k].as_u64().with_context(|| format!("no count `{k}`"));
    let text = |k: &str| v[k].as_str().unwrap_or("").to_string();
    Ok(Meta {
        renderer: text("renderer"),
        variant: text("variant"),
        integrator: text("integrator"),
        spp: count("spp")?,
        passes: count("passes")?,
        pass_spp: count("pass_spp")?,
        threads: v["threads"].as_u64(),
        load_seconds: num("load_s")?,
        render_seconds: num("render_s")?,
        first_pass_seconds: v["first_pass_s"].as_f64(),
        script_seconds: v["wall_s_total"].as_f64(),
    })
}

/// The scene's `peers` entry when Mitsuba cannot run (the reason is the row).
pub(super) fn absent_entry(reason: &str) -> PeerRecord {
    PeerRecord::absent(MITSUBA, reason)
}

/// One Mitsuba run aiming at `target` seconds of whole wall time (`None`: one pass).
pub(super) struct Job<'a> {
    pub(super) setup: &'a Setup,
    pub(super) script: &'a Path,
    pub(super) scene: &'a SceneSource,
    pub(super) name: &'a str,
    pub(super) dir: &'a Path,
    pub(super) target: Option<f64>,
    /// The script's `--time`: the target minus the expected overhead.
    pub(super) render_budget: f64,
    pub(super) seed: u64,
    pub(super) threads: Option<usize>,
}

impl Job<'_> {
    /// The script's budget arguments: `--time` (render passes only, whole passes), or one
    /// pass.
    fn script_budget(&self) -> Vec<String> {
        match self.target {
            Some(_) => vec!["--time".into(), format!("{:.3}", self.render_budget.max(MIN_BUDGET))],
            None => vec!["--spp".into(), PASS_SPP.to_string()],
        }
    }

    pub(super) fn settings_label(&self) -> String {
        self.target.map_or("passes=1".to_string(), |t| format!("target_s={t:.3}"))
    }
}

/// Runs the script for `job`, waits (killable through `slot`), reads its image and JSON
/// back and compares with the reference.
pub(super) fn execute(job: &Job, reference: &Image, slot: &ChildSlot) -> anyhow::Result<Run> {
    let image_path = job.dir.join(format!("{}.exr", job.name));
    let meta_path = job.dir.join(format!("{}.json", job.name));
    let log_path = job.dir.join(format!("{}.log", job.name));
    // A failed run must not read an older run's files.
    let _ = std::fs::remove_file(&meta_path);
    let _ = std::fs::remove_file(&image_path);
    let log = std::fs::File::create(&log_path).with_context(|| format!("creating {}", log_path.display()))?;
    let mut cmd = Command::new(&job.setup.python);
    cmd.arg(job.script)
        .arg(&job.scene.path)
        .arg(&image_path)
        .args(job.script_budget())
        .args(["--pass-spp", &PASS_SPP.to_string()])
        .args(["--variant", job.setup.variant])
        .args(["--seed", &job.seed.to_string()])
        .arg("--meta")
        .arg(&meta_path)
        .stdin(Stdio::null())
        .stdout(log.try_clone()?)
        .stderr(log);
    if let Some(t) = job.threads {
        cmd.args(["--threads", &t.to_string()]);
    }
    for d in &super::reference::defines(job.scene) {
        cmd.args(["--param", d]);
    }
    if let Some(p) = &job.setup.llvm_path {
        cmd.env("DRJIT_LIBLLVM_PATH", p);
    }

    let start = Instant::now();
    let child = cmd.spawn().with_context(|| format!("starting {}", job.setup.python.display()))?;
    *slot.lock().unwrap_or_else(|e| e.into_inner()) = Some(child);
    let kill_after = KILL_AFTER_FACTOR * job.target.unwrap_or(0.0) + KILL_AFTER_SLACK;
    let status = loop {
        {
            let mut guard = slot.lock().unwrap_or_else(|e| e.into_inner());
            let child = guard.as_mut().expect("the child is in the slot until it ends");
            if let Some(status) = child.try_wait()? {
                guard.take();
                break Ok(status);
            }
            if start.elapsed().as_secs_f64() > kill_after {
                let _ = child.kill();
                let _ = child.wait();
                guard.take();
                break Err(kill_after);
            }
        }
        std::thread::sleep(Duration::from_millis(2));
    };
    let wall = start.elapsed().as_secs_f64();
    let log_tail = || last_line(&std::fs::read_to_string(&log_path).unwrap_or_default());
    match status {
        Err(limit) => bail!("killed after {limit:.0} s (see {})", log_path.display()),
        Ok(s) if !s.success() => bail!("{s}: {} (see {})", log_tail(), log_path.display()),
        Ok(_) => {}
    }
    let text =
        std::fs::read_to_string(&meta_path).with_context(|| format!("reading {}", meta_path.display()))?;
    let meta = parse_meta(&text).with_context(|| format!("parsing {}", meta_path.display()))?;
    let image = Image::read(&image_path)?;
    let cmp = metrics::compare(&image, reference).context("comparing with the reference")?;
    Ok(run_from(job, &meta, wall, image_path, meta_path, cmp))
}

/// The run as the bench records it: method time = whole wall time (see the module docs).
fn run_from(
    job: &Job,
    meta: &Meta,
    wall: f64,
    image: PathBuf,
    stats: PathBuf,
    cmp: metrics::Comparison,
) -> Run {
    let render = meta.render_seconds.min(wall);
    let mut phases = BTreeMap::new();
    phases.insert("startup_and_writing".into(), (wall - render - meta.load_seconds).max(0.0));
    phases.insert("load".into(), meta.load_seconds);
    phases.insert("render".into(), render);
    if let Some(f) = meta.first_pass_seconds {
        phases.insert("first_pass_with_jit".into(), f);
    }
    let mut counts = BTreeMap::new();
    counts.insert("passes".into(), CountValue::Integer(meta.passes as i64));
    counts.insert("pass_spp".into(), CountValue::Integer(meta.pass_spp as i64));
    if let Some(t) = meta.threads {
        counts.insert("threads".into(), CountValue::Integer(t as i64));
    }
    counts.insert("renderer".into(), CountValue::Text(meta.renderer.clone()));
    counts.insert("integrator".into(), CountValue::Text(meta.integrator.clone()));
    let mut set = match job.target {
        Some(t) => vec![
            ("target_s".to_string(), format!("{t:.3}")),
            ("time".to_string(), format!("{:.3}", job.render_budget.max(MIN_BUDGET))),
        ],
        None => vec![("passes".to_string(), "1".to_string())],
    };
    set.push(("pass_spp".into(), meta.pass_spp.to_string()));
    set.push(("variant".into(), meta.variant.clone()));
    let step = Step {
        method: MITSUBA,
        variant: job.target.map_or("one pass".to_string(), |t| format!("equal time {t:.3} s")),
        spp: u32::try_from(meta.spp).unwrap_or(u32::MAX),
        set,
    };
    Run {
        name: job.name.to_string(),
        step,
        image,
        stats,
        spp_done: meta.spp,
        seconds_total: wall,
        seconds_preprocess: wall - render,
        seconds_render: render,
        phases,
        repeats: Vec::new(),
        counts,
        cmp,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    /// A line the script printed (Mitsuba 3.9.1, scalar_rgb, the shared Cornell box).
    const SCRIPT_JSON: &str = r#"{"renderer": "mitsuba 3.9.1", "variant": "scalar_rgb", "scene": "scene-mi3.xml", "scene_params": {"max_depth": "-1"}, "out": "/tmp/mt/a.exr", "integrator": "PathIntegrator", "sampler": "IndependentSampler", "rfilter": "BoxFilter", "film": "HDRFilm", "resolution": [256, 256], "spp": 8, "spp_target": 0, "time_cap_s": 1.0, "pass_spp": 4, "passes": 2, "seed": 0, "pass_seeds": [0, 1], "max_depth": -1, "threads": 2, "load_s": 0.033, "render_s": 1.279, "first_pass_s": 0.634, "median_pass_s": 0.64, "wall_s_total": 1.893, "mean_rgb": [0.2267, 0.1163, 0.0265], "mean_luminance": 0.1333, "nonfinite_pixels": 0}"#;

    #[test]
    fn parses_the_scripts_json() {
        let m = parse_meta(SCRIPT_JSON).unwrap();
        assert_eq!((m.spp, m.passes, m.pass_spp, m.threads), (8, 2, 4, Some(2)));
        assert_eq!((m.load_seconds, m.render_seconds), (0.033, 1.279));
        assert_eq!((m.first_pass_seconds, m.script_seconds), (Some(0.634), Some(1.893)));
        assert_eq!((m.variant.as_str(), m.integrator.as_str()), ("scalar_rgb", "PathIntegrator"));
        assert!(parse_meta("{\"spp\": 8}").unwrap_err().to_string().contains("passes"));
        assert!(parse_meta("Traceback").is_err());
    }

    #[test]
    fn the_recorded_time_is_the_whole_wall_time() {
        let m = parse_meta(SCRIPT_JSON).unwrap();
        let setup = Setup {
            python: "python3".into(),
            version: "3.9.1".into(),
            variant: "scalar_rgb",
            llvm_path: None,
            note: String::new(),
            startup_seconds: 0.3,
        };
        let scene = SceneSource {
            path: "s.xml".into(),
            load: Default::default(),
            accel: parallax_core::accel::AccelKind::Bvh,
        };
        let job = Job {
            setup: &setup,
            script: Path::new("x.py"),
            scene: &scene,
            name: "mitsuba-1",
            dir: Path::new("."),
            target: Some(2.0),
            render_budget: 1.7,
            seed: 0,
            threads: None,
        };
        let cmp = metrics::Comparison {
            rmse: 0.0,
            rel_mse: 0.01,
            robust_rel_mse: 0.005,
            mean_luminance_ratio: 1.0,
            mean_luminance_ratio_unlit: 1.0,
            bright_pixels: 0,
            nonfinite_pixels: 0,
        };
        let r = run_from(&job, &m, 2.2, "a.exr".into(), "a.json".into(), cmp);
        assert_eq!(r.seconds(), 2.2);
        assert_eq!((r.seconds_render, r.spp_done, r.step.spp, r.step.method), (1.279, 8, 8, MITSUBA));
        assert!(r.step.settings().contains("variant=scalar_rgb"), "{}", r.step.settings());
    }

    #[test]
    fn a_bogus_python_gives_the_explanatory_row() {
        let e =
            probe(Path::new("/nonexistent/python3"), None, Path::new("/nonexistent/libLLVM.so")).unwrap_err();
        assert!(e.starts_with("mitsuba not importable: cannot run `/nonexistent/python3`"), "{e}");
        // A Python without the package (`-S`-like failure simulated by the probe's JSON).
        let info = json!({"error": "ModuleNotFoundError: No module named 'mitsuba'"});
        let e = parse_probe(&info, Path::new("python3"), None, Err("x".into())).unwrap_err();
        assert_eq!(e, "mitsuba not importable: ModuleNotFoundError: No module named 'mitsuba'");
        assert_eq!(absent_entry(&e).note, e);
    }

    #[test]
    fn without_llvm_19_the_variant_is_scalar_and_the_row_says_why() {
        let info = json!({"version": "3.9.1", "variants": ["scalar_rgb", "llvm_ad_rgb"], "seconds": 0.4});
        let s = parse_probe(&info, Path::new("python3"), None, Err("DRJIT_LIBLLVM_PATH is unset".into()))
            .unwrap();
        assert_eq!(s.variant, "scalar_rgb");
        assert!(s.note.contains("DRJIT_LIBLLVM_PATH is unset"), "{}", s.note);
        let info = json!({"version": "3.9.1", "variants": ["scalar_rgb", "llvm_ad_rgb"], "variant_ok": false,
                          "variant_error": "ImportError: no libLLVM"});
        let s = parse_probe(&info, Path::new("python3"), Some("/l.so".into()), Ok("set".into())).unwrap();
        assert_eq!((s.variant, s.llvm_path.is_none()), ("scalar_rgb", true));
        assert!(s.note.contains("ImportError: no libLLVM"), "{}", s.note);
        let info = json!({"version": "3.9.1", "variants": ["llvm_ad_rgb"], "variant_ok": true});
        let s = parse_probe(&info, Path::new("python3"), Some("/l.so".into()), Ok("set".into())).unwrap();
        assert_eq!((s.variant, s.llvm_path.as_deref()), ("llvm_ad_rgb", Some(Path::new("/l.so"))));
    }

    #[test]
    fn a_missing_script_is_explained() {
        let e =
            find_script(Some(Path::new("/nonexistent/mitsuba_render.py")), Path::new("s.xml")).unwrap_err();
        assert!(e.contains("mitsuba peer script not found"), "{e}");
        let e = find_script(None, Path::new("/nonexistent/dir/scene.xml")).unwrap_err();
        assert!(e.contains("--mitsuba-script"), "{e}");
    }
}
