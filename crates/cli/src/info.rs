//! `parallax info SCENE`: what the renderer makes of a scene file.

use clap::Args;

use crate::SceneArgs;

#[derive(Args)]
pub struct InfoArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
}

pub fn run(args: InfoArgs) -> anyhow::Result<()> {
    let source = args.scene.source()?;
    let desc = parallax_scene::load(&source.path, &source.load)?;
    let built = parallax_scene::instantiate(&desc, source.accel)?;
    let scene = &built.scene;
    let (lo, hi) = scene.bounds();
    outln!("scene      {}", args.scene.scene.display());
    outln!("shapes     {}", desc.shapes.len());
    outln!("triangles  {}", scene.geometry.triangle_count());
    outln!("vertices   {}", scene.geometry.positions.len());
    outln!("materials  {}", desc.materials.len());
    for (i, m) in desc.materials.iter().enumerate() {
        outln!(
            "  [{i}] {:<16} {:?}{}",
            m.name.as_deref().unwrap_or("(unnamed)"),
            m.kind,
            if m.two_sided { " two-sided" } else { "" }
        );
    }
    let emissive: Vec<_> = desc.shapes.iter().filter(|s| s.emission.is_some()).collect();
    let mut kinds: std::collections::BTreeMap<&str, usize> = Default::default();
    for l in &scene.lights.lights {
        use parallax_core::light::Light;
        let k = match l {
            Light::Area(_) => "area triangle",
            Light::Sphere(_) => "sphere",
            Light::Point(_) => "point",
            Light::Spot(_) => "spot",
            Light::Directional(_) => "directional",
            Light::Constant(_) => "constant",
            Light::Envmap(_) => "envmap",
            Light::SunSky(_) => "sunsky",
        };
        *kinds.entry(k).or_default() += 1;
    }
    let list: Vec<String> = kinds.iter().map(|(k, n)| format!("{n} {k}")).collect();
    outln!(
        "lights     {} ({}); {} emitting shapes",
        scene.lights.lights.len(),
        list.join(", "),
        emissive.len()
    );
    for s in emissive {
        outln!("  {:<16} radiance {}", s.name, s.emission.unwrap_or_default());
    }
    for e in &desc.emitters {
        outln!("  {:?} ({})", e.kind, e.loc);
    }
    outln!("bounds     {lo} .. {hi}  (diagonal {:.4})", (hi - lo).length());
    match &desc.camera {
        Some(c) => outln!(
            "camera     {}x{}, fov {}° ({:?}), spp {}",
            c.film.width,
            c.film.height,
            c.fov_degrees,
            c.fov_axis,
            c.sampler.sample_count.map_or("-".into(), |s| s.to_string())
        ),
        None => outln!("camera     none in the file (framed automatically)"),
    }
    if let Some(i) = &desc.integrator {
        outln!(
            "integrator {} {:?}",
            i.kind,
            i.params.iter().map(|(k, v, _)| format!("{k}={v:?}")).collect::<Vec<_>>()
        );
    }
    outln!("accel      {} ({:.3} s to build)", scene.accel.name(), built.accel_build_seconds);
    for n in &built.notes {
        outln!("note       {n}");
    }
    for w in &desc.warnings {
        outln!("warning    {w}");
    }
    Ok(())
}
