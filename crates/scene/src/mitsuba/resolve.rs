//! Stage 2 of the Mitsuba pipeline: everything that rewrites the element tree before any
//! plugin is looked at.
//!
//! - `<default name="spp" value="64"/>` declares a parameter (a `-D spp=256` define from
//!   [`LoadOptions::defines`] overrides it; of two defaults, the first wins, as in Mitsuba).
//! - `$name` in any attribute value is replaced by the parameter's value, in document order
//!   (a default must come before its first use); `\$` is a literal dollar sign; an
//!   undefined `$name` is an error at its attribute.
//! - `<include filename="fragments/base.xml"/>` splices in another file (relative to the
//!   including file's folder, then to the main scene's folder). An included `<scene>`
//!   contributes its children; an included single object is inserted as it is. Include
//!   cycles and more than 16 nested includes are errors.
//! - Files with `version` below 2.0 (Mitsuba 0.x) are upgraded as Mitsuba 3 does:
//!   camelCase parameter names become snake_case (`fovAxis` → `fov_axis`, `toWorld` →
//!   `to_world`, `intIOR` → `int_ior`) and the `lookAt` tag becomes `lookat`.
//!
//! ```xml
//! <scene version="3.0.0">
//!     <default name="res" value="256"/>
//!     <include filename="fragments/base.xml"/>
//!     <integer name="width" value="$res"/>
//! </scene>
//! ```
//!
//! [`LoadOptions::defines`]: crate::LoadOptions::defines

use std::path::{Component, Path, PathBuf};
use std::sync::Arc;

use crate::description::{SceneError, SourceLoc};
use crate::mitsuba::xml::{self, Element};
use crate::source::{self, FileSource};

const MAX_INCLUDE_DEPTH: usize = 16;
/// Substitution results longer than this are refused (defaults that expand each other
/// could otherwise grow exponentially).
const MAX_VALUE_LEN: usize = 1 << 24;

struct Param {
    name: String,
    value: String,
    from_define: bool,
    used: bool,
}

/// The resolved scene: the `<scene>` element, plus defines that nothing used.
#[derive(Debug)]
pub(crate) struct Resolved {
    pub root: Element,
    pub unused_defines: Vec<String>,
}

struct Resolver<'a> {
    files: &'a dyn FileSource,
    main_dir: PathBuf,
    params: Vec<Param>,
    /// Files being included, outermost first (for cycle detection).
    stack: Vec<PathBuf>,
}

/// Mitsuba's camelCase → snake_case rule: an uppercase letter after a lowercase one starts a
/// new word; a run of uppercase letters stays in that word (`intIOR` → `int_ior`).
pub(crate) fn camel_to_snake(name: &str) -> String {
    let chars: Vec<char> = name.chars().collect();
    let mut out = String::with_capacity(name.len() + 4);
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        if i > 0 && chars[i - 1].is_ascii_lowercase() && c.is_ascii_uppercase() {
            out.push('_');
            out.push(c.to_ascii_lowercase());
            while i + 1 < chars.len() && chars[i + 1].is_ascii_uppercase() {
                i += 1;
                out.push(chars[i].to_ascii_lowercase());
            }
        } else {
            out.push(c);
        }
        i += 1;
    }
    out
}

/// Parses a `version` attribute ("0.6.0", "3.0.0") into (major, minor, patch).
fn parse_version(v: &str) -> Option<(u32, u32, u32)> {
    let parts: Vec<&str> = v.trim().split('.').collect();
    if parts.is_empty() || parts.len() > 3 {
        return None;
    }
    let mut n = [0u32; 3];
    for (k, p) in parts.iter().enumerate() {
        n[k] = p.parse().ok()?;
    }
    Some((n[0], n[1], n[2]))
}

/// Removes `.` and resolves `..` without touching the file system.
fn normalize(p: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in p.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                if !out.pop() {
                    out.push("..");
                }
            }
            other => out.push(other.as_os_str()),
        }
    }
    out
}

