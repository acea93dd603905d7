//! `parallax render`: load, build, render in waves, write the image (and `--stats`).

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use clap::Args;
use parallax_core::image::{self, Layers, ToneMap};
use parallax_core::integrator::decomp::io as far_io;
use parallax_core::integrator::irrcache::io as irrcache_io;
use parallax_core::integrator::{self, ParamValue, Params};
use parallax_core::photon_map::caustic::CausticMap;
use parallax_core::photon_map::{io as photon_io, PhotonMap};
use parallax_core::render::{Cancel, Component, RenderSettings};

use crate::progress::Progress;
use crate::SceneArgs;

/// Samples per pixel when neither the command line nor the scene file says.
pub const DEFAULT_SPP: u32 = 16;

#[derive(Args)]
pub struct RenderArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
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
    #[arg(long, default_value = "all", value_name = "all|direct|indirect", value_parser = parse_component)]
    pub component: Component,
}

pub fn parse_component(s: &str) -> Result<Component, String> {
    s.parse()
}

fn peak_memory_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

fn default_output(scene: &Path) -> PathBuf {
    let stem = scene.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "render".into());
    PathBuf::from(format!("{stem}.exr"))
}

pub fn run(args: RenderArgs) -> anyhow::Result<()> {
    if args.spp == Some(0) {
        bail!("--spp must be at least 1");
    }
    if let Some(t) = args.time_limit {
        if !(t.is_finite() && t > 0.0) {
            bail!("--time-limit must be a positive number of seconds");
        }
    }
    let output = args.output.clone().unwrap_or_else(|| default_output(&args.scene.scene));
    // Fail on an unwritable or unknown output before spending time rendering.
    match output.extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase()).as_deref() {
        Some("exr" | "pfm" | "png") => {}
        _ => bail!("{}: unknown output format (use .exr, .pfm or .png)", output.display()),
    }

    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = args.threads {
        if n == 0 {
            bail!("--threads must be at least 1");
        }
        builder = builder.num_threads(n);
    }
    let pool = builder.build().context("starting worker threads")?;
    pool.install(|| render_in_pool(&args, &output, pool.current_num_threads()))
}

