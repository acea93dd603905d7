//! Stage 3a of the Mitsuba pipeline: the resolved element tree to typed objects.
//!
//! Object tags (`bsdf`, `shape`, `sensor`, ...) become [`Object`]s; property tags become
//! typed [`Prop`]s, checked here (required attributes, number syntax, finite values):
//!
//! | tag | value |
//! |---|---|
//! | `integer`, `float`, `boolean`, `string` | `value` (booleans are `true`/`false`) |
//! | `rgb` | `value="r, g, b"` or a single value (commas and/or spaces) |
//! | `spectrum` | `value="v"` (uniform) or `value="400:0.5, 500:0.7, ..."`; `filename` is kept but unsupported |
//! | `blackbody` | `temperature` (K), optional `scale` (Mitsuba 0.x) |
//! | `point`, `vector` | `x`, `y`, `z` or `value` |
//! | `transform` | see [`crate::mitsuba::transform`] |
//! | `ref` | `id`, optional `name` |
//!
//! Every object with an `id` (at any depth) is registered in an [`Ids`] table; `<alias
//! id="a" as="b"/>` adds a second name. Duplicate ids are errors naming both places.
//!
//! ```xml
//! <bsdf type="diffuse" id="white">
//!     <rgb name="reflectance" value="0.8, 0.8, 0.8"/>
//! </bsdf>
//! ```

use std::collections::HashMap;

use glam::{DMat4, DVec3};

use crate::description::{SceneError, SourceLoc};
use crate::mitsuba::transform::parse_transform;
use crate::mitsuba::xml::Element;

/// The kind of object a tag declares.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Category {
    Scene,
    Integrator,
    Sensor,
    Film,
    Sampler,
    Rfilter,
    Bsdf,
    Shape,
    Emitter,
    Texture,
    Medium,
    Phase,
    Volume,
}

impl Category {
    fn from_tag(tag: &str) -> Option<Category> {
        Some(match tag {
            "scene" => Category::Scene,
            "integrator" => Category::Integrator,
            "sensor" => Category::Sensor,
            "film" => Category::Film,
            "sampler" => Category::Sampler,
            "rfilter" => Category::Rfilter,
            "bsdf" => Category::Bsdf,
            "shape" => Category::Shape,
            "emitter" => Category::Emitter,
            "texture" => Category::Texture,
            "medium" => Category::Medium,
            "phase" => Category::Phase,
            "volume" => Category::Volume,
            _ => return None,
        })
    }

