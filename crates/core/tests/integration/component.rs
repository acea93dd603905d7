//! Direct and indirect light rendered apart (`render::component`): with one seed the two
//! add up to the full image for every integrator, the direct image is Mitsuba's
//! `max_depth` = 2 (our `direct` integrator), and a furnace splits as its series says.

use parallax_core::accel::AccelKind;
use parallax_core::image::Image;
use parallax_core::integrator::{create, Integrator, ParamValue, Params, INTEGRATORS};
use parallax_core::render::{Cancel, Component, NoProgress, RenderSettings};
use parallax_core::scene::Scene;
use parallax_core::Vec3;

use crate::common::{furnace_box, little_room_with_block, near_mirror_silver};

fn render(integrator: &dyn Integrator, scene: &Scene, spp: u32, component: Component) -> Image {
    let settings = RenderSettings { spp, seed: 5, component, ..Default::default() };
    integrator.render(scene, &settings, &NoProgress, &Cancel::new()).expect("render").film.develop().beauty
}

/// `name` with small photon maps, so that the test stays quick.
fn integrator(name: &str) -> Box<dyn Integrator> {
    let mut params = Params::new();
    if ["photon", "decomp", "irrcache"].contains(&name) {
        params.push("photons", ParamValue::Integer(20_000), "test");
    }
    create(name, &mut params).unwrap()
}

fn mean(image: &Image) -> f32 {
    let m = image.pixels.iter().copied().sum::<Vec3>() / image.pixels.len() as f32;
    (m.x + m.y + m.z) / 3.0
}

#[test]
fn direct_plus_indirect_is_the_full_image_for_every_integrator() {
    // The near-mirror block sends camera paths through glossy vertices to their first
    // diffuse vertex, where the caches are read: the split must hold along those too.
    let scene = little_room_with_block(20, 20, AccelKind::Obvhs, near_mirror_silver());
    for &name in INTEGRATORS {
        let method = integrator(name);
        let all = render(method.as_ref(), &scene, 2, Component::All);
        let direct = render(method.as_ref(), &scene, 2, Component::Direct);
        let indirect = render(method.as_ref(), &scene, 2, Component::Indirect);
        let mut worst = 0.0f32;
        for ((a, d), i) in all.pixels.iter().zip(&direct.pixels).zip(&indirect.pixels) {
            worst = worst.max(((*a - (*d + *i)).abs() / a.abs().max(Vec3::ONE)).max_element());
        }
        eprintln!(
            "{name}: all {:.4}, direct {:.4}, indirect {:.4}, worst |all - direct - indirect| {worst:.2e}",
            mean(&all),
            mean(&direct),
            mean(&indirect)
        );
        assert!(worst < 1e-5, "{name}: direct + indirect differs from the full image by {worst}");
        assert!(mean(&direct) > 0.0, "{name}: no direct light");
        if name == "direct" {
            assert_eq!(mean(&indirect), 0.0, "the direct integrator has no indirect light");
        } else {
            // The open room keeps about 14% of its light indirect (the path tracer's split).
            assert!(mean(&indirect) > 0.08 * mean(&all), "{name}: indirect light {}", mean(&indirect));
        }
    }
}

#[test]
fn the_direct_component_is_the_direct_integrator() {
    let scene = little_room_with_block(16, 16, AccelKind::Obvhs, near_mirror_silver());
    let path_direct = render(integrator("path").as_ref(), &scene, 4, Component::Direct);
    let direct = render(integrator("direct").as_ref(), &scene, 4, Component::All);
    assert!(
        path_direct.pixels == direct.pixels,
        "path's direct component is not the direct integrator's image"
    );
}

#[test]
fn a_furnace_splits_into_its_first_bounce_and_the_rest() {
    // Inside a closed box with albedo ρ emitting Le, L = Le Σ ρ^k: paths of 1 and 2
    // segments give Le (1 + ρ), the rest Le ρ² / (1 − ρ). ρ = Le = 0.5: 0.75 and 0.25.
    let scene = furnace_box(0.5, 0.5, 16, 16, AccelKind::Obvhs);
    let path = integrator("path");
    let direct = mean(&render(path.as_ref(), &scene, 64, Component::Direct));
    let indirect = mean(&render(path.as_ref(), &scene, 64, Component::Indirect));
    eprintln!("furnace: direct {direct:.4} (0.75), indirect {indirect:.4} (0.25)");
    // Standard errors are below 5e-3 with 16x16x64 samples (the full image's is, and each
    // part has less variance); the bounds are 4 of them.
    assert!((direct - 0.75).abs() < 0.02, "direct {direct}, expected 0.75");
    assert!((indirect - 0.25).abs() < 0.02, "indirect {indirect}, expected 0.25");
}
