//! BSDF plugins to materials, with Mitsuba 3's parameter names and defaults (0.x names are
//! upgraded before this stage: `intIOR` → `int_ior`, `specularReflectance` →
//! `specular_reflectance`, ...). "tex" marks parameters that accept a texture
//! (see [`crate::mitsuba::texture`]); the models are documented in `parallax_core::bsdf`.
//!
//! | plugin | parameter | default | meaning |
//! |---|---|---|---|
//! | `diffuse` | `reflectance` (tex) | 0.5 | albedo (0.x: also `diffuse_reflectance`) |
//! | `conductor`, `roughconductor` | `material` | `none` | preset (`Cu`, `Au`, `Ag`, `Al`, `Cr`, `W`, `Hg`, ... as Mitsuba; `none` = perfect mirror) |
//! | | `eta`, `k` | 0, 1 | complex IOR instead of `material` |
//! | | `specular_reflectance` (tex) | 1 | factor |
//! | | `ext_eta` | 1 | 0.x only: η and k are divided by it |
//! | `dielectric`, `thindielectric`, `roughdielectric` | `int_ior`, `ext_ior` | `bk7`, `air` | number or name (`water`, `diamond`, ...) |
//! | | `specular_reflectance`, `specular_transmittance` (tex) | 1 | factors |
//! | `plastic`, `roughplastic` | `int_ior`, `ext_ior` | `polypropylene`, `air` | coating IORs |
//! | | `diffuse_reflectance` (tex) | 0.5 | base albedo |
//! | | `specular_reflectance` (tex) | 1 | factor on the coating's reflection |
//! | | `nonlinear` | false | internal scattering shifts colours |
//! | rough ones | `distribution` | `beckmann` | `beckmann` or `ggx` (0.x `phong`, `as`: Beckmann, with a warning) |
//! | | `alpha` (tex; a number for `roughplastic`) or `alpha_u`, `alpha_v` | 0.1 | roughness |
//! | | `sample_visible` | true | sample visible normals |
//! | `twosided` | nested `<bsdf>` | — | the nested material on both sides (not for transmissive BSDFs, as Mitsuba) |
//! | `mask` | `opacity` (tex) | 0.5 | probability that the surface is there; nested `<bsdf>` |
//! | `bumpmap` | nested `<texture>`, `<bsdf>` | — | **mapped to the nested BSDF** (bumps ignored, one warning) |
//! | `phong` (0.x) | `exponent`, `specular_reflectance`, `diffuse_reflectance` | 30, 0.2, 0.5 | **mapped to `roughplastic`** (below) |
//!
//! `phong` has no Mitsuba 3 equivalent. It becomes a `roughplastic` with a Beckmann
//! roughness α = √(2 / (exponent + 2)) (Walter et al. 2007, eq. 36), `int_ior` 1.5,
//! `ext_ior` 1, the Phong `diffuse_reflectance` as the base and `specular_reflectance` 1:
//! the highlight's size matches; its strength follows the coating's Fresnel term rather
//! than Phong's `specular_reflectance` (one warning).
//!
//! A `<bsdf>` referenced by several shapes is one [`MaterialDesc`] (shared by index).
//! Unknown plugins with `allow_unsupported`: diffuse 0.5 grey (one warning per kind).
//!
//! ```xml
//! <bsdf type="twosided" id="floor">
//!     <bsdf type="roughplastic">
//!         <string name="distribution" value="ggx"/>
//!         <float name="alpha" value="0.2"/>
//!         <texture name="diffuse_reflectance" type="bitmap">
//!             <string name="filename" value="textures/tiles.png"/>
//!         </texture>
//!     </bsdf>
//! </bsdf>
//! ```

use glam::Vec3;

use crate::description::{
    DistributionDesc, MaterialDesc, MaterialKind, RoughnessDesc, SceneError, TextureDesc,
};
use crate::mitsuba::build::Ctx;
use crate::mitsuba::ior::{conductor_by_name, ior_by_name};
use crate::mitsuba::params::{ColorValue, Params};
use crate::mitsuba::texture::{build_texture, scalar_param, texture_param};
use crate::mitsuba::tree::{Category, Ids, Object};
use crate::spectrum::ColorRole;

