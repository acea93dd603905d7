//! Sensor, film, reconstruction filter and sampler plugins.
//!
//! | plugin | parameter | default | meaning |
//! |---|---|---|---|
//! | sensor `perspective` | `fov` | — | field of view in degrees along `fov_axis` |
//! | | `fov_axis` | `x` | `x`, `y`, `diagonal`, `smaller` or `larger` |
//! | | `focal_length` | `50mm` | used when `fov` is absent: fov of a 36×24 mm film's diagonal |
//! | | `near_clip`, `far_clip` | 0.01, 10000 | clip distances (0 < near < far) |
//! | | `to_world` | identity | camera to world (no scale allowed, a mirror is) |
//! | | `focus_distance`, `shutter_open`, `shutter_close` | | accepted, ignored (pinhole, no motion) |
//! | film `hdrfilm` | `width`, `height` | 768, 576 | pixels (1 to 32768 per side, at most 2²⁸ in all) |
//! | | `pixel_format`, `component_format`, `file_format`, `banner`, `attach_log`, `high_quality_edges`, `sample_border` | | accepted, ignored (output details) |
//! | rfilter `box` | `radius` | 0.5 | only 0.5 (one pixel) |
//! | sampler `independent` | `sample_count` | (Parallax's) | samples per pixel |
//! | | `seed` | (Parallax's) | |
//!
//! `tent` and `gaussian` are supported; other reconstruction filters (`mitchell`, ...) become [`FilterDesc::FallbackToBox`]
//! with a warning. Other samplers (`stratified`, `ldsampler`, `sobol`, ...) are treated as
//! `independent` with their `sample_count`/`seed`, with a warning. With `allow_unsupported`,
//! `thinlens` is used as a pinhole; an `ldrfilm` sets the display mapping of 8-bit outputs
//! (`exposure`, `gamma`), and other
//! sensors are skipped (no camera: the builder frames the scene).
//!
//! ```xml
//! <sensor type="perspective">
//!     <float name="fov" value="39.3"/>
//!     <string name="fov_axis" value="smaller"/>
//!     <transform name="to_world"><lookat origin="0, 1, 5" target="0, 1, 0" up="0, 1, 0"/></transform>
//!     <sampler type="independent"><integer name="sample_count" value="64"/></sampler>
//!     <film type="hdrfilm"><integer name="width" value="256"/><integer name="height" value="256"/></film>
//! </sensor>
//! ```

use glam::{DMat3, DMat4};

use crate::description::{CameraDesc, FilmDesc, FilterDesc, FovAxis, SamplerDesc, SceneError, ToneMapDesc};
use crate::mitsuba::build::Ctx;
use crate::mitsuba::params::{ChildObj, Params};
use crate::mitsuba::tree::{Category, Ids, Object};

const MAX_SIDE: i64 = 32768;
const MAX_PIXELS: i64 = 1 << 28;

const SAMPLERS: [&str; 8] = [
    "stratified",
    "multijitter",
    "orthogonal",
    "ldsampler",
    "halton",
    "sobol",
    "hammersley",
    "low_discrepancy",
];
const FILTERS: [&str; 6] = ["gaussian", "tent", "mitchell", "catmullrom", "lanczos", "lanczos_sinc"];

fn only_one<'a>(
    list: Vec<ChildObj<'a>>,
    what: &str,
    parent: &Object,
) -> Result<Option<ChildObj<'a>>, SceneError> {
    if list.len() > 1 {
        return Err(SceneError::at(list[1].loc, format!("{} can have only one {what}", parent.describe())));
    }
    Ok(list.into_iter().next())
}

