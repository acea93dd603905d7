use parallax_core::image::Image;

use crate::{parallax, scratch, workspace_root};

#[test]
fn renders_the_default_scene_to_exr_png_and_stats() {
    let scene = workspace_root().join("scenes/cornell-box.xml");
    let exr = scratch("default.exr");
    let stats = scratch("default.json");
    let out = parallax(&[
        "render",
        scene.to_str().unwrap(),
        "-D",
        "res=48",
        "--spp",
        "4",
        "-o",
        exr.to_str().unwrap(),
        "--stats",
        stats.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let img = Image::read(&exr).unwrap();
    assert_eq!((img.width, img.height), (48, 48));
    assert!(img.pixels.iter().all(|p| p.is_finite()));
    assert!(img.mean().min_element() > 0.01, "the box is lit: mean {}", img.mean());
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert_eq!(json["spp"], 4);
    assert!(json["rays"]["total"].as_u64().unwrap() > 48 * 48 * 4);
    for phase in ["load", "accel_build", "render"] {
        assert!(json["seconds"][phase].as_f64().is_some(), "phase {phase} in {json}");
    }

    let png = scratch("default.png");
    let out = parallax(&[
        "render",
        scene.to_str().unwrap(),
        "-D",
        "res=16",
        "--spp",
        "1",
        "-o",
        png.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(std::fs::metadata(&png).unwrap().len() > 0);

    // The image compares with itself perfectly.
    let out = parallax(&["compare", exr.to_str().unwrap(), exr.to_str().unwrap(), "--json"]);
    assert!(out.status.success());
    let c: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(c["rel_mse"], 0.0);
}

#[test]
fn thread_count_does_not_change_the_image() {
    let scene = workspace_root().join("scenes/cornell-box.xml");
    let a = scratch("t1.pfm");
    let b = scratch("t2.pfm");
    for (threads, out) in [("1", &a), ("2", &b)] {
        let o = parallax(&[
            "render",
            scene.to_str().unwrap(),
            "-D",
            "res=24",
            "--spp",
            "3",
            "--threads",
            threads,
            "-o",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
}

#[test]
fn photon_maps_save_and_load_through_the_cli() {
    let scene = workspace_root().join("scenes/cornell-box.xml");
    let s = scene.to_str().unwrap();
    let map = scratch("cornell.pxpm");
    let (built, loaded) = (scratch("pm-built.pfm"), scratch("pm-loaded.pfm"));
    let stats = scratch("pm-loaded.json");
    let common =
        ["render", s, "-D", "res=16", "--spp", "1", "--integrator", "photon", "--set", "photons=3000"];
    let run = |extra: &[&str]| {
        let args: Vec<&str> = common.iter().chain(extra).copied().collect();
        let o = parallax(&args);
        assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
    };
    run(&["--set", "fg_samples=2", "--save-photons", map.to_str().unwrap(), "-o", built.to_str().unwrap()]);
    run(&[
        "--set",
        "fg_samples=2",
        "--load-photons",
        map.to_str().unwrap(),
        "-o",
        loaded.to_str().unwrap(),
        "--stats",
        stats.to_str().unwrap(),
    ]);
    assert_eq!(std::fs::read(&built).unwrap(), std::fs::read(&loaded).unwrap());
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert_eq!(json["photon_map"]["source"], "loaded", "{json}");
    assert!(json["seconds"]["photon_load"].as_f64().is_some(), "{json}");
    assert!(json["seconds"].get("photons").is_none(), "the photon phase is skipped: {json}");

    let out = scratch("pm-x.pfm");
    let o = out.to_str().unwrap();
    fails_with(
        &["render", s, "-D", "res=8", "--load-photons", map.to_str().unwrap(), "-o", o],
        "the integrator photon, decomp or irrcache",
    );
    let mut bytes = std::fs::read(&map).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 1;
    let damaged = scratch("damaged.pxpm");
    std::fs::write(&damaged, bytes).unwrap();
    fails_with(
        &[
            "render",
            s,
            "-D",
            "res=8",
            "--integrator",
            "photon",
            "--load-photons",
            damaged.to_str().unwrap(),
            "-o",
            o,
        ],
        "checksum",
    );
}

/// decomp's map carries its boundary correction (`photon_map::coverage`) through a file: the
/// loaded map renders the image of the built one, which is the plain render's.
#[test]
fn decomp_photon_maps_keep_their_boundary_correction_through_a_file() {
    let scene = workspace_root().join("scenes/cornell-box.xml");
    let s = scene.to_str().unwrap();
    let map = scratch("cornell-decomp.pxpm");
    let images = [scratch("dpm-plain.pfm"), scratch("dpm-built.pfm"), scratch("dpm-loaded.pfm")];
    let common =
        ["render", s, "-D", "res=16", "--spp", "1", "--integrator", "decomp", "--set", "photons=3000"];
    let extras: [Vec<&str>; 3] = [
        vec![],
        vec!["--save-photons", map.to_str().unwrap()],
        vec!["--load-photons", map.to_str().unwrap()],
    ];
    for (extra, image) in extras.iter().zip(&images) {
        let args: Vec<&str> = common
            .iter()
            .copied()
            .chain(extra.iter().copied())
            .chain(["-o", image.to_str().unwrap()])
            .collect();
        let o = parallax(&args);
        assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
        if extra.first() == Some(&"--load-photons") {
            // The file says the map was corrected, as decomp's default asks: no warning.
            assert!(!String::from_utf8_lossy(&o.stderr).contains("the map was built with"));
        }
    }
    let bytes: Vec<Vec<u8>> = images.iter().map(|i| std::fs::read(i).unwrap()).collect();
    assert_eq!(bytes[0], bytes[1], "saving changed the image");
    assert_eq!(bytes[1], bytes[2], "the loaded map renders another image");
    // Asking for no correction with the corrected map is a warning, and the file's map is used.
    let o = parallax(&[
        "render",
        s,
        "-D",
        "res=16",
        "--spp",
        "1",
        "--integrator",
        "decomp",
        "--set",
        "photons=3000",
        "--set",
        "boundary_correction=false",
        "--load-photons",
        map.to_str().unwrap(),
        "-o",
        scratch("dpm-x.pfm").to_str().unwrap(),
    ]);
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("boundary_correction: true"));
}

fn fails_with(args: &[&str], needle: &str) {
    let out = parallax(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{args:?} should fail");
    assert!(err.contains(needle), "{args:?}: expected '{needle}' in: {err}");
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
}

#[test]
fn bad_input_gives_clear_errors() {
    let scene = workspace_root().join("scenes/cornell-box.xml");
    let s = scene.to_str().unwrap();
    fails_with(&["render", "/nonexistent/scene.xml"], "/nonexistent/scene.xml");
    fails_with(&["render", s, "--set", "max_deph=3", "-o", scratch("x.exr").to_str().unwrap()], "max_deph");
    fails_with(
        &["render", s, "--set", "max_depth=abc", "-o", scratch("x.exr").to_str().unwrap()],
        "max_depth",
    );
    fails_with(&["render", s, "-o", scratch("x.bmp").to_str().unwrap()], "unknown output format");
    fails_with(
        &["render", s, "--integrator", "nope", "-o", scratch("x.exr").to_str().unwrap()],
        "unknown integrator",
    );
    fails_with(&["render", s, "--spp", "0"], "--spp");
    // A limit beyond what a `Duration` holds is an error, not a panic.
    for value in ["1e300", "inf", "nan", "-1", "0"] {
        let arg = format!("--time-limit={value}");
        fails_with(&["render", s, &arg, "-o", scratch("x.exr").to_str().unwrap()], "--time-limit must be");
    }
    let bad = scratch("bad.xml");
    std::fs::write(&bad, "<scene version=\"3.0.0\">\n  <shape type=\"rectangle\">\n    <float name=\"nonsense\" value=\"1\"/>\n  </shape>\n</scene>\n").unwrap();
    fails_with(&["render", bad.to_str().unwrap()], "bad.xml:3:");
    fails_with(&["compare", "/nonexistent/a.exr", "/nonexistent/b.exr"], "/nonexistent/a.exr");
}

#[test]
fn decomp_writes_its_layers_and_counts_and_reuses_its_cache() {
    let scene = workspace_root().join("scenes/cornell-box.xml");
    let s = scene.to_str().unwrap();
    let cache = scratch("cornell.pxfar");
    let (built, loaded) = (scratch("dc-built.exr"), scratch("dc-loaded.exr"));
    let (stats_built, stats_loaded) = (scratch("dc-built.json"), scratch("dc-loaded.json"));
    let common =
        ["render", s, "-D", "res=24", "--spp", "2", "--integrator", "decomp", "--set", "photons=5000"];
    let run = |extra: &[&str]| {
        let args: Vec<&str> = common.iter().chain(extra).copied().collect();
        let o = parallax(&args);
        assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
    };
    let (c, b, sb) = (cache.to_str().unwrap(), built.to_str().unwrap(), stats_built.to_str().unwrap());
    run(&["--save-cache", c, "-o", b, "--stats", sb]);
    let (l, sl) = (loaded.to_str().unwrap(), stats_loaded.to_str().unwrap());
    run(&["--load-cache", c, "-o", l, "--stats", sl]);
    let beauty = |p: &std::path::Path| Image::read(p).unwrap().pixels;
    assert_eq!(beauty(&built), beauty(&loaded), "the loaded cache renders the same image");
    for layer in ["far", "near", "samples", "albedo"] {
        let img = parallax_core::image::exr_io::read_layer(&built, layer).unwrap();
        assert_eq!((img.width, img.height), (24, 24), "layer {layer}");
        assert!(img.pixels.iter().all(|p| p.is_finite()), "layer {layer}");
    }
    let far = parallax_core::image::exr_io::read_layer(&built, "far").unwrap();
    assert!(far.mean().min_element() > 0.0, "the far field lights the box: {}", far.mean());
    let samples = parallax_core::image::exr_io::read_layer(&built, "samples").unwrap();
    assert!(samples.pixels.iter().any(|p| p.x == 1.0), "some far-field sample is visible");

    let read_json = |p: &std::path::Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
    };
    let jb = read_json(&stats_built);
    for phase in ["photons", "shading_points", "far_field", "near_field", "cache_save", "render"] {
        assert!(jb["seconds"][phase].as_f64().is_some(), "phase {phase} in {jb}");
    }
    assert!(jb["counts"]["far_samples"].as_f64().unwrap() > 0.0, "{jb}");
    assert_eq!(jb["cache"]["saved"], c, "{jb}");
    for count in ["near_triangles", "mean_viable_triangles", "near_sums", "photons_stored"] {
        assert!(jb["counts"][count].as_f64().is_some(), "count {count} in {jb}");
    }
    let jl = read_json(&stats_loaded);
    assert_eq!(jl["cache"]["source"], "loaded", "{jl}");
    assert!(jl["seconds"].get("far_field").is_none(), "the far-field phase is skipped: {jl}");

    let o = scratch("dc-x.pfm");
    let o = o.to_str().unwrap();
    fails_with(
        &["render", s, "-D", "res=8", "--load-cache", c, "-o", o],
        "the integrator decomp or irrcache",
    );
    let mut bytes = std::fs::read(&cache).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 4;
    let damaged = scratch("damaged.pxfar");
    std::fs::write(&damaged, bytes).unwrap();
    let d = damaged.to_str().unwrap();
    fails_with(
        &["render", s, "-D", "res=8", "--integrator", "decomp", "--load-cache", d, "-o", o],
        "checksum",
    );
    fails_with(
        &["render", s, "-D", "res=8", "--integrator", "decomp", "--set", "threshold=-1", "-o", o],
        "threshold",
    );
}

#[test]
fn irrcache_records_save_and_load_through_the_cli() {
    let scene = workspace_root().join("scenes/cornell-box.xml");
    let s = scene.to_str().unwrap();
    let cache = scratch("cornell.pxirc");
    let (built, loaded, stats) =
        (scratch("ic-built.exr"), scratch("ic-loaded.exr"), scratch("ic-loaded.json"));
    let common = [
        "render",
        s,
        "-D",
        "res=24",
        "--spp",
        "2",
        "--integrator",
        "irrcache",
        "--set",
        "photons=5000",
        "--set",
        "rays=64",
    ];
    let run = |extra: &[&str]| {
        let args: Vec<&str> = common.iter().chain(extra).copied().collect();
        let o = parallax(&args);
        assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
    };
    run(&["--save-cache", cache.to_str().unwrap(), "-o", built.to_str().unwrap()]);
    run(&[
        "--load-cache",
        cache.to_str().unwrap(),
        "-o",
        loaded.to_str().unwrap(),
        "--stats",
        stats.to_str().unwrap(),
    ]);
    assert_eq!(Image::read(&built).unwrap().pixels, Image::read(&loaded).unwrap().pixels);
    let records = parallax_core::image::exr_io::read_layer(&built, "records").unwrap();
    assert!(records.pixels.iter().any(|p| p.x == 1.0), "some record is visible");
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert_eq!(json["cache"]["source"], "loaded", "{json}");
    assert!(json["cache"]["records"].as_u64().unwrap() > 10, "{json}");
}

#[test]
fn a_closed_stdout_ends_quietly_instead_of_panicking() {
    // `parallax info scene | head -1`: the reader is gone before parallax prints.
    let scene = workspace_root().join("scenes/cornell-box.xml");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_parallax"))
        .args(["info", scene.to_str().unwrap()])
        .env("PARALLAX_LOG", "warn")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("the binary runs");
    drop(child.stdout.take());
    let out = child.wait_with_output().expect("it ends");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "panicked: {err}");
    assert!(out.status.success(), "status {:?}: {err}", out.status);
}