/// Deeper than this is a reference cycle (or an absurd scene).
const MAX_NESTING: usize = 16;

/// The material index for `obj`, building it the first time.
pub(crate) fn material_for(obj: &Object, ids: &Ids, cx: &mut Ctx, depth: usize) -> Result<usize, SceneError> {
    if let Some(&m) = cx.material_of.get(&obj.index) {
        return Ok(m);
    }
    let desc = build_material(obj, ids, cx, depth)?;
    cx.materials.push(desc);
    let index = cx.materials.len() - 1;
    cx.material_of.insert(obj.index, index);
    Ok(index)
}

fn grey() -> MaterialKind {
    MaterialKind::Diffuse { reflectance: TextureDesc::Constant(Vec3::splat(0.5)) }
}

fn one() -> TextureDesc {
    TextureDesc::Constant(Vec3::ONE)
}

/// An IOR given as a number or a name.
fn ior(p: &mut Params, name: &str, default: f64) -> Result<f32, SceneError> {
    let value = match p.float(name) {
        Ok(Some(v)) => v,
        Ok(None) => default,
        // Not a number: a name.
        Err(_) => {
            let n = p.string(name)?.unwrap_or_default();
            ior_by_name(&n).ok_or_else(|| {
                let known: Vec<&str> = crate::mitsuba::ior::IORS.iter().map(|(n, _)| *n).collect();
                SceneError::at(&p.loc_of(name), format!("unknown IOR '{n}' (known: {})", known.join(", ")))
            })?
        }
    };
    if !(value > 0.0) {
        return Err(SceneError::at(&p.loc_of(name), format!("'{name}' must be positive, not {value}")));
    }
    Ok(value as f32)
}

fn iors(p: &mut Params, obj: &Object, int_default: f64) -> Result<(f32, f32), SceneError> {
    let int_ior = ior(p, "int_ior", int_default)?;
    let ext_ior = ior(p, "ext_ior", 1.000277)?;
    if int_ior == ext_ior {
        return Err(SceneError::at(&obj.loc, "the interior and exterior IORs must differ"));
    }
    Ok((int_ior, ext_ior))
}

fn color_or(
    p: &mut Params,
    name: &str,
    default: f32,
    ids: &Ids,
    cx: &mut Ctx,
) -> Result<TextureDesc, SceneError> {
    Ok(texture_param(p, name, ColorRole::Reflectance, ids, cx)?
        .unwrap_or(TextureDesc::Constant(Vec3::splat(default))))
}

fn distribution(p: &mut Params, cx: &mut Ctx) -> Result<DistributionDesc, SceneError> {
    match p.string("distribution")?.map(|s| s.to_ascii_lowercase()).as_deref() {
        None | Some("beckmann") => Ok(DistributionDesc::Beckmann),
        Some("ggx") => Ok(DistributionDesc::Ggx),
        Some(d @ ("phong" | "as")) => {
            cx.unsupported(
                &p.loc_of("distribution"),
                "distribution",
                || format!("the '{d}' microfacet distribution (Mitsuba 0.x) is not supported"),
                "Beckmann with the same alpha is used",
            )?;
            Ok(DistributionDesc::Beckmann)
        }
        Some(other) => Err(SceneError::at(
            &p.loc_of("distribution"),
            format!("unknown distribution '{other}' (expected beckmann or ggx)"),
        )),
    }
}