/// Reads, parses and resolves the scene file at `path`.
pub(crate) fn resolve(
    files: &dyn FileSource,
    path: &Path,
    defines: &[(String, String)],
) -> Result<Resolved, SceneError> {
    let mut params: Vec<Param> = Vec::new();
    for (name, value) in defines {
        params.retain(|p| p.name != *name);
        params.push(Param { name: name.clone(), value: value.clone(), from_define: true, used: false });
    }
    let main_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let mut r = Resolver { files, main_dir, params, stack: vec![normalize(path)] };
    let text = files
        .read_text(path)
        .map_err(|e| SceneError::file(path, format!("cannot read the scene file: {e}")))?;
    let file = Arc::new(path.to_path_buf());
    let root = xml::parse(&text, &file)?;
    if root.tag != "scene" {
        return Err(SceneError::at(
            &root.loc,
            format!("the root element must be <scene>, not <{}>", root.tag),
        ));
    }
    let legacy = r.file_version(&root)?;
    let mut resolved = r.process(root, legacy, path)?;
    let root = resolved.pop().ok_or_else(|| SceneError::file(path, "empty scene"))?;
    let unused_defines = r
        .params
        .iter()
        .filter(|p| p.from_define && !p.used)
        .map(|p| format!("{}={}", p.name, p.value))
        .collect();
    Ok(Resolved { root, unused_defines })
}

