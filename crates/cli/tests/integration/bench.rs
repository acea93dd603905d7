//! `parallax bench SCENE...` on a tiny Cornell box, and `parallax bench rays` still parsing.

use crate::{parallax, scratch, workspace_root};

fn render(scene: &str, spp: &str, seed: &str, out: &std::path::Path) {
    let o = parallax(&[
        "render",
        scene,
        "-D",
        "res=16",
        "--spp",
        spp,
        "--seed",
        seed,
        "-o",
        out.to_str().unwrap(),
    ]);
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

    // `bench rays` is still a subcommand (checked before any work), and cannot be mixed
    // with scene paths.
    let o = parallax(&["bench", "rays", "--threads", "0"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("thread counts must be at least 1"));
    assert!(parallax(&["bench", "rays", "--help"]).status.success());
    let o = parallax(&["bench", "rays", scene]);
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
}
