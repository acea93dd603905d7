//! A job run end to end on the bundled Cornell box: its image, its statistics, and the
//! statistics' JSON read back unchanged.

use std::path::PathBuf;

use parallax_core::accel::AccelKind;
use parallax_core::integrator::{CacheFiles, ParamValue};
use parallax_core::render::{Cancel, Component, NoProgress};
use parallax_job::{
    load, read_stats, run, run_loaded, write_stats, FileSource, JobSpec, SceneSource, DEFAULT_SPP,
};

fn cornell_box() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenes/cornell-box.xml")
}

fn tiny_box() -> SceneSource {
    SceneSource::new(cornell_box(), &["res=8".to_string()], false, false, AccelKind::Bvh).unwrap()
}

fn job(integrator: &str, output: PathBuf) -> JobSpec {
    JobSpec {
        output,
        integrator: Some(integrator.to_string()),
        spp: Some(2),
        seed: 1,
        threads: Some(1),
        time_limit: None,
        set: vec![("photons".into(), ParamValue::Integer(2000))],
        component: Component::All,
        files: CacheFiles::default(),
    }
}

#[test]
fn a_job_writes_its_image_and_reports_typed_statistics() {
    let dir = std::env::temp_dir().join(format!("parallax-job-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let map = dir.join("map.pxpm");
    let mut spec = job("decomp", dir.join("decomp.pfm"));
    spec.files.save_photons = Some(map.clone());
    let stats = run(&tiny_box(), &spec, &NoProgress, &Cancel::new()).unwrap();
    assert!(spec.output.is_file());
    assert_eq!((stats.integrator.as_str(), stats.spp, stats.resolution), ("decomp", 2, [8, 8]));
    assert!(stats.seconds.contains_key("far_field") && stats.seconds.contains_key("render"), "{stats:?}");
    assert!(stats.preprocess_seconds() > 0.0 && stats.render_seconds() > 0.0);
    assert!(stats.counts["far_samples"] > 0.0, "{:?}", stats.counts);
    let photon_map = stats.photon_map.as_ref().unwrap();
    assert_eq!((photon_map.source, photon_map.saved.as_ref()), (FileSource::Built, Some(&map)));
    assert_eq!(stats.cache.as_ref().unwrap().source, FileSource::Built);

    let json = dir.join("stats.json");
    write_stats(&json, &stats).unwrap();
    assert_eq!(read_stats(&json).unwrap(), stats);

    // The saved map is the loaded map: the same image, the photon phase skipped.
    let mut again = job("decomp", dir.join("decomp-loaded.pfm"));
    again.files.load_photons = Some(map);
    let loaded = run(&tiny_box(), &again, &NoProgress, &Cancel::new()).unwrap();
    assert_eq!(std::fs::read(&spec.output).unwrap(), std::fs::read(&again.output).unwrap());
    assert_eq!(loaded.photon_map.unwrap().source, FileSource::Loaded);
    assert!(loaded.seconds.contains_key("photon_load") && !loaded.seconds.contains_key("photons"));

    // A scene loaded once renders the image a job that loads it makes, every time.
    let scene = load(&tiny_box()).unwrap();
    for k in 0..2 {
        let again = job("decomp", dir.join(format!("decomp-once-{k}.pfm")));
        let stats = run_loaded(&scene, &again, &NoProgress, &Cancel::new()).unwrap();
        assert_eq!(std::fs::read(&spec.output).unwrap(), std::fs::read(&again.output).unwrap(), "run {k}");
        assert_eq!(stats.seconds["load"], scene.load_seconds, "the one load is what it reports");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_job_refuses_files_its_method_cannot_use_before_rendering() {
    let dir = std::env::temp_dir().join(format!("parallax-job-refuse-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut spec = job("path", dir.join("path.pfm"));
    spec.set.clear();
    spec.files.load_cache = Some(dir.join("absent.pxfar"));
    let err = run(&tiny_box(), &spec, &NoProgress, &Cancel::new()).unwrap_err().to_string();
    assert!(err.contains("decomp or irrcache"), "{err}");
    assert!(!spec.output.exists(), "nothing is written");
    assert_eq!(DEFAULT_SPP, 16);
    std::fs::remove_dir_all(&dir).ok();
}
