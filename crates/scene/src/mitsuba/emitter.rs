//! Emitter plugins that are not shapes: `point`, `spot`, `directional`, `constant`,
//! `envmap`, `sunsky` (its parameters: `sunsky.rs`). (Area emitters live inside shapes, `shape.rs`.) Defaults are Mitsuba 3's.
//!
//! | plugin | parameter | default | meaning |
//! |---|---|---|---|
//! | `point` | `intensity` | 1 | W sr⁻¹ |
//! | | `position` or `to_world` | origin | |
//! | `spot` | `intensity` | 1 | W sr⁻¹ on the axis |
//! | | `cutoff_angle` | 20 | cone half-angle, degrees |
//! | | `beam_width` | ¾ of `cutoff_angle` | full-intensity half-angle, degrees |
//! | | `to_world` | identity | shines along local +z |
//! | `directional` | `irradiance` | 1 | W m⁻² |
//! | | `direction` or `to_world` | +z | direction of travel |
//! | `constant` | `radiance` | 1 | W m⁻² sr⁻¹ |
//! | `envmap` | `filename` | — | latitude–longitude image (EXR or PFM) |
//! | | `scale` | 1 | radiance multiplier |
//! | | `to_world` | identity | a rotation |
//!
//! `sampling_weight` is accepted and ignored (Parallax picks lights by power).
//!
//! ```xml
//! <emitter type="envmap">
//!     <string name="filename" value="envmap.exr"/>
//!     <transform name="to_world"><rotate y="1" angle="90"/></transform>
//! </emitter>
//! ```

use std::path::Path;

use glam::{DMat4, DVec3, Vec3};

use crate::description::{EmitterDesc, EmitterKind, SceneError};
use crate::mitsuba::build::Ctx;
use crate::mitsuba::params::{ColorValue, Params};
use crate::mitsuba::tree::{Ids, Object};
use crate::source;
use crate::spectrum::ColorRole;

/// A colour parameter for emission, defaulting to 1; textures are unsupported here.
fn emission(p: &mut Params, name: &str, cx: &mut Ctx) -> Result<Option<Vec3>, SceneError> {
    match p.color(name, ColorRole::Emission, cx)? {
        None => Ok(Some(Vec3::ONE)),
        Some(ColorValue::Rgb(c)) => Ok(Some(c.as_vec3())),
        Some(ColorValue::Unsupported { what, loc }) => {
            cx.unsupported(
                &loc,
                "emitter-texture",
                || format!("{what} are not supported as '{name}'"),
                "the emitter is skipped",
            )?;
            Ok(None)
        }
    }
}

/// Whether a transform's linear part is not a rotation (envmap and sunsky frames must be).
pub(crate) fn has_scale_or_shear(m: &DMat4) -> bool {
    let cols = [m.x_axis.truncate(), m.y_axis.truncate(), m.z_axis.truncate()];
    cols.iter().any(|c| (c.length() - 1.0).abs() > 1e-4)
        || cols[0].dot(cols[1]).abs() > 1e-4
        || cols[0].dot(cols[2]).abs() > 1e-4
        || cols[1].dot(cols[2]).abs() > 1e-4
}

