//! Shapes through the public API: PLY files written here in every encoding, Mitsuba's
//! `.serialized` (matpreview), the sphere lights of veach-mis, and damaged files.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use parallax_scene::{load, load_mitsuba_str, LoadOptions, MeshDesc, SceneDescription};

use crate::{shared, triangles};

fn lenient() -> LoadOptions {
    LoadOptions { allow_unsupported: true, skip_missing: true, ..Default::default() }
}

fn area(m: &MeshDesc) -> f64 {
    m.indices
        .iter()
        .map(|t| {
            let p = t.map(|i| m.positions[i as usize].as_dvec3());
            0.5 * (p[1] - p[0]).cross(p[2] - p[0]).length()
        })
        .sum()
}

/// A fresh folder for this test's files (removed by the caller's `cleanup`).
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("parallax-shapes-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// A PLY with positions, normals, uvs (`texture_u`/`texture_v`), a colour and one quad
/// plus one triangle, written independently of the crate's own test writer.
fn write_ply(format: &str) -> Vec<u8> {
    let verts: [[f32; 8]; 5] = [
        [0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0],
        [2.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0],
        [2.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0],
        [0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0],
        [0.0, 0.0, 1.0, -1.0, 0.0, 0.0, 0.5, 0.5],
    ];
    let faces: [&[u32]; 2] = [&[0, 1, 2, 3], &[0, 3, 4]];
    let mut out = format!(
        "ply\nformat {format} 1.0\nelement vertex 5\nproperty float x\nproperty float y\nproperty float z\n\
         property float nx\nproperty float ny\nproperty float nz\nproperty float texture_u\n\
         property float texture_v\nproperty uchar red\nelement face 2\n\
         property list uchar uint vertex_indices\nelement edge 1\nproperty int vertex1\nproperty int vertex2\n\
         end_header\n"
    )
    .into_bytes();
    let big = format == "binary_big_endian";
    let word = |out: &mut Vec<u8>, b: [u8; 4]| out.extend(if big { [b[3], b[2], b[1], b[0]] } else { b });
    for v in verts {
        if format == "ascii" {
            let line: Vec<String> = v.iter().map(|x| x.to_string()).collect();
            out.extend(format!("{} 7\n", line.join(" ")).bytes());
        } else {
            v.iter().for_each(|x| word(&mut out, x.to_le_bytes()));
            out.push(7);
        }
    }
    for f in faces {
        if format == "ascii" {
            let line: Vec<String> = f.iter().map(|x| x.to_string()).collect();
            out.extend(format!("{} {}\n", f.len(), line.join(" ")).bytes());
        } else {
            out.push(f.len() as u8);
            f.iter().for_each(|i| word(&mut out, i.to_le_bytes()));
        }
    }
    if format == "ascii" {
        out.extend(b"0 1\n");
    } else {
        word(&mut out, 0i32.to_le_bytes());
        word(&mut out, 1i32.to_le_bytes());
    }
    out
}

/// The error message (a scene that loads fails the test without dumping its meshes).
fn expect_err(r: Result<SceneDescription, String>) -> String {
    match r {
        Ok(d) => panic!("expected an error, the scene loaded ({} shapes)", d.shapes.len()),
        Err(e) => e,
    }
}

fn ply_scene(dir: &Path, file: &str, options: &LoadOptions) -> Result<SceneDescription, String> {
    let xml = format!(
        r#"<scene version="3.0.0"><shape type="ply"><string name="filename" value="{file}"/>
           <transform name="to_world"><translate z="1"/></transform></shape></scene>"#
    );
    load_mitsuba_str(&xml, &dir.join("scene.xml"), options).map_err(|e| e.to_string())
}

#[test]
fn ply_round_trips_in_ascii_and_both_byte_orders() {
    let dir = scratch("ply");
    for format in ["ascii", "binary_little_endian", "binary_big_endian"] {
        let file = format!("{format}.ply");
        std::fs::write(dir.join(&file), write_ply(format)).expect("write");
        let d = ply_scene(&dir, &file, &LoadOptions::default()).unwrap_or_else(|e| panic!("{format}: {e}"));
        let m = &d.shapes[0].mesh;
        assert_eq!(m.indices, vec![[0, 1, 2], [0, 2, 3], [0, 3, 4]], "{format}");
        assert_eq!(m.positions[4].to_array(), [0.0, 0.0, 2.0], "{format}");
        assert_eq!(m.normals[4].to_array(), [-1.0, 0.0, 0.0], "{format}");
        assert_eq!(m.uvs[2].to_array(), [1.0, 1.0], "{format}");
        assert!((area(m) - 2.5).abs() < 1e-6, "{format}");
        assert_eq!(d.shapes[0].name, file);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn damaged_mesh_files_are_errors_not_panics() {
    let dir = scratch("damaged");
    let good = write_ply("binary_little_endian");
    for cut in [0, 10, good.len() / 2, good.len() - 9] {
        std::fs::write(dir.join("cut.ply"), &good[..cut]).expect("write");
        let err = expect_err(ply_scene(&dir, "cut.ply", &LoadOptions::default()));
        assert!(err.contains("scene.xml:1:") && err.contains("cut.ply"), "cut at {cut}: {err}");
    }
    let ascii = String::from_utf8(write_ply("ascii")).expect("text");
    std::fs::write(dir.join("bad.ply"), ascii.replace("4 0 1 2 3", "4 0 1 2 30")).expect("write");
    let err = expect_err(ply_scene(&dir, "bad.ply", &LoadOptions::default()));
    assert!(err.contains("bad.ply") && err.contains("vertex 30"), "{err}");

    if let Some(src) = shared("scenes/matpreview-mitsuba3/matpreview.serialized") {
        let bytes = std::fs::read(src).expect("read");
        let scene = |index: u32| {
            format!(
                r#"<scene version="3.0.0"><shape type="serialized"><string name="filename" value="x.serialized"/>
                   <integer name="shape_index" value="{index}"/></shape></scene>"#
            )
        };
        let xml = dir.join("scene.xml");
        // Shape 0 needs only the start of the file; the others need the dictionary at its end.
        for (cut, index) in [(4, 0), (100, 0), (3000, 0), (bytes.len() / 3, 1), (bytes.len() - 5, 2)] {
            std::fs::write(dir.join("x.serialized"), &bytes[..cut]).expect("write");
            let err = expect_err(
                load_mitsuba_str(&scene(index), &xml, &LoadOptions::default()).map_err(|e| e.to_string()),
            );
            assert!(err.contains("x.serialized"), "{err}");
        }
        for at in (0..bytes.len()).step_by(bytes.len() / 23) {
            let mut bad = bytes.clone();
            bad[at] ^= 0x5A;
            std::fs::write(dir.join("x.serialized"), &bad).expect("write");
            for index in 0..3 {
                let _ = load_mitsuba_str(&scene(index), &xml, &LoadOptions::default());
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn matpreview_serialized_shapes() {
    for rel in ["scenes/matpreview-mitsuba3/matpreview.xml", "references/matpreview-mitsuba3/scene-mi3.xml"] {
        let Some(path) = shared(rel) else { return };
        let d = load(&path, &lenient()).unwrap_or_else(|e| panic!("{rel}: {e}"));
        let counts: Vec<(&str, usize)> =
            d.shapes.iter().map(|s| (s.name.as_str(), s.mesh.indices.len())).collect();
        assert_eq!(
            counts,
            [
                ("shape-plane", 512),
                ("shape-matpreview-interior", 3936),
                ("shape-matpreview-exterior", 57_152)
            ],
            "{rel}"
        );
        assert_eq!(triangles(&d), 61_600);
        for s in &d.shapes {
            assert_eq!(s.mesh.normals.len(), s.mesh.positions.len(), "{}", s.name);
        }
    }
}

#[test]
fn veach_mis_sphere_lights_are_round() {
    for rel in ["scenes/veach-mis-mitsuba/mi.xml", "references/veach-mis-mitsuba/scene-mi3.xml"] {
        let Some(path) = shared(rel) else { return };
        let d = load(&path, &lenient()).unwrap_or_else(|e| panic!("{rel}: {e}"));
        let spheres: Vec<_> = d.shapes.iter().filter(|s| s.name == "sphere").collect();
        assert_eq!(spheres.len(), 5, "{rel}");
        for (s, (r, centre)) in spheres.iter().zip([
            (0.5, [10.0, 10.0, 4.0]),
            (0.1, [-1.25, 0.0, 0.0]),
            (0.03333, [-3.75, 0.0, 0.0]),
            (0.3, [1.25, 0.0, 0.0]),
            (0.9, [3.75, 0.0, 0.0]),
        ]) {
            assert!(s.emission.is_some());
            let rel_area = area(&s.mesh) / (4.0 * PI * r * r) - 1.0;
            assert!(rel_area.abs() < 0.005, "{rel}: radius {r}: area off by {rel_area}");
            let c = glam::DVec3::from_array(centre);
            for p in &s.mesh.positions {
                assert!(((p.as_dvec3() - c).length() / r - 1.0).abs() < 1e-4, "{rel}: radius {r}");
            }
        }
    }
}