fn roughness(p: &mut Params, obj: &Object, ids: &Ids, cx: &mut Ctx) -> Result<RoughnessDesc, SceneError> {
    let distribution = distribution(p, cx)?;
    let alpha = scalar_param(p, "alpha", ids, cx)?;
    let alpha_u = scalar_param(p, "alpha_u", ids, cx)?;
    let alpha_v = scalar_param(p, "alpha_v", ids, cx)?;
    let (alpha_u, alpha_v) = match (alpha, alpha_u, alpha_v) {
        (Some(a), None, None) => (a.clone(), a),
        (None, None, None) => {
            (TextureDesc::Constant(Vec3::splat(0.1)), TextureDesc::Constant(Vec3::splat(0.1)))
        }
        (None, Some(u), Some(v)) => (u, v),
        (Some(_), _, _) => {
            return Err(SceneError::at(&obj.loc, "give either 'alpha' or 'alpha_u' and 'alpha_v', not both"))
        }
        _ => return Err(SceneError::at(&obj.loc, "'alpha_u' and 'alpha_v' must be given together")),
    };
    let sample_visible = p.boolean("sample_visible")?.unwrap_or(true);
    Ok(RoughnessDesc { distribution, alpha_u, alpha_v, sample_visible })
}

/// Conductor η and k: a preset, or `eta`/`k`, divided by 0.x's `ext_eta`.
fn conductor_ior(p: &mut Params, obj: &Object, cx: &mut Ctx) -> Result<(Vec3, Vec3), SceneError> {
    let constant = |p: &mut Params, name: &str, cx: &mut Ctx| -> Result<Option<Vec3>, SceneError> {
        Ok(match p.color(name, ColorRole::Emission, cx)? {
            None => None,
            Some(ColorValue::Rgb(c)) => Some(c.as_vec3()),
            Some(ColorValue::Unsupported { what, loc }) => {
                cx.unsupported(
                    &loc,
                    "conductor-ior",
                    || format!("{what} are not supported for '{name}'"),
                    "aluminium is used",
                )?;
                let (e, k) = conductor_by_name("Al").unwrap_or(([0.0; 3], [1.0; 3]));
                Some(Vec3::from(if name == "eta" { e } else { k }))
            }
        })
    };
    let eta = constant(p, "eta", cx)?;
    let k = constant(p, "k", cx)?;
    let material = p.string("material")?;
    let (mut eta, mut k) = match (material, eta, k) {
        (Some(m), None, None) => {
            let (e, k) = conductor_by_name(&m).ok_or_else(|| {
                let known: Vec<&str> = crate::mitsuba::ior::CONDUCTORS.iter().map(|c| c.0).collect();
                SceneError::at(
                    &p.loc_of("material"),
                    format!("unknown conductor '{m}' (known: {})", known.join(", ")),
                )
            })?;
            (Vec3::from(e), Vec3::from(k))
        }
        (Some(m), _, _) if m != "none" => {
            return Err(SceneError::at(&obj.loc, "give either 'material' or 'eta' and 'k', not both"));
        }
        (_, eta, k) => (eta.unwrap_or(Vec3::ZERO), k.unwrap_or(Vec3::ONE)),
    };
    if obj.legacy {
        if let Some(ext) = p.float("ext_eta")? {
            if !(ext > 0.0) {
                return Err(SceneError::at(&p.loc_of("ext_eta"), "'ext_eta' must be positive"));
            }
            eta /= ext as f32;
            k /= ext as f32;
        }
    }
    Ok((eta, k))
}

/// The material of a nested `<bsdf>` (cached when it is shared).
fn nested(obj: &Object, ids: &Ids, cx: &mut Ctx, depth: usize) -> Result<MaterialDesc, SceneError> {
    match cx.material_of.get(&obj.index) {
        Some(&m) => Ok(cx.materials[m].clone()),
        None => build_material(obj, ids, cx, depth + 1),
    }
}

fn only_bsdf<'a>(p: &mut Params<'a>, obj: &Object) -> Result<&'a Object, SceneError> {
    let inner = p.objects(Category::Bsdf)?;
    match inner.as_slice() {
        [one] => Ok(one.obj),
        [] => {
            Err(SceneError::at(&obj.loc, format!("{} needs a nested <bsdf> (or a <ref> to one)", obj.plugin)))
        }
        [_, second, ..] => Err(SceneError::at(second.loc, format!("{} takes one nested <bsdf>", obj.plugin))),
    }
}

