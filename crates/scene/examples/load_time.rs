//! Times `parallax_scene::load` on a scene file (the parse only, no acceleration structure).
//!
//! ```text
//! cargo run --release -p parallax-scene --example load_time -- SCENE.xml [--skip-missing] [--allow-unsupported] [--runs N]
//! ```
//!
//! Prints the wall-clock seconds of each run, the shape and triangle counts, and the best run.

use std::path::PathBuf;
use std::time::Instant;

use parallax_scene::{load, LoadOptions};

fn main() {
    let mut args = std::env::args().skip(1);
    let mut path = None;
    let mut options = LoadOptions::default();
    let mut runs = 3;
    while let Some(a) = args.next() {
        match a.as_str() {
            "--skip-missing" => options.skip_missing = true,
            "--allow-unsupported" => options.allow_unsupported = true,
            "--runs" => runs = args.next().and_then(|n| n.parse().ok()).unwrap_or(3),
            _ => path = Some(PathBuf::from(a)),
        }
    }
    let Some(path) = path else {
        eprintln!("usage: load_time SCENE [--skip-missing] [--allow-unsupported] [--runs N]");
        std::process::exit(2);
    };
    let mut best = f64::INFINITY;
    for run in 0..runs {
        let t = Instant::now();
        match load(&path, &options) {
            Ok(d) => {
                let s = t.elapsed().as_secs_f64();
                best = best.min(s);
                let tris: usize = d.shapes.iter().map(|s| s.mesh.indices.len()).sum();
                println!("run {run}: {s:.3} s, {} shapes, {tris} triangles", d.shapes.len());
            }
            Err(e) => {
                eprintln!("error: {e}");
                std::process::exit(1);
            }
        }
    }
    println!("best {best:.3} s");
}