impl Resolver<'_> {
    /// Whether the file whose root is `root` is a Mitsuba 0.x file.
    fn file_version(&mut self, root: &Element) -> Result<bool, SceneError> {
        let attr = root.attr("version").ok_or_else(|| {
            SceneError::at(
                &root.loc,
                format!("<{}> needs a version attribute, e.g. version=\"3.0.0\"", root.tag),
            )
        })?;
        let value = self.substitute(&attr.value, &attr.loc)?;
        let (major, _, _) = parse_version(&value).ok_or_else(|| {
            SceneError::at(
                &attr.loc,
                format!("invalid version '{value}' (expected e.g. \"0.6.0\" or \"3.0.0\")"),
            )
        })?;
        Ok(major < 2)
    }

    fn substitute(&mut self, value: &str, loc: &SourceLoc) -> Result<String, SceneError> {
        if !value.contains('$') {
            return Ok(value.to_string());
        }
        let mut out = String::with_capacity(value.len());
        let mut rest = value;
        while let Some(pos) = rest.find(['$', '\\']) {
            out.push_str(&rest[..pos]);
            let tail = &rest[pos..];
            if let Some(after) = tail.strip_prefix("\\$") {
                out.push('$');
                rest = after;
                continue;
            }
            if let Some(after) = tail.strip_prefix('\\') {
                out.push('\\');
                rest = after;
                continue;
            }
            let after = &tail[1..];
            // The longest parameter name that the text continues with, as Mitsuba does.
            let best = self
                .params
                .iter_mut()
                .filter(|p| !p.name.is_empty() && after.starts_with(p.name.as_str()))
                .max_by_key(|p| p.name.len());
            match best {
                Some(p) => {
                    p.used = true;
                    if out.len() + p.value.len() > MAX_VALUE_LEN {
                        return Err(SceneError::at(
                            loc,
                            "parameter substitution gives a value longer than 16 MiB",
                        ));
                    }
                    out.push_str(&p.value);
                    rest = &after[p.name.len()..];
                }
                None => {
                    let ident: String =
                        after.chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '_').collect();
                    let known: Vec<&str> = self.params.iter().map(|p| p.name.as_str()).collect();
                    return Err(SceneError::at(
                        loc,
                        format!(
                            "undefined parameter ${ident} (declare it with <default name=\"{ident}\" value=\"...\"/> \
                             or pass -D {ident}=...; defined: {})",
                            if known.is_empty() { "none".to_string() } else { known.join(", ") }
                        ),
                    ));
                }
            }
        }
        out.push_str(rest);
        Ok(out)
    }

    /// Resolves one element of the file at `file_path`; returns what replaces it
    /// (nothing for `<default>`, the included elements for `<include>`).
    fn process(
        &mut self,
        mut el: Element,
        legacy: bool,
        file_path: &Path,
    ) -> Result<Vec<Element>, SceneError> {
        for i in 0..el.attrs.len() {
            let (value, loc) = (el.attrs[i].value.clone(), el.attrs[i].loc.clone());
            el.attrs[i].value = self.substitute(&value, &loc)?;
        }
        el.legacy = legacy;
        if legacy {
            if el.tag == "lookAt" {
                el.tag = "lookat".into();
            }
            if el.tag != "default" {
                for a in el.attrs.iter_mut().filter(|a| a.name == "name") {
                    a.value = camel_to_snake(&a.value);
                }
            }
        }
        match el.tag.as_str() {
            "default" => {
                el.check_attrs(&["name", "value"], &[])?;
                let name = el.required("name")?.value.clone();
                if name.is_empty() {
                    return Err(SceneError::at(&el.loc, "<default> needs a non-empty name"));
                }
                if !self.params.iter().any(|p| p.name == name) {
                    let value = el.required("value")?.value.clone();
                    self.params.push(Param { name, value, from_define: false, used: true });
                }
                Ok(Vec::new())
            }
            "include" => self.include(&el, file_path),
            _ => {
                let children = std::mem::take(&mut el.children);
                for child in children {
                    let replaced = self.process(child, legacy, file_path)?;
                    el.children.extend(replaced);
                }
                Ok(vec![el])
            }
        }
    }

    fn include(&mut self, el: &Element, file_path: &Path) -> Result<Vec<Element>, SceneError> {
        el.check_attrs(&["filename"], &["name"])?;
        let attr = el.required("filename")?;
        let here = file_path.parent().unwrap_or(Path::new(""));
        let path = source::resolve(self.files, &attr.value, &[here, &self.main_dir]).map_err(|tried| {
            let tried: Vec<String> = tried.iter().map(|p| p.display().to_string()).collect();
            SceneError::at(
                &attr.loc,
                format!("included file '{}' not found (looked for {})", attr.value, tried.join(", ")),
            )
        })?;
        let key = normalize(&path);
        if self.stack.contains(&key) {
            let chain: Vec<String> =
                self.stack.iter().chain([&key]).map(|p| p.display().to_string()).collect();
            return Err(SceneError::at(&el.loc, format!("include cycle: {}", chain.join(" -> "))));
        }
        if self.stack.len() > MAX_INCLUDE_DEPTH {
            return Err(SceneError::at(
                &el.loc,
                format!("includes nested more than {MAX_INCLUDE_DEPTH} deep"),
            ));
        }
        let text = self.files.read_text(&path).map_err(|e| {
            SceneError::at(&attr.loc, format!("cannot read included file '{}': {e}", path.display()))
        })?;
        let file = Arc::new(path.clone());
        let root = xml::parse(&text, &file)?;
        self.stack.push(key);
        let legacy = self.file_version(&root)?;
        let is_scene = root.tag == "scene";
        let mut out = self.process(root, legacy, &path)?;
        self.stack.pop();
        if is_scene {
            Ok(out.pop().map(|scene| scene.children).unwrap_or_default())
        } else {
            // A single object: the include's `name` (if any) becomes the object's name.
            if let (Some(name), Some(obj)) = (el.attr("name"), out.first_mut()) {
                obj.attrs.retain(|a| a.name != "name" && a.name != "version");
                obj.attrs.push(name.clone());
            } else if let Some(obj) = out.first_mut() {
                obj.attrs.retain(|a| a.name != "version");
            }
            Ok(out)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::source::MemFiles;

    fn run(files: &MemFiles, defines: &[(&str, &str)]) -> Result<Resolved, SceneError> {
        let defines: Vec<(String, String)> =
            defines.iter().map(|(a, b)| (a.to_string(), b.to_string())).collect();
        resolve(files, Path::new("/s/main.xml"), &defines)
    }

    fn value_of(root: &Element, i: usize) -> String {
        root.children[i].value("value").unwrap().to_string()
    }

    #[test]
    fn camel_case_mapping() {
        for (a, b) in [
            ("fovAxis", "fov_axis"),
            ("maxDepth", "max_depth"),
            ("sampleCount", "sample_count"),
            ("faceNormals", "face_normals"),
            ("flipNormals", "flip_normals"),
            ("toWorld", "to_world"),
            ("nearClip", "near_clip"),
            ("intIOR", "int_ior"),
            ("diffuseReflectance", "diffuse_reflectance"),
            ("fov", "fov"),
            ("sample_count", "sample_count"),
        ] {
            assert_eq!(camel_to_snake(a), b);
        }
    }

    #[test]
    fn defaults_defines_and_substitution() {
        let files = MemFiles::default().with(
            "/s/main.xml",
            r#"<scene version="3.0.0">
                <default name="spp" value="64"/>
                <default name="spp" value="1"/>
                <default name="res" value="256"/>
                <integer name="a" value="$spp"/>
                <integer name="b" value="$res"/>
                <string name="c" value="\$spp $res-x"/>
            </scene>"#,
        );
        let r = run(&files, &[]).unwrap();
        assert_eq!(r.root.children.len(), 3);
        assert_eq!(value_of(&r.root, 0), "64");
        assert_eq!(value_of(&r.root, 1), "256");
        assert_eq!(value_of(&r.root, 2), "$spp 256-x");
        let r = run(&files, &[("spp", "512"), ("unused", "1")]).unwrap();
        assert_eq!(value_of(&r.root, 0), "512");
        assert_eq!(r.unused_defines, vec!["unused=1".to_string()]);
    }

    #[test]
    fn undefined_parameter_is_located() {
        let files = MemFiles::default().with(
            "/s/main.xml",
            "<scene version=\"3.0.0\">\n    <integer name=\"a\" value=\"$nope\"/>\n</scene>",
        );
        let err = run(&files, &[]).unwrap_err().to_string();
        assert!(err.starts_with("/s/main.xml:2:30: undefined parameter $nope"), "{err}");
        // A default declared after its use does not count (document order, as Mitsuba).
        let files = MemFiles::default().with(
            "/s/main.xml",
            "<scene version=\"3.0.0\"><integer name=\"a\" value=\"$x\"/><default name=\"x\" value=\"1\"/></scene>",
        );
        assert!(run(&files, &[]).is_err());
    }

    #[test]
    fn includes_splice_and_detect_cycles() {
        let files = MemFiles::default()
            .with("/s/main.xml", r#"<scene version="3.0.0"><include filename="frag/a.xml"/><float name="z" value="1"/></scene>"#)
            .with("/s/frag/a.xml", r#"<scene version="0.6.0"><float name="nearClip" value="$n"/><include filename="b.xml"/></scene>"#)
            .with("/s/frag/b.xml", r#"<bsdf version="3.0.0" type="diffuse" id="x"/>"#);
        let r = run(&files, &[("n", "2")]).unwrap();
        let tags: Vec<&str> = r.root.children.iter().map(|c| c.tag.as_str()).collect();
        assert_eq!(tags, ["float", "bsdf", "float"]);
        // camelCase upgraded in the 0.6 file only
        assert_eq!(r.root.children[0].value("name"), Some("near_clip"));
        assert!(r.root.children[0].legacy && !r.root.children[2].legacy);
        assert_eq!(r.root.children[1].loc.file.as_path(), Path::new("/s/frag/b.xml"));

        let files = MemFiles::default()
            .with("/s/main.xml", r#"<scene version="3.0.0"><include filename="a.xml"/></scene>"#)
            .with("/s/a.xml", r#"<scene version="3.0.0"><include filename="./main.xml"/></scene>"#);
        let err = run(&files, &[]).unwrap_err().to_string();
        assert!(err.contains("include cycle"), "{err}");

        let files = MemFiles::default()
            .with("/s/main.xml", r#"<scene version="3.0.0"><include filename="gone.xml"/></scene>"#);
        let err = run(&files, &[]).unwrap_err().to_string();
        assert!(err.starts_with("/s/main.xml:1:43") && err.contains("'gone.xml' not found"), "{err}");
    }

    #[test]
    fn version_is_required() {
        let files = MemFiles::default().with("/s/main.xml", "<scene><shape type=\"cube\"/></scene>");
        assert!(run(&files, &[]).unwrap_err().to_string().contains("version"));
        let files = MemFiles::default().with("/s/main.xml", "<scene version=\"three\"/>");
        assert!(run(&files, &[]).unwrap_err().to_string().contains("invalid version"));
        let files = MemFiles::default().with("/s/main.xml", "<scene version=\"0.5.0\"><lookAt/></scene>");
        assert_eq!(run(&files, &[]).unwrap().root.children[0].tag, "lookat");
    }
}
