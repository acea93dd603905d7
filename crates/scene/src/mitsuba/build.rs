//! Stage 3c of the Mitsuba pipeline: the object tree to a [`SceneDescription`].
//!
//! The scene's children are visited in document order: the first `<sensor>` becomes the
//! camera, the `<integrator>` is kept as written, every top-level `<bsdf>` becomes a
//! material (shared by all shapes that reference it), and every `<shape>` a
//! [`ShapeDesc`](crate::ShapeDesc). Top-level objects that only exist to be referenced
//! (an `<emitter type="area" id=..>`, a `<texture id=..>`) are used where referenced.
//!
//! Unsupported plugins go through [`Ctx::unsupported`]: an error naming the place, or, with
//! `allow_unsupported`, one warning per kind and the documented fallback.
//!
//! ```xml
//! <scene version="3.0.0">
//!     <integrator type="path"><integer name="max_depth" value="8"/></integrator>
//!     <sensor type="perspective"> ... </sensor>
//!     <bsdf type="diffuse" id="white"/>
//!     <shape type="cube"><ref id="white"/></shape>
//! </scene>
//! ```

use std::collections::HashMap;
use std::path::PathBuf;

use crate::description::{
    IntegratorDesc, LoadOptions, MaterialDesc, ParamValue, SceneDescription, SceneError, SourceLoc,
};
use crate::mitsuba::params::Params;
use crate::mitsuba::tree::{Category, Child, Ids, Object, PropValue, Spectrum};
use crate::mitsuba::{bsdf, emitter, meshfile, sensor, shape};
use crate::source::FileSource;
use crate::warnings::Warnings;

/// Everything the plugin builders share while one scene is built.
pub(crate) struct Ctx<'a> {
    pub options: &'a LoadOptions,
    pub files: &'a dyn FileSource,
    /// The main scene file's folder (mesh paths are also looked up there).
    pub main_dir: PathBuf,
    pub warnings: Warnings,
    pub materials: Vec<MaterialDesc>,
    /// Object index of a `<bsdf>` → its material.
    pub material_of: HashMap<usize, usize>,
    /// The black material Mitsuba gives emitters that have no BSDF.
    pub black_material: Option<usize>,
    /// Shapes skipped because their mesh file is missing ("file (at loc)").
    pub missing: Vec<String>,
    /// Mesh files (OBJ, PLY, serialized) parsed ahead in parallel, taken by the shapes.
    pub meshes: crate::mitsuba::meshfile::MeshCache,
}

impl Ctx<'_> {
    /// An unsupported feature at `loc`: an error, or (with `allow_unsupported`) a warning
    /// once per `kind`, after which the caller takes `fallback`.
    pub fn unsupported(
        &mut self,
        loc: &SourceLoc,
        kind: &str,
        message: impl FnOnce() -> String,
        fallback: &str,
    ) -> Result<(), SceneError> {
        if !self.options.allow_unsupported {
            return Err(SceneError::at(loc, format!("{}; with --allow-unsupported {fallback}", message())));
        }
        self.warnings.once(kind, || format!("{loc}: {}; {fallback}", message()));
        Ok(())
    }
}

/// The object a scene-level child stands for.
fn resolve<'a>(child: &'a Child, ids: &'a Ids<'a>) -> Result<(&'a Object, &'a SourceLoc), SceneError> {
    match child {
        Child::Object(o) => Ok((o, &o.loc)),
        Child::Ref(r) => ids
            .get(&r.id)
            .map(|o| (*o, &r.loc))
            .ok_or_else(|| SceneError::at(&r.loc, format!("<ref id=\"{}\">: no object has this id", r.id))),
    }
}