pub(crate) fn build_emitter(
    obj: &Object,
    ids: &Ids,
    cx: &mut Ctx,
) -> Result<Option<EmitterDesc>, SceneError> {
    let mut p = Params::new(obj, ids);
    p.ignore(&["sampling_weight"]);
    let kind = match obj.plugin.as_str() {
        "point" => {
            let to_world = p.transform("to_world")?;
            let position = match (p.point("position")?, to_world) {
                (Some(_), Some(_)) => {
                    return Err(SceneError::at(
                        &obj.loc,
                        "a point emitter takes 'position' or 'to_world', not both",
                    ));
                }
                (Some(pos), None) => pos,
                (None, Some(m)) => m.transform_point3(DVec3::ZERO),
                (None, None) => DVec3::ZERO,
            };
            let Some(intensity) = emission(&mut p, "intensity", cx)? else { return Ok(None) };
            EmitterKind::Point { position: position.as_vec3(), intensity }
        }
        "spot" => {
            let to_world = p.transform("to_world")?.unwrap_or(DMat4::IDENTITY);
            let Some(intensity) = emission(&mut p, "intensity", cx)? else { return Ok(None) };
            let cutoff = p.float("cutoff_angle")?.unwrap_or(20.0);
            let beam = p.float("beam_width")?.unwrap_or(cutoff * 0.75);
            let valid = cutoff > 0.0 && cutoff <= 180.0 && beam > 0.0 && beam <= cutoff;
            if !valid {
                return Err(SceneError::at(
                    &p.loc_of("cutoff_angle"),
                    format!("spot: need 0 < beam_width ({beam}) ≤ cutoff_angle ({cutoff}) ≤ 180 degrees"),
                ));
            }
            EmitterKind::Spot {
                to_world: to_world.as_mat4(),
                intensity,
                cutoff_degrees: cutoff as f32,
                beam_width_degrees: beam as f32,
            }
        }
        "directional" => {
            let to_world = p.transform("to_world")?;
            let direction = match (p.point("direction")?, to_world) {
                (Some(_), Some(_)) => {
                    return Err(SceneError::at(
                        &obj.loc,
                        "a directional emitter takes 'direction' or 'to_world', not both",
                    ));
                }
                (Some(d), None) => d,
                (None, Some(m)) => m.transform_vector3(DVec3::Z),
                (None, None) => DVec3::Z,
            };
            if !(direction.length() > 0.0 && direction.is_finite()) {
                return Err(SceneError::at(
                    &p.loc_of("direction"),
                    "the direction must be a non-zero vector",
                ));
            }
            let Some(irradiance) = emission(&mut p, "irradiance", cx)? else { return Ok(None) };
            EmitterKind::Directional { direction: direction.normalize().as_vec3(), irradiance }
        }
        "constant" => {
            let Some(radiance) = emission(&mut p, "radiance", cx)? else { return Ok(None) };
            EmitterKind::Constant { radiance }
        }
        "envmap" => {
            let filename = p.string("filename")?.ok_or_else(|| {
                SceneError::at(&obj.loc, "an envmap needs <string name=\"filename\" value=\"...\"/>")
            })?;
            let file_loc = p.loc_of("filename");
            let xml_dir = obj.loc.file.parent().map(Path::to_path_buf).unwrap_or_default();
            let main_dir = cx.main_dir.clone();
            let path = match source::resolve(cx.files, &filename, &[&xml_dir, &main_dir]) {
                Ok(path) => path,
                Err(tried) => {
                    if cx.options.skip_missing {
                        cx.missing.push(format!("{filename} (at {file_loc})"));
                        p.finish(cx)?;
                        return Ok(None);
                    }
                    let tried: Vec<String> = tried.iter().map(|p| p.display().to_string()).collect();
                    return Err(SceneError::at(
                        &file_loc,
                        format!("environment map '{filename}' not found (looked for {})", tried.join(", ")),
                    ));
                }
            };
            let scale = p.float("scale")?.unwrap_or(1.0);
            if !(scale.is_finite() && scale >= 0.0) {
                return Err(SceneError::at(
                    &p.loc_of("scale"),
                    "envmap 'scale' must be a non-negative number",
                ));
            }
            let to_world = p.transform("to_world")?.unwrap_or(DMat4::IDENTITY);
            if has_scale_or_shear(&to_world) {
                return Err(SceneError::at(&p.loc_of("to_world"), "an envmap's to_world must be a rotation"));
            }
            p.ignore(&["filter_type", "mis_compensation"]);
            EmitterKind::Envmap { path, scale: scale as f32, to_world: to_world.as_mat4() }
        }
        "sunsky" => match crate::mitsuba::sunsky::build_sunsky(obj, &mut p, cx)? {
            Some(kind) => kind,
            None => return Ok(None),
        },
        "area" => {
            // Referenced from shapes by id; handled there.
            return Ok(None);
        }
        other => {
            cx.unsupported(
                &obj.loc,
                &format!("emitter:{other}"),
                || format!("unsupported emitter {} (supported: area, point, spot, directional, constant, envmap, sunsky)", obj.describe()),
                "the emitter is skipped",
            )?;
            return Ok(None);
        }
    };
    p.finish(cx)?;
    Ok(Some(EmitterDesc { kind, loc: obj.loc.clone() }))
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use crate::description::{EmitterKind, LoadOptions};

    fn load(body: &str) -> Result<crate::SceneDescription, crate::SceneError> {
        let xml = format!("<scene version=\"3.0.0\">\n{body}\n</scene>\n");
        crate::load_mitsuba_str(&xml, Path::new("/virtual/scene.xml"), &LoadOptions::default())
    }

    #[test]
    fn point_spot_directional_and_constant() {
        let d = load(
            r#"<emitter type="point"><point name="position" x="1" y="2" z="3"/><rgb name="intensity" value="5"/></emitter>
               <emitter type="spot"><float name="cutoff_angle" value="30"/></emitter>
               <emitter type="directional"><vector name="direction" x="0" y="-2" z="0"/></emitter>
               <emitter type="constant"><rgb name="radiance" value="0.25"/></emitter>"#,
        )
        .unwrap();
        assert_eq!(d.emitters.len(), 4);
        match &d.emitters[0].kind {
            EmitterKind::Point { position, intensity } => {
                assert_eq!(*position, glam::Vec3::new(1.0, 2.0, 3.0));
                assert_eq!(*intensity, glam::Vec3::splat(5.0));
            }
            k => panic!("{k:?}"),
        }
        match &d.emitters[1].kind {
            EmitterKind::Spot { cutoff_degrees, beam_width_degrees, .. } => {
                assert_eq!(*cutoff_degrees, 30.0);
                assert_eq!(*beam_width_degrees, 22.5);
            }
            k => panic!("{k:?}"),
        }
        match &d.emitters[2].kind {
            EmitterKind::Directional { direction, .. } => assert_eq!(*direction, -glam::Vec3::Y),
            k => panic!("{k:?}"),
        }
    }

    #[test]
    fn area_emitters_may_have_a_textured_radiance() {
        let d = load(
            r#"<shape type="rectangle"><emitter type="area">
                 <texture name="radiance" type="checkerboard"><rgb name="color0" value="0"/><rgb name="color1" value="1"/></texture>
               </emitter></shape>
               <shape type="cube"><emitter type="area"><rgb name="radiance" value="3"/></emitter></shape>"#,
        )
        .unwrap();
        assert!(matches!(d.shapes[0].emission_texture, Some(crate::TextureDesc::Checkerboard { .. })));
        assert_eq!(d.shapes[0].emission, Some(glam::Vec3::ONE));
        assert!(d.shapes[1].emission_texture.is_none());
        assert_eq!(d.shapes[1].emission, Some(glam::Vec3::splat(3.0)));
    }

    #[test]
    fn bad_emitters_are_located_errors() {
        let e =
            load(r#"<emitter type="spot"><float name="cutoff_angle" value="-3"/></emitter>"#).unwrap_err();
        assert!(e.to_string().contains("scene.xml:2:"), "{e}");
        let e = load(r#"<emitter type="constant"><float name="radiance_typo" value="1"/></emitter>"#)
            .unwrap_err();
        assert!(e.to_string().contains("radiance_typo"), "{e}");
        let e = load(r#"<emitter type="envmap"><string name="filename" value="missing.exr"/></emitter>"#)
            .unwrap_err();
        assert!(e.to_string().contains("missing.exr"), "{e}");
        let e = load(r#"<emitter type="laser"/>"#).unwrap_err();
        assert!(e.to_string().contains("laser"), "{e}");
    }
}
