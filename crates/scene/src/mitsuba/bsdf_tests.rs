//! Tests of BSDF and texture parsing on small in-memory scenes.

use std::path::Path;

use glam::{Vec2, Vec3};

use crate::description::{
    BitmapFilter, DistributionDesc, LoadOptions, MaterialDesc, MaterialKind, SceneDescription, TextureDesc,
};
use crate::source::MemFiles;

fn load_version(version: &str, body: &str, options: &LoadOptions) -> Result<SceneDescription, String> {
    let files = MemFiles::default()
        .with("/s/scene.xml", &format!("<scene version=\"{version}\">\n{body}\n</scene>"))
        .with("/s/tex/wood.png", "not decoded at parse time");
    super::load(&files, Path::new("/s/scene.xml"), options).map_err(|e| e.to_string())
}

fn material(version: &str, bsdf: &str) -> Result<MaterialDesc, String> {
    let d = load_version(version, bsdf, &LoadOptions::default())?;
    d.materials.first().cloned().ok_or_else(|| "no material".into())
}

fn c(v: f32) -> TextureDesc {
    TextureDesc::Constant(Vec3::splat(v))
}

#[test]
fn defaults_follow_mitsuba() {
    let m = material("3.0.0", r#"<bsdf type="roughplastic" id="a"/>"#).unwrap();
    let MaterialKind::RoughPlastic {
        int_ior,
        ext_ior,
        diffuse_reflectance,
        nonlinear,
        distribution,
        alpha,
        ..
    } = m.kind
    else {
        panic!("{m:?}")
    };
    assert_eq!((int_ior, ext_ior, alpha, nonlinear), (1.49, 1.000277, 0.1, false));
    assert_eq!((diffuse_reflectance, distribution), (c(0.5), DistributionDesc::Beckmann));
    let m = material("3.0.0", r#"<bsdf type="dielectric" id="a"/>"#).unwrap();
    assert!(matches!(m.kind, MaterialKind::Dielectric { int_ior, .. } if int_ior == 1.5046));
    // A conductor without a material is Mitsuba 3's "none": η = 0, k = 1 (a mirror).
    let m = material("3.0.0", r#"<bsdf type="conductor" id="a"/>"#).unwrap();
    assert!(matches!(m.kind, MaterialKind::Conductor { eta, k, .. } if eta == Vec3::ZERO && k == Vec3::ONE));
}

#[test]
fn legacy_names_presets_and_named_iors() {
    let m = material(
        "0.5.0",
        r#"<bsdf type="roughconductor" id="a"><float name="alpha" value="0.25"/>
            <string name="distribution" value="ggx"/><string name="material" value="Au"/>
            <float name="extEta" value="2"/><rgb name="specularReflectance" value="1, 0.5, 1"/></bsdf>"#,
    )
    .unwrap();
    let MaterialKind::RoughConductor { eta, k, roughness, specular_reflectance } = m.kind else { panic!() };
    assert!((eta - Vec3::new(0.143036, 0.375307, 1.44205) / 2.0).length() < 1e-5);
    assert!((k - Vec3::new(3.983, 2.38556, 1.60336) / 2.0).length() < 1e-5);
    assert_eq!(roughness.distribution, DistributionDesc::Ggx);
    assert_eq!(roughness.alpha_u, c(0.25));
    assert_eq!(specular_reflectance, TextureDesc::Constant(Vec3::new(1.0, 0.5, 1.0)));
    let m = material(
        "0.6.0",
        r#"<bsdf type="plastic" id="a"><string name="intIOR" value="water"/><float name="extIOR" value="1"/>
            <boolean name="nonlinear" value="true"/><rgb name="diffuseReflectance" value="0.2"/></bsdf>"#,
    )
    .unwrap();
    assert!(matches!(m.kind, MaterialKind::Plastic { int_ior, ext_ior, nonlinear: true, .. }
        if int_ior == 1.333 && ext_ior == 1.0));
    let err =
        material("3.0.0", r#"<bsdf type="dielectric"><string name="int_ior" value="kryptonite"/></bsdf>"#)
            .unwrap_err();
    assert!(err.contains("unknown IOR 'kryptonite'") && err.contains("bk7"), "{err}");
    let err = material("3.0.0", r#"<bsdf type="conductor"><string name="material" value="Xx"/></bsdf>"#)
        .unwrap_err();
    assert!(err.contains("unknown conductor 'Xx'") && err.contains("Cu"), "{err}");
    let err = material("3.0.0", r#"<bsdf type="roughconductor"><float name="alpah" value="0.1"/></bsdf>"#)
        .unwrap_err();
    assert!(err.contains("alpah") && err.starts_with("/s/scene.xml:2:"), "{err}");
    let err = material("3.0.0", r#"<bsdf type="roughdielectric"><float name="alpha" value="0.1"/><float name="alpha_u" value="0.1"/></bsdf>"#)
        .unwrap_err();
    assert!(err.contains("either 'alpha'"), "{err}");
}

#[test]
fn textures_nested_and_referenced() {
    let d = load_version(
        "0.5.0",
        r#"<texture type="checkerboard" id="checks"><rgb name="color0" value="0.8"/><float name="uscale" value="20"/><float name="vscale" value="80"/></texture>
        <bsdf type="roughconductor" id="floor"><ref name="specularReflectance" id="checks"/></bsdf>
        <bsdf type="diffuse" id="wood"><texture name="reflectance" type="bitmap">
            <string name="filename" value="tex/wood.png"/><string name="filterType" value="trilinear"/>
            <float name="uoffset" value="0.5"/></texture></bsdf>
        <bsdf type="diffuse" id="w2"><texture name="reflectance" type="bitmap">
            <string name="filename" value="tex/wood.png"/><string name="filterType" value="ewa"/></texture></bsdf>"#,
        &LoadOptions::default(),
    )
    .unwrap();
    let MaterialKind::RoughConductor { specular_reflectance, .. } = &d.materials[0].kind else { panic!() };
    let TextureDesc::Checkerboard { color0, color1, to_uv } = specular_reflectance else { panic!() };
    assert_eq!((*color0, *color1), (Vec3::splat(0.8), Vec3::splat(0.2)));
    assert_eq!(to_uv.transform_point2(Vec2::new(0.5, 0.5)), Vec2::new(10.0, 40.0));
    let MaterialKind::Diffuse { reflectance } = &d.materials[1].kind else { panic!() };
    let TextureDesc::Bitmap { path, to_uv, raw, filter, .. } = reflectance else { panic!() };
    assert_eq!(path, Path::new("/s/tex/wood.png"));
    assert_eq!((*raw, *filter), (false, BitmapFilter::Bilinear));
    assert_eq!(to_uv.transform_point2(Vec2::ZERO), Vec2::new(0.5, 0.0));
    // One warning for both trilinear and ewa.
    assert_eq!(d.warnings.iter().filter(|w| w.contains("filter_type")).count(), 1, "{:?}", d.warnings);

    let d = load_version(
        "3.0.0",
        r#"<bsdf type="diffuse" id="a"><texture name="reflectance" type="bitmap">
            <string name="filename" value="tex/wood.png"/><boolean name="raw" value="true"/>
            <string name="filter_type" value="nearest"/>
            <transform name="to_uv"><scale x="2" y="3"/><translate x="0.25"/></transform></texture></bsdf>"#,
        &LoadOptions::default(),
    )
    .unwrap();
    let MaterialKind::Diffuse { reflectance: TextureDesc::Bitmap { to_uv, raw, filter, .. } } =
        &d.materials[0].kind
    else {
        panic!()
    };
    assert_eq!((*raw, *filter), (true, BitmapFilter::Nearest));
    assert_eq!(to_uv.transform_point2(Vec2::new(1.0, 1.0)), Vec2::new(2.25, 3.0));

    let err = load_version(
        "3.0.0",
        r#"<bsdf type="diffuse"><texture name="reflectance" type="bitmap"><string name="filename" value="gone.png"/></texture></bsdf>"#,
        &LoadOptions::default(),
    )
    .unwrap_err();
    assert!(err.contains("'gone.png' not found"), "{err}");
}

#[test]
fn wrappers_mask_bumpmap_phong_twosided() {
    let m = material(
        "3.0.0",
        r#"<bsdf type="mask" id="m"><float name="opacity" value="0.25"/><bsdf type="diffuse"/></bsdf>"#,
    )
    .unwrap();
    assert_eq!(m.opacity, Some(c(0.25)));
    assert_eq!(m.name.as_deref(), Some("m"));
    let d = load_version(
        "3.0.0",
        r#"<bsdf type="bumpmap" id="b"><texture type="checkerboard"/><float name="scale" value="2"/><bsdf type="conductor"/></bsdf>"#,
        &LoadOptions::default(),
    )
    .unwrap();
    assert!(matches!(d.materials[0].kind, MaterialKind::Conductor { .. }));
    assert!(d.warnings.iter().any(|w| w.contains("bumpmap")), "{:?}", d.warnings);
    let d = load_version(
        "0.5.0",
        r#"<bsdf type="phong" id="p"><float name="exponent" value="98"/><rgb name="diffuseReflectance" value="0.3"/></bsdf>"#,
        &LoadOptions::default(),
    )
    .unwrap();
    let MaterialKind::RoughPlastic { alpha, diffuse_reflectance, distribution, .. } = &d.materials[0].kind
    else {
        panic!()
    };
    assert!((alpha - 0.02f32.sqrt()).abs() < 1e-6 && *diffuse_reflectance == c(0.3));
    assert_eq!(*distribution, DistributionDesc::Beckmann);
    let m = material("3.0.0", r#"<bsdf type="twosided"><bsdf type="plastic"/></bsdf>"#).unwrap();
    assert!(m.two_sided);
    let err = material("3.0.0", r#"<bsdf type="twosided"><bsdf type="dielectric"/></bsdf>"#).unwrap_err();
    assert!(err.contains("transmissive"), "{err}");
}