pub(crate) fn build(
    root: &Object,
    ids: &Ids,
    cx: &mut Ctx,
    source: PathBuf,
) -> Result<SceneDescription, SceneError> {
    let mut camera = None;
    let mut integrator: Option<IntegratorDesc> = None;
    let mut shapes = Vec::new();
    let mut emitters = Vec::new();
    for p in &root.props {
        cx.unsupported(
            &p.loc,
            "param:scene",
            || format!("<scene> has no parameter '{}'", p.name),
            "it is ignored",
        )?;
    }
    let mut sensors_seen = 0;
    meshfile::preload(root, ids, cx);
    for child in &root.children {
        let (obj, loc) = resolve(child, ids)?;
        match obj.category {
            Category::Integrator => {
                if let Some(first) = &integrator {
                    return Err(SceneError::at(
                        loc,
                        format!("a scene has one <integrator> (the first is at {})", first.loc),
                    ));
                }
                integrator = Some(build_integrator(obj, ids, cx)?);
            }
            Category::Sensor => {
                sensors_seen += 1;
                if sensors_seen > 1 {
                    cx.warnings.once("extra-sensor", || {
                        format!("{loc}: only the first <sensor> is used; this one is ignored")
                    });
                    continue;
                }
                camera = sensor::build_sensor(obj, ids, cx)?;
            }
            Category::Bsdf => {
                bsdf::material_for(obj, ids, cx, 0)?;
            }
            Category::Shape => {
                shapes.extend(shape::build_shapes(obj, ids, cx)?);
            }
            Category::Emitter if obj.plugin == "area" => {
                if obj.id.is_none() {
                    return Err(SceneError::at(
                        loc,
                        "an area emitter must be inside a <shape> (or have an id and be referenced from one)",
                    ));
                }
            }
            Category::Emitter => {
                if let Some(e) = emitter::build_emitter(obj, ids, cx)? {
                    emitters.push(e);
                }
            }
            Category::Texture | Category::Film | Category::Sampler | Category::Rfilter
                if obj.id.is_some() =>
            {
                // Declared for reference by id; used (or not) where referenced.
            }
            Category::Texture => {}
            Category::Medium | Category::Phase | Category::Volume => {
                cx.unsupported(
                    loc,
                    &format!("{}:{}", obj.category.tag(), obj.plugin),
                    || format!("unsupported {} (participating media are not supported)", obj.describe()),
                    "it is skipped",
                )?;
            }
            Category::Film | Category::Sampler | Category::Rfilter | Category::Scene => {
                return Err(SceneError::at(
                    loc,
                    format!("{} is not allowed directly inside <scene>", obj.describe()),
                ));
            }
        }
    }
    if !cx.missing.is_empty() {
        let n = cx.missing.len();
        let list = cx.missing.join(", ");
        cx.warnings.push(format!("skipped {n} shape(s) whose mesh file is missing: {list}"));
    }
    let warnings = std::mem::take(&mut cx.warnings).finish();
    Ok(SceneDescription {
        source,
        camera,
        integrator,
        materials: std::mem::take(&mut cx.materials),
        shapes,
        emitters,
        warnings,
    })
}

/// Any integrator, kept as written: Parallax decides what it can run.
fn build_integrator(obj: &Object, ids: &Ids, cx: &mut Ctx) -> Result<IntegratorDesc, SceneError> {
    let mut p = Params::new(obj, ids);
    let mut params = Vec::new();
    for prop in p.take_all_props() {
        let value = match &prop.value {
            PropValue::Integer(v) => ParamValue::Integer(*v),
            PropValue::Float(v) => ParamValue::Float(*v),
            PropValue::Boolean(v) => ParamValue::Boolean(*v),
            PropValue::String(v) => ParamValue::String(v.clone()),
            PropValue::Rgb(v) => ParamValue::Rgb(v.as_vec3()),
            PropValue::Spectrum(Spectrum::Uniform(v)) => ParamValue::Float(*v),
            other => {
                cx.unsupported(
                    &prop.loc,
                    "integrator-param-type",
                    || {
                        format!(
                            "integrator parameter '{}' has an unsupported type <{}>",
                            prop.name,
                            other.tag()
                        )
                    },
                    "it is dropped",
                )?;
                continue;
            }
        };
        params.push((prop.name.clone(), value, prop.loc.clone()));
    }
    p.finish(cx)?;
    Ok(IntegratorDesc { kind: obj.plugin.clone(), params, loc: obj.loc.clone() })
}