    pub fn tag(self) -> &'static str {
        match self {
            Category::Scene => "scene",
            Category::Integrator => "integrator",
            Category::Sensor => "sensor",
            Category::Film => "film",
            Category::Sampler => "sampler",
            Category::Rfilter => "rfilter",
            Category::Bsdf => "bsdf",
            Category::Shape => "shape",
            Category::Emitter => "emitter",
            Category::Texture => "texture",
            Category::Medium => "medium",
            Category::Phase => "phase",
            Category::Volume => "volume",
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Spectrum {
    Uniform(f64),
    Pairs(Vec<(f64, f64)>),
}

#[derive(Clone, Debug, PartialEq)]
pub(crate) enum PropValue {
    Integer(i64),
    Float(f64),
    Boolean(bool),
    String(String),
    Rgb(DVec3),
    Spectrum(Spectrum),
    /// `<spectrum filename=...>`: recognised, not supported.
    SpectrumFile(String),
    Blackbody {
        temperature: f64,
        scale: f64,
    },
    Point(DVec3),
    Vector(DVec3),
    Transform(DMat4),
}

impl PropValue {
    /// The tag it was written with, for messages.
    pub fn tag(&self) -> &'static str {
        match self {
            PropValue::Integer(_) => "integer",
            PropValue::Float(_) => "float",
            PropValue::Boolean(_) => "boolean",
            PropValue::String(_) => "string",
            PropValue::Rgb(_) => "rgb",
            PropValue::Spectrum(_) | PropValue::SpectrumFile(_) => "spectrum",
            PropValue::Blackbody { .. } => "blackbody",
            PropValue::Point(_) => "point",
            PropValue::Vector(_) => "vector",
            PropValue::Transform(_) => "transform",
        }
    }
}

#[derive(Clone, Debug)]
pub(crate) struct Prop {
    pub name: String,
    pub value: PropValue,
    /// The property element.
    pub loc: SourceLoc,
    /// Its `value` attribute (or the element when there is none).
    pub value_loc: SourceLoc,
}

#[derive(Clone, Debug)]
pub(crate) struct RefChild {
    pub id: String,
    pub name: Option<String>,
    pub loc: SourceLoc,
}

#[derive(Clone, Debug)]
pub(crate) enum Child {
    Object(Object),
    Ref(RefChild),
}

#[derive(Clone, Debug)]
pub(crate) struct Object {
    /// Unique per object in the scene (materials referenced twice are shared by it).
    pub index: usize,
    pub category: Category,
    /// The `type` attribute (`"scene"` for the root).
    pub plugin: String,
    pub id: Option<String>,
    /// The `name` attribute: which parameter of the parent this object is.
    pub name: Option<String>,
    pub props: Vec<Prop>,
    pub children: Vec<Child>,
    /// `<alias id="a" as="b"/>` elements found directly inside this object.
    pub aliases: Vec<Alias>,
    pub loc: SourceLoc,
    /// From a Mitsuba 0.x file.
    pub legacy: bool,
}

#[derive(Clone, Debug)]
pub(crate) struct Alias {
    pub id: String,
    pub alias: String,
    pub loc: SourceLoc,
}

impl Object {
    /// `<bsdf type="diffuse" id="white">`, for messages.
    pub fn describe(&self) -> String {
        match &self.id {
            Some(id) => format!("<{} type=\"{}\" id=\"{id}\">", self.category.tag(), self.plugin),
            None => format!("<{} type=\"{}\">", self.category.tag(), self.plugin),
        }
    }
}

/// Objects by id (borrowed from the tree).
pub(crate) type Ids<'a> = HashMap<String, &'a Object>;

/// A number; errors name the text and the location.
pub(crate) fn parse_f64(text: &str, loc: &SourceLoc) -> Result<f64, SceneError> {
    let t = text.trim();
    let v: f64 = t.parse().map_err(|_| {
        SceneError::at(loc, format!("could not parse '{t}' as a number (expected e.g. 0.5 or 1e-3)"))
    })?;
    if !v.is_finite() {
        return Err(SceneError::at(loc, format!("'{t}' is not a finite number")));
    }
    Ok(v)
}

/// Numbers separated by commas and/or whitespace.
pub(crate) fn parse_list(text: &str, loc: &SourceLoc) -> Result<Vec<f64>, SceneError> {
    text.split(|c: char| c == ',' || c.is_whitespace())
        .filter(|t| !t.is_empty())
        .map(|t| parse_f64(t, loc))
        .collect()
}

fn parse_i64(text: &str, loc: &SourceLoc) -> Result<i64, SceneError> {
    let t = text.trim();
    t.parse()
        .map_err(|_| SceneError::at(loc, format!("could not parse '{t}' as an integer (expected e.g. 64)")))
}

fn parse_spectrum(text: &str, loc: &SourceLoc) -> Result<Spectrum, SceneError> {
    let tokens: Vec<&str> =
        text.split(|c: char| c == ',' || c.is_whitespace()).filter(|t| !t.is_empty()).collect();
    if tokens.len() == 1 && !tokens[0].contains(':') {
        return Ok(Spectrum::Uniform(parse_f64(tokens[0], loc)?));
    }
    let mut pairs = Vec::with_capacity(tokens.len());
    for t in tokens {
        let (w, v) = t.split_once(':').ok_or_else(|| {
            SceneError::at(
                loc,
                format!("'{t}' is not a wavelength:value pair (expected e.g. \"400:0.5, 500:0.8\")"),
            )
        })?;
        pairs.push((parse_f64(w, loc)?, parse_f64(v, loc)?));
    }
    crate::spectrum::check_pairs(&pairs).map_err(|m| SceneError::at(loc, m))?;
    Ok(Spectrum::Pairs(pairs))
}

fn xyz(el: &Element) -> Result<DVec3, SceneError> {
    if let Some(v) = el.attr("value") {
        let n = parse_list(&v.value, &v.loc)?;
        return match n.as_slice() {
            [s] => Ok(DVec3::splat(*s)),
            [x, y, z] => Ok(DVec3::new(*x, *y, *z)),
            _ => Err(SceneError::at(&v.loc, format!("<{}> needs 1 or 3 numbers, found {}", el.tag, n.len()))),
        };
    }
    let mut out = DVec3::ZERO;
    for (k, key) in ["x", "y", "z"].iter().enumerate() {
        let a = el.required(key)?;
        out[k] = parse_f64(&a.value, &a.loc)?;
    }
    Ok(out)
}

/// Parses a property element (anything that is not an object, `ref` or `alias`).
fn parse_prop(el: &Element) -> Result<Prop, SceneError> {
    if el.tag != "transform" {
        if let Some(c) = el.children.first() {
            return Err(SceneError::at(&c.loc, format!("<{}> cannot contain <{}>", el.tag, c.tag)));
        }
    }
    let value_attr = |el: &Element| -> Result<(String, SourceLoc), SceneError> {
        let a = el.required("value")?;
        Ok((a.value.clone(), a.loc.clone()))
    };
    let (value, value_loc) = match el.tag.as_str() {
        "integer" | "float" | "boolean" | "string" | "rgb" => {
            el.check_attrs(&["name", "value"], &[])?;
            let (text, loc) = value_attr(el)?;
            let v = match el.tag.as_str() {
                "integer" => PropValue::Integer(parse_i64(&text, &loc)?),
                "float" => PropValue::Float(parse_f64(&text, &loc)?),
                "boolean" => match text.trim().to_ascii_lowercase().as_str() {
                    "true" => PropValue::Boolean(true),
                    "false" => PropValue::Boolean(false),
                    _ => {
                        return Err(SceneError::at(
                            &loc,
                            format!("'{text}' is not a boolean (expected true or false)"),
                        ))
                    }
                },
                "string" => PropValue::String(text),
                _ => {
                    let n = parse_list(&text, &loc)?;
                    match n.as_slice() {
                        [v] => PropValue::Rgb(DVec3::splat(*v)),
                        [r, g, b] => PropValue::Rgb(DVec3::new(*r, *g, *b)),
                        _ => {
                            return Err(SceneError::at(
                                &loc,
                                format!("<rgb> needs one or three values (\"r, g, b\"), found {}", n.len()),
                            ))
                        }
                    }
                }
            };
            (v, loc)
        }
        "spectrum" => {
            el.check_attrs(&["name"], &["value", "filename"])?;
            match (el.attr("value"), el.attr("filename")) {
                (Some(v), None) => (PropValue::Spectrum(parse_spectrum(&v.value, &v.loc)?), v.loc.clone()),
                (None, Some(f)) => (PropValue::SpectrumFile(f.value.clone()), f.loc.clone()),
                _ => {
                    return Err(SceneError::at(
                        &el.loc,
                        "<spectrum> needs either 'value' or 'filename' (not both)",
                    ))
                }
            }
        }
        "blackbody" => {
            el.check_attrs(&["name", "temperature"], &["scale"])?;
            let t = el.required("temperature")?;
            let text = t.value.trim();
            let temperature = parse_f64(text.strip_suffix(['K', 'k']).unwrap_or(text), &t.loc)?;
            if temperature <= 0.0 {
                return Err(SceneError::at(&t.loc, "the blackbody temperature must be positive (in kelvin)"));
            }
            let scale = match el.attr("scale") {
                Some(s) => parse_f64(&s.value, &s.loc)?,
                None => 1.0,
            };
            (PropValue::Blackbody { temperature, scale }, t.loc.clone())
        }
        "point" | "vector" => {
            el.check_attrs(&["name"], &["x", "y", "z", "value"])?;
            let v = xyz(el)?;
            (if el.tag == "point" { PropValue::Point(v) } else { PropValue::Vector(v) }, el.loc.clone())
        }
        "transform" => {
            el.check_attrs(&["name"], &[])?;
            (PropValue::Transform(parse_transform(el)?), el.loc.clone())
        }
        other => {
            return Err(SceneError::at(
                &el.loc,
                format!(
                    "unknown element <{other}> (expected an object such as <shape> or <bsdf>, or a property \
                     such as <float>, <rgb>, <transform>)"
                ),
            ))
        }
    };
    let name = el.required("name")?.value.clone();
    Ok(Prop { name, value, loc: el.loc.clone(), value_loc })
}

/// Builds the object tree from the resolved `<scene>` element.
pub(crate) fn build_tree(root: &Element) -> Result<Object, SceneError> {
    let mut next_index = 0;
    build_object(root, &mut next_index)
}

fn build_object(el: &Element, next_index: &mut usize) -> Result<Object, SceneError> {
    let category = Category::from_tag(&el.tag)
        .ok_or_else(|| SceneError::at(&el.loc, format!("<{}> is not an object", el.tag)))?;
    let plugin = if category == Category::Scene {
        el.check_attrs(&[], &["version", "type", "id", "name"])?;
        "scene".to_string()
    } else {
        el.check_attrs(&["type"], &["id", "name"])?;
        el.required("type")?.value.trim().to_string()
    };
    let index = *next_index;
    *next_index += 1;
    let mut obj = Object {
        index,
        category,
        plugin,
        id: el.value("id").map(str::to_string),
        name: el.value("name").map(str::to_string),
        props: Vec::new(),
        children: Vec::new(),
        aliases: Vec::new(),
        loc: el.loc.clone(),
        legacy: el.legacy,
    };
    for child in &el.children {
        let is_object = Category::from_tag(&child.tag).is_some() && child.tag != "scene"
            || (child.tag == "spectrum" && child.attr("type").is_some());
        if child.tag == "spectrum" && child.attr("type").is_some() {
            // <spectrum type="blackbody" name="radiance"> is a spectrum plugin (a texture).
            let mut as_texture = child.clone();
            as_texture.tag = "texture".into();
            obj.children.push(Child::Object(build_object(&as_texture, next_index)?));
        } else if is_object {
            obj.children.push(Child::Object(build_object(child, next_index)?));
        } else if child.tag == "ref" {
            child.check_attrs(&["id"], &["name"])?;
            obj.children.push(Child::Ref(RefChild {
                id: child.required("id")?.value.clone(),
                name: child.value("name").map(str::to_string),
                loc: child.loc.clone(),
            }));
        } else if child.tag == "alias" {
            child.check_attrs(&["id", "as"], &[])?;
            obj.aliases.push(Alias {
                id: child.required("id")?.value.clone(),
                alias: child.required("as")?.value.clone(),
                loc: child.loc.clone(),
            });
        } else if child.tag == "scene" {
            return Err(SceneError::at(&child.loc, "<scene> cannot be nested"));
        } else {
            let prop = parse_prop(child)?;
            if let Some(prev) = obj.props.iter().find(|p| p.name == prop.name) {
                return Err(SceneError::at(
                    &prop.loc,
                    format!(
                        "parameter '{}' given twice in {} (first at {})",
                        prop.name,
                        obj.describe(),
                        prev.loc
                    ),
                ));
            }
            obj.props.push(prop);
        }
    }
    Ok(obj)
}

/// Registers every object with an id, and every `<alias>`.
pub(crate) fn collect_ids(root: &Object) -> Result<Ids<'_>, SceneError> {
    let mut ids: Ids = HashMap::new();
    let mut aliases = Vec::new();
    let mut stack = vec![root];
    while let Some(obj) = stack.pop() {
        if let Some(id) = &obj.id {
            if let Some(prev) = ids.insert(id.clone(), obj) {
                let (first, second) = if prev.loc.line <= obj.loc.line { (prev, obj) } else { (obj, prev) };
                return Err(SceneError::at(
                    &second.loc,
                    format!("duplicate id \"{id}\" (first used at {})", first.loc),
                ));
            }
        }
        aliases.extend(obj.aliases.iter());
        for c in &obj.children {
            if let Child::Object(o) = c {
                stack.push(o);
            }
        }
    }
    for a in aliases {
        let target = *ids
            .get(&a.id)
            .ok_or_else(|| SceneError::at(&a.loc, format!("<alias>: no object with id \"{}\"", a.id)))?;
        if ids.insert(a.alias.clone(), target).is_some() {
            return Err(SceneError::at(&a.loc, format!("<alias>: the id \"{}\" is already taken", a.alias)));
        }
    }
    Ok(ids)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;
    use std::sync::Arc;

