//! BSDF plugins to materials.
//!
//! | plugin | parameter | default | meaning |
//! |---|---|---|---|
//! | `diffuse` | `reflectance` | 0.5 | albedo: `<rgb>`, `<spectrum>` or `<float>` (0.x: also `diffuseReflectance`) |
//! | `twosided` | one nested `<bsdf>` | — | the nested material, scattering on both sides |
//!
//! A `<bsdf>` referenced by several shapes is one [`MaterialDesc`] (shared by index). Plain
//! `diffuse` is one-sided, as in Mitsuba: black seen from the back.
//!
//! Fallbacks with `allow_unsupported` (one warning per kind): any other BSDF plugin becomes
//! diffuse 0.5 grey (two-sided when wrapped in `twosided`); a textured reflectance becomes
//! 0.5 grey; a `twosided` with different front and back BSDFs uses the front one.
//!
//! ```xml
//! <bsdf type="twosided" id="wall">
//!     <bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.8, 0.8"/></bsdf>
//! </bsdf>
//! ```

use glam::DVec3;

use crate::description::{MaterialDesc, MaterialKind, SceneError};
use crate::mitsuba::build::Ctx;
use crate::mitsuba::params::{ColorValue, Params};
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

fn grey(obj: &Object, two_sided: bool) -> MaterialDesc {
    MaterialDesc {
        name: obj.id.clone(),
        kind: MaterialKind::Diffuse { reflectance: DVec3::splat(0.5).as_vec3() },
        two_sided,
        loc: obj.loc.clone(),
    }
}

fn build_material(obj: &Object, ids: &Ids, cx: &mut Ctx, depth: usize) -> Result<MaterialDesc, SceneError> {
    if depth > MAX_NESTING {
        return Err(SceneError::at(&obj.loc, "BSDFs nested too deep (a <ref> cycle?)"));
    }
    match obj.plugin.as_str() {
        "diffuse" => {
            let mut p = Params::new(obj, ids);
            let mut value = p.color("reflectance", ColorRole::Reflectance, cx)?;
            if value.is_none() && obj.legacy {
                value = p.color("diffuse_reflectance", ColorRole::Reflectance, cx)?;
            }
            let reflectance = match value {
                None => DVec3::splat(0.5),
                Some(ColorValue::Rgb(c)) => c,
                Some(ColorValue::Unsupported { what, loc }) => {
                    cx.unsupported(
                        &loc,
                        "reflectance-texture",
                        || format!("{what} are not supported as a diffuse reflectance"),
                        "a uniform 0.5 grey reflectance is used",
                    )?;
                    DVec3::splat(0.5)
                }
            };
            p.finish(cx)?;
            Ok(MaterialDesc {
                name: obj.id.clone(),
                kind: MaterialKind::Diffuse { reflectance: reflectance.as_vec3() },
                two_sided: false,
                loc: obj.loc.clone(),
            })
        }
        "twosided" => {
            let mut p = Params::new(obj, ids);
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
            let mut desc = match cx.material_of.get(&first.obj.index) {
                Some(&m) => cx.materials[m].clone(),
                None => build_material(first.obj, ids, cx, depth + 1)?,
            };
            p.finish(cx)?;
            desc.two_sided = true;
            desc.name = obj.id.clone().or(desc.name);
            desc.loc = obj.loc.clone();
            Ok(desc)
        }
        other => {
            cx.unsupported(
                &obj.loc,
                &format!("bsdf:{other}"),
                || format!("unsupported BSDF {} (Parallax supports diffuse and twosided)", obj.describe()),
                "it is rendered as diffuse 0.5 grey",
            )?;
            Ok(grey(obj, false))
        }
    }
}
