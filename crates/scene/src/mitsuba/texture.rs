//! Texture plugins to [`TextureDesc`]: a BSDF parameter given as a nested
//! `<texture name="reflectance" type="...">` or as `<ref name="reflectance" id="..."/>`.
//!
//! | plugin | parameter | default | meaning |
//! |---|---|---|---|
//! | `bitmap` | `filename` | — | PNG, JPEG or EXR, relative to the scene file (then the main scene's folder) |
//! | | `raw` | false | 8-bit PNG/JPEG are sRGB-decoded unless `raw`; EXR is always linear |
//! | | `filter_type` | `bilinear` | `bilinear` or `nearest`; 0.x `trilinear`/`ewa` become `bilinear` (one warning) |
//! | | `wrap_mode` | `repeat` | only `repeat` is supported |
//! | | `to_uv` | identity | 2-D affine map of (u, v) (3.x) |
//! | | `uscale`, `vscale`, `uoffset`, `voffset` | 1, 1, 0, 0 | 0.x: uv · scale + offset |
//! | | `gamma` | −1 | 0.x: −1 sRGB, 1 linear (= `raw`) |
//! | `checkerboard` | `color0`, `color1` | 0.4, 0.2 | the two colours (constants) |
//! | | `to_uv` / `uscale`... | identity | as for `bitmap` |
//! | `scale` | `scale` | 1 | factor on one nested texture (0.x) |
//!
//! Textures are descriptions here; `instantiate` loads each distinct image file once.
//!
//! ```xml
//! <texture name="reflectance" type="bitmap">
//!     <string name="filename" value="textures/wood.jpg"/>
//!     <transform name="to_uv"><scale x="4" y="4"/></transform>
//! </texture>
//! ```

use std::path::Path;

use glam::{Affine2, DVec3, Mat2, Vec2, Vec3};

use crate::description::{BitmapFilter, SceneError, TextureDesc};
use crate::mitsuba::build::Ctx;
use crate::mitsuba::params::{ColorValue, Params};
use crate::mitsuba::tree::{Category, Ids, Object};
use crate::spectrum::ColorRole;

/// Textures nested deeper than this are refused (a reference cycle).
const MAX_DEPTH: usize = 16;

/// A colour parameter that may be a texture: `Ok(None)` when absent.
pub(crate) fn texture_param(
    p: &mut Params,
    name: &str,
    role: ColorRole,
    ids: &Ids,
    cx: &mut Ctx,
) -> Result<Option<TextureDesc>, SceneError> {
    if let Some(c) = p.named_object(name)? {
        if c.obj.category == Category::Texture && c.obj.plugin != "blackbody" {
            return build_texture(c.obj, ids, cx, 0).map(Some);
        }
    }
    match p.color(name, role, cx)? {
        None => Ok(None),
        Some(ColorValue::Rgb(c)) => Ok(Some(TextureDesc::Constant(c.as_vec3()))),
        Some(ColorValue::Unsupported { what, loc }) => {
            cx.unsupported(
                &loc,
                "texture-value",
                || format!("{what} are not supported"),
                "0.5 grey is used",
            )?;
            Ok(Some(TextureDesc::Constant(Vec3::splat(0.5))))
        }
    }
}

/// A scalar parameter (roughness, opacity) that may be a texture: a `<float>` or a texture.
pub(crate) fn scalar_param(
    p: &mut Params,
    name: &str,
    ids: &Ids,
    cx: &mut Ctx,
) -> Result<Option<TextureDesc>, SceneError> {
    if let Some(v) = p.float(name)? {
        return Ok(Some(TextureDesc::Constant(Vec3::splat(v as f32))));
    }
    texture_param(p, name, ColorRole::Reflectance, ids, cx)
}

/// The (u, v) map: `to_uv` (3.x) or `uscale`/`vscale`/`uoffset`/`voffset` (0.x).
fn uv_transform(p: &mut Params, obj: &Object) -> Result<Affine2, SceneError> {
    let mut out = Affine2::IDENTITY;
    if let Some(m) = p.transform("to_uv")? {
        // Mitsuba drops the z row and column of the 4×4 (`Transform4f::extract`).
        out = Affine2::from_mat2_translation(
            Mat2::from_cols(
                Vec2::new(m.x_axis.x as f32, m.x_axis.y as f32),
                Vec2::new(m.y_axis.x as f32, m.y_axis.y as f32),
            ),
            Vec2::new(m.w_axis.x as f32, m.w_axis.y as f32),
        );
    }
    if obj.legacy {
        let us = p.float("uscale")?.unwrap_or(1.0) as f32;
        let vs = p.float("vscale")?.unwrap_or(1.0) as f32;
        let uo = p.float("uoffset")?.unwrap_or(0.0) as f32;
        let vo = p.float("voffset")?.unwrap_or(0.0) as f32;
        let legacy =
            Affine2::from_mat2_translation(Mat2::from_diagonal(Vec2::new(us, vs)), Vec2::new(uo, vo));
        out = legacy * out;
    }
    Ok(out)
}

