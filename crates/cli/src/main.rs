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

mod bench;
mod bench_report;
mod bench_scenes;
mod compare;
mod info;
mod progress;
mod render;
mod stdout;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand, ValueEnum};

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
    Bench(bench::BenchArgs),
}

/// Options shared by every command that loads a scene.
#[derive(Args, Clone)]
pub struct SceneArgs {
    /// Scene file (.xml Mitsuba 0.x/3.x, or .obj with its .mtl).
    pub scene: PathBuf,
    /// Set a Mitsuba `<default>` / `$name` parameter.
    #[arg(short = 'D', value_name = "NAME=VALUE")]
    pub define: Vec<String>,
    /// Downgrade unsupported plugins and parameters to one warning each, with a fallback.
    #[arg(long)]
    pub allow_unsupported: bool,
    /// Skip shapes whose mesh file is missing (one warning lists them).
    #[arg(long)]
    pub skip_missing: bool,
    /// Ray-query backend.
    #[arg(long, value_enum)]
    pub accel: Option<AccelArg>,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum AccelArg {
    Embree,
    /// The pure-Rust 8-wide BVH (the default without Embree).
    Bvh,
    /// obvhs' compressed wide BVH (pure Rust; for comparison).
    Obvhs,
    /// The brute-force oracle (tests every triangle; tiny scenes only).
    Brute,
}

impl SceneArgs {
    pub fn load_options(&self) -> anyhow::Result<parallax_scene::LoadOptions> {
        let mut defines = Vec::new();
        for d in &self.define {
            let (k, v) = d.split_once('=').ok_or_else(|| anyhow::anyhow!("-D {d}: expected NAME=VALUE"))?;
            defines.push((k.trim().to_string(), v.to_string()));
        }
        Ok(parallax_scene::LoadOptions {
            defines,
            allow_unsupported: self.allow_unsupported,
            skip_missing: self.skip_missing,
        })
    }

    pub fn accel_kind(&self) -> parallax_core::accel::AccelKind {
        self.accel.map_or_else(parallax_core::accel::AccelKind::best_available, accel_kind)
    }
}

pub fn accel_kind(arg: AccelArg) -> parallax_core::accel::AccelKind {
    use parallax_core::accel::AccelKind;
    match arg {
        AccelArg::Embree => AccelKind::Embree,
        AccelArg::Bvh => AccelKind::Bvh,
        AccelArg::Obvhs => AccelKind::Obvhs,
        AccelArg::Brute => AccelKind::Brute,
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    progress::init_logging();
    let result = match cli.command {
        Command::Render(args) => render::run(args),
        Command::Compare(args) => compare::run(args),
        Command::Info(args) => info::run(args),
        Command::Bench(args) => bench::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
