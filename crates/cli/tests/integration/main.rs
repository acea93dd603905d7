//! End-to-end tests of the `parallax` binary: the README's default scene, bad input, and
//! (ignored, slow) the Mitsuba 3 reference comparison.

mod bench;
mod commands;
mod reference;
mod report;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub fn parallax(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_parallax"))
        .args(args)
        .env("PARALLAX_LOG", "warn")
        .output()
        .expect("the binary runs")
}

pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap()
}

/// `../shared` beside the checkout, when present.
pub fn shared_dir() -> Option<PathBuf> {
    let p = workspace_root().join("../shared");
    p.is_dir().then_some(p)
}

pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("parallax-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}
