//! Shape plugins end to end, on in-memory scenes: PLY and serialized files, spheres,
//! disks, cylinders, instancing, missing files and the parallel mesh cache.

use std::f64::consts::PI;
use std::path::Path;

use glam::{Vec2, Vec3};

use crate::description::{LoadOptions, MeshDesc, SceneDescription};
use crate::mesh::{area, ply, serialized};
use crate::source::MemFiles;

const QUAD: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3 4/4\n";

fn load(files: &MemFiles, options: &LoadOptions) -> Result<SceneDescription, String> {
    super::super::load(files, Path::new("/s/scene.xml"), options).map_err(|e| e.to_string())
}

fn files(body: &str) -> MemFiles {
    let tri = MeshDesc {
        positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y],
        normals: vec![],
        uvs: vec![Vec2::ZERO, Vec2::X, Vec2::new(0.0, 0.25)],
        indices: vec![[0, 1, 2]],
    };
    let two = MeshDesc { positions: tri.positions.iter().map(|p| *p * 2.0).collect(), ..tri.clone() };
    MemFiles::default()
        .with("/s/scene.xml", &format!("<scene version=\"3.0.0\">\n{body}\n</scene>"))
        .with("/s/quad.obj", QUAD)
        .with_bytes("/s/tri.ply", &ply::write_ply(&tri, "binary_big_endian"))
        .with_bytes("/s/m.serialized", &serialized::write_serialized(&[("a", &tri), ("b", &two)], 4, false))
}

fn areas(d: &SceneDescription) -> Vec<f64> {
    d.shapes.iter().map(|s| area(&s.mesh)).collect()
}

#[test]
fn ply_and_serialized_shapes() {
    let f = files(
        r#"<shape type="ply"><string name="filename" value="tri.ply"/>
               <transform name="to_world"><scale value="3"/></transform></shape>
           <shape type="serialized" id="s1"><string name="filename" value="m.serialized"/>
               <integer name="shape_index" value="1"/><boolean name="face_normals" value="true"/></shape>
           <shape type="serialized"><string name="filename" value="m.serialized"/><boolean name="flip_normals" value="true"/></shape>"#,
    );
    let d = load(&f, &LoadOptions::default()).unwrap();
    assert_eq!(d.shapes.len(), 3);
    let a = areas(&d);
    assert!((a[0] - 4.5).abs() < 1e-6 && (a[1] - 2.0).abs() < 1e-6 && (a[2] - 0.5).abs() < 1e-6, "{a:?}");
    assert_eq!(d.shapes[1].name, "s1");
    assert_eq!(d.shapes[2].name, "a"); // the name stored in the file (version 4)
                                       // PLY and serialized uvs are not flipped; smooth normals computed unless face_normals.
    assert_eq!(d.shapes[0].mesh.uvs[2], Vec2::new(0.0, 0.25));
    assert_eq!(d.shapes[0].mesh.normals, vec![Vec3::Z; 3]);
    assert!(d.shapes[1].mesh.normals.is_empty());
    assert_eq!(d.shapes[2].mesh.normals, vec![-Vec3::Z; 3]);
    assert_eq!(d.shapes[2].mesh.indices, vec![[0, 2, 1]]);
}

