//! Detects Intel Embree 3 (libembree3) and, when it is usable, links it and sets
//! `cfg(parallax_embree)`, which compiles `src/accel/embree.rs` in.
//!
//! Detection, in order:
//! 1. `PARALLAX_NO_EMBREE=1` (any value but empty or `0`) forces the pure-Rust fallback.
//! 2. `pkg-config embree3`, if the `pkg-config` binary and an `embree3.pc` exist (Debian's
//!    libembree-dev ships none, so this is for other installs).
//! 3. `libembree3.so` (or `libembree3.dylib`) in the usual library directories, with the
//!    headers under the matching `include/embree3`.
//!
//! The FFI in `embree.rs` is written by hand against Embree 3.13's headers with
//! `RTC_MAX_INSTANCE_LEVEL_COUNT == 1` and `RTC_MIN_WIDTH == 0`, both of which change struct
//! layouts. So a library is only accepted when its `rtcore_config.h` is found and says
//! exactly that; otherwise the build falls back with a warning rather than risk a
//! mismatched struct.
//!
//! The library is linked dynamically from a directory the dynamic loader searches by
//! default on Debian; an install elsewhere needs `LD_LIBRARY_PATH` at run time.

use std::env;
use std::path::{Path, PathBuf};
use std::process::Command;

struct Found {
    lib_dir: PathBuf,
    lib_file: PathBuf,
    config_header: PathBuf,
}

fn main() {
    println!("cargo:rustc-check-cfg=cfg(parallax_embree)");
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-env-changed=PARALLAX_NO_EMBREE");
    println!("cargo:rerun-if-env-changed=PKG_CONFIG_PATH");

    let disabled = env::var("PARALLAX_NO_EMBREE").is_ok_and(|v| !v.is_empty() && v != "0");
    if disabled {
        println!(
            "cargo:warning=Embree backend disabled by PARALLAX_NO_EMBREE; \
             only the pure-Rust obvhs backend is built"
        );
        return;
    }

    match find_embree() {
        Ok(found) => {
            println!("cargo:rustc-link-search=native={}", found.lib_dir.display());
            println!("cargo:rustc-link-lib=dylib=embree3");
            println!("cargo:rustc-cfg=parallax_embree");
            println!("cargo:rerun-if-changed={}", found.lib_file.display());
            println!("cargo:rerun-if-changed={}", found.config_header.display());
        }
        Err(why) => {
            println!(
                "cargo:warning=building without the Embree backend ({why}); \
                 only the pure-Rust obvhs backend is available. \
                 On Debian: apt-get install libembree-dev"
            );
            // Re-detect after a package install (Debian's package database changes then).
            // Watching the library directories instead would make cargo scan them
            // recursively on every build; watching missing files would rebuild every time.
            let dpkg = Path::new("/var/lib/dpkg/status");
            if dpkg.exists() {
                println!("cargo:rerun-if-changed={}", dpkg.display());
            }
        }
    }
}

fn find_embree() -> Result<Found, String> {
    let os = env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    let arch = env::var("CARGO_CFG_TARGET_ARCH").unwrap_or_default();
    if !matches!(arch.as_str(), "x86_64" | "aarch64") {
        return Err(format!("Embree 3 does not support target arch {arch}"));
    }
    let lib_name = match os.as_str() {
        "linux" => "libembree3.so",
        "macos" => "libembree3.dylib",
        _ => return Err(format!("Embree detection is not implemented for target OS {os}")),
    };
    // Detection looks at the build machine; it only describes the target when they agree.
    if env::var("HOST").ok() != env::var("TARGET").ok() {
        return Err("cross-compiling".into());
    }

    // Candidate (library directory, include directory) pairs: pkg-config first.
    let mut candidates: Vec<(PathBuf, PathBuf)> = Vec::new();
    if let (Some(lib), Some(inc)) = (pkg_config_var("libdir"), pkg_config_var("includedir")) {
        candidates.push((lib, inc));
    }
    let multiarch = format!("/usr/lib/{arch}-linux-gnu");
    for (lib, inc) in [
        (multiarch.as_str(), "/usr/include"),
        ("/usr/lib64", "/usr/include"),
        ("/usr/lib", "/usr/include"),
        ("/usr/local/lib", "/usr/local/include"),
        ("/usr/local/lib64", "/usr/local/include"),
        ("/opt/homebrew/lib", "/opt/homebrew/include"),
    ] {
        candidates.push((lib.into(), inc.into()));
    }

    let mut reasons = Vec::new();
    for (lib_dir, inc_dir) in candidates {
        let lib_file = lib_dir.join(lib_name);
        if !lib_file.exists() {
            continue;
        }
        let config_header = inc_dir.join("embree3").join("rtcore_config.h");
        match check_config_header(&config_header) {
            Ok(()) => return Ok(Found { lib_dir, lib_file, config_header }),
            Err(e) => reasons.push(format!("{}: {e}", lib_file.display())),
        }
    }
    if reasons.is_empty() {
        Err(format!("{lib_name} not found"))
    } else {
        Err(reasons.join("; "))
    }
}

/// `pkg-config --variable=NAME embree3`, if pkg-config and embree3.pc exist.
fn pkg_config_var(name: &str) -> Option<PathBuf> {
    let out = Command::new("pkg-config").args([&format!("--variable={name}"), "embree3"]).output().ok()?;
    let s = String::from_utf8(out.stdout).ok()?;
    let s = s.trim();
    (out.status.success() && !s.is_empty()).then(|| PathBuf::from(s))
}

/// Accepts only Embree 3.x headers configured the way `embree.rs`' struct layouts assume.
fn check_config_header(path: &Path) -> Result<(), String> {
    let text = std::fs::read_to_string(path).map_err(|_| format!("header {} not found", path.display()))?;
    let define = |name: &str| -> Option<String> {
        text.lines().find_map(|line| {
            let mut words = line.split_whitespace();
            (words.next() == Some("#define") && words.next() == Some(name))
                .then(|| words.next().unwrap_or("").to_string())
        })
    };
    let expect = |name: &str, want: &str| -> Result<(), String> {
        match define(name) {
            Some(v) if v == want => Ok(()),
            Some(v) => Err(format!("{name} is {v}, the FFI assumes {want}")),
            None => Err(format!("{name} not defined in {}", path.display())),
        }
    };
    expect("RTC_VERSION_MAJOR", "3")?;
    expect("RTC_MAX_INSTANCE_LEVEL_COUNT", "1")?;
    expect("EMBREE_MIN_WIDTH", "0")?;
    Ok(())
}