    fn tree(xml: &str) -> Result<Object, SceneError> {
        let el = crate::mitsuba::xml::parse(xml, &Arc::new(PathBuf::from("t.xml")))?;
        build_tree(&el)
    }

    #[test]
    fn property_tags_are_typed() {
        let t = tree(
            r#"<scene version="3.0.0"><bsdf type="diffuse" id="a">
                <integer name="i" value=" 42 "/><float name="f" value="1e-3"/><boolean name="b" value="TRUE"/>
                <string name="s" value="x y"/><rgb name="c" value="0.1 0.2,0.3"/><rgb name="g" value="0.5"/>
                <spectrum name="u" value="0.25"/><spectrum name="p" value="400:0.1, 700:0.9"/>
                <point name="pt" x="1" y="2" z="3"/><vector name="v" value="4 5 6"/>
                <blackbody name="bb" temperature="3500K"/>
            </bsdf></scene>"#,
        )
        .unwrap();
        let Child::Object(b) = &t.children[0] else { panic!() };
        let v: Vec<&PropValue> = b.props.iter().map(|p| &p.value).collect();
        assert_eq!(*v[0], PropValue::Integer(42));
        assert_eq!(*v[1], PropValue::Float(1e-3));
        assert_eq!(*v[2], PropValue::Boolean(true));
        assert_eq!(*v[3], PropValue::String("x y".into()));
        assert_eq!(*v[4], PropValue::Rgb(DVec3::new(0.1, 0.2, 0.3)));
        assert_eq!(*v[5], PropValue::Rgb(DVec3::splat(0.5)));
        assert_eq!(*v[6], PropValue::Spectrum(Spectrum::Uniform(0.25)));
        assert_eq!(*v[7], PropValue::Spectrum(Spectrum::Pairs(vec![(400.0, 0.1), (700.0, 0.9)])));
        assert_eq!(*v[8], PropValue::Point(DVec3::new(1.0, 2.0, 3.0)));
        assert_eq!(*v[9], PropValue::Vector(DVec3::new(4.0, 5.0, 6.0)));
        assert_eq!(*v[10], PropValue::Blackbody { temperature: 3500.0, scale: 1.0 });
    }

