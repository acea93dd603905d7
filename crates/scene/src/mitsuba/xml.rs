//! Stage 1 of the Mitsuba pipeline: XML text to a small element tree with source locations.
//!
//! `roxmltree` parses (its errors carry line:column); every element and every attribute
//! keeps its [`SourceLoc`] (attributes point at their value, so "bad number" errors land on
//! the number). Comments, text and processing instructions are dropped.
//!
//! ```xml
//! <float name="fov" value="39.3"/>   <!-- Element { tag: "float", attrs: [name, value], .. } -->
//! ```

use std::path::PathBuf;
use std::sync::Arc;

use crate::description::{SceneError, SourceLoc};

/// Deeper nesting than this is rejected (no real scene comes close).
const MAX_DEPTH: usize = 128;

#[derive(Clone, Debug)]
pub(crate) struct Attr {
    pub name: String,
    pub value: String,
    pub loc: SourceLoc,
}

#[derive(Clone, Debug)]
pub(crate) struct Element {
    pub tag: String,
    pub attrs: Vec<Attr>,
    pub children: Vec<Element>,
    pub loc: SourceLoc,
    /// The file declared a Mitsuba version below 2.0 (camelCase names, `lookAt`).
    /// Set by the resolve stage.
    pub legacy: bool,
}

impl Element {
    pub fn attr(&self, name: &str) -> Option<&Attr> {
        self.attrs.iter().find(|a| a.name == name)
    }

    pub fn value(&self, name: &str) -> Option<&str> {
        self.attr(name).map(|a| a.value.as_str())
    }

    /// Errors unless every attribute is in `allowed` and every one in `required` is present.
    pub fn check_attrs(&self, required: &[&str], allowed: &[&str]) -> Result<(), SceneError> {
        for a in &self.attrs {
            if !required.contains(&a.name.as_str()) && !allowed.contains(&a.name.as_str()) {
                let mut expected: Vec<&str> = required.iter().chain(allowed).copied().collect();
                expected.sort_unstable();
                return Err(SceneError::at(
                    &a.loc,
                    format!(
                        "unexpected attribute '{}' on <{}> (expected: {})",
                        a.name,
                        self.tag,
                        expected.join(", ")
                    ),
                ));
            }
        }
        for r in required {
            if self.attr(r).is_none() {
                return Err(SceneError::at(
                    &self.loc,
                    format!("<{}> is missing the required attribute '{r}'", self.tag),
                ));
            }
        }
        Ok(())
    }

    /// The value of a required attribute (call `check_attrs` first for the message).
    pub fn required(&self, name: &str) -> Result<&Attr, SceneError> {
        self.attr(name).ok_or_else(|| {
            SceneError::at(&self.loc, format!("<{}> is missing the required attribute '{name}'", self.tag))
        })
    }
}

/// Parses `text` (the contents of `file`) into its root element.
pub(crate) fn parse(text: &str, file: &Arc<PathBuf>) -> Result<Element, SceneError> {
    let options = roxmltree::ParsingOptions { allow_dtd: true, ..Default::default() };
    let doc = roxmltree::Document::parse_with_options(text, options).map_err(|e| {
        let pos = e.pos();
        let text = e.to_string();
        let suffix = format!(" at {}:{}", pos.row, pos.col);
        let text = text.strip_suffix(&suffix).unwrap_or(&text);
        SceneError::At {
            loc: SourceLoc { file: file.clone(), line: pos.row, column: pos.col },
            message: format!("malformed XML: {text}"),
        }
    })?;
    // roxmltree's `text_pos_at` scans from the start of the text on every call; a table of
    // line starts makes locating thousands of elements cheap. Columns count characters.
    let line_starts: Vec<usize> =
        std::iter::once(0).chain(text.match_indices('\n').map(|(i, _)| i + 1)).collect();
    let loc_at = |pos: usize| {
        let line = line_starts.partition_point(|&s| s <= pos).max(1);
        let start = line_starts[line - 1];
        let column = text.get(start..pos).map_or(1, |t| t.chars().count() + 1);
        SourceLoc { file: file.clone(), line: line as u32, column: column as u32 }
    };
    convert(doc.root_element(), &loc_at, 0)
}

fn convert(
    node: roxmltree::Node,
    loc_at: &dyn Fn(usize) -> SourceLoc,
    depth: usize,
) -> Result<Element, SceneError> {
    let loc = loc_at(node.range().start);
    if depth > MAX_DEPTH {
        return Err(SceneError::at(&loc, format!("elements nested more than {MAX_DEPTH} deep")));
    }
    let attrs = node
        .attributes()
        .map(|a| Attr {
            name: a.name().to_string(),
            value: a.value().to_string(),
            loc: loc_at(a.range_value().start),
        })
        .collect();
    let mut children = Vec::new();
    for child in node.children().filter(|c| c.is_element()) {
        children.push(convert(child, loc_at, depth + 1)?);
    }
    Ok(Element { tag: node.tag_name().name().to_string(), attrs, children, loc, legacy: false })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file() -> Arc<PathBuf> {
        Arc::new(PathBuf::from("t.xml"))
    }

    #[test]
    fn keeps_locations() {
        let e = parse("<scene version=\"3.0.0\">\n  <float name=\"fov\" value=\"45\"/>\n</scene>", &file())
            .unwrap();
        assert_eq!(e.tag, "scene");
        let f = &e.children[0];
        assert_eq!((f.loc.line, f.loc.column), (2, 3));
        let v = f.attr("value").unwrap();
        assert_eq!((v.loc.line, v.loc.column), (2, 28));
    }

    #[test]
    fn malformed_xml_is_located() {
        let err = parse("<scene version=\"3.0.0\">\n  <float name=\"fov\" value=\"45\">\n</scene>", &file())
            .unwrap_err();
        let msg = err.to_string();
        assert!(msg.starts_with("t.xml:3:"), "{msg}");
        assert!(msg.contains("malformed XML"), "{msg}");
    }

    #[test]
    fn attribute_checks() {
        let e = parse("<float name=\"a\" valeu=\"1\"/>", &file()).unwrap();
        let err = e.check_attrs(&["name", "value"], &[]).unwrap_err().to_string();
        assert!(err.contains("unexpected attribute 'valeu'"), "{err}");
        let e = parse("<float name=\"a\"/>", &file()).unwrap();
        let err = e.check_attrs(&["name", "value"], &[]).unwrap_err().to_string();
        assert!(err.starts_with("t.xml:1:1") && err.contains("'value'"), "{err}");
    }
}
