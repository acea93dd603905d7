//! `<transform>` elements to matrices, composed exactly as Mitsuba does: each child
//! operation is applied after the ones before it (`M = op · M`), in double precision.
//!
//! | child | attributes |
//! |---|---|
//! | `translate` | `x`, `y`, `z` (default 0), or `value="x y z"` |
//! | `rotate` | axis `x`, `y`, `z` (default 0) or `value="x y z"`; `angle` in degrees (right-handed) |
//! | `scale` | `x`, `y`, `z` (default 1), or `value="s"` (uniform) or `value="x y z"` |
//! | `matrix` | `value` = 16 numbers (4×4) or 9 (3×3), row-major |
//! | `lookat` (`lookAt` in 0.x) | `origin`, `target`, optional `up` ("x, y, z") |
//!
//! `lookat` builds Mitsuba's camera frame: columns `left = normalize(up × dir)`,
//! `up' = dir × left`, `dir = normalize(target − origin)`, and `origin`; without `up` (or
//! with a zero one) an arbitrary perpendicular is chosen as Mitsuba does.
//!
//! One deliberate difference: the `rotate` axis is normalised (as in Mitsuba 0.6). Mitsuba 3
//! plugs the axis into Rodrigues' formula as written, so a non-unit axis there gives a
//! matrix that also scales; for unit axes (what scenes use) the two agree.
//!
//! ```xml
//! <transform name="to_world">
//!     <scale value="2"/>
//!     <rotate y="1" angle="90"/>
//!     <translate x="1" y="0" z="0"/>
//! </transform>
//! ```

use glam::{DMat3, DMat4, DVec3, DVec4};

use crate::description::SceneError;
use crate::mitsuba::tree::{parse_f64, parse_list};
use crate::mitsuba::xml::Element;

/// The transform described by the children of a `<transform>` element.
pub(crate) fn parse_transform(el: &Element) -> Result<DMat4, SceneError> {
    let mut m = DMat4::IDENTITY;
    for op in &el.children {
        let t = parse_op(op)?;
        m = t * m;
        if !m.is_finite() {
            return Err(SceneError::at(&op.loc, "the transform is not finite after this operation"));
        }
    }
    Ok(m)
}

/// `x`/`y`/`z` attributes (each defaulting to `default`) or a `value` of 1 or 3 numbers.
fn xyz(el: &Element, default: f64) -> Result<DVec3, SceneError> {
    if let Some(v) = el.attr("value") {
        if let Some(a) = ["x", "y", "z"].iter().find_map(|k| el.attr(k)) {
            return Err(SceneError::at(
                &a.loc,
                format!("<{}> takes either 'value' or 'x'/'y'/'z', not both", el.tag),
            ));
        }
        let n = parse_list(&v.value, &v.loc)?;
        return match n.as_slice() {
            [s] => Ok(DVec3::splat(*s)),
            [x, y, z] => Ok(DVec3::new(*x, *y, *z)),
            _ => Err(SceneError::at(
                &v.loc,
                format!("<{}> value needs 1 or 3 numbers, found {}", el.tag, n.len()),
            )),
        };
    }
    let mut out = DVec3::splat(default);
    for (k, key) in ["x", "y", "z"].iter().enumerate() {
        if let Some(a) = el.attr(key) {
            out[k] = parse_f64(&a.value, &a.loc)?;
        }
    }
    Ok(out)
}

/// Three numbers "x, y, z" (commas and/or spaces).
fn vec3_attr(el: &Element, name: &str) -> Result<Option<DVec3>, SceneError> {
    let Some(a) = el.attr(name) else {
        return Ok(None);
    };
    let n = parse_list(&a.value, &a.loc)?;
    match n.as_slice() {
        [x, y, z] => Ok(Some(DVec3::new(*x, *y, *z))),
        _ => Err(SceneError::at(&a.loc, format!("'{name}' needs 3 numbers \"x, y, z\", found {}", n.len()))),
    }
}

/// Mitsuba's `coordinate_system`: a unit vector perpendicular to the unit vector `n`.
fn perpendicular(n: DVec3) -> DVec3 {
    let sign = 1.0f64.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    DVec3::new(n.x * n.x * a * sign + 1.0, sign * b, -sign * n.x)
}

/// Mitsuba's `Transform4f::look_at`.
pub(crate) fn look_at(origin: DVec3, target: DVec3, up: DVec3) -> DMat4 {
    let dir = (target - origin).normalize();
    let left = up.cross(dir).normalize();
    let new_up = dir.cross(left);
    DMat4::from_cols(left.extend(0.0), new_up.extend(0.0), dir.extend(0.0), origin.extend(1.0))
}

