//! `parallax bench SCENE...` on a tiny Cornell box, and `parallax bench rays` still parsing.

use crate::{parallax, scratch, workspace_root};

fn render(scene: &str, spp: &str, seed: &str, out: &std::path::Path) {
    render_with(scene, spp, seed, out, &[]);
}

/// [`render`] with more arguments.
fn render_with(scene: &str, spp: &str, seed: &str, out: &std::path::Path, extra: &[&str]) {
    let mut args =
        vec!["render", scene, "-D", "res=16", "--spp", spp, "--seed", seed, "-o", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let o = parallax(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn bench_scenes_writes_results_per_run_and_bench_rays_still_parses() {
    let scene = workspace_root().join("scenes/cornell-box.xml");
    let scene = scene.to_str().unwrap();
    // A reference laid out like ../shared/references: ref.exr with its spp in ref.meta.json
    // and an independent render beside it for the noise floor.
    let refs = scratch("bench-reference");
    std::fs::create_dir_all(&refs).unwrap();
    let reference = refs.join("ref.exr");
    render(scene, "64", "7", &reference);
    std::fs::write(refs.join("ref.meta.json"), r#"{"spp": 64}"#).unwrap();
    render(scene, "16", "8", &refs.join("spp256.exr"));
    std::fs::write(refs.join("spp256.meta.json"), r#"{"spp": 16}"#).unwrap();

    let out = scratch("bench-out");
    let o = parallax(&[
        "bench",
        scene,
        "--quick",
        "-D",
        "res=16",
        "--reference",
        reference.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("headline"), "{stdout}");

    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col =
        |name: &str| header.iter().position(|h| *h == name).unwrap_or_else(|| panic!("{name} in {header:?}"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    // Two quick steps for each of the four methods.
    assert_eq!(rows.len(), 8, "{csv}");
    for method in ["path", "decomp", "irrcache", "photon"] {
        assert_eq!(rows.iter().filter(|r| r[col("method")] == method).count(), 2, "{method} in {csv}");
    }
    for r in &rows {
        assert_eq!(r.len(), header.len(), "{r:?}");
        for c in ["rel_mse", "robust_rel_mse", "mean_lum_ratio", "seconds_total"] {
            let v: f64 = r[col(c)].parse().unwrap_or_else(|_| panic!("{c} = {:?}", r[col(c)]));
            assert!(v.is_finite() && v >= 0.0, "{c} = {v}");
        }
        // The floor is known, so every run is flagged one way or the other.
        assert!(["true", "false"].contains(&r[col("on_noise_floor")]), "{r:?}");
        assert!(out.join("cornell-box").join(format!("{}.exr", r[col("run")])).is_file());
    }
    let decomp = rows.iter().find(|r| r[col("method")] == "decomp").unwrap();
    assert!(decomp[col("far_samples")].parse::<f64>().unwrap() > 0.0);
    let irrcache = rows.iter().find(|r| r[col("method")] == "irrcache").unwrap();
    assert!(irrcache[col("records")].parse::<f64>().unwrap() > 0.0);

    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    assert!(json["command"].is_array());
    let s = &json["scenes"][0];
    assert_eq!(s["name"], "cornell-box");
    assert_eq!(s["reference"]["source"], "given");
    assert_eq!(s["reference"]["spp"], 64);
    assert_eq!(s["noise_floor"]["kind"], "estimate");
    assert!(s["noise_floor"]["rel_mse"].as_f64().unwrap() > 0.0);
    assert_eq!(s["runs"].as_array().unwrap().len(), 8);
    for key in ["irrcache_over_decomp", "photon_over_decomp"] {
        let v = s["headline"].get(key).unwrap_or_else(|| panic!("{key} in {}", s["headline"]));
        assert!(v.is_null() || v.as_f64().unwrap() > 0.0, "{key} = {v}");
    }
    for metric in ["rel_mse", "robust_rel_mse"] {
        assert!(!s["time_to_error"][metric].as_array().unwrap().is_empty());
        assert!(!s["error_at_equal_time"][metric].as_array().unwrap().is_empty());
    }

    // --budget: after a run longer than the budget the method's ladder stops.
    let out2 = scratch("bench-budget");
    let o = parallax(&[
        "bench",
        scene,
        "--quick",
        "--methods",
        "path",
        "--budget",
        "1e-9",
        "--repeat",
        "2",
        "-D",
        "res=16",
        "--reference",
        reference.to_str().unwrap(),
        "--out",
        out2.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out2.join("results.json")).unwrap()).unwrap();
    assert_eq!(json["scenes"][0]["runs"].as_array().unwrap().len(), 1);
    assert_eq!(json["scenes"][0]["skipped"][0]["run"], "path-2");
    // --repeat 2: the finished run ran twice (its time is one of the two), the skipped one not at all.
    let run = &json["scenes"][0]["runs"][0];
    let repeats: Vec<f64> =
        run["seconds_method_repeats"].as_array().unwrap().iter().map(|t| t.as_f64().unwrap()).collect();
    assert_eq!(repeats.len(), 2, "{run}");
    assert!(repeats.contains(&run["seconds_method"].as_f64().unwrap()), "{run}");
    assert!(String::from_utf8_lossy(&o.stdout).contains("repetitions:"));

    // `bench rays` is still a subcommand (checked before any work), and cannot be mixed
    // with scene paths.
    let o = parallax(&["bench", "rays", "--threads", "0"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("thread counts must be at least 1"));
    assert!(parallax(&["bench", "rays", "--help"]).status.success());
    let o = parallax(&["bench", "rays", scene]);
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
}

/// `--compare-with mitsuba`: without Mitsuba (a bogus Python) the peer row says why and the
/// bench goes on; with the pip package importable, a tiny real run on the shared Cornell
/// box adds `mitsuba` runs (skips with a message when `../shared` or Mitsuba is absent).
#[test]
fn bench_compare_with_mitsuba() {
    let scene = workspace_root().join("scenes/cornell-box.xml");
    let scene = scene.to_str().unwrap();
    let reference = scratch("peer-ref.exr");
    render(scene, "16", "3", &reference);
    let out = scratch("peer-absent");
    let o = parallax(&[
        "bench",
        scene,
        "--quick",
        "--methods",
        "decomp",
        "-D",
        "res=16",
        "--reference",
        reference.to_str().unwrap(),
        "--compare-with",
        "mitsuba",
        "--mitsuba-python",
        "/nonexistent/python3",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("peer mitsuba (absent): mitsuba not importable"), "{stdout}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    let s = &json["scenes"][0];
    assert_eq!(s["peers"][0]["status"], "absent");
    assert!(s["peers"][0]["note"].as_str().unwrap().starts_with("mitsuba not importable"));
    assert_eq!(s["runs"].as_array().unwrap().len(), 2);
    assert!(s["headline"]["mitsuba_error_over_decomp"].is_null());
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("mitsuba not importable"));

    let Some(shared) = crate::shared_dir() else {
        eprintln!("bench_compare_with_mitsuba: no ../shared: skipping the real Mitsuba run");
        return;
    };
    let importable = std::process::Command::new("python3")
        .args(["-c", "import numpy, mitsuba"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !importable {
        eprintln!(
            "bench_compare_with_mitsuba: python3 cannot import numpy and mitsuba: skipping the real run"
        );
        return;
    }
    let mi3 = shared.join("references/cornell-box-mitsuba3/scene-mi3.xml");
    let mi3 = mi3.to_str().unwrap();
    let reference = scratch("peer-ref-mi3.exr");
    render(mi3, "16", "3", &reference);
    let out = scratch("peer-mitsuba");
    let o = parallax(&[
        "bench",
        mi3,
        "--quick",
        "--methods",
        "decomp",
        "-D",
        "res=16",
        "--reference",
        reference.to_str().unwrap(),
        "--compare-with",
        "mitsuba",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    let s = &json["scenes"][0];
    assert_eq!(s["peers"][0]["status"], "ran", "{}", s["peers"]);
    let runs: Vec<&serde_json::Value> =
        s["runs"].as_array().unwrap().iter().filter(|r| r["method"] == "mitsuba").collect();
    // The front needs two points: decomp's time (or Mitsuba's one-pass run) and a longer one.
    assert!(runs.len() >= 2, "{}", s["runs"]);
    for r in &runs {
        assert!(r["spp_done"].as_u64().unwrap() >= 4, "{r}");
        assert!(r["rel_mse"].as_f64().unwrap().is_finite(), "{r}");
        assert!(r["seconds_method"].as_f64().unwrap() >= r["seconds_render"].as_f64().unwrap());
    }
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    assert_eq!(csv.lines().filter(|l| l.split(',').nth(1) == Some("mitsuba")).count(), runs.len(), "{csv}");
    assert!(s["headline"].get("mitsuba_error_target_met").is_some(), "{}", s["headline"]);
}

/// A copy of the bundled Cornell box in a fresh scratch folder `name`: (the folder, the scene).
fn bundled_box_in(name: &str) -> (std::path::PathBuf, std::path::PathBuf) {
    let dir = scratch(name);
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("scene.xml");
    std::fs::copy(workspace_root().join("scenes/cornell-box.xml"), &scene).unwrap();
    (dir, scene)
}

/// `--component indirect`: every run renders indirect light only, against `ref.exr` minus
/// `direct.exr` beside the scene; without `direct.exr` the scene is a clear error, and
/// Mitsuba's row says why it cannot take part.
#[test]
fn bench_component_indirect_uses_the_reference_minus_its_direct_light() {
    let (dir, scene) = bundled_box_in("bench-indirect-refs");
    let scene = scene.to_str().unwrap();
    render(scene, "64", "7", &dir.join("ref.exr"));
    std::fs::write(dir.join("ref.meta.json"), r#"{"spp": 64}"#).unwrap();
    render(scene, "16", "8", &dir.join("spp256.exr"));
    std::fs::write(dir.join("spp256.meta.json"), r#"{"spp": 16}"#).unwrap();

    // No direct.exr yet: the scene cannot be benchmarked, and the error says what is missing.
    let out = scratch("bench-indirect-missing");
    let bench = |out: &std::path::Path| {
        parallax(&[
            "bench",
            scene,
            "--quick",
            "--methods",
            "path,decomp",
            "--component",
            "indirect",
            "-D",
            "res=16",
            "--compare-with",
            "mitsuba",
            "--mitsuba-python",
            "/nonexistent/python3",
            "--out",
            out.to_str().unwrap(),
        ])
    };
    let o = bench(&out);
    assert!(!o.status.success());
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("direct.exr"), "{stderr}");

    render_with(scene, "64", "9", &dir.join("direct.exr"), &["--component", "direct"]);
    let out = scratch("bench-indirect-out");
    let o = bench(&out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    let s = &json["scenes"][0];
    assert_eq!(s["reference"]["source"], "beside_scene_minus_direct");
    assert_eq!(s["noise_floor"]["kind"], "estimate");
    let reference =
        parallax_core::image::Image::read(std::path::Path::new(s["reference"]["path"].as_str().unwrap()))
            .unwrap();
    let full = parallax_core::image::Image::read(&dir.join("ref.exr")).unwrap();
    let direct = parallax_core::image::Image::read(&dir.join("direct.exr")).unwrap();
    let expected = full.mean() - direct.mean();
    assert!((reference.mean() - expected).abs().max_element() < 1e-5, "{} vs {expected}", reference.mean());
    // The bundled box's indirect light is a fifth or so of its light.
    assert!(expected.min_element() > 0.0 && expected.max_element() < 0.6 * full.mean().max_element());
    let runs = s["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 4);
    for r in runs {
        let stats: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(r["stats"].as_str().unwrap()).unwrap()).unwrap();
        assert_eq!(stats["component"], "indirect", "{r}");
        // Against the indirect reference a run of indirect light is not off by its direct light.
        let ratio = r["mean_lum_ratio"].as_f64().unwrap();
        assert!((0.7..1.3).contains(&ratio), "{r}");
    }
    assert_eq!(s["peers"][0]["status"], "absent");
    assert!(s["peers"][0]["note"].as_str().unwrap().contains("--component indirect"), "{}", s["peers"]);
}

/// `--component indirect` with a `direct.exr` rendered with `ref.exr`'s own spp, passes and
/// seed (as `tools/mitsuba/direct_references.sh` renders them): the reference is exactly the
/// indirect light of `ref.exr`'s paths, pixel by pixel, and the noise floor subtracts
/// `spp256.exr`'s own matched direct light.
#[test]
fn bench_component_indirect_with_a_matched_direct_image_is_the_references_own_indirect_light() {
    let (dir, scene) = bundled_box_in("bench-indirect-matched-refs");
    let scene = scene.to_str().unwrap();
    let settings = |spp: &str, seed: &str| format!(r#"{{"spp": {spp}, "pass_spp": {spp}, "seed": {seed}}}"#);
    render(scene, "64", "7", &dir.join("ref.exr"));
    render_with(scene, "64", "7", &dir.join("direct.exr"), &["--component", "direct"]);
    render(scene, "16", "8", &dir.join("spp256.exr"));
    render_with(scene, "16", "8", &dir.join("spp256-direct.exr"), &["--component", "direct"]);
    for (image, spp, seed) in
        [("ref", "64", "7"), ("direct", "64", "7"), ("spp256", "16", "8"), ("spp256-direct", "16", "8")]
    {
        std::fs::write(dir.join(format!("{image}.meta.json")), settings(spp, seed)).unwrap();
    }
    let indirect = dir.join("indirect.exr");
    render_with(scene, "64", "7", &indirect, &["--component", "indirect"]);

    // A quick path-only indirect bench into `OUT`; its results.json.
    let bench = |name: &str| -> serde_json::Value {
        let out = scratch(name);
        let o = parallax(&[
            "bench",
            scene,
            "--quick",
            "--methods",
            "path",
            "--component",
            "indirect",
            "-D",
            "res=16",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap()
    };
    let json = bench("bench-indirect-matched-out");
    let s = &json["scenes"][0];
    assert_eq!(s["reference"]["source"], "beside_scene_minus_matched_direct");
    let floor_source = s["noise_floor"]["source"].as_str().unwrap();
    assert!(floor_source.contains("spp256-direct.exr"), "{floor_source}");
    let reference =
        parallax_core::image::Image::read(std::path::Path::new(s["reference"]["path"].as_str().unwrap()))
            .unwrap();
    let expected = parallax_core::image::Image::read(&indirect).unwrap();
    let largest = reference
        .pixels
        .iter()
        .zip(&expected.pixels)
        .map(|(a, b)| (*a - *b).abs().max_element())
        .fold(0.0f32, f32::max);
    assert!(largest < 1e-4, "largest pixel difference {largest}");

    // Metadata of another seed: the two renders are not matched.
    std::fs::write(dir.join("direct.meta.json"), settings("64", "9")).unwrap();
    let json = bench("bench-indirect-unmatched-out");
    assert_eq!(json["scenes"][0]["reference"]["source"], "beside_scene_minus_direct");
}
