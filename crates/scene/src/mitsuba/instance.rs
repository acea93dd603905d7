//! Instancing (`shapegroup` + `instance`), flattened: every instance becomes world-space
//! copies of its group's shapes.
//!
//! | plugin | parameter | default | meaning |
//! |---|---|---|---|
//! | `shapegroup` | child `<shape>`s (inline or `<ref>`) | — | drawn only through instances; not nested |
//! | `instance` | one `<ref>` to a `shapegroup` | — | the group to draw |
//! | | `to_world` | identity | placed as `instance.to_world · shape.to_world` |
//!
//! Copies share their materials (a BSDF is one material however often it is drawn) and
//! are named `instance/shape`. Flattening costs memory proportional to the number of
//! copies; none of the shared scenes instances anything, and it keeps every method's view
//! of the scene a plain triangle list. Unlike Mitsuba 3, emitters inside a group are
//! allowed (each copy emits).
//!
//! ```xml
//! <shape type="shapegroup" id="chair">
//!     <shape type="ply"><string name="filename" value="chair.ply"/></shape>
//! </shape>
//! <shape type="instance">
//!     <ref id="chair"/>
//!     <transform name="to_world"><translate x="2"/></transform>
//! </shape>
//! ```

use glam::DMat4;

use crate::description::{SceneError, ShapeDesc};
use crate::mitsuba::build::Ctx;
use crate::mitsuba::params::{ChildObj, Params};
use crate::mitsuba::shape;
use crate::mitsuba::tree::{Category, Ids, Object};

/// The shapes of a group, after checking that it holds nothing else.
fn group_shapes<'a>(group: &'a Object, ids: &'a Ids, cx: &mut Ctx) -> Result<Vec<ChildObj<'a>>, SceneError> {
    let mut p = Params::new(group, ids);
    let shapes = p.objects(Category::Shape)?;
    if let Some(nested) = shapes.iter().find(|s| matches!(s.obj.plugin.as_str(), "shapegroup" | "instance")) {
        return Err(SceneError::at(
            nested.loc,
            format!("{} cannot be nested in a shapegroup", nested.obj.describe()),
        ));
    }
    p.finish(cx)?;
    Ok(shapes)
}

/// A top-level `shapegroup`: checked, drawn only by instances.
pub(crate) fn check_group(group: &Object, ids: &Ids, cx: &mut Ctx) -> Result<(), SceneError> {
    group_shapes(group, ids, cx).map(|_| ())
}

/// An `instance`: the copies of its group's shapes.
pub(crate) fn build_instance(obj: &Object, ids: &Ids, cx: &mut Ctx) -> Result<Vec<ShapeDesc>, SceneError> {
    let mut p = Params::new(obj, ids);
    let to_world = p.transform("to_world")?.unwrap_or(DMat4::IDENTITY);
    let groups = p.objects(Category::Shape)?;
    let group = match groups.as_slice() {
        [g] if g.obj.plugin == "shapegroup" => g.obj,
        [g] => {
            return Err(SceneError::at(
                g.loc,
                format!("an instance refers to a shapegroup, not to {}", g.obj.describe()),
            ))
        }
        _ => {
            return Err(SceneError::at(
                &obj.loc,
                format!("an instance needs exactly one <ref> to a shapegroup (found {})", groups.len()),
            ))
        }
    };
    p.finish(cx)?;
    let prefix = obj.id.clone().unwrap_or_else(|| group.id.clone().unwrap_or_else(|| "instance".into()));
    let mut out = Vec::new();
    for s in group_shapes(group, ids, cx)? {
        if let Some(mut shape) = shape::build_shape(s.obj, ids, cx, &to_world)? {
            shape.name = format!("{prefix}/{}", shape.name);
            out.push(shape);
        }
    }
    Ok(out)
}