fn parse_op(el: &Element) -> Result<DMat4, SceneError> {
    if !el.children.is_empty() {
        return Err(SceneError::at(&el.children[0].loc, format!("<{}> cannot have child elements", el.tag)));
    }
    match el.tag.as_str() {
        "translate" => {
            el.check_attrs(&[], &["x", "y", "z", "value"])?;
            Ok(DMat4::from_translation(xyz(el, 0.0)?))
        }
        "scale" => {
            el.check_attrs(&[], &["x", "y", "z", "value"])?;
            Ok(DMat4::from_scale(xyz(el, 1.0)?))
        }
        "rotate" => {
            el.check_attrs(&["angle"], &["x", "y", "z", "value"])?;
            let axis = xyz(el, 0.0)?;
            if axis == DVec3::ZERO {
                return Err(SceneError::at(&el.loc, "<rotate> needs a non-zero axis (x, y, z or value)"));
            }
            let angle = el.required("angle")?;
            let degrees = parse_f64(&angle.value, &angle.loc)?;
            Ok(DMat4::from_axis_angle(axis.normalize(), degrees.to_radians()))
        }
        "matrix" => {
            el.check_attrs(&["value"], &[])?;
            let a = el.required("value")?;
            let n = parse_list(&a.value, &a.loc)?;
            match n.len() {
                16 => {
                    let rows: Vec<DVec4> = n.chunks_exact(4).map(|r| DVec4::new(r[0], r[1], r[2], r[3])).collect();
                    // Points and normals are transformed as affine; a projective matrix would
                    // be silently misread.
                    if !rows[3].abs_diff_eq(DVec4::W, 1e-9) {
                        return Err(SceneError::at(
                            &a.loc,
                            format!(
                                "<matrix> is projective (bottom row {} {} {} {}); only affine transforms \
                                 (bottom row 0 0 0 1) are supported",
                                rows[3].x, rows[3].y, rows[3].z, rows[3].w
                            ),
                        ));
                    }
                    Ok(DMat4::from_cols(rows[0], rows[1], rows[2], rows[3]).transpose())
                }
                9 => {
                    let m = DMat3::from_cols_array(&[n[0], n[1], n[2], n[3], n[4], n[5], n[6], n[7], n[8]]).transpose();
                    Ok(DMat4::from_mat3(m))
                }
                k => Err(SceneError::at(&a.loc, format!("<matrix> needs 16 (or 9) numbers, row-major; found {k}"))),
            }
        }
        "lookat" => {
            el.check_attrs(&["origin", "target"], &["up"])?;
            let origin = vec3_attr(el, "origin")?.unwrap_or_default();
            let target = vec3_attr(el, "target")?.unwrap_or_default();
            let dir = (target - origin).normalize_or_zero();
            if dir == DVec3::ZERO {
                return Err(SceneError::at(&el.loc, "<lookat> needs distinct origin and target"));
            }
            let mut up = vec3_attr(el, "up")?.unwrap_or(DVec3::ZERO);
            if up == DVec3::ZERO {
                up = perpendicular(dir);
            }
            let m = look_at(origin, target, up);
            if !m.is_finite() {
                return Err(SceneError::at(&el.loc, "invalid <lookat>: 'up' is parallel to the viewing direction"));
            }
            Ok(m)
        }
        "lookAt" => Err(SceneError::at(&el.loc, "<lookAt> is the Mitsuba 0.x spelling; in a version 2+ file write <lookat>")),
        other => Err(SceneError::at(
            &el.loc,
            format!("unexpected <{other}> inside <transform> (expected translate, rotate, scale, matrix or lookat)"),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;
    use std::sync::Arc;

    fn transform(children: &str) -> Result<DMat4, SceneError> {
        let xml = format!("<transform name=\"to_world\">{children}</transform>");
        let el = crate::mitsuba::xml::parse(&xml, &Arc::new(PathBuf::from("t.xml")))?;
        parse_transform(&el)
    }

    fn assert_mat(got: DMat4, rows: [[f64; 4]; 4], tol: f64) {
        let want = DMat4::from_cols_array_2d(&rows).transpose();
        assert!(got.abs_diff_eq(want, tol), "got {got:?}\nwant {want:?}");
    }

    #[test]
    fn lookat_matches_mitsuba() {
        // Mitsuba 3.9.1: mi.ScalarTransform4f().look_at(origin=[278, 273, -800], target=[278, 273, -799], up=[0, 1, 0])
        let m = transform(r#"<lookat origin="278, 273, -800" target="278, 273, -799" up="  0,   1,    0"/>"#)
            .unwrap();
        assert_mat(
            m,
            [[1.0, 0.0, 0.0, 278.0], [0.0, 1.0, 0.0, 273.0], [0.0, 0.0, 1.0, -800.0], [0.0, 0.0, 0.0, 1.0]],
            1e-12,
        );
        // Mitsuba 3.9.1: look_at(origin=[1, 2, 3], target=[4, 6, 3.5], up=[0, 0, 1])
        let m = transform(r#"<lookat origin="1 2 3" target="4 6 3.5" up="0 0 1"/>"#).unwrap();
        assert_mat(
            m,
            [
                [-0.8, -0.059702, 0.597022, 1.0],
                [0.6, -0.079603, 0.79603, 2.0],
                [0.0, 0.995037, 0.099504, 3.0],
                [0.0, 0.0, 0.0, 1.0],
            ],
            2e-6,
        );
        assert!(transform(r#"<lookat origin="0 0 0" target="0 1 0" up="0 1 0"/>"#).is_err());
        assert!(transform(r#"<lookat origin="0 0 0" target="0 0 0"/>"#).is_err());
        // Missing up: any perpendicular, still a rotation.
        let m = transform(r#"<lookat origin="0 0 0" target="0 0 -1"/>"#).unwrap();
        assert!((DMat3::from_mat4(m).determinant().abs() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn composition_applies_later_operations_last() {
        // Mitsuba 3.9.1: T = mi.ScalarTransform4f; a = [1, 2, 3] / sqrt(14)
        //   T().translate([1, 2, 3]) @ T().rotate(a, 30) @ T().scale([2, 3, 4])
        let m = transform(
            r#"<scale x="2" y="3" z="4"/><rotate x="1" y="2" z="3" angle="30"/><translate value="1 2 3"/>"#,
        )
        .unwrap();
        assert_mat(
            m,
            [
                [1.751189947128296, -1.1452579498291016, 1.18388032913208, 1.0],
                [0.8400622010231018, 2.712911605834961, -0.3048517107963562, 2.0],
                [-0.4771047830581665, 0.5731449127197266, 3.808607816696167, 3.0],
                [0.0, 0.0, 0.0, 1.0],
            ],
            1e-6,
        );
        let p = m.transform_point3(DVec3::new(1.0, 0.0, 0.0));
        assert!((p - DVec3::new(2.75119, 2.84006, 2.5229)).length() < 1e-4);
    }

    #[test]
    fn scale_forms_and_matrix() {
        assert_eq!(transform(r#"<scale value="2"/>"#).unwrap(), DMat4::from_scale(DVec3::splat(2.0)));
        assert_eq!(
            transform(r#"<scale value="1, 2, 3"/>"#).unwrap(),
            DMat4::from_scale(DVec3::new(1.0, 2.0, 3.0))
        );
        assert_eq!(transform(r#"<scale y="5"/>"#).unwrap(), DMat4::from_scale(DVec3::new(1.0, 5.0, 1.0)));
        assert!(transform(r#"<scale value="2" x="1"/>"#).is_err());
        // Row-major: the last column of the first three rows is the translation.
        let m = transform(r#"<matrix value="1 0 0 4  0 1 0 5  0 0 1 6  0 0 0 1"/>"#).unwrap();
        assert_eq!(m, DMat4::from_translation(DVec3::new(4.0, 5.0, 6.0)));
        let m = transform(r#"<matrix value="0 -1 0  1 0 0  0 0 1"/><translate x="1"/>"#).unwrap();
        assert!(m.transform_point3(DVec3::X).abs_diff_eq(DVec3::new(1.0, 1.0, 0.0), 1e-12));
        let err = transform(r#"<matrix value="1 2 3"/>"#).unwrap_err().to_string();
        assert!(err.contains("16"), "{err}");
        // A projective matrix is refused, not read as affine.
        let err =
            transform(r#"<matrix value="1 0 0 0  0 1 0 0  0 0 1 0  0 0 0.5 1"/>"#).unwrap_err().to_string();
        assert!(err.starts_with("t.xml:1:") && err.contains("projective"), "{err}");
        let err = transform(r#"<rotate angle="10"/>"#).unwrap_err().to_string();
        assert!(err.contains("axis"), "{err}");
        let err = transform(r#"<rotate x="1" angle="ten"/>"#).unwrap_err().to_string();
        assert!(err.starts_with("t.xml:1:"), "{err}");
        assert!(transform(r#"<shear x="1"/>"#).is_err());
    }

    #[test]
    fn rotation_is_right_handed() {
        let m = transform(r#"<rotate z="1" angle="90"/>"#).unwrap();
        assert!(m.transform_point3(DVec3::X).abs_diff_eq(DVec3::Y, 1e-12));
    }
}