/// The camera, or `None` when an unsupported sensor was skipped.
pub(crate) fn build_sensor(obj: &Object, ids: &Ids, cx: &mut Ctx) -> Result<Option<CameraDesc>, SceneError> {
    match obj.plugin.as_str() {
        "perspective" => {}
        "thinlens" => cx.unsupported(
            &obj.loc,
            "sensor:thinlens",
            || "the thinlens sensor (depth of field) is not supported".into(),
            "it is rendered as a pinhole perspective camera",
        )?,
        other => {
            cx.unsupported(
                &obj.loc,
                &format!("sensor:{other}"),
                || format!("unsupported sensor {} (Parallax supports perspective)", obj.describe()),
                "the sensor is skipped and the builder frames the scene",
            )?;
            return Ok(None);
        }
    }
    let mut p = Params::new(obj, ids);
    let fov = p.float("fov")?;
    let focal = focal_length(&mut p)?;
    let (fov_degrees, fov_axis) = match (fov, focal) {
        (Some(_), Some(_)) => {
            return Err(SceneError::at(
                &p.loc_of("focal_length"),
                "give either 'fov' or 'focal_length', not both",
            ))
        }
        (Some(f), None) => (f, parse_fov_axis(&mut p)?),
        (None, f) => {
            let f = f.unwrap_or(50.0);
            (2.0 * (36.0f64.hypot(24.0) / (2.0 * f)).atan().to_degrees(), FovAxis::Diagonal)
        }
    };
    if !(fov_degrees > 0.0 && fov_degrees < 180.0) {
        return Err(SceneError::at(
            &p.loc_of("fov"),
            format!("fov must be between 0 and 180 degrees, got {fov_degrees}"),
        ));
    }
    let near_clip = p.float("near_clip")?.unwrap_or(1e-2);
    let far_clip = p.float("far_clip")?.unwrap_or(1e4);
    if near_clip <= 0.0 {
        return Err(SceneError::at(&p.loc_of("near_clip"), "near_clip must be greater than zero"));
    }
    if far_clip <= near_clip {
        return Err(SceneError::at(&p.loc_of("far_clip"), "far_clip must be greater than near_clip"));
    }
    let to_world = p.transform("to_world")?.unwrap_or(DMat4::IDENTITY);
    check_rigid(&to_world).map_err(|m| SceneError::at(&p.loc_of("to_world"), m))?;
    p.ignore(&["focus_distance", "shutter_open", "shutter_close", "shutter_open_time"]);
    if obj.plugin == "thinlens" {
        p.ignore(&["aperture_radius"]);
    }
    let film = match only_one(p.objects(Category::Film)?, "<film>", obj)? {
        Some(f) => build_film(f.obj, ids, cx)?,
        None => FilmDesc {
            width: 768,
            height: 576,
            filter: FilterDesc::Box,
            crop: None,
            tonemap: None,
            loc: obj.loc.clone(),
        },
    };
    let sampler = match only_one(p.objects(Category::Sampler)?, "<sampler>", obj)? {
        Some(s) => build_sampler(s.obj, ids, cx)?,
        None => SamplerDesc::default(),
    };
    p.finish(cx)?;
    Ok(Some(CameraDesc {
        to_world: to_world.as_mat4(),
        fov_degrees: fov_degrees as f32,
        fov_axis,
        near_clip: near_clip as f32,
        far_clip: far_clip as f32,
        film,
        sampler,
        loc: obj.loc.clone(),
    }))
}

/// `focal_length` in mm, as `<string value="35mm">` or a number.
fn focal_length(p: &mut Params) -> Result<Option<f64>, SceneError> {
    let text = match p.string("focal_length") {
        Ok(Some(s)) => s,
        Ok(None) => return Ok(None),
        Err(_) => return p.float("focal_length"),
    };
    let loc = p.loc_of("focal_length");
    let t = text.trim();
    let f = crate::mitsuba::tree::parse_f64(t.strip_suffix("mm").unwrap_or(t), &loc)?;
    if f <= 0.0 {
        return Err(SceneError::at(&loc, "focal_length must be positive"));
    }
    Ok(Some(f))
}

fn parse_fov_axis(p: &mut Params) -> Result<FovAxis, SceneError> {
    let Some(s) = p.string("fov_axis")? else {
        return Ok(FovAxis::X);
    };
    Ok(match s.trim().to_ascii_lowercase().as_str() {
        "x" => FovAxis::X,
        "y" => FovAxis::Y,
        "diagonal" => FovAxis::Diagonal,
        "smaller" => FovAxis::Smaller,
        "larger" => FovAxis::Larger,
        _ => {
            return Err(SceneError::at(
                &p.loc_of("fov_axis"),
                format!("fov_axis '{s}' is not one of x, y, diagonal, smaller, larger"),
            ))
        }
    })
}

