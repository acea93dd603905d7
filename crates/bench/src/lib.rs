//! Parallax's benchmarks, run as `parallax bench`:
//!
//! - `parallax bench SCENE...`: the equal-error method benchmark over real scenes
//!   ([`scenes`]), its results files and its report ([`report`]);
//! - `parallax bench rays`: ray throughput of each backend on a generated ≥ 1 M-triangle
//!   interior, for camera, diffuse-bounce and shadow rays, at 1 and 2 threads ([`rays`]).
//!   Ratios are against baselines measured in the same run (Embree vs obvhs, 2 threads vs 1).

pub mod rays;
pub mod report;
pub mod results;
pub mod scenes;

use std::path::PathBuf;

use clap::{Args, Subcommand};
use parallax_core::accel::AccelKind;
use rays::{default_backends, ray_benchmark, RayBenchConfig};

/// Either a subcommand (`rays`) or scene files: clap rejects a mix of the two.
#[derive(Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct BenchArgs {
    #[command(subcommand)]
    pub what: Option<BenchWhat>,
    #[command(flatten)]
    pub scenes: scenes::SceneBenchArgs,
}

#[derive(Subcommand)]
pub enum BenchWhat {
    /// Rays per second per backend, ray kind and thread count.
    Rays(RayArgs),
}

#[derive(Args)]
pub struct RayArgs {
    /// Triangles in the generated interior.
    #[arg(long, default_value_t = 1_000_000)]
    pub triangles: usize,
    /// Camera rays per set (the bounce and shadow sets follow from the camera hits).
    #[arg(long, default_value_t = 1 << 20)]
    pub rays: usize,
    /// Timed repetitions per measurement (median reported; at least 3).
    #[arg(long, default_value_t = 5)]
    pub repetitions: usize,
    /// Thread counts to measure.
    #[arg(long, value_delimiter = ',', default_values_t = vec![1usize, 2])]
    pub threads: Vec<usize>,
    /// Backends (default: every available one): embree, bvh, obvhs, brute.
    #[arg(long, value_delimiter = ',')]
    pub accel: Vec<AccelKind>,
    /// Also measure Embree without its robust (watertight) mode.
    #[arg(long)]
    pub embree_fast: bool,
    /// Write the report as JSON.
    #[arg(long, value_name = "FILE.json")]
    pub json: Option<PathBuf>,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

/// Runs the bench `args` ask for; `print` takes what goes to stdout (the summary or the
/// ray report), whole lines.
pub fn run(args: BenchArgs, print: &dyn Fn(&str)) -> anyhow::Result<()> {
    match args.what {
        None => scenes::run(args.scenes, print),
        Some(BenchWhat::Rays(a)) => {
            if a.threads.contains(&0) {
                anyhow::bail!("--threads: thread counts must be at least 1");
            }
            let backends = if a.accel.is_empty() { default_backends() } else { a.accel.clone() };
            let config = RayBenchConfig {
                triangles: a.triangles,
                rays_per_set: a.rays,
                backends,
                threads: a.threads.clone(),
                repetitions: a.repetitions,
                compare_embree_robustness: a.embree_fast,
                seed: a.seed,
            };
            let report = ray_benchmark(&config);
            print(&format!("{report}\n"));
            if let Some(path) = &a.json {
                let text = report.to_json_string();
                parallax_core::image::atomic_write(path, |tmp| {
                    std::fs::write(tmp, &text).map_err(|e| parallax_core::image::ImageError::Io {
                        path: tmp.to_path_buf(),
                        message: e.to_string(),
                    })
                })?;
            }
            Ok(())
        }
    }
}