fn build_material(obj: &Object, ids: &Ids, cx: &mut Ctx, depth: usize) -> Result<MaterialDesc, SceneError> {
    if depth > MAX_NESTING {
        return Err(SceneError::at(&obj.loc, "BSDFs nested too deep (a <ref> cycle?)"));
    }
    let mut p = Params::new(obj, ids);
    let simple = |kind| MaterialDesc {
        name: obj.id.clone(),
        kind,
        two_sided: false,
        opacity: None,
        loc: obj.loc.clone(),
    };
    let desc = match obj.plugin.as_str() {
        "diffuse" => {
            let mut value = texture_param(&mut p, "reflectance", ColorRole::Reflectance, ids, cx)?;
            if value.is_none() && obj.legacy {
                value = texture_param(&mut p, "diffuse_reflectance", ColorRole::Reflectance, ids, cx)?;
            }
            simple(MaterialKind::Diffuse {
                reflectance: value.unwrap_or(TextureDesc::Constant(Vec3::splat(0.5))),
            })
        }
        "conductor" | "roughconductor" => {
            let (eta, k) = conductor_ior(&mut p, obj, cx)?;
            let specular_reflectance = color_or(&mut p, "specular_reflectance", 1.0, ids, cx)?;
            if obj.plugin == "conductor" {
                simple(MaterialKind::Conductor { specular_reflectance, eta, k })
            } else {
                let roughness = roughness(&mut p, obj, ids, cx)?;
                simple(MaterialKind::RoughConductor { specular_reflectance, eta, k, roughness })
            }
        }
        "dielectric" | "thindielectric" | "roughdielectric" => {
            let (int_ior, ext_ior) = iors(&mut p, obj, 1.5046)?;
            let specular_reflectance = color_or(&mut p, "specular_reflectance", 1.0, ids, cx)?;
            let specular_transmittance = color_or(&mut p, "specular_transmittance", 1.0, ids, cx)?;
            simple(match obj.plugin.as_str() {
                "dielectric" => MaterialKind::Dielectric {
                    int_ior,
                    ext_ior,
                    specular_reflectance,
                    specular_transmittance,
                },
                "thindielectric" => MaterialKind::ThinDielectric {
                    int_ior,
                    ext_ior,
                    specular_reflectance,
                    specular_transmittance,
                },
                _ => MaterialKind::RoughDielectric {
                    int_ior,
                    ext_ior,
                    specular_reflectance,
                    specular_transmittance,
                    roughness: roughness(&mut p, obj, ids, cx)?,
                },
            })
        }
        "plastic" | "roughplastic" => {
            let (int_ior, ext_ior) = iors(&mut p, obj, 1.49)?;
            let diffuse_reflectance = color_or(&mut p, "diffuse_reflectance", 0.5, ids, cx)?;
            let specular_reflectance = color_or(&mut p, "specular_reflectance", 1.0, ids, cx)?;
            let nonlinear = p.boolean("nonlinear")?.unwrap_or(false);
            if obj.plugin == "plastic" {
                simple(MaterialKind::Plastic {
                    int_ior,
                    ext_ior,
                    diffuse_reflectance,
                    specular_reflectance,
                    nonlinear,
                })
            } else {
                let distribution = distribution(&mut p, cx)?;
                let alpha = p.float("alpha")?.unwrap_or(0.1) as f32;
                let sample_visible = p.boolean("sample_visible")?.unwrap_or(true);
                simple(MaterialKind::RoughPlastic {
                    int_ior,
                    ext_ior,
                    diffuse_reflectance,
                    specular_reflectance,
                    nonlinear,
                    distribution,
                    alpha,
                    sample_visible,
                })
            }
        }
        "phong" => {
            let exponent = match p.float("exponent")? {
                Some(e) => e,
                None => {
                    if p.named_object("exponent")?.is_some() {
                        cx.unsupported(
                            &obj.loc,
                            "phong-exponent",
                            || "a textured Phong exponent is not supported".into(),
                            "30 is used",
                        )?;
                    }
                    30.0
                }
            };
            let diffuse_reflectance = color_or(&mut p, "diffuse_reflectance", 0.5, ids, cx)?;
            let _ = texture_param(&mut p, "specular_reflectance", ColorRole::Reflectance, ids, cx)?;
            let loc = obj.loc.clone();
            cx.warnings.once("phong", || {
                format!("{loc}: phong is rendered as roughplastic (Beckmann α = √(2/(exponent+2)), int_ior 1.5); its specular_reflectance is not used")
            });
            simple(MaterialKind::RoughPlastic {
                int_ior: 1.5,
                ext_ior: 1.0,
                diffuse_reflectance,
                specular_reflectance: one(),
                nonlinear: false,
                distribution: DistributionDesc::Beckmann,
                alpha: (2.0 / (exponent.max(0.0) + 2.0)).sqrt() as f32,
                sample_visible: true,
            })
        }
        "twosided" => {
            let inner = p.objects(Category::Bsdf)?;
            let Some(first) = inner.first() else {
                return Err(SceneError::at(&obj.loc, "twosided needs a nested <bsdf> (or a <ref> to one)"));
            };
            if let Some(second) = inner.get(1) {
                cx.unsupported(
                    second.loc,
                    "twosided-two-bsdfs",
                    || "a twosided BSDF with different front and back BSDFs is not supported".into(),
                    "the front BSDF is used on both sides",
                )?;
            }
            let mut desc = nested(first.obj, ids, cx, depth)?;
            if transmits(&desc.kind) {
                cx.unsupported(
                    first.loc,
                    "twosided-transmission",
                    || "twosided cannot hold a transmissive BSDF (Mitsuba 3 refuses it too)".into(),
                    "the nested BSDF is used as it is",
                )?;
            } else {
                desc.two_sided = true;
            }
            desc.name = obj.id.clone().or(desc.name);
            desc.loc = obj.loc.clone();
            desc
        }
        "mask" => {
            let opacity =
                scalar_param(&mut p, "opacity", ids, cx)?.unwrap_or(TextureDesc::Constant(Vec3::splat(0.5)));
            let inner = only_bsdf(&mut p, obj)?;
            let mut desc = nested(inner, ids, cx, depth)?;
            desc.opacity = match opacity.constant() {
                Some(c) if c.min_element() >= 1.0 => desc.opacity,
                _ => Some(opacity),
            };
            desc.name = obj.id.clone().or(desc.name);
            desc.loc = obj.loc.clone();
            desc
        }
        "bumpmap" | "normalmap" => {
            for t in p.objects(Category::Texture)? {
                // Parsed for errors, then unused.
                build_texture(t.obj, ids, cx, 0)?;
            }
            p.ignore(&["scale", "filename", "flip_invert"]);
            let inner = only_bsdf(&mut p, obj)?;
            let loc = obj.loc.clone();
            let plugin = obj.plugin.clone();
            cx.warnings.once("bumpmap", || {
                format!("{loc}: {plugin} is rendered as its nested BSDF (the surface's bumps are ignored)")
            });
            let mut desc = nested(inner, ids, cx, depth)?;
            desc.name = obj.id.clone().or(desc.name);
            desc.loc = obj.loc.clone();
            desc
        }
        other => {
            cx.unsupported(
                &obj.loc,
                &format!("bsdf:{other}"),
                || format!("unsupported BSDF {}", obj.describe()),
                "it is rendered as diffuse 0.5 grey",
            )?;
            p.take_all_props();
            let _ = p.objects(Category::Bsdf)?;
            let _ = p.objects(Category::Texture)?;
            simple(grey())
        }
    };
    p.finish(cx)?;
    Ok(desc)
}

fn transmits(kind: &MaterialKind) -> bool {
    matches!(
        kind,
        MaterialKind::Dielectric { .. }
            | MaterialKind::ThinDielectric { .. }
            | MaterialKind::RoughDielectric { .. }
    )
}