/// Mitsuba refuses camera transforms that scale (a mirror is fine).
fn check_rigid(m: &DMat4) -> Result<(), String> {
    let l = DMat3::from_mat4(*m);
    let norms = [l.x_axis.length(), l.y_axis.length(), l.z_axis.length()];
    if norms.iter().any(|n| (n - 1.0).abs() > 1e-3) {
        return Err(format!(
            "scale factors in the camera's to_world are not allowed (column lengths {:.4}, {:.4}, {:.4})",
            norms[0], norms[1], norms[2]
        ));
    }
    Ok(())
}

fn build_film(obj: &Object, ids: &Ids, cx: &mut Ctx) -> Result<FilmDesc, SceneError> {
    match obj.plugin.as_str() {
        "hdrfilm" | "ldrfilm" => {}
        other => cx.unsupported(
            &obj.loc,
            &format!("film:{other}"),
            || format!("unsupported film {} (Parallax supports hdrfilm)", obj.describe()),
            "it is treated as an hdrfilm",
        )?,
    }
    let mut p = Params::new(obj, ids);
    let width = size(&mut p, "width", 768)?;
    let height = size(&mut p, "height", 576)?;
    if width * height > MAX_PIXELS {
        return Err(SceneError::at(&obj.loc, format!("{width}x{height} is more than 2^28 pixels")));
    }
    p.ignore(&[
        "pixel_format",
        "component_format",
        "file_format",
        "banner",
        "attach_log",
        "high_quality_edges",
        "sample_border",
    ]);
    let tonemap = if obj.plugin == "ldrfilm" { Some(ldr_tonemap(&mut p, cx)?) } else { None };
    let filter = match only_one(p.objects(Category::Rfilter)?, "<rfilter>", obj)? {
        Some(f) => build_filter(f.obj, ids, cx)?,
        None => FilterDesc::Box,
    };
    if obj.plugin != "hdrfilm" && obj.plugin != "ldrfilm" {
        let all: Vec<String> = obj.props.iter().map(|x| x.name.clone()).collect();
        let all: Vec<&str> = all.iter().map(String::as_str).collect();
        p.ignore(&all);
    }
    let crop = crop_window(&mut p, width, height)?;
    p.finish(cx)?;
    Ok(FilmDesc { width: width as u32, height: height as u32, filter, crop, tonemap, loc: obj.loc.clone() })
}

/// An `ldrfilm`'s display mapping: `exposure` (stops, default 0) and `gamma` (-1, the
/// default, means the sRGB curve). Reinhard tone mapping is not supported: gamma is used.
fn ldr_tonemap(p: &mut Params, cx: &mut Ctx) -> Result<ToneMapDesc, SceneError> {
    let exposure = p.float("exposure")?.unwrap_or(0.0);
    let gamma = p.float("gamma")?.unwrap_or(-1.0);
    if !exposure.is_finite() || !(gamma == -1.0 || gamma > 0.0) {
        return Err(SceneError::at(
            &p.loc_of("gamma"),
            "ldrfilm: exposure must be finite and gamma -1 (sRGB) or positive",
        ));
    }
    if let Some(m) = p.string("tonemap_method")? {
        if m != "gamma" {
            let loc = p.loc_of("tonemap_method");
            cx.unsupported(
                &loc,
                "ldrfilm:reinhard",
                || format!("ldrfilm tonemap_method '{m}' is not supported"),
                "the gamma curve is used",
            )?;
        }
    }
    p.ignore(&["key", "burn", "dithering"]);
    Ok(ToneMapDesc { exposure: exposure as f32, gamma: (gamma > 0.0).then_some(gamma as f32) })
}

/// `crop_offset_x/y`, `crop_width/height` (Mitsuba 3; 0.x names map to these), checked to
/// lie inside the image.
fn crop_window(p: &mut Params, width: i64, height: i64) -> Result<Option<[u32; 4]>, SceneError> {
    let x = p.integer("crop_offset_x")?;
    let y = p.integer("crop_offset_y")?;
    let w = p.integer("crop_width")?;
    let h = p.integer("crop_height")?;
    if x.is_none() && y.is_none() && w.is_none() && h.is_none() {
        return Ok(None);
    }
    let (x, y) = (x.unwrap_or(0), y.unwrap_or(0));
    let (w, h) = (w.unwrap_or(width - x), h.unwrap_or(height - y));
    if x < 0 || y < 0 || w < 1 || h < 1 || x + w > width || y + h > height {
        return Err(SceneError::at(
            &p.loc_of("crop_width"),
            format!("crop window {w}x{h} at ({x}, {y}) must lie inside the {width}x{height} image"),
        ));
    }
    Ok(Some([x as u32, y as u32, w as u32, h as u32]))
}

