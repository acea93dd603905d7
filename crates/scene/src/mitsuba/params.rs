//! Stage 3b helper: a plugin's view of its parameters, in the style of Mitsuba's
//! `Properties` and pbrt's `ReportUnused`.
//!
//! A plugin builder asks for each parameter it understands (`float("fov")`,
//! `color("reflectance", ..)`, `objects(Category::Bsdf)`); every request marks the
//! parameter as used and checks its tag (`<string name="fov">` where a float is expected is
//! an error naming both). [`Params::finish`] then reports every parameter and child object
//! nobody asked for: an error at its line:column, or with `allow_unsupported` one warning
//! per kind and the parameter is ignored.
//!
//! ```ignore
//! let mut p = Params::new(obj, ids);
//! let fov = p.float("fov")?.unwrap_or(39.6);
//! p.ignore(&["focus_distance"]);
//! p.finish(cx)?;
//! ```

use glam::{DMat4, DVec3};

use crate::description::{SceneError, SourceLoc};
use crate::mitsuba::build::Ctx;
use crate::mitsuba::tree::{Category, Child, Ids, Object, Prop, PropValue, Spectrum};
use crate::spectrum::{self, ColorRole};

/// A child object, reached directly or through `<ref>`.
#[derive(Clone, Copy)]
pub(crate) struct ChildObj<'a> {
    pub obj: &'a Object,
    /// Where the child (or the `<ref>` to it) is written.
    pub loc: &'a SourceLoc,
}

/// A colour parameter's value.
pub(crate) enum ColorValue {
    Rgb(DVec3),
    /// A form Parallax cannot evaluate (a texture, a spectrum file): what it is, and where.
    Unsupported {
        what: String,
        loc: SourceLoc,
    },
}

pub(crate) struct Params<'a> {
    obj: &'a Object,
    ids: &'a Ids<'a>,
    used_props: Vec<bool>,
    used_children: Vec<bool>,
    /// Every parameter name asked for, for "supported: ..." lists.
    known: Vec<String>,
}

impl<'a> Params<'a> {
    pub fn new(obj: &'a Object, ids: &'a Ids<'a>) -> Self {
        Params {
            obj,
            ids,
            used_props: vec![false; obj.props.len()],
            used_children: vec![false; obj.children.len()],
            known: Vec::new(),
        }
    }

