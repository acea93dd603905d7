//! The Mitsuba 3 Cornell box: the scene as shipped and the patched reference copy.

use parallax_scene::{load, FilterDesc, FovAxis, LoadOptions, ParamValue, SceneDescription};

use crate::{assert_close, reflectance, shared, triangles};

/// Linear sRGB values Mitsuba 3.9.1 (variant scalar_rgb) gives these spectra, read with
/// `mi.traverse(mi.load_file("shared/references/cornell-box-mitsuba3/scene-mi3.xml"))`.
const MI_WHITE: [f64; 3] = [0.735013008, 0.735624611, 0.736264348];
const MI_RED: [f64; 3] = [0.491320044, 0.0492281057, 0.0509218983];
const MI_GREEN: [f64; 3] = [0.0682825372, 0.397760183, 0.0862908736];
const MI_LIGHT: [f64; 3] = [0.77636677, 0.779810011, 0.77602911];
const MI_RADIANCE: [f64; 3] = [20.7108364, 10.8546343, 2.77115202];

fn check_common(d: &SceneDescription) {
    assert_eq!(d.shapes.len(), 8);
    assert_eq!(triangles(d), 38);
    assert_eq!(d.materials.len(), 5);
    let by_name = |n: &str| d.materials.iter().position(|m| m.name.as_deref() == Some(n)).unwrap();
    assert_close(reflectance(d, by_name("white")), MI_WHITE, 1e-4);
    assert_close(reflectance(d, by_name("box")), MI_WHITE, 1e-4);
    assert_close(reflectance(d, by_name("red")), MI_RED, 1e-4);
    assert_close(reflectance(d, by_name("green")), MI_GREEN, 1e-4);
    assert_close(reflectance(d, by_name("light")), MI_LIGHT, 1e-4);
    assert!(d.materials.iter().all(|m| !m.two_sided));

    let emitters: Vec<_> = d.shapes.iter().filter(|s| s.emission.is_some()).collect();
    assert_eq!(emitters.len(), 1);
    let light = emitters[0];
    assert_eq!(light.name, "cbox_luminaire.obj");
    assert_close(light.emission.unwrap(), MI_RADIANCE, 1e-4);
    assert_eq!(light.material, Some(by_name("light")));
    // translated down by 0.5, facing down (-y) into the box
    assert!(light.mesh.positions.iter().all(|p| (p.y - 548.3).abs() < 1e-3));
    let [a, b, c] = light.mesh.indices[0].map(|i| light.mesh.positions[i as usize]);
    assert!((b - a).cross(c - a).y < 0.0);
    // the two boxes share one material
    assert_eq!(d.shapes[6].material, d.shapes[7].material);

    let cam = d.camera.as_ref().unwrap();
    assert_eq!((cam.fov_degrees, cam.fov_axis), (39.3077, FovAxis::Smaller));
    assert_eq!((cam.film.width, cam.film.height), (256, 256));
    assert_eq!((cam.near_clip, cam.far_clip), (10.0, 2800.0));
    assert_eq!(cam.sampler.sample_count, Some(128));
    assert_eq!(cam.to_world.w_axis.truncate(), glam::Vec3::new(278.0, 273.0, -800.0));
    assert_eq!(d.integrator.as_ref().unwrap().kind, "path");
}

#[test]
fn cbox_xml() {
    let Some(path) = shared("scenes/cornell-box-mitsuba3/cbox.xml") else {
        return;
    };
    let d = load(&path, &LoadOptions::default()).unwrap();
    check_common(&d);
    let cam = d.camera.as_ref().unwrap();
    assert_eq!(cam.film.filter, FilterDesc::Gaussian { stddev: 0.5 });
    assert!(d.warnings.is_empty(), "{:?}", d.warnings);
    assert_eq!(d.integrator.as_ref().unwrap().params[0].1, ParamValue::Integer(6));
}

#[test]
fn reference_copy() {
    let Some(path) = shared("references/cornell-box-mitsuba3/scene-mi3.xml") else {
        return;
    };
    let d = load(&path, &LoadOptions::default()).unwrap();
    check_common(&d);
    assert_eq!(d.camera.as_ref().unwrap().film.filter, FilterDesc::Box);
    assert!(d.warnings.is_empty(), "{:?}", d.warnings);
    assert_eq!(d.integrator.as_ref().unwrap().params[0].1, ParamValue::Integer(-1));
}

#[test]
fn defines_override_defaults() {
    let Some(path) = shared("references/cornell-box-mitsuba3/scene-mi3.xml") else {
        return;
    };
    let options = LoadOptions {
        defines: vec![("res".into(), "64".into()), ("spp".into(), "4".into())],
        ..Default::default()
    };
    let d = load(&path, &options).unwrap();
    let cam = d.camera.unwrap();
    assert_eq!((cam.film.width, cam.film.height, cam.sampler.sample_count), (64, 64, Some(4)));
}

#[test]
fn rgb_variant_with_includes() {
    let Some(path) = shared("scenes/cornell-box-mitsuba3/cbox-rgb.xml") else {
        return;
    };
    let d = load(&path, &LoadOptions::default()).unwrap();
    assert_eq!(triangles(&d), 38);
    let light = d.shapes.iter().find(|s| s.emission.is_some()).unwrap();
    assert_close(light.emission.unwrap(), [18.387, 10.9873, 2.75357], 1e-6);
    assert_eq!(
        (d.camera.as_ref().unwrap().film.width, d.camera.as_ref().unwrap().sampler.sample_count),
        (256, Some(256))
    );
}
