//! `parallax`: render scenes, compare images, inspect scenes.

/// `print!` / `println!` to stdout that end the program quietly when stdout is closed
/// (`parallax compare a b | head -3`) instead of panicking as the std macros do.
macro_rules! outln {
    () => { $crate::stdout::write_line(format_args!("")) };
    ($($arg:tt)*) => { $crate::stdout::write_line(format_args!($($arg)*)) };
}
macro_rules! out {
    ($($arg:tt)*) => { $crate::stdout::write(format_args!($($arg)*)) };
}

mod compare;
mod info;
mod progress;
mod render;
mod stdout;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};
use parallax_core::accel::AccelKind;
use parallax_job::SceneSource;

#[derive(Parser)]
#[command(name = "parallax", version, about = "A physically based global-illumination renderer")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene (Mitsuba XML or OBJ) to EXR, PFM or PNG.
    Render(render::RenderArgs),
    /// Compare an image with a reference: RMSE, relMSE, robust relMSE, mean luminance.
    Compare(compare::CompareArgs),
    /// Describe a scene: shapes, triangles, lights, materials, bounds, warnings.
    Info(info::InfoArgs),
    /// Benchmarks: `bench SCENE...` times decomp against irrcache, photon and path at equal
    /// error; `bench rays` measures ray throughput per backend.
    Bench(parallax_bench::BenchArgs),
}

/// A scene file and how to load it, for the commands that load one.
#[derive(Args, Clone)]
pub struct SceneArgs {
    /// Scene file (.xml Mitsuba 0.x/3.x, or .obj with its .mtl).
    pub scene: PathBuf,
    #[command(flatten)]
    pub options: SceneOptions,
}

/// How to load a scene.
#[derive(Args, Clone)]
pub struct SceneOptions {
    /// Set a Mitsuba `<default>` / `$name` parameter.
    #[arg(short = 'D', value_name = "NAME=VALUE")]
    pub define: Vec<String>,
    /// Downgrade unsupported plugins and parameters to one warning each, with a fallback.
    #[arg(long)]
    pub allow_unsupported: bool,
    /// Skip shapes whose mesh file is missing (one warning lists them).
    #[arg(long)]
    pub skip_missing: bool,
    /// Ray-query backend: `embree`, `bvh` (the pure-Rust 8-wide BVH, the default without
    /// Embree), `obvhs` (obvhs' compressed wide BVH, for comparison) or `brute` (tests every
    /// triangle; tiny scenes only).
    #[arg(long, value_name = "embree|bvh|obvhs|brute")]
    pub accel: Option<AccelKind>,
}

impl SceneOptions {
    /// The scene at `path` loaded with these options.
    pub fn source(&self, path: &std::path::Path) -> anyhow::Result<SceneSource> {
        SceneSource::new(
            path.to_path_buf(),
            &self.define,
            self.allow_unsupported,
            self.skip_missing,
            self.accel.unwrap_or_else(AccelKind::best_available),
        )
    }
}

impl SceneArgs {
    pub fn source(&self) -> anyhow::Result<SceneSource> {
        self.options.source(&self.scene)
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    progress::init_logging();
    let result = match cli.command {
        Command::Render(args) => render::run(args),
        Command::Compare(args) => compare::run(args),
        Command::Info(args) => info::run(args),
        Command::Bench(args) => parallax_bench::run(args, &|text| out!("{text}")),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