    fn find(&mut self, name: &str) -> Option<&'a Prop> {
        if !self.known.iter().any(|k| k == name) {
            self.known.push(name.to_string());
        }
        let i = self.obj.props.iter().position(|p| p.name == name)?;
        self.used_props[i] = true;
        Some(&self.obj.props[i])
    }

    fn wrong_type(&self, p: &Prop, expected: &str) -> SceneError {
        SceneError::at(
            &p.loc,
            format!(
                "parameter '{}' of {}: expected {expected}, found <{}>",
                p.name,
                self.obj.describe(),
                p.value.tag()
            ),
        )
    }

    /// A `<point>` or `<vector>` (three coordinates).
    pub fn point(&mut self, name: &str) -> Result<Option<DVec3>, SceneError> {
        match self.find(name) {
            None => Ok(None),
            Some(p) => match &p.value {
                PropValue::Point(v) | PropValue::Vector(v) => Ok(Some(*v)),
                _ => Err(self.wrong_type(p, "a <point> or <vector>")),
            },
        }
    }

    /// Where a parameter's value is written (for range errors found later).
    pub fn loc_of(&self, name: &str) -> SourceLoc {
        self.obj
            .props
            .iter()
            .find(|p| p.name == name)
            .map(|p| p.value_loc.clone())
            .unwrap_or_else(|| self.obj.loc.clone())
    }

    /// A `<float>` (an `<integer>` is accepted too, as in Mitsuba).
    pub fn float(&mut self, name: &str) -> Result<Option<f64>, SceneError> {
        match self.find(name) {
            None => Ok(None),
            Some(p) => match &p.value {
                PropValue::Float(v) => Ok(Some(*v)),
                PropValue::Integer(v) => Ok(Some(*v as f64)),
                _ => Err(self.wrong_type(p, "<float>")),
            },
        }
    }

    pub fn integer(&mut self, name: &str) -> Result<Option<i64>, SceneError> {
        match self.find(name) {
            None => Ok(None),
            Some(p) => match &p.value {
                PropValue::Integer(v) => Ok(Some(*v)),
                _ => Err(self.wrong_type(p, "<integer>")),
            },
        }
    }

    pub fn boolean(&mut self, name: &str) -> Result<Option<bool>, SceneError> {
        match self.find(name) {
            None => Ok(None),
            Some(p) => match &p.value {
                PropValue::Boolean(v) => Ok(Some(*v)),
                _ => Err(self.wrong_type(p, "<boolean>")),
            },
        }
    }

    pub fn string(&mut self, name: &str) -> Result<Option<String>, SceneError> {
        match self.find(name) {
            None => Ok(None),
            Some(p) => match &p.value {
                PropValue::String(v) => Ok(Some(v.clone())),
                _ => Err(self.wrong_type(p, "<string>")),
            },
        }
    }

    pub fn transform(&mut self, name: &str) -> Result<Option<DMat4>, SceneError> {
        match self.find(name) {
            None => Ok(None),
            Some(p) => match &p.value {
                PropValue::Transform(m) => Ok(Some(*m)),
                _ => Err(self.wrong_type(p, "<transform>")),
            },
        }
    }

    /// Parameters that are accepted and have no effect in Parallax (output formats, hints).
    pub fn ignore(&mut self, names: &[&str]) {
        for n in names {
            self.find(n);
        }
    }

    /// All properties in the order written (integrators keep them as they are).
    pub fn take_all_props(&mut self) -> &'a [Prop] {
        self.used_props.iter_mut().for_each(|u| *u = true);
        &self.obj.props
    }

    fn resolve(&self, child: &'a Child) -> Result<ChildObj<'a>, SceneError> {
        match child {
            Child::Object(o) => Ok(ChildObj { obj: o, loc: &o.loc }),
            Child::Ref(r) => {
                let obj = self.ids.get(&r.id).copied().ok_or_else(|| {
                    SceneError::at(
                        &r.loc,
                        format!("<ref id=\"{}\">: no object has this id (ids are case-sensitive)", r.id),
                    )
                })?;
                Ok(ChildObj { obj, loc: &r.loc })
            }
        }
    }

    fn child_name(child: &Child) -> Option<&str> {
        match child {
            Child::Object(o) => o.name.as_deref(),
            Child::Ref(r) => r.name.as_deref(),
        }
    }

    /// All child objects of `category` (named or not, direct or by reference).
    pub fn objects(&mut self, category: Category) -> Result<Vec<ChildObj<'a>>, SceneError> {
        let mut out = Vec::new();
        for (i, child) in self.obj.children.iter().enumerate() {
            if self.used_children[i] {
                continue;
            }
            let c = self.resolve(child)?;
            if c.obj.category == category {
                self.used_children[i] = true;
                out.push(c);
            }
        }
        Ok(out)
    }

    /// The child object given as parameter `name` (`<texture name="reflectance">`).
    pub fn named_object(&mut self, name: &str) -> Result<Option<ChildObj<'a>>, SceneError> {
        for (i, child) in self.obj.children.iter().enumerate() {
            if Self::child_name(child) == Some(name) {
                self.used_children[i] = true;
                return self.resolve(child).map(Some);
            }
        }
        Ok(None)
    }

    /// A colour: `<rgb>`, `<spectrum>`, `<float>`/`<integer>`, `<blackbody>` (emission), or a
    /// texture object (reported as unsupported, except the `blackbody` spectrum plugin).
    pub fn color(
        &mut self,
        name: &str,
        role: ColorRole,
        cx: &mut Ctx,
    ) -> Result<Option<ColorValue>, SceneError> {
        let Some(p) = self.find(name) else {
            return match self.named_object(name)? {
                None => Ok(None),
                Some(c) => self.color_object(c, role, cx).map(Some),
            };
        };
        let what = self.obj.describe();
        let loc = &p.value_loc;
        let check = |rgb: DVec3| -> Result<ColorValue, SceneError> {
            let bad = match role {
                ColorRole::Reflectance => rgb.min_element() < 0.0 || rgb.max_element() > 1.0,
                ColorRole::Emission => rgb.min_element() < 0.0,
            };
            if bad {
                let range = if role == ColorRole::Reflectance { "within [0, 1]" } else { "non-negative" };
                return Err(SceneError::at(
                    loc,
                    format!("parameter '{name}' of {what}: {rgb:?} must be {range}"),
                ));
            }
            Ok(ColorValue::Rgb(rgb))
        };
        match &p.value {
            PropValue::Rgb(c) => check(*c).map(Some),
            PropValue::Float(v) => check(DVec3::splat(*v)).map(Some),
            PropValue::Integer(v) => check(DVec3::splat(*v as f64)).map(Some),
            PropValue::Spectrum(Spectrum::Uniform(v)) => check(spectrum::uniform_to_srgb(*v, role)).map(Some),
            PropValue::Spectrum(Spectrum::Pairs(pairs)) => {
                let c = spectrum::pairs_to_srgb(pairs, role);
                if let Some(raw) = c.clamped_from {
                    cx.warnings.once("spectrum-clamped", || {
                        format!("{loc}: spectrum '{name}' gives the out-of-gamut colour {raw:.6?}; clamped to {:.6?} as Mitsuba does", c.rgb)
                    });
                }
                Ok(Some(ColorValue::Rgb(c.rgb)))
            }
            PropValue::Blackbody { temperature, scale } => {
                if role != ColorRole::Emission {
                    return Err(SceneError::at(
                        &p.loc,
                        format!("parameter '{name}' of {what}: <blackbody> is only meaningful for emission"),
                    ));
                }
                check(spectrum::blackbody_to_srgb(*temperature, *scale)).map(Some)
            }
            PropValue::SpectrumFile(file) => Ok(Some(ColorValue::Unsupported {
                what: format!("spectrum files (<spectrum filename=\"{file}\">)"),
                loc: loc.clone(),
            })),
            _ => Err(self.wrong_type(p, "a colour (<rgb>, <spectrum> or <float>)")),
        }
    }

    fn color_object(&self, c: ChildObj<'a>, role: ColorRole, cx: &mut Ctx) -> Result<ColorValue, SceneError> {
        if c.obj.category != Category::Texture {
            return Err(SceneError::at(
                c.loc,
                format!("{} cannot be used as a colour of {}", c.obj.describe(), self.obj.describe()),
            ));
        }
        if c.obj.plugin == "blackbody" && role == ColorRole::Emission {
            let mut p = Params::new(c.obj, self.ids);
            let t = p
                .float("temperature")?
                .ok_or_else(|| SceneError::at(&c.obj.loc, "blackbody needs a 'temperature'"))?;
            if t <= 0.0 {
                return Err(SceneError::at(
                    &p.loc_of("temperature"),
                    "the blackbody temperature must be positive (kelvin)",
                ));
            }
            p.ignore(&["wavelength_min", "wavelength_max"]);
            p.finish(cx)?;
            return Ok(ColorValue::Rgb(spectrum::blackbody_to_srgb(t, 1.0)));
        }
        Ok(ColorValue::Unsupported { what: format!("textures ({})", c.obj.describe()), loc: c.loc.clone() })
    }

    /// Reports what nobody asked for.
    pub fn finish(self, cx: &mut Ctx) -> Result<(), SceneError> {
        let what = self.obj.describe();
        let plugin = format!("{}:{}", self.obj.category.tag(), self.obj.plugin);
        for (i, p) in self.obj.props.iter().enumerate() {
            if self.used_props[i] {
                continue;
            }
            let supported = if self.known.is_empty() { "none".to_string() } else { self.known.join(", ") };
            cx.unsupported(
                &p.loc,
                &format!("param:{plugin}:{}", p.name),
                || format!("parameter '{}' is not supported by {what} (supported: {supported})", p.name),
                "the parameter is ignored",
            )?;
        }
        for (i, child) in self.obj.children.iter().enumerate() {
            if self.used_children[i] {
                continue;
            }
            let c = self.resolve(child)?;
            cx.unsupported(
                c.loc,
                &format!("child:{plugin}:{}:{}", c.obj.category.tag(), c.obj.plugin),
                || match Self::child_name(child) {
                    Some(n) => format!("parameter '{n}' ({}) is not supported by {what}", c.obj.describe()),
                    None => format!("{} is not expected inside {what}", c.obj.describe()),
                },
                "it is ignored",
            )?;
        }
        Ok(())
    }
}
