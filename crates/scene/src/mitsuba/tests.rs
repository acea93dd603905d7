//! End-to-end tests of the Mitsuba reader on small in-memory scenes.

use std::path::Path;

use glam::Vec3;

use crate::description::{FilterDesc, FovAxis, LoadOptions, MaterialKind, ParamValue, SceneDescription};
use crate::source::MemFiles;

const QUAD: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n";

fn load(files: &MemFiles, options: &LoadOptions) -> Result<SceneDescription, String> {
    super::load(files, Path::new("/s/scene.xml"), options).map_err(|e| e.to_string())
}

fn scene(body: &str) -> MemFiles {
    MemFiles::default()
        .with("/s/scene.xml", &format!("<scene version=\"3.0.0\">\n{body}\n</scene>"))
        .with("/s/quad.obj", QUAD)
}

fn strict() -> LoadOptions {
    LoadOptions::default()
}

fn lenient() -> LoadOptions {
    LoadOptions { allow_unsupported: true, ..Default::default() }
}

fn reflectance(d: &SceneDescription, shape: usize) -> Vec3 {
    let MaterialKind::Diffuse { reflectance } = &d.materials[d.shapes[shape].material.unwrap()].kind else {
        panic!("not diffuse")
    };
    reflectance.constant().expect("a constant reflectance")
}

#[test]
fn camera_film_sampler_and_integrator() {
    let files = scene(
        r#"<default name="spp" value="16"/>
        <integrator type="path"><integer name="max_depth" value="6"/><boolean name="hide_emitters" value="true"/></integrator>
        <sensor type="perspective">
            <string name="fov_axis" value="smaller"/><float name="fov" value="39.3077"/>
            <float name="near_clip" value="10"/><float name="far_clip" value="2800"/><float name="focus_distance" value="1000"/>
            <transform name="to_world"><lookat origin="278, 273, -800" target="278, 273, -799" up="0, 1, 0"/></transform>
            <sampler type="independent"><integer name="sample_count" value="$spp"/><integer name="seed" value="7"/></sampler>
            <film type="hdrfilm"><integer name="width" value="320"/><integer name="height" value="240"/>
                <rfilter type="gaussian"/><string name="pixel_format" value="rgb"/></film>
        </sensor>"#,
    );
    let d = load(&files, &strict()).unwrap();
    let c = d.camera.as_ref().unwrap();
    assert_eq!(
        (c.fov_degrees, c.fov_axis, c.near_clip, c.far_clip),
        (39.3077, FovAxis::Smaller, 10.0, 2800.0)
    );
    assert_eq!(c.to_world.w_axis.truncate(), Vec3::new(278.0, 273.0, -800.0));
    assert_eq!(
        (c.film.width, c.film.height, c.film.filter),
        (320, 240, FilterDesc::Gaussian { stddev: 0.5 })
    );
    assert_eq!((c.sampler.sample_count, c.sampler.seed), (Some(16), Some(7)));
    let i = d.integrator.as_ref().unwrap();
    assert_eq!(i.kind, "path");
    assert_eq!(i.params[0].0, "max_depth");
    assert_eq!(i.params[0].1, ParamValue::Integer(6));
    // -D overrides the default
    let options = LoadOptions { defines: vec![("spp".into(), "256".into())], ..Default::default() };
    assert_eq!(load(&files, &options).unwrap().camera.unwrap().sampler.sample_count, Some(256));
}

