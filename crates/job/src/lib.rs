//! One render as a library call, the one way Parallax runs a job: `parallax render` calls
//! [`run`], the bench loads each scene once ([`load`]) and calls [`run_loaded`] per step.
//! A job builds the integrator with `integrator::create_with_files` (photon-map and cache
//! files are the integrator's own inputs and outputs), renders in a pool of `threads`
//! workers, writes the image whole or not at all, and returns [`RunStats`].

mod stats;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::Context;
use parallax_core::accel::AccelKind;
use parallax_core::image::{self, Layers, ToneMap};
use parallax_core::integrator::{self, CacheFiles, ParamValue, Params};
use parallax_core::render::{Cancel, Component, ProgressSink, RenderSettings};

pub use stats::{CacheStats, FileSource, PhotonMapStats, RayStats, RunStats};

/// Samples per pixel when neither the job nor the scene file says.
pub const DEFAULT_SPP: u32 = 16;

/// A scene file and how to load it.
#[derive(Clone, Debug)]
pub struct SceneSource {
    pub path: PathBuf,
    pub load: parallax_scene::LoadOptions,
    pub accel: AccelKind,
}

impl SceneSource {
    /// `defines` are `NAME=VALUE` settings of the file's `<default>` / `$name` parameters.
    pub fn new(
        path: PathBuf,
        defines: &[String],
        allow_unsupported: bool,
        skip_missing: bool,
        accel: AccelKind,
    ) -> anyhow::Result<Self> {
        let mut parsed = Vec::new();
        for d in defines {
            let (k, v) = d.split_once('=').ok_or_else(|| anyhow::anyhow!("-D {d}: expected NAME=VALUE"))?;
            parsed.push((k.trim().to_string(), v.to_string()));
        }
        let load = parallax_scene::LoadOptions { defines: parsed, allow_unsupported, skip_missing };
        Ok(SceneSource { path, load, accel })
    }
}

/// A scene parsed and built once, for any number of jobs.
pub struct LoadedScene {
    pub source: SceneSource,
    pub desc: parallax_scene::SceneDescription,
    pub built: parallax_scene::Instantiated,
    /// Seconds the parse took (the acceleration structure's are in `built`).
    pub load_seconds: f64,
}

/// Parses and builds `source`'s scene, its warnings and notes logged.
pub fn load(source: &SceneSource) -> anyhow::Result<LoadedScene> {
    let t0 = Instant::now();
    let desc = parallax_scene::load(&source.path, &source.load)?;
    for w in &desc.warnings {
        tracing::warn!("{w}");
    }
    let load_seconds = t0.elapsed().as_secs_f64();
    let built = parallax_scene::instantiate(&desc, source.accel)?;
    for n in &built.notes {
        tracing::info!("{n}");
    }
    Ok(LoadedScene { source: source.clone(), desc, built, load_seconds })
}

/// Everything one render needs besides its scene.
#[derive(Clone, Debug)]
pub struct JobSpec {
    /// Output image: .exr (with its layers), .pfm or .png.
    pub output: PathBuf,
    /// The method (default: the scene file's, else `path`).
    pub integrator: Option<String>,
    /// Samples per pixel (default: the scene file's, else [`DEFAULT_SPP`]).
    pub spp: Option<u32>,
    pub seed: u64,
    /// Worker threads (default: all cores); the image does not depend on it.
    pub threads: Option<usize>,
    pub time_limit: Option<Duration>,
    /// Integrator parameters given beside the scene file's, which they override.
    pub set: Vec<(String, ParamValue)>,
    pub component: Component,
    pub files: CacheFiles,
}

/// Loads `scene`, renders `spec` over it, writes its image and returns its statistics.
/// `cancel` stops the render at the next sample-wave boundary; the image written then holds
/// the waves finished.
pub fn run(
    scene: &SceneSource,
    spec: &JobSpec,
    progress: &dyn ProgressSink,
    cancel: &Cancel,
) -> anyhow::Result<RunStats> {
    in_pool(spec, |threads| {
        let started = Instant::now();
        let loaded = load(scene)?;
        render_job(&loaded, spec, progress, cancel, threads, started, 0.0)
    })
}

/// [`run`] over a scene loaded before. Its statistics count the scene's one load in
/// `seconds` (`load`, `accel_build`) and in `total_seconds`.
pub fn run_loaded(
    scene: &LoadedScene,
    spec: &JobSpec,
    progress: &dyn ProgressSink,
    cancel: &Cancel,
) -> anyhow::Result<RunStats> {
    let prior = scene.load_seconds + scene.built.accel_build_seconds;
    in_pool(spec, |threads| render_job(scene, spec, progress, cancel, threads, Instant::now(), prior))
}

/// Checks `spec` and runs `f` in a pool of `spec.threads` workers.
fn in_pool(
    spec: &JobSpec,
    f: impl FnOnce(usize) -> anyhow::Result<RunStats> + Send,
) -> anyhow::Result<RunStats> {
    if spec.spp == Some(0) {
        anyhow::bail!("spp must be at least 1");
    }
    match spec.output.extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase()).as_deref() {
        Some("exr" | "pfm" | "png") => {}
        _ => anyhow::bail!("{}: unknown output format (use .exr, .pfm or .png)", spec.output.display()),
    }
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = spec.threads {
        anyhow::ensure!(n > 0, "threads must be at least 1");
        builder = builder.num_threads(n);
    }
    let pool = builder.build().context("starting worker threads")?;
    let threads = pool.current_num_threads();
    pool.install(|| f(threads))
}