#[test]
fn mesh_file_errors_name_the_file_and_never_panic() {
    for (body, needle) in [
        (
            r#"<shape type="serialized"><string name="filename" value="m.serialized"/><integer name="shape_index" value="2"/></shape>"#,
            "out of range",
        ),
        (
            r#"<shape type="serialized"><string name="filename" value="m.serialized"/><integer name="shape_index" value="-1"/></shape>"#,
            "non-negative",
        ),
        (
            r#"<shape type="serialized"><string name="filename" value="quad.obj"/></shape>"#,
            "/s/quad.obj': not a Mitsuba serialized",
        ),
        (
            r#"<shape type="ply"><string name="filename" value="quad.obj"/></shape>"#,
            "/s/quad.obj': not a PLY file",
        ),
        (
            r#"<shape type="ply"><string name="filename" value="gone.ply"/></shape>"#,
            "mesh file 'gone.ply' not found",
        ),
        (r#"<shape type="ply"/>"#, "needs <string name=\"filename\""),
        (r#"<shape type="sphere"><float name="radius" value="-1"/></shape>"#, "must be positive"),
        (r#"<shape type="cylinder"><point name="p1" x="0" y="0" z="0"/></shape>"#, "must differ"),
    ] {
        let err = load(&files(body), &LoadOptions::default()).unwrap_err();
        assert!(err.contains(needle) && err.starts_with("/s/scene.xml:"), "{body}: {err}");
    }
    let f = files(r#"<shape type="ply"><string name="filename" value="cut.ply"/></shape>"#);
    let whole = ply::write_ply(
        &MeshDesc { positions: vec![Vec3::ZERO; 3], indices: vec![[0, 1, 2]], ..Default::default() },
        "binary_little_endian",
    );
    let f = f.with_bytes("/s/cut.ply", &whole[..whole.len() - 3]);
    let err = load(&f, &LoadOptions::default()).unwrap_err();
    assert!(err.contains("cut.ply': face 0: the file ends early"), "{err}");
}

#[test]
fn missing_mesh_files_are_skipped_with_one_warning() {
    let f = files(
        r#"<shape type="ply"><string name="filename" value="a.ply"/></shape>
           <shape type="serialized"><string name="filename" value="b.serialized"/></shape>
           <shape type="obj"><string name="filename" value="c.obj"/></shape>
           <shape type="obj"><string name="filename" value="quad.obj"/></shape>"#,
    );
    assert!(load(&f, &LoadOptions::default()).unwrap_err().contains("'a.ply' not found"));
    let d = load(&f, &LoadOptions { skip_missing: true, ..Default::default() }).unwrap();
    assert_eq!(d.shapes.len(), 1);
    let w: Vec<&String> = d.warnings.iter().filter(|w| w.contains("missing")).collect();
    assert_eq!(w.len(), 1, "{:?}", d.warnings);
    assert!(
        w[0].contains("skipped 3")
            && w[0].contains("a.ply")
            && w[0].contains("b.serialized")
            && w[0].contains("c.obj")
    );
}

#[test]
fn spheres_disks_and_cylinders() {
    let f = files(
        r#"<shape type="sphere"><point name="center" x="1" y="2" z="3"/><float name="radius" value="0.03333"/></shape>
           <shape type="sphere"><transform name="to_world"><scale value="2"/></transform><boolean name="flip_normals" value="true"/></shape>
           <shape type="disk"><transform name="to_world"><scale value="0.5"/></transform></shape>
           <shape type="cylinder"><point name="p0" x="1" y="1" z="1"/><point name="p1" x="1" y="4" z="1"/><float name="radius" value="0.5"/></shape>"#,
    );
    let d = load(&f, &LoadOptions::default()).unwrap();
    let a = areas(&d);
    let want = [4.0 * PI * 0.03333f64.powi(2), 16.0 * PI, 0.25 * PI, 2.0 * PI * 0.5 * 3.0];
    for (got, want) in a.iter().zip(want) {
        assert!((got / want - 1.0).abs() < 5e-4, "{a:?} vs {want}");
    }
    let s = &d.shapes[0].mesh;
    for (p, n) in s.positions.iter().zip(&s.normals) {
        let r = *p - Vec3::new(1.0, 2.0, 3.0);
        assert!((r.length() - 0.03333).abs() < 1e-6 && (r.normalize() - *n).length() < 1e-4);
    }
    // Flipped: normals inward, winding reversed with them.
    let s = &d.shapes[1].mesh;
    assert!(s.positions.iter().zip(&s.normals).all(|(p, n)| p.dot(*n) < 0.0));
    let t = s.indices[0].map(|i| s.positions[i as usize]);
    assert!((t[1] - t[0]).cross(t[2] - t[0]).dot(t[0]) < 0.0);
    // The cylinder runs along +y from (1,1,1), normals radial.
    let c = &d.shapes[3].mesh;
    assert!(c.positions.iter().all(|p| (p.y - 1.0).abs() < 1e-5 || (p.y - 4.0).abs() < 1e-5));
    assert!(c.normals.iter().all(|n| n.y.abs() < 1e-6));
}

#[test]
fn instances_are_flattened() {
    let f = files(
        r#"<bsdf type="diffuse" id="white"/>
           <shape type="shapegroup" id="g">
               <shape type="obj"><string name="filename" value="quad.obj"/><ref id="white"/></shape>
               <shape type="ply"><string name="filename" value="tri.ply"/></shape>
           </shape>
           <shape type="instance"><ref id="g"/></shape>
           <shape type="instance" id="moved"><ref id="g"/><transform name="to_world"><translate x="5"/><scale value="2"/></transform></shape>"#,
    );
    let d = load(&f, &LoadOptions::default()).unwrap();
    let names: Vec<&str> = d.shapes.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["g/quad.obj", "g/tri.ply", "moved/quad.obj", "moved/tri.ply"]);
    assert_eq!(d.shapes[0].material, d.shapes[2].material);
    assert_eq!(d.materials.len(), 1);
    let a = areas(&d);
    assert!((a[2] / a[0] - 4.0).abs() < 1e-6 && (a[3] / a[1] - 4.0).abs() < 1e-6);
    assert!(d.shapes[2].mesh.positions.iter().all(|p| p.x >= 5.0 - 1e-6));
    for (body, needle) in [
        (r#"<shape type="instance"/>"#, "exactly one <ref>"),
        (
            r#"<shape type="cube" id="c"/><shape type="instance"><ref id="c"/></shape>"#,
            "refers to a shapegroup",
        ),
        (r#"<shape type="shapegroup" id="g"><shape type="shapegroup"/></shape>"#, "cannot be nested"),
    ] {
        let err = load(&files(body), &LoadOptions::default()).unwrap_err();
        assert!(err.contains(needle), "{body}: {err}");
    }
}

#[test]
fn the_cache_serves_repeated_files_and_keeps_document_order() {
    let mut body = String::new();
    for i in 0..40 {
        let (plugin, file) = [("obj", "quad.obj"), ("ply", "tri.ply"), ("serialized", "m.serialized")][i % 3];
        body +=
            &format!(r#"<shape type="{plugin}" id="s{i}"><string name="filename" value="{file}"/></shape>"#);
    }
    let d = load(&files(&body), &LoadOptions::default()).unwrap();
    assert_eq!(d.shapes.len(), 40);
    for (i, s) in d.shapes.iter().enumerate() {
        assert_eq!(s.name, format!("s{i}"));
        assert_eq!(s.mesh.indices.len(), [2, 1, 1][i % 3]);
    }
}

#[test]
fn emitting_spheres_keep_their_analytic_centre_and_radius() {
    use glam::{DMat4, DVec3};
    let similar = DMat4::from_translation(DVec3::new(1.0, 2.0, 3.0))
        * DMat4::from_rotation_y(0.7)
        * DMat4::from_scale(DVec3::splat(0.25));
    let (c, r) = super::analytic_sphere(&similar).unwrap();
    assert!((c - glam::Vec3::new(1.0, 2.0, 3.0)).length() < 1e-6 && (r - 0.25).abs() < 1e-6);
    assert!(super::analytic_sphere(&DMat4::from_scale(DVec3::new(1.0, 2.0, 1.0))).is_none(), "ellipsoid");
    assert!(super::analytic_sphere(&DMat4::from_scale(DVec3::new(-1.0, 1.0, 1.0))).is_none(), "mirrored");
}