fn constant_color(p: &mut Params, name: &str, default: f64, cx: &mut Ctx) -> Result<Vec3, SceneError> {
    Ok(match p.color(name, ColorRole::Reflectance, cx)? {
        None => Vec3::splat(default as f32),
        Some(ColorValue::Rgb(c)) => c.as_vec3(),
        Some(ColorValue::Unsupported { what, loc }) => {
            cx.unsupported(
                &loc,
                "checkerboard-color",
                || format!("{what} are not supported"),
                "its default is used",
            )?;
            DVec3::splat(default).as_vec3()
        }
    })
}

/// A `<texture>` object to its description.
pub(crate) fn build_texture(
    obj: &Object,
    ids: &Ids,
    cx: &mut Ctx,
    depth: usize,
) -> Result<TextureDesc, SceneError> {
    if depth > MAX_DEPTH {
        return Err(SceneError::at(&obj.loc, "textures nested too deep (a <ref> cycle?)"));
    }
    let mut p = Params::new(obj, ids);
    let desc = match obj.plugin.as_str() {
        "bitmap" => {
            let file =
                p.string("filename")?.ok_or_else(|| SceneError::at(&obj.loc, "bitmap needs a 'filename'"))?;
            let mut raw = p.boolean("raw")?.unwrap_or(false);
            if obj.legacy {
                if let Some(g) = p.float("gamma")? {
                    if g == 1.0 {
                        raw = true;
                    } else if g != -1.0 {
                        cx.unsupported(
                            &p.loc_of("gamma"),
                            "bitmap-gamma",
                            || format!("bitmap gamma {g} is not supported (only -1 = sRGB and 1 = linear)"),
                            "sRGB decoding is used",
                        )?;
                    }
                }
            }
            let filter = match p.string("filter_type")?.as_deref() {
                None | Some("bilinear") => BitmapFilter::Bilinear,
                Some("nearest") => BitmapFilter::Nearest,
                Some(f @ ("trilinear" | "ewa")) => {
                    let loc = p.loc_of("filter_type");
                    cx.warnings.once("bitmap-filter", || {
                        format!("{loc}: bitmap filter_type '{f}' is rendered as 'bilinear' (no mip-mapping, as in Mitsuba 3)")
                    });
                    BitmapFilter::Bilinear
                }
                Some(other) => {
                    return Err(SceneError::at(
                        &p.loc_of("filter_type"),
                        format!("unknown bitmap filter_type '{other}' (expected bilinear or nearest)"),
                    ))
                }
            };
            for key in ["wrap_mode", "wrap_mode_u", "wrap_mode_v"] {
                if let Some(w) = p.string(key)? {
                    if w != "repeat" {
                        cx.unsupported(
                            &p.loc_of(key),
                            "bitmap-wrap",
                            || format!("bitmap {key} '{w}' is not supported (only repeat)"),
                            "repeat is used",
                        )?;
                    }
                }
            }
            let to_uv = uv_transform(&mut p, obj)?;
            p.ignore(&["format", "max_anisotropy", "cache", "accurate"]);
            let here = obj.loc.file.parent().unwrap_or(Path::new(""));
            let main_dir = cx.main_dir.clone();
            let path = match crate::source::resolve(cx.files, &file, &[here, &main_dir]) {
                Ok(path) => path,
                Err(tried) => {
                    let tried: Vec<String> = tried.iter().map(|t| t.display().to_string()).collect();
                    let message =
                        format!("texture file '{file}' not found (looked for {})", tried.join(", "));
                    if !cx.options.skip_missing {
                        return Err(SceneError::at(&p.loc_of("filename"), message));
                    }
                    let loc = p.loc_of("filename");
                    cx.warnings.push(format!("{loc}: {message}; a 0.5 grey is used instead"));
                    p.finish(cx)?;
                    return Ok(TextureDesc::Constant(Vec3::splat(0.5)));
                }
            };
            TextureDesc::Bitmap { path, to_uv, raw, filter, loc: obj.loc.clone() }
        }
        "checkerboard" => {
            let color0 = constant_color(&mut p, "color0", 0.4, cx)?;
            let color1 = constant_color(&mut p, "color1", 0.2, cx)?;
            let to_uv = uv_transform(&mut p, obj)?;
            TextureDesc::Checkerboard { color0, color1, to_uv }
        }
        "scale" => {
            let scale = p.float("scale")?.unwrap_or(1.0) as f32;
            let inner = p.objects(Category::Texture)?;
            let [only] = inner.as_slice() else {
                return Err(SceneError::at(&obj.loc, "a scale texture needs exactly one nested <texture>"));
            };
            TextureDesc::Scale { scale, inner: Box::new(build_texture(only.obj, ids, cx, depth + 1)?) }
        }
        other => {
            cx.unsupported(
                &obj.loc,
                &format!("texture:{other}"),
                || {
                    format!(
                        "unsupported texture {} (Parallax supports bitmap, checkerboard, scale)",
                        obj.describe()
                    )
                },
                "0.5 grey is used",
            )?;
            p.take_all_props();
            TextureDesc::Constant(Vec3::splat(0.5))
        }
    };
    p.finish(cx)?;
    Ok(desc)
}
