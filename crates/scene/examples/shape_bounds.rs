fn main() {
    let path = std::env::args().nth(1).unwrap();
    let d = parallax_scene::load(std::path::Path::new(&path), &Default::default()).unwrap();
    for kind in [
        parallax_core::accel::AccelKind::Embree,
        parallax_core::accel::AccelKind::Obvhs,
        parallax_core::accel::AccelKind::Brute,
    ] {
        let inst = parallax_scene::instantiate(&d, kind).unwrap();
        let s = &inst.scene;
        let o = s.camera.origin();
        let target = glam::Vec3::new(-3.75, 0.0, 0.0);
        let ray = parallax_core::geometry::Ray::new(o, (target - o).normalize());
        let hit = s.intersect(&ray);
        println!(
            "{:?} origin {o} dist {} hit {:?} light {:?}",
            kind,
            (target - o).length(),
            hit,
            hit.map(|h| s.triangle_light[h.prim as usize])
        );
        if let Some(h) = hit {
            let si = s.geometry.surface(&h);
            println!("  p {} ng {} wo.ng {}", si.p, si.ng, si.ng.dot(-ray.d));
        }
    }
}
