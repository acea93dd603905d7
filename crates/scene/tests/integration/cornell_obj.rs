//! The McGuire Cornell box, an OBJ/MTL scene without camera.

use parallax_scene::{load, LoadOptions};

use crate::{assert_close, reflectance, shared, triangles};

#[test]
fn cornell_box_original_obj() {
    let Some(path) = shared("scenes/cornell-box-mcguire-obj/CornellBox-Original.obj") else {
        return;
    };
    let d = load(&path, &LoadOptions::default()).unwrap();
    assert!(d.camera.is_none() && d.integrator.is_none());
    assert_eq!(triangles(&d), 36);
    // One shape per (group, material) run. The file names each box's group after its faces
    // (`g shortBox` follows the short box), so by OBJ rules the short box is still in group
    // leftWall and the tall box in group shortBox: the material names tell them apart.
    assert_eq!(d.shapes.len(), 8);
    assert_eq!(d.materials.len(), 8);
    let mut used: Vec<&str> =
        d.shapes.iter().map(|s| d.materials[s.material.unwrap()].name.as_deref().unwrap()).collect();
    used.sort_unstable();
    assert_eq!(
        used,
        ["backWall", "ceiling", "floor", "leftWall", "light", "rightWall", "shortBox", "tallBox"]
    );
    assert!(d.materials.iter().all(|m| m.two_sided));
    let emitters: Vec<_> = d.shapes.iter().filter(|s| s.emission.is_some()).collect();
    assert_eq!(emitters.len(), 1);
    assert_eq!(emitters[0].name, "light");
    assert_close(emitters[0].emission.unwrap(), [17.0, 12.0, 4.0], 1e-6);
    let left = d.shapes.iter().find(|s| s.name == "leftWall").unwrap();
    assert_close(reflectance(&d, left.material.unwrap()), [0.63, 0.065, 0.05], 1e-6);
    // The file says `mtllib scenes/CornellBox-Original.mtl`; the MTL sits beside the OBJ.
    assert_eq!(d.warnings.len(), 1, "{:?}", d.warnings);
    assert!(d.warnings[0].contains("not found; using"), "{:?}", d.warnings);
}