fn render_in_pool(args: &RenderArgs, output: &Path, threads: usize) -> anyhow::Result<()> {
    let t0 = Instant::now();
    let desc = parallax_scene::load(&args.scene.scene, &args.scene.load_options()?)?;
    for w in &desc.warnings {
        tracing::warn!("{w}");
    }
    let load_seconds = t0.elapsed().as_secs_f64();
    let accel = args.scene.accel_kind();
    let built = parallax_scene::instantiate(&desc, accel)?;
    for n in &built.notes {
        tracing::info!("{n}");
    }
    let scene = &built.scene;

    let file_integrator = desc.integrator.as_ref();
    let name = match (&args.integrator, file_integrator) {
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
    for s in &args.set {
        let (k, v) = s.split_once('=').ok_or_else(|| anyhow::anyhow!("--set {s}: expected NAME=VALUE"))?;
        params.push(k.trim(), ParamValue::parse_cli(v.trim()), "--set");
    }
    let cache_file = args.save_cache.is_some() || args.load_cache.is_some();
    if cache_file && name != "decomp" && name != "irrcache" {
        bail!(
            "--save-cache and --load-cache need --integrator decomp or irrcache (this render uses `{name}`)"
        );
    }
    if args.save_cache.is_some() && args.load_cache.is_some() {
        bail!("--save-cache and --load-cache cannot be used together");
    }
    let photon_file = args.save_photons.is_some() || args.load_photons.is_some() || cache_file;
    if photon_file && !["photon", "decomp", "irrcache"].contains(&name.as_str()) {
        bail!(
            "--save-photons and --load-photons need --integrator photon, decomp or irrcache (this render uses `{name}`)"
        );
    }
    let progress = Progress::for_stderr();
    let mut cache_json = serde_json::Value::Null;
    let spp = args.spp.or(built.file_spp).unwrap_or(DEFAULT_SPP).max(1);
    // With a photon map file the CLI builds or loads the map and hands it to the integrator.
    let mut photon_phases = Vec::new();
    let mut photon_rays = 0;
    let mut photon_map_json = serde_json::Value::Null;
    let integrator: Box<dyn integrator::Integrator> = if photon_file {
        // Every method reads the same global map; `decomp` and `irrcache` keep their own
        // parameters beside it.
        let decomp = if name == "decomp" {
            Some(integrator::decomp::DecompIntegrator::from_params(&mut params)?)
        } else {
            None
        };
        let irrcache = if name == "irrcache" {
            Some(integrator::irrcache::IrrCacheIntegrator::from_params(&mut params)?)
        } else {
            None
        };
        let p = match (&decomp, &irrcache) {
            (Some(d), _) => integrator::photon::PhotonIntegrator { map: d.photon_map, ..Default::default() },
            (_, Some(i)) => integrator::photon::PhotonIntegrator { map: i.photon_map, ..Default::default() },
            _ => integrator::photon::PhotonIntegrator::from_params(&mut params)?,
        };
        params.finish()?;
        let wanted = p.photon_settings(scene, args.seed);
        // `photons` = 0 asks for the automatic count.
        let automatic = decomp.as_ref().is_some_and(|d| d.automatic_photons());
        let mut decomp_points = None;
        let t = Instant::now();
        // Only `photon` reads a caustic map.
        let photon_method = decomp.is_none() && irrcache.is_none();
        let (map, made_with, caustic) = if let Some(path) = &args.load_photons {
            let photon_io::PhotonFile { map, settings: file, caustic } = photon_io::load(path, scene)?;
            photon_phases.push(("photon_load".to_string(), t.elapsed().as_secs_f64()));
            let differ = (wanted.photons != file.photons && !automatic)
                || wanted.seed != file.seed
                || wanted.lookup != file.lookup
                || wanted.radius.to_bits() != file.radius.to_bits()
                || wanted.radiance_photons.to_bits() != file.radiance_photons.to_bits()
                || wanted.boundary_correction != file.boundary_correction;
            if differ {
                tracing::warn!(
                    "{}: the map was built with {:?}; this render asked for {:?}; the file's map is used",
                    path.display(),
                    file,
                    wanted
                );
            }
            tracing::info!(
                "loaded photon map {} ({} photons{}), photon phase skipped",
                path.display(),
                map.len(),
                caustic.as_ref().map_or(String::new(), |(c, _)| format!(", {} caustic photons", c.len()))
            );
            photon_map_json = serde_json::json!({ "source": "loaded", "file": path });
            (map, file, caustic)
        } else if let Some(d) = decomp.as_ref().filter(|_| automatic) {
            let mut report = parallax_core::render::PhaseReport::default();
            let points = d.shading_point_phase(scene, args.seed, &progress, &mut report);
            let (map, made_with) = d.build_photon_map(scene, args.seed, spp, &points, &progress, &mut report);
            photon_phases.extend(report.phases);
            photon_rays = report.rays;
            photon_map_json = serde_json::json!({ "source": "built", "emitted": made_with.photons });
            decomp_points = Some(points);
            (map, made_with, None)
        } else {
            let (map, stats) = PhotonMap::build(scene, &wanted);
            photon_phases.push(("photons".to_string(), t.elapsed().as_secs_f64()));
            photon_rays = stats.rays;
            photon_map_json = serde_json::json!({ "source": "built" });
            let caustic = (photon_method && p.wants_caustic_map(scene)).then(|| {
                let t = Instant::now();
                let settings = p.caustic_settings(scene, args.seed);
                let (c, cstats) = CausticMap::build(scene, &settings);
                photon_phases.push(("caustic_photons".to_string(), t.elapsed().as_secs_f64()));
                photon_rays += cstats.rays;
                (c, settings)
            });
            (map, wanted, caustic)
        };
        if let Some(path) = &args.save_photons {
            let t = Instant::now();
            photon_io::save(path, scene, &map, &made_with, caustic.as_ref().map(|(c, s)| (c, s)))?;
            photon_phases.push(("photon_save".to_string(), t.elapsed().as_secs_f64()));
            tracing::info!("saved photon map {} ({} photons)", path.display(), map.len());
            photon_map_json["saved"] = serde_json::json!(path);
        }
        photon_map_json["photons"] = serde_json::json!(map.len());
        photon_map_json["radiance_photons"] = serde_json::json!(map.radiance_photon_count());
        photon_map_json["caustic_photons"] = serde_json::json!(caustic.as_ref().map_or(0, |(c, _)| c.len()));
        match (decomp, irrcache) {
            (_, Some(mut ic)) => {
                if let Some(path) = &args.load_cache {
                    let t = Instant::now();
                    let cache = irrcache_io::load(path, scene)?;
                    photon_phases.push(("cache_load".to_string(), t.elapsed().as_secs_f64()));
                    tracing::info!(
                        "loaded irradiance cache {} ({} records), first pass skipped",
                        path.display(),
                        cache.len()
                    );
                    cache_json =
                        serde_json::json!({ "source": "loaded", "file": path, "records": cache.len() });
                    ic = ic.with_cache(cache);
                } else if let Some(path) = &args.save_cache {
                    let mut report = parallax_core::render::PhaseReport::default();
                    let cache =
                        ic.build_cache(scene, Some(&map), args.seed, &progress, &Cancel::new(), &mut report);
                    photon_phases.extend(report.phases);
                    photon_rays += report.rays;
                    let t = Instant::now();
                    irrcache_io::save(path, scene, &cache)?;
                    photon_phases.push(("cache_save".to_string(), t.elapsed().as_secs_f64()));
                    tracing::info!("saved irradiance cache {} ({} records)", path.display(), cache.len());
                    let counts: serde_json::Map<String, serde_json::Value> =
                        report.counts.into_iter().map(|(k, v)| (k, serde_json::json!(v))).collect();
                    cache_json = serde_json::json!({ "source": "built", "saved": path, "counts": counts });
                    ic = ic.with_cache(cache);
                }
                Box::new(ic.with_map(map))
            }
            (Some(mut d), None) => {
                if let Some(path) = &args.load_cache {
                    let t = Instant::now();
                    let far = far_io::load(path, scene)?;
                    photon_phases.push(("cache_load".to_string(), t.elapsed().as_secs_f64()));
                    tracing::info!(
                        "loaded far-field cache {} ({} samples), shading-point and far-field phases skipped",
                        path.display(),
                        far.len()
                    );
                    cache_json =
                        serde_json::json!({ "source": "loaded", "file": path, "samples": far.len() });
                    d = d.with_far_field(far);
                } else if let Some(path) = &args.save_cache {
                    let mut report = parallax_core::render::PhaseReport::default();
                    let far = match decomp_points.as_mut() {
                        Some(points) => {
                            d.build_far_field_at(scene, &map, points, args.seed, &progress, &mut report)
                        }
                        None => d.build_far_field(scene, &map, args.seed, &progress, &mut report),
                    };
                    photon_phases.extend(report.phases);
                    photon_rays += report.rays;
                    let t = Instant::now();
                    far_io::save(path, scene, &far)?;
                    photon_phases.push(("cache_save".to_string(), t.elapsed().as_secs_f64()));
                    tracing::info!("saved far-field cache {} ({} samples)", path.display(), far.len());
                    let counts: serde_json::Map<String, serde_json::Value> =
                        report.counts.into_iter().map(|(k, v)| (k, serde_json::json!(v))).collect();
                    cache_json = serde_json::json!({ "source": "built", "saved": path, "counts": counts });
                    d = d.with_far_field(far);
                }
                Box::new(d.with_map(map))
            }
            (None, None) => match caustic {
                Some((c, _)) if photon_method => Box::new(p.with_map(map).with_caustic_map(c)),
                _ => Box::new(p.with_map(map)),
            },
        }
    } else {
        integrator::create(&name, &mut params)?
    };

    let settings = RenderSettings {
        spp,
        seed: args.seed,
        time_limit: args.time_limit.map(Duration::from_secs_f64),
        component: args.component,
        ..Default::default()
    };
    tracing::info!(
        "{}: {} triangles, {} lights, {}x{}, {} spp, integrator {}{}, accel {} ({:.2} s), {} threads",
        args.scene.scene.display(),
        scene.geometry.triangle_count(),
        scene.lights.lights.len(),
        scene.camera.width,
        scene.camera.height,
        spp,
        integrator.name(),
        match args.component {
            Component::All => String::new(),
            c => format!(" ({c} light only)"),
        },
        scene.accel.name(),
        built.accel_build_seconds,
        threads
    );

    let cancel = Cancel::new();
    {
        let c = cancel.clone();
        // A second Ctrl-C while we finish the wave and write still gets the default action
        // from the shell's point of view only if the handler is gone; we keep it simple.
        let _ = ctrlc::set_handler(move || {
            eprintln!("\ninterrupted: finishing at the current wave boundary and writing the image");
            c.cancel();
        });
    }
    let mut outcome = integrator.render(scene, &settings, &progress, &cancel);
    outcome.phases.splice(0..0, photon_phases);
    outcome.counters.rays += photon_rays;
    if outcome.stopped_early {
        tracing::warn!("stopped early after {} of {} spp", outcome.spp_done, spp);
    }
    let render_seconds: f64 = outcome.phases.iter().map(|(_, s)| s).sum();

    let images = outcome.film.develop();
    let mut named: Vec<(&str, &parallax_core::image::Image)> =
        vec![("albedo", &images.albedo), ("normal", &images.normal)];
    named.extend(outcome.aux_names.iter().zip(&images.aux).map(|(n, img)| (n.as_str(), img)));
    named.extend(outcome.extra_layers.iter().map(|(n, img)| (n.as_str(), img)));
    image::write(
        output,
        &images.beauty,
        &Layers {
            named,
            tonemap: desc
                .camera
                .as_ref()
                .and_then(|c| c.film.tonemap)
                .map(|t| ToneMap { exposure: t.exposure, gamma: t.gamma })
                .unwrap_or_default(),
        },
    )
    .with_context(|| format!("writing {}", output.display()))?;
    let rays = outcome.counters.rays + outcome.counters.shadow_rays;
    tracing::info!(
        "wrote {} ({} spp, {:.2} s, {:.2} M rays/s)",
        output.display(),
        outcome.spp_done,
        render_seconds,
        rays as f64 / render_seconds.max(1e-9) / 1e6
    );

    if let Some(stats_path) = &args.stats {
        let phases: serde_json::Map<String, serde_json::Value> =
            [("load".to_string(), load_seconds), ("accel_build".to_string(), built.accel_build_seconds)]
                .into_iter()
                .chain(outcome.phases.iter().cloned())
                .map(|(k, v)| (k, serde_json::json!(v)))
                .collect();
        let v = serde_json::json!({
            "scene": args.scene.scene,
            "output": output,
            "integrator": integrator.name(),
            "accel": scene.accel.name(),
            "threads": threads,
            "resolution": [scene.camera.width, scene.camera.height],
            "spp_requested": spp,
            "spp": outcome.spp_done,
            "stopped_early": outcome.stopped_early,
            "seed": args.seed,
            "component": args.component.name(),
            "triangles": scene.geometry.triangle_count(),
            "seconds": phases,
            "total_seconds": t0.elapsed().as_secs_f64(),
            "rays": { "camera_and_bounce": outcome.counters.rays, "shadow": outcome.counters.shadow_rays, "total": rays },
            "rays_per_second": rays as f64 / render_seconds.max(1e-9),
            "peak_memory_bytes": peak_memory_bytes(),
            "photon_map": photon_map_json,
            "cache": cache_json,
            "counts": outcome.counts.iter().map(|(k, v)| (k.clone(), serde_json::json!(v))).collect::<serde_json::Map<String, serde_json::Value>>(),
        });
        let text = serde_json::to_string_pretty(&v)?;
        image::atomic_write(stats_path, |tmp| {
            std::fs::write(tmp, &text).map_err(|e| parallax_core::image::ImageError::Io {
                path: tmp.to_path_buf(),
                message: e.to_string(),
            })
        })
        .with_context(|| format!("writing {}", stats_path.display()))?;
    }
    Ok(())
}