#[test]
fn defaults_without_film_and_fov() {
    let d = load(&scene(r#"<sensor type="perspective"/>"#), &strict()).unwrap();
    let c = d.camera.unwrap();
    assert_eq!((c.film.width, c.film.height, c.film.filter), (768, 576, FilterDesc::Box));
    // focal_length 50mm over a 36x24 mm diagonal (Mitsuba gives x_fov 42.3117 at 2:1)
    assert_eq!(c.fov_axis, FovAxis::Diagonal);
    assert!((c.fov_degrees - 46.7930).abs() < 1e-3, "{}", c.fov_degrees);
    assert_eq!((c.near_clip, c.far_clip), (0.01, 10000.0));
    assert_eq!(c.sampler.sample_count, None);
}

#[test]
fn legacy_camel_case_scene() {
    let files = MemFiles::default()
        .with(
            "/s/scene.xml",
            r#"<scene version="0.5.0">
            <integrator type="path"><integer name="maxDepth" value="13"/><boolean name="strictNormals" value="true"/></integrator>
            <sensor type="perspective"><string name="fovAxis" value="y"/><float name="fov" value="28"/><float name="nearClip" value="0.5"/>
                <transform name="toWorld"><lookAt origin="0, 2, 15" target="0, -2, 2.5" up="0, 1, 0"/></transform>
                <sampler type="ldsampler"><integer name="sampleCount" value="16"/><integer name="dimension" value="1"/></sampler>
                <film type="hdrfilm"><integer name="width" value="768"/><integer name="height" value="512"/><boolean name="banner" value="false"/></film>
            </sensor>
            <shape type="obj"><string name="filename" value="quad.obj"/><boolean name="faceNormals" value="true"/><boolean name="flipNormals" value="true"/>
                <bsdf type="diffuse"><rgb name="diffuseReflectance" value="0.1 0.2 0.3"/></bsdf></shape>
            </scene>"#,
        )
        .with("/s/quad.obj", QUAD);
    let d = load(&files, &strict()).unwrap();
    let names: Vec<&str> = d.integrator.as_ref().unwrap().params.iter().map(|p| p.0.as_str()).collect();
    assert_eq!(names, ["max_depth", "strict_normals"]);
    let c = d.camera.as_ref().unwrap();
    assert_eq!((c.fov_axis, c.near_clip, c.sampler.sample_count), (FovAxis::Y, 0.5, Some(16)));
    assert!(d.warnings.iter().any(|w| w.contains("ldsampler")));
    let s = &d.shapes[0];
    assert!(s.mesh.normals.is_empty());
    // flipped: the quad in z = 0 now faces -z
    let [a, b, c] = s.mesh.indices[0].map(|i| s.mesh.positions[i as usize]);
    assert!((b - a).cross(c - a).z < 0.0);
    assert!((reflectance(&d, 0) - Vec3::new(0.1, 0.2, 0.3)).length() < 1e-6);
}

#[test]
fn refs_share_materials_and_emitters() {
    let files = scene(
        r#"<bsdf type="diffuse" id="white"><spectrum name="reflectance" value="0.7"/></bsdf>
        <bsdf type="twosided" id="two"><ref id="white"/></bsdf>
        <emitter type="area" id="lamp"><rgb name="radiance" value="1, 2, 3"/></emitter>
        <shape type="obj"><string name="filename" value="quad.obj"/><ref id="white"/></shape>
        <shape type="cube"><ref name="bsdf" id="white"/></shape>
        <shape type="rectangle"><ref id="two"/><ref id="lamp"/></shape>
        <shape type="rectangle"><emitter type="area"><spectrum name="radiance" value="2"/></emitter></shape>
        <shape type="cube" id="plain"/>"#,
    );
    let d = load(&files, &strict()).unwrap();
    assert_eq!(d.shapes.len(), 5);
    assert_eq!(d.shapes[0].material, d.shapes[1].material);
    assert_eq!(d.materials.len(), 3, "{:?}", d.materials); // white, two, black (emitter default)
    assert!(!d.materials[d.shapes[0].material.unwrap()].two_sided);
    assert!(d.materials[d.shapes[2].material.unwrap()].two_sided);
    assert!((reflectance(&d, 2) - Vec3::splat(0.7)).length() < 1e-6);
    assert_eq!(d.shapes[2].emission, Some(Vec3::new(1.0, 2.0, 3.0)));
    // uniform emission spectrum: v * xyz_to_srgb(1, 1, 1), and Mitsuba's black BSDF
    let e = d.shapes[3].emission.unwrap();
    assert!((e - 2.0 * Vec3::new(1.204794, 0.948291, 0.908916)).length() < 1e-5);
    assert_eq!(reflectance(&d, 3), Vec3::ZERO);
    assert_eq!((d.shapes[4].material, d.shapes[4].name.as_str()), (None, "plain"));
    assert_eq!(d.shapes[0].name, "quad.obj");
    // An OBJ without normals gets smooth ones; the cube keeps face normals.
    assert_eq!(d.shapes[0].mesh.normals.len(), 4);
    assert!(d.shapes[1].mesh.normals.is_empty());
}

#[test]
fn transforms_are_applied_to_meshes() {
    let files = scene(
        r#"<shape type="rectangle"><transform name="to_world"><scale x="2" y="3"/><rotate x="1" angle="90"/><translate z="5"/></transform></shape>"#,
    );
    let d = load(&files, &strict()).unwrap();
    let m = &d.shapes[0].mesh;
    assert!((crate::mesh::area(m) - 24.0).abs() < 1e-4);
    // +z rotated about x by 90 degrees faces -y
    let [a, b, c] = m.indices[0].map(|i| m.positions[i as usize]);
    let n = (b - a).cross(c - a).normalize();
    assert!((n - Vec3::NEG_Y).length() < 1e-6, "{n:?}");
    assert!(m.positions.iter().all(|p| (p.z - 5.0).abs() < 3.0 + 1e-5));
}

#[test]
fn unknown_parameter_is_located() {
    let files = scene("<shape type=\"cube\">\n    <float name=\"radius\" value=\"1\"/>\n</shape>");
    let err = load(&files, &strict()).unwrap_err();
    assert!(
        err.starts_with("/s/scene.xml:3:5: parameter 'radius' is not supported by <shape type=\"cube\">"),
        "{err}"
    );
    let d = load(&files, &lenient()).unwrap();
    assert_eq!(d.shapes.len(), 1);
    assert!(d.warnings[0].contains("'radius'"), "{:?}", d.warnings);
}

#[test]
fn unknown_plugin_is_located() {
    let files = scene("<shape type=\"obj\"><string name=\"filename\" value=\"quad.obj\"/>\n  <bsdf type=\"difuse\"/></shape>");
    let err = load(&files, &strict()).unwrap_err();
    assert!(err.starts_with("/s/scene.xml:3:3: unsupported BSDF <bsdf type=\"difuse\">"), "{err}");
    let files = scene("\n\n<shape type=\"teapot\"/>");
    let err = load(&files, &strict()).unwrap_err();
    assert!(err.starts_with("/s/scene.xml:4:1: unsupported shape <shape type=\"teapot\">"), "{err}");
}

#[test]
fn malformed_xml_and_bad_numbers_are_located() {
    let files = scene("<shape type=\"cube\">\n<float name=\"x\" value=\"1\">\n</shape>");
    let err = load(&files, &strict()).unwrap_err();
    assert!(err.starts_with("/s/scene.xml:4:1: malformed XML: expected 'float' tag, not 'shape'"), "{err}");
    let files = scene("<sensor type=\"perspective\">\n  <float name=\"fov\" value=\"4o\"/>\n</sensor>");
    let err = load(&files, &strict()).unwrap_err();
    assert!(err.starts_with("/s/scene.xml:3:28: could not parse '4o' as a number"), "{err}");
    let files = scene("<sensor type=\"perspective\">\n  <string name=\"fov\" value=\"40\"/>\n</sensor>");
    let err = load(&files, &strict()).unwrap_err();
    assert!(err.starts_with("/s/scene.xml:3:3: parameter 'fov' of <sensor type=\"perspective\">: expected <float>, found <string>"), "{err}");
}

#[test]
fn film_sizes_and_camera_checks() {
    for (body, needle) in [
        (r#"<integer name="width" value="0"/>"#, "between 1 and 32768"),
        (r#"<integer name="width" value="40000"/>"#, "between 1 and 32768"),
        (r#"<integer name="width" value="32768"/><integer name="height" value="32768"/>"#, "2^28"),
        (r#"<integer name="height" value="-3"/>"#, "between 1 and 32768"),
        (r#"<float name="width" value="100"/>"#, "expected <integer>"),
    ] {
        let files =
            scene(&format!("<sensor type=\"perspective\"><film type=\"hdrfilm\">{body}</film></sensor>"));
        let err = load(&files, &strict()).unwrap_err();
        assert!(err.contains(needle) && err.starts_with("/s/scene.xml:2:"), "{body}: {err}");
    }
    for (body, needle) in [
        (r#"<float name="fov" value="180"/>"#, "between 0 and 180"),
        (r#"<float name="near_clip" value="0"/>"#, "near_clip"),
        (r#"<float name="far_clip" value="0.001"/>"#, "far_clip"),
        (r#"<string name="fov_axis" value="z"/>"#, "fov_axis"),
        (r#"<transform name="to_world"><scale value="2"/></transform>"#, "scale factors"),
        (r#"<float name="fov" value="30"/><string name="focal_length" value="35mm"/>"#, "not both"),
    ] {
        let files = scene(&format!("<sensor type=\"perspective\">{body}</sensor>"));
        let err = load(&files, &strict()).unwrap_err();
        assert!(err.contains(needle), "{body}: {err}");
    }
}

#[test]
fn missing_mesh_error_versus_skip_missing() {
    let files = scene(
        "<shape type=\"obj\">\n  <string name=\"filename\" value=\"gone.obj\"/>\n</shape>\n\
         <shape type=\"obj\"><string name=\"filename\" value=\"also-gone.obj\"/></shape>\n\
         <shape type=\"obj\"><string name=\"filename\" value=\"quad.obj\"/></shape>",
    );
    let err = load(&files, &strict()).unwrap_err();
    assert!(err.starts_with("/s/scene.xml:3:34: mesh file 'gone.obj' not found"), "{err}");
    let options = LoadOptions { skip_missing: true, ..Default::default() };
    let d = load(&files, &options).unwrap();
    assert_eq!(d.shapes.len(), 1);
    assert_eq!(d.warnings.len(), 1, "{:?}", d.warnings);
    assert!(
        d.warnings[0].contains("gone.obj (at /s/scene.xml:3:34)") && d.warnings[0].contains("also-gone.obj")
    );
}

#[test]
fn broken_meshes_are_errors() {
    let files = scene(r#"<shape type="obj"><string name="filename" value="nan.obj"/></shape>"#)
        .with("/s/nan.obj", "v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n");
    let err = load(&files, &strict()).unwrap_err();
    assert!(
        err.starts_with("/s/scene.xml:2:") && err.contains("nan.obj") && err.contains("non-finite"),
        "{err}"
    );
    let files = scene(r#"<shape type="obj"><string name="filename" value="bad.obj"/></shape>"#)
        .with("/s/bad.obj", "v 0 0 0\nv 1 0 0\nf 1 2 3\n");
    let err = load(&files, &strict()).unwrap_err();
    assert!(err.contains("line 3") && err.contains("out of range"), "{err}");
    let files = scene(r#"<shape type="obj"><string name="filename" value="inf.obj"/><transform name="to_world"><scale value="1e38"/></transform></shape>"#)
        .with("/s/inf.obj", "v 0 0 0\nv 100 0 0\nv 0 1 0\nf 1 2 3\n");
    assert!(load(&files, &strict()).unwrap_err().contains("non-finite"));
}

#[test]
fn unsupported_features_warn_once_per_kind() {
    let files = scene(
        r#"<bsdf type="blendbsdf" id="a"><float name="weight" value="0.1"/></bsdf>
        <bsdf type="twosided" id="b"><bsdf type="principled"/></bsdf>
        <bsdf type="diffuse" id="c"><texture name="reflectance" type="voxelgrid"><string name="filename" value="x.vol"/></texture></bsdf>
        <shape type="hair"/><shape type="hair"/><shape type="sdfgrid"/>
        <emitter type="projector"><string name="filename" value="e.exr"/></emitter>
        <shape type="rectangle"><ref id="a"/></shape><shape type="rectangle"><ref id="b"/></shape><shape type="rectangle"><ref id="c"/></shape>
        <shape type="rectangle"><bsdf type="blendbsdf"/></shape>"#,
    );
    assert!(load(&files, &strict()).unwrap_err().contains("blendbsdf"));
    let d = load(&files, &lenient()).unwrap();
    assert_eq!(d.shapes.len(), 4);
    for s in 0..4 {
        assert_eq!(reflectance(&d, s), Vec3::splat(0.5));
    }
    assert!(d.materials[d.shapes[1].material.unwrap()].two_sided);
    let w = d.warnings.join("\n");
    assert_eq!(w.matches("blendbsdf").count(), 1, "{w}");
    assert!(
        w.contains("(1 more like this)")
            && w.contains("hair")
            && w.contains("sdfgrid")
            && w.contains("projector"),
        "{w}"
    );
    assert!(w.contains("unsupported texture"), "{w}");
}

#[test]
fn structural_errors() {
    for (body, needle) in [
        (r#"<shape type="cube"><ref id="nothing"/></shape>"#, "no object has this id"),
        (r#"<shape type="cube"><bsdf type="diffuse"/><bsdf type="diffuse"/></shape>"#, "only one BSDF"),
        (r#"<emitter type="area"/>"#, "must be inside a <shape>"),
        (r#"<bsdf type="diffuse"><rgb name="reflectance" value="1.5, 0, 0"/></bsdf>"#, "within [0, 1]"),
        (r#"<bsdf type="twosided" id="loop"><ref id="loop"/></bsdf>"#, "nested too deep"),
        (r#"<integrator type="path"/><integrator type="direct"/>"#, "one <integrator>"),
        (r#"<shape type="cube"><transform name="to_world"><scale x="0"/></transform></shape>"#, "singular"),
        (r#"<film type="hdrfilm"/>"#, "not allowed directly inside <scene>"),
        (r#"<shape type="obj"/>"#, "filename"),
    ] {
        let err = load(&scene(body), &strict()).unwrap_err();
        assert!(err.contains(needle) && err.starts_with("/s/scene.xml:2:"), "{body}: {err}");
    }
}

/// Deterministic mutations of a small scene and its mesh: each must load or fail with an
/// error, never panic.
#[test]
fn mutated_inputs_never_panic() {
    let xml = r#"<scene version="0.6.0"><default name="r" value="64"/>
        <sensor type="perspective"><float name="fov" value="40"/><transform name="toWorld"><lookAt origin="0,0,5" target="0,0,0" up="0,1,0"/><rotate y="1" angle="30"/><matrix value="1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1"/></transform>
        <film type="hdrfilm"><integer name="width" value="$r"/><integer name="height" value="$r"/><rfilter type="box"/></film>
        <sampler type="independent"><integer name="sampleCount" value="4"/></sampler></sensor>
        <bsdf type="twosided" id="w"><bsdf type="diffuse"><spectrum name="reflectance" value="400:0.5, 700:0.8"/></bsdf></bsdf>
        <shape type="obj"><string name="filename" value="quad.obj"/><ref id="w"/><emitter type="area"><blackbody name="radiance" temperature="3000"/></emitter></shape>
        <shape type="cube"><transform name="toWorld"><scale value="2"/></transform></shape></scene>"#;
    let obj = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvn 0 0 1\nf 1/1/1 2/2/1 3/2/1 4/1/1\nf -1 -2 -3\n";
    let mut seed: u64 = 0x2545_f491_4f6c_dd1d;
    let mut next = move |n: usize| {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed % n.max(1) as u64) as usize
    };
    const INSERTS: [&str; 10] = ["\"", "<", ">", "$", "-", "1e40", "/", "nan", "0", ":"];
    for round in 0..300 {
        let mutate = |text: &str, next: &mut dyn FnMut(usize) -> usize| -> String {
            let mut bytes = text.as_bytes().to_vec();
            for _ in 0..1 + next(3) {
                if bytes.is_empty() {
                    break;
                }
                let at = next(bytes.len());
                match next(3) {
                    0 => {
                        bytes.remove(at);
                    }
                    1 => bytes.splice(at..at, INSERTS[next(INSERTS.len())].bytes()).for_each(drop),
                    _ => bytes.truncate(at),
                }
            }
            String::from_utf8_lossy(&bytes).into_owned()
        };
        let (x, o) = if round % 2 == 0 {
            (mutate(xml, &mut next), obj.to_string())
        } else {
            (xml.to_string(), mutate(obj, &mut next))
        };
        let files = MemFiles::default().with("/s/scene.xml", &x).with("/s/quad.obj", &o);
        let result = std::panic::catch_unwind(|| {
            let _ = load(&files, &lenient());
            let _ = load(&files, &strict());
        });
        assert!(result.is_ok(), "panic on\n{x}\n---\n{o}");
    }
}