    #[test]
    fn bad_numbers_are_located() {
        let err = tree("<scene version=\"3.0.0\">\n<sensor type=\"perspective\">\n  <float name=\"fov\" value=\"4o\"/>\n</sensor></scene>")
            .unwrap_err()
            .to_string();
        assert!(err.starts_with("t.xml:3:28: could not parse '4o' as a number"), "{err}");
        for bad in [
            r#"<integer name="i" value="1.5"/>"#,
            r#"<float name="f" value="nan"/>"#,
            r#"<float name="f" value="inf"/>"#,
            r#"<boolean name="b" value="yes"/>"#,
            r#"<rgb name="c" value="1 2"/>"#,
            r#"<spectrum name="s" value="400:1"/>"#,
            r#"<spectrum name="s" value="500:1, 400:1"/>"#,
            r#"<spectrum name="s" value="400-1, 500:1"/>"#,
            r#"<float name="f"/>"#,
            r#"<float value="1"/>"#,
            r#"<float name="f" value="1" extra="2"/>"#,
            r#"<colour name="c" value="1"/>"#,
            r#"<float name="a" value="1"/><float name="a" value="2"/>"#,
        ] {
            let xml = format!("<scene version=\"3.0.0\"><bsdf type=\"diffuse\">{bad}</bsdf></scene>");
            let err = tree(&xml).unwrap_err().to_string();
            assert!(err.starts_with("t.xml:1:"), "{bad}: {err}");
        }
    }

    #[test]
    fn ids_refs_and_aliases() {
        let t = tree(
            r#"<scene version="3.0.0"><bsdf type="diffuse" id="a"/><shape type="cube"><ref id="a"/><bsdf type="diffuse" id="b"/></shape><alias id="a" as="c"/></scene>"#,
        )
        .unwrap();
        let ids = collect_ids(&t).unwrap();
        assert_eq!(ids["a"].index, ids["c"].index);
        assert!(ids.contains_key("b"));
        let t = tree(
            r#"<scene version="3.0.0"><bsdf type="diffuse" id="a"/><bsdf type="diffuse" id="a"/></scene>"#,
        )
        .unwrap();
        let err = collect_ids(&t).unwrap_err().to_string();
        assert!(err.contains("duplicate id \"a\""), "{err}");
    }
}
