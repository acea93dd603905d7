//! The other shared scenes: what Parallax cannot render yet is an error, and with
//! `allow_unsupported` / `skip_missing` a warning with a fallback.

use std::time::Instant;

use parallax_scene::{load, FovAxis, LoadOptions};

use crate::{shared, triangles};

fn lenient() -> LoadOptions {
    LoadOptions { allow_unsupported: true, skip_missing: true, ..Default::default() }
}

#[test]
fn veach_mis_mitsuba_04() {
    let Some(path) = shared("scenes/veach-mis-mitsuba/mi.xml") else {
        return;
    };
    if let Err(e) = load(&path, &LoadOptions::default()) {
        assert!(e.to_string().contains("mi.xml:"), "{e}");
    }
    let d = load(&path, &lenient()).unwrap();
    let cam = d.camera.as_ref().unwrap();
    assert_eq!(
        (cam.fov_degrees, cam.fov_axis, cam.film.width, cam.film.height),
        (28.0, FovAxis::Smaller, 768, 512)
    );
    assert_eq!(cam.sampler.sample_count, Some(16));
    assert_eq!(d.integrator.as_ref().unwrap().kind, "direct");
    let names: Vec<&str> = d.integrator.as_ref().unwrap().params.iter().map(|p| p.0.as_str()).collect();
    assert_eq!(names, ["emitter_samples", "bsdf_samples"]);
    assert_eq!(d.shapes.len(), 10); // 5 sphere lights, the 4 plates and the floor
    assert_eq!(triangles(&d), 12 + 5 * 20_480);
}

#[test]
fn veach_ajar_mitsuba_05() {
    let Some(path) = shared("scenes/veach-ajar-mitsuba/scene.xml") else {
        return;
    };
    assert!(load(&path, &LoadOptions::default()).is_err());
    let start = Instant::now();
    let d = load(&path, &lenient()).unwrap();
    eprintln!("veach-ajar: {} shapes, {} triangles in {:?}", d.shapes.len(), triangles(&d), start.elapsed());
    assert_eq!(triangles(&d), 4544 + 2);
    let cam = d.camera.as_ref().unwrap();
    assert_eq!((cam.fov_degrees, cam.film.width, cam.film.height), (60.0, 1280, 720));
    let lights: Vec<_> = d.shapes.iter().filter(|s| s.emission.is_some()).collect();
    assert_eq!(lights.len(), 1);
    assert_eq!(lights[0].emission, Some(glam::Vec3::splat(1000.0)));
    let w = d.warnings.join("\n");
    assert!(w.contains("Mesh000.obj") && w.contains("Mesh009.obj"), "{w}");
}

#[test]
fn contemporary_bathroom_mitsuba_06() {
    let Some(path) = shared("scenes/contemporary-bathroom-mitsuba/scene.xml") else {
        return;
    };
    let start = Instant::now();
    let d = load(&path, &lenient()).unwrap();
    eprintln!("bathroom: {} shapes, {} triangles in {:?}", d.shapes.len(), triangles(&d), start.elapsed());
    assert_eq!(triangles(&d), 380_280);
    let lights: Vec<_> = d.shapes.iter().filter(|s| s.emission.is_some()).collect();
    assert_eq!(lights.len(), 4);
    // blackbody 3500 K, as the shared Mitsuba references convert it
    crate::assert_close(lights[0].emission.unwrap(), [2172.67, 1239.45, 563.58], 1e-5);
    let cam = d.camera.as_ref().unwrap();
    assert_eq!((cam.film.width, cam.sampler.sample_count), (1024, Some(64)));
}

#[test]
fn reference_copies_of_the_other_scenes() {
    for rel in [
        "references/veach-mis-mitsuba/scene-mi3.xml",
        "references/veach-ajar-mitsuba/scene-mi3.xml",
        "references/contemporary-bathroom-mitsuba/scene-mi3.xml",
        "references/matpreview-mitsuba3/scene-mi3.xml",
    ] {
        let Some(path) = shared(rel) else { return };
        let d = load(&path, &lenient()).unwrap_or_else(|e| panic!("{rel}: {e}"));
        assert!(d.camera.is_some(), "{rel}");
    }
}