fn render_job(
    loaded: &LoadedScene,
    spec: &JobSpec,
    progress: &dyn ProgressSink,
    cancel: &Cancel,
    threads: usize,
    started: Instant,
    prior_seconds: f64,
) -> anyhow::Result<RunStats> {
    let (desc, built, load_seconds) = (&loaded.desc, &loaded.built, loaded.load_seconds);
    let scene = &built.scene;

    let file_integrator = desc.integrator.as_ref();
    let name = match (&spec.integrator, file_integrator) {
        (Some(n), _) => n.clone(),
        (None, Some(f)) => f.kind.clone(),
        (None, None) => "path".to_string(),
    };
    let mut params = Params::new();
    if let Some(f) = file_integrator.filter(|f| f.kind == name) {
        for (k, v, loc) in &f.params {
            let value = match v {
                parallax_scene::ParamValue::Integer(i) => ParamValue::Integer(*i),
                parallax_scene::ParamValue::Float(x) => ParamValue::Float(*x),
                parallax_scene::ParamValue::Boolean(b) => ParamValue::Boolean(*b),
                parallax_scene::ParamValue::String(s) => ParamValue::String(s.clone()),
                parallax_scene::ParamValue::Rgb(c) => ParamValue::String(format!("{c}")),
            };
            params.push(k, value, loc.to_string());
        }
    }
    for (k, v) in &spec.set {
        params.push(k, v.clone(), "--set");
    }
    let integrator = integrator::create_with_files(&name, &mut params, &spec.files)?;
    let spp = spec.spp.or(built.file_spp).unwrap_or(DEFAULT_SPP).max(1);
    let settings = RenderSettings {
        spp,
        seed: spec.seed,
        time_limit: spec.time_limit,
        component: spec.component,
        ..Default::default()
    };
    tracing::info!(
        "{}: {} triangles, {} lights, {}x{}, {} spp, integrator {}{}, accel {} ({:.2} s), {} threads",
        loaded.source.path.display(),
        scene.geometry.triangle_count(),
        scene.lights.lights.len(),
        scene.camera.width,
        scene.camera.height,
        spp,
        integrator.name(),
        match spec.component {
            Component::All => String::new(),
            c => format!(" ({c} light only)"),
        },
        scene.accel.name(),
        built.accel_build_seconds,
        threads
    );

    let outcome = integrator.render(scene, &settings, progress, cancel)?;
    if outcome.stopped_early {
        tracing::warn!("stopped early after {} of {} spp", outcome.spp_done, spp);
    }
    let render_seconds: f64 = outcome.phases.iter().map(|(_, s)| s).sum();

    let images = outcome.film.develop();
    let mut named: Vec<(&str, &image::Image)> = vec![("albedo", &images.albedo), ("normal", &images.normal)];
    named.extend(outcome.aux_names.iter().zip(&images.aux).map(|(n, img)| (n.as_str(), img)));
    named.extend(outcome.extra_layers.iter().map(|(n, img)| (n.as_str(), img)));
    let tonemap = desc
        .camera
        .as_ref()
        .and_then(|c| c.film.tonemap)
        .map(|t| ToneMap { exposure: t.exposure, gamma: t.gamma })
        .unwrap_or_default();
    image::write(&spec.output, &images.beauty, &Layers { named, tonemap })
        .with_context(|| format!("writing {}", spec.output.display()))?;
    let rays = outcome.counters.total();
    tracing::info!(
        "wrote {} ({} spp, {:.2} s, {:.2} M rays/s)",
        spec.output.display(),
        outcome.spp_done,
        render_seconds,
        rays as f64 / render_seconds.max(1e-9) / 1e6
    );

    let seconds =
        [("load".to_string(), load_seconds), ("accel_build".to_string(), built.accel_build_seconds)]
            .into_iter()
            .chain(outcome.phases.iter().cloned())
            .collect();
    Ok(RunStats {
        scene: loaded.source.path.clone(),
        output: spec.output.clone(),
        integrator: integrator.name().to_string(),
        accel: scene.accel.name().to_string(),
        threads,
        resolution: [scene.camera.width, scene.camera.height],
        spp_requested: spp,
        spp: outcome.spp_done,
        stopped_early: outcome.stopped_early,
        seed: spec.seed,
        component: spec.component.name().to_string(),
        triangles: scene.geometry.triangle_count() as u64,
        seconds,
        total_seconds: prior_seconds + started.elapsed().as_secs_f64(),
        rays: RayStats {
            camera_and_bounce: outcome.counters.rays,
            shadow: outcome.counters.shadow_rays,
            total: rays,
        },
        rays_per_second: rays as f64 / render_seconds.max(1e-9),
        peak_memory_bytes: peak_memory_bytes(),
        photon_map: outcome.photon_map.as_ref().map(PhotonMapStats::from),
        cache: outcome.cache.as_ref().map(CacheStats::from),
        counts: outcome.counts.entries().into_iter().map(|(k, v)| (k.to_string(), v)).collect(),
    })
}

/// Writes `stats` as pretty JSON to `path`, whole or not at all.
pub fn write_stats(path: &Path, stats: &RunStats) -> anyhow::Result<()> {
    let text = serde_json::to_string_pretty(stats)?;
    image::atomic_write(path, |tmp| {
        std::fs::write(tmp, &text)
            .map_err(|e| image::ImageError::Io { path: tmp.to_path_buf(), message: e.to_string() })
    })
    .with_context(|| format!("writing {}", path.display()))
}

/// Reads statistics written by [`write_stats`].
pub fn read_stats(path: &Path) -> anyhow::Result<RunStats> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))
}

/// The process's peak resident memory, where the system tells it (Linux).
fn peak_memory_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}
