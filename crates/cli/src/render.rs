//! `parallax render`: the command line of one job (`parallax_job::run`), and its `--stats`.

use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::bail;
use clap::Args;
use parallax_core::integrator::{CacheFiles, ParamValue};
use parallax_core::render::{Cancel, Component};
use parallax_job::{JobSpec, RunStats, SceneSource};

use crate::progress::Progress;
use crate::SceneOptions;

#[derive(Args)]
pub struct RenderArgs {
    /// Scene file (.xml Mitsuba 0.x/3.x, or .obj with its .mtl).
    #[arg(required_unless_present = "help_integrator")]
    pub scene: Option<PathBuf>,
    #[command(flatten)]
    pub scene_options: SceneOptions,
    /// Print an integrator's parameters (name, default, values, meaning) and exit; `all`
    /// prints every table as Markdown (`docs/parameters.md`).
    #[arg(long, value_name = "NAME|all", exclusive = true)]
    pub help_integrator: Option<String>,
    /// Output image: .exr (with albedo and normal layers), .pfm or .png.
    #[arg(short = 'o', long = "output", value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// Rendering method (default: the scene file's, else `path`).
    #[arg(long)]
    pub integrator: Option<String>,
    /// Samples per pixel (default: the scene file's, else 16).
    #[arg(long)]
    pub spp: Option<u32>,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Worker threads (default: all cores). The image does not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Stop at the first sample-wave boundary after this many seconds and write the image.
    #[arg(long, value_name = "SECONDS")]
    pub time_limit: Option<f64>,
    /// Set an integrator parameter (typed and checked; unknown names are errors).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// Write timings and counters as JSON.
    #[arg(long, value_name = "FILE.json")]
    pub stats: Option<PathBuf>,
    /// Save the photon map to FILE (`--integrator photon` or `decomp`).
    #[arg(long, value_name = "FILE")]
    pub save_photons: Option<PathBuf>,
    /// Render with the photon map in FILE instead of shooting photons (`photon` or `decomp`;
    /// the file must have been saved for the same scene).
    #[arg(long, value_name = "FILE")]
    pub load_photons: Option<PathBuf>,
    /// Save the method's cache to FILE: the far-field cache (`decomp`, view-independent)
    /// or the irradiance-cache records (`irrcache`).
    #[arg(long, value_name = "FILE")]
    pub save_cache: Option<PathBuf>,
    /// Render with the cache in FILE instead of building one (`decomp` or `irrcache`;
    /// saved for the same scene; a far-field cache's threshold is used).
    #[arg(long, value_name = "FILE")]
    pub load_cache: Option<PathBuf>,
    /// Light paths to keep, by length as Mitsuba counts it: `all`; `direct` (emitters seen
    /// and direct light, Mitsuba's `max_depth` = 2); `indirect` (the rest). With one seed,
    /// `direct` + `indirect` = `all`.
    #[arg(long, default_value = "all", value_name = "all|direct|indirect")]
    pub component: Component,
}

fn default_output(scene: &Path) -> PathBuf {
    let stem = scene.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "render".into());
    PathBuf::from(format!("{stem}.exr"))
}

impl RenderArgs {
    /// The scene and the job these arguments ask for.
    pub fn job(&self) -> anyhow::Result<(SceneSource, JobSpec)> {
        let Some(scene) = &self.scene else { bail!("render: give a scene file") };
        if self.spp == Some(0) {
            bail!("--spp must be at least 1");
        }
        let time_limit = match self.time_limit {
            None => None,
            // `Duration` holds up to about 5.8e11 years; beyond that is no limit a user means.
            Some(t) => match Duration::try_from_secs_f64(t) {
                Ok(d) if t > 0.0 => Some(d),
                _ => bail!(
                    "--time-limit must be a positive number of seconds, at most {}",
                    Duration::MAX.as_secs()
                ),
            },
        };
        if self.threads == Some(0) {
            bail!("--threads must be at least 1");
        }
        let mut set = Vec::new();
        for s in &self.set {
            let (k, v) =
                s.split_once('=').ok_or_else(|| anyhow::anyhow!("--set {s}: expected NAME=VALUE"))?;
            set.push((k.trim().to_string(), ParamValue::parse_cli(v.trim())));
        }
        let files = CacheFiles {
            load_photons: self.load_photons.clone(),
            save_photons: self.save_photons.clone(),
            load_cache: self.load_cache.clone(),
            save_cache: self.save_cache.clone(),
        };
        let job = JobSpec {
            output: self.output.clone().unwrap_or_else(|| default_output(scene)),
            integrator: self.integrator.clone(),
            spp: self.spp,
            seed: self.seed,
            threads: self.threads,
            time_limit,
            set,
            component: self.component,
            files,
        };
        Ok((self.scene_options.source(scene)?, job))
    }
}

/// Runs the job, with progress on stderr and Ctrl-C ending it at the next wave boundary.
pub fn run(args: RenderArgs) -> anyhow::Result<()> {
    if let Some(name) = &args.help_integrator {
        return help_integrator(name);
    }
    let stats = run_job(&args)?;
    if let Some(path) = &args.stats {
        parallax_job::write_stats(path, &stats)?;
    }
    Ok(())
}

/// Runs the job the arguments ask for and returns its statistics.
fn run_job(args: &RenderArgs) -> anyhow::Result<RunStats> {
    let (scene, job) = args.job()?;
    let cancel = Cancel::new();
    {
        let c = cancel.clone();
        let _ = ctrlc::set_handler(move || {
            eprintln!("\ninterrupted: finishing at the current wave boundary and writing the image");
            c.cancel();
        });
    }
    parallax_job::run(&scene, &job, &Progress::for_stderr(), &cancel)
}

/// `--help-integrator NAME|all`.
fn help_integrator(name: &str) -> anyhow::Result<()> {
    use parallax_core::integrator::{param_specs, parameters_markdown, text_table, INTEGRATORS};
    if name == "all" {
        out!("{}", parameters_markdown());
        return Ok(());
    }
    let Some(specs) = param_specs(name) else {
        bail!("unknown integrator '{name}' (available: {}, or all)", INTEGRATORS.join(", "));
    };
    outln!("{name}: set with `--set NAME=VALUE` or in the scene's <integrator type=\"{name}\">");
    out!("{}", text_table(&specs));
    Ok(())
}
