//! Integration tests: the shared third-party scenes through the public `load`.
//!
//! They need `shared/` beside the repository (`CARGO_MANIFEST_DIR/../../../shared`); from a
//! plain clone without it every test prints a skip message and passes.

mod cornell_mitsuba;
mod cornell_obj;
mod shapes;
mod shared_scenes;

use std::path::PathBuf;

use glam::Vec3;
use parallax_scene::{MaterialKind, SceneDescription};

/// `shared/<rel>`, or `None` (with a skip message) when the shared folder is absent.
pub fn shared(rel: &str) -> Option<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared");
    let path = dir.join(rel);
    if path.exists() {
        Some(path)
    } else {
        eprintln!("skipped: {} is not available (no shared/ folder beside the repository)", path.display());
        None
    }
}

pub fn triangles(d: &SceneDescription) -> usize {
    d.shapes.iter().map(|s| s.mesh.indices.len()).sum()
}

pub fn reflectance(d: &SceneDescription, material: usize) -> Vec3 {
    let MaterialKind::Diffuse { reflectance } = &d.materials[material].kind else {
        panic!("material {material} is not diffuse")
    };
    reflectance.constant().expect("a constant reflectance")
}

pub fn assert_close(got: Vec3, want: [f64; 3], rel: f64) {
    for k in 0..3 {
        let tol = rel * want[k].abs().max(1e-6);
        let diff = (f64::from(got[k]) - want[k]).abs();
        assert!(diff <= tol, "component {k}: got {got:?}, want {want:?}");
    }
}