fn size(p: &mut Params, name: &str, default: i64) -> Result<i64, SceneError> {
    let v = p.integer(name)?.unwrap_or(default);
    if !(1..=MAX_SIDE).contains(&v) {
        return Err(SceneError::at(
            &p.loc_of(name),
            format!("film {name} must be between 1 and {MAX_SIDE}, got {v}"),
        ));
    }
    Ok(v)
}

fn build_filter(obj: &Object, ids: &Ids, cx: &mut Ctx) -> Result<FilterDesc, SceneError> {
    let mut p = Params::new(obj, ids);
    let filter = match obj.plugin.as_str() {
        "box" => {
            let r = p.float("radius")?.unwrap_or(0.5);
            if (r - 0.5).abs() > 1e-9 {
                cx.warnings.once("rfilter:box-radius", || {
                    format!("{}: box filter radius {r} is not supported; a one-pixel box (radius 0.5) is used", p.loc_of("radius"))
                });
                FilterDesc::FallbackToBox
            } else {
                FilterDesc::Box
            }
        }
        "tent" => {
            let r = p.float("radius")?.unwrap_or(1.0);
            if !(r > 0.0 && r <= 16.0) {
                return Err(SceneError::at(&p.loc_of("radius"), "tent radius must be in (0, 16] pixels"));
            }
            FilterDesc::Tent { radius: r as f32 }
        }
        "gaussian" => {
            let s = p.float("stddev")?.unwrap_or(0.5);
            if !(s > 0.0 && s <= 4.0) {
                return Err(SceneError::at(&p.loc_of("stddev"), "gaussian stddev must be in (0, 4] pixels"));
            }
            FilterDesc::Gaussian { stddev: s as f32 }
        }
        name if FILTERS.contains(&name) => {
            cx.warnings.once(&format!("rfilter:{name}"), || {
                format!("{}: reconstruction filter '{name}' is not supported yet; a one-pixel box filter is used", obj.loc)
            });
            p.ignore(&["radius", "stddev", "b", "c", "lobes"]);
            FilterDesc::FallbackToBox
        }
        other => {
            return Err(SceneError::at(
                &obj.loc,
                format!("unknown reconstruction filter '{other}' (expected box, gaussian, tent, mitchell, catmullrom or lanczos)"),
            ))
        }
    };
    p.finish(cx)?;
    Ok(filter)
}

fn build_sampler(obj: &Object, ids: &Ids, cx: &mut Ctx) -> Result<SamplerDesc, SceneError> {
    let mut p = Params::new(obj, ids);
    match obj.plugin.as_str() {
        "independent" => {}
        name if SAMPLERS.contains(&name) => {
            cx.warnings.once(&format!("sampler:{name}"), || {
                format!("{}: sampler '{name}' is treated as 'independent' (same sample count and seed)", obj.loc)
            });
            p.ignore(&["jitter", "dimension", "scramble", "strength", "pixel_samples"]);
        }
        other => cx.unsupported(
            &obj.loc,
            &format!("sampler:{other}"),
            || format!("unknown sampler '{other}' (expected independent, stratified, multijitter, ldsampler, ...)"),
            "it is treated as independent",
        )?,
    }
    let sample_count = match p.integer("sample_count")? {
        None => None,
        Some(n) if (1..=u32::MAX as i64).contains(&n) => Some(n as u32),
        Some(n) => {
            return Err(SceneError::at(
                &p.loc_of("sample_count"),
                format!("sample_count must be positive, got {n}"),
            ))
        }
    };
    let seed = match p.integer("seed")? {
        None => None,
        Some(s) if s >= 0 => Some(s as u64),
        Some(s) => {
            return Err(SceneError::at(&p.loc_of("seed"), format!("seed must not be negative, got {s}")))
        }
    };
    if !SAMPLERS.contains(&obj.plugin.as_str()) && obj.plugin != "independent" {
        let all: Vec<String> = obj.props.iter().map(|x| x.name.clone()).collect();
        let all: Vec<&str> = all.iter().map(String::as_str).collect();
        p.ignore(&all);
    }
    p.finish(cx)?;
    Ok(SamplerDesc { sample_count, seed })
}
