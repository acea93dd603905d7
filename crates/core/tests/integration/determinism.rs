//! An image must not depend on the thread count: 1 and 2 threads give bitwise equal films.

use parallax_core::accel::AccelKind;
use parallax_core::integrator::path::PathIntegrator;
use parallax_core::integrator::Integrator;
use parallax_core::render::{Cancel, NoProgress, RenderSettings};

use crate::common::little_room;

#[test]
fn one_and_two_threads_are_bitwise_equal() {
    let scene = little_room(40, 30, AccelKind::Obvhs);
    let settings = RenderSettings { spp: 8, seed: 11, tile_size: 8, ..Default::default() };
    let render = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            PathIntegrator::default().render(&scene, &settings, &NoProgress, &Cancel::new()).expect("render")
        })
    };
    let a = render(1).film.develop();
    let b = render(2).film.develop();
    let bits = |img: &parallax_core::image::Image| {
        img.pixels.iter().flat_map(|p| p.to_array().map(f32::to_bits)).collect::<Vec<u32>>()
    };
    assert_eq!(bits(&a.beauty), bits(&b.beauty));
    assert_eq!(bits(&a.albedo), bits(&b.albedo));
    assert!(a.beauty.mean().max_element() > 0.0, "the room is lit");
}

#[test]
fn cancelled_render_stops_on_a_wave_boundary() {
    let scene = little_room(16, 16, AccelKind::Obvhs);
    let cancel = Cancel::new();
    cancel.cancel();
    let settings = RenderSettings { spp: 64, ..Default::default() };
    let out = PathIntegrator::default().render(&scene, &settings, &NoProgress, &cancel).expect("render");
    assert!(out.stopped_early);
    assert_eq!(out.spp_done, 0);
}
