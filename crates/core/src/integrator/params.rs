//! Typed, validated integrator parameters. Values come from the scene file and from
//! `--set name=value`; each integrator takes the names it knows, and any left over is an
//! error naming where it came from (a misspelt parameter must never be ignored).
//!
//! Each integrator declares its parameters in a table of [`ParamSpec`] (name, type,
//! default, range, one-line doc). The same table reads the values ([`Params::read`], with
//! the range errors), prints `parallax render --help-integrator NAME` and writes the
//! README's parameter lists ([`markdown_table`]), so the three cannot drift apart.

use std::cell::Cell;
use std::fmt;

#[derive(Clone, Debug, PartialEq)]
pub enum ParamValue {
    Integer(i64),
    Float(f64),
    Boolean(bool),
    String(String),
}

impl fmt::Display for ParamValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParamValue::Integer(v) => write!(f, "{v}"),
            ParamValue::Float(v) => write!(f, "{v}"),
            ParamValue::Boolean(v) => write!(f, "{v}"),
            ParamValue::String(v) => write!(f, "\"{v}\""),
        }
    }
}

impl ParamValue {
    /// Reads a command-line value: integer, then float, then boolean, else string.
    pub fn parse_cli(text: &str) -> ParamValue {
        if let Ok(i) = text.parse::<i64>() {
            ParamValue::Integer(i)
        } else if let Ok(x) = text.parse::<f64>() {
            ParamValue::Float(x)
        } else if text == "true" || text == "false" {
            ParamValue::Boolean(text == "true")
        } else {
            ParamValue::String(text.to_string())
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum ParamError {
    #[error("{origin}: unknown parameter '{name}' for integrator '{integrator}' (known: {known})")]
    Unknown { origin: String, name: String, integrator: String, known: String },
    #[error("{origin}: parameter '{name}' expects {expected}, got {got}")]
    WrongType { origin: String, name: String, expected: &'static str, got: String },
    #[error("{origin}: parameter '{name}' = {got}: {why}")]
    OutOfRange { origin: String, name: String, got: String, why: String },
    #[error("unknown integrator '{0}' (available: {1})")]
    UnknownIntegrator(String, String),
    /// Photon-map or cache files the method cannot use.
    #[error("{0}")]
    Files(String),
}

/// The values a number parameter may take.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    pub min: f64,
    /// `min` itself is excluded.
    pub min_open: bool,
    pub max: f64,
    /// `max` itself is excluded.
    pub max_open: bool,
}

impl Range {
    /// min ≤ v ≤ max.
    pub const fn closed(min: f64, max: f64) -> Self {
        Range { min, min_open: false, max, max_open: false }
    }
    /// min < v ≤ max.
    pub const fn above(min: f64, max: f64) -> Self {
        Range { min, min_open: true, max, max_open: false }
    }
    /// min ≤ v < max.
    pub const fn below(min: f64, max: f64) -> Self {
        Range { min, min_open: false, max, max_open: true }
    }

    pub fn contains(&self, v: f64) -> bool {
        let above = if self.min_open { v > self.min } else { v >= self.min };
        let below = if self.max_open { v < self.max } else { v <= self.max };
        above && below
    }

    /// "between 1 and 1000", "in (0, 1]", "at least 0".
    pub fn describe(&self) -> String {
        let num = |x: f64| {
            if x == x.trunc() && x.abs() < 1e15 {
                format!("{}", x as i64)
            } else {
                format!("{x}")
            }
        };
        // A bound at a type's limit is no bound a user meets.
        if self.max >= i32::MAX as f64 {
            let op = if self.min_open { "above" } else { "at least" };
            return format!("{op} {}", num(self.min));
        }
        if !self.min_open && !self.max_open {
            return format!("between {} and {}", num(self.min), num(self.max));
        }
        let (l, r) = (if self.min_open { "(" } else { "[" }, if self.max_open { ")" } else { "]" });
        format!("in {l}{}, {}{r}", num(self.min), num(self.max))
    }
}

/// What values a parameter takes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ParamKind {
    Integer(Range),
    Float(Range),
    Boolean,
    /// One of these words.
    Choice(&'static [&'static str]),
}

/// One row of an integrator's parameter table.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamSpec {
    pub name: &'static str,
    pub kind: ParamKind,
    /// The value when none is given (its type is the parameter's).
    pub default: ParamValue,
    /// What the parameter does, one line.
    pub doc: &'static str,
}

impl ParamSpec {
    pub fn integer(name: &'static str, default: i64, range: Range, doc: &'static str) -> Self {
        ParamSpec { name, kind: ParamKind::Integer(range), default: ParamValue::Integer(default), doc }
    }
    pub fn float(name: &'static str, default: f64, range: Range, doc: &'static str) -> Self {
        ParamSpec { name, kind: ParamKind::Float(range), default: ParamValue::Float(default), doc }
    }
    pub fn boolean(name: &'static str, default: bool, doc: &'static str) -> Self {
        ParamSpec { name, kind: ParamKind::Boolean, default: ParamValue::Boolean(default), doc }
    }
    pub fn choice(
        name: &'static str,
        default: &'static str,
        choices: &'static [&'static str],
        doc: &'static str,
    ) -> Self {
        ParamSpec { name, kind: ParamKind::Choice(choices), default: ParamValue::String(default.into()), doc }
    }

    /// The same parameter with another default (a method whose default differs).
    pub fn with_default(mut self, default: ParamValue) -> Self {
        self.default = default;
        self
    }

    /// The type and range as the tables show them.
    pub fn values(&self) -> String {
        match &self.kind {
            ParamKind::Integer(r) => format!("integer, {}", r.describe()),
            ParamKind::Float(r) => format!("number, {}", r.describe()),
            ParamKind::Boolean => "true or false".to_string(),
            ParamKind::Choice(c) => c.iter().map(|w| format!("`{w}`")).collect::<Vec<_>>().join(", "),
        }
    }
}

/// A Markdown table of `specs`: parameter, default, values, meaning.
pub fn markdown_table(specs: &[ParamSpec]) -> String {
    let mut out = String::from("| parameter | default | values | meaning |\n|---|---|---|---|\n");
    for p in specs {
        let default = match &p.default {
            ParamValue::String(s) => format!("`{s}`"),
            v => v.to_string(),
        };
        out.push_str(&format!("| `{}` | {} | {} | {} |\n", p.name, default, p.values(), p.doc));
    }
    out
}

/// The table as `--help-integrator` prints it: each parameter with its default and values,
/// its meaning on the next line.
pub fn text_table(specs: &[ParamSpec]) -> String {
    let width = specs.iter().map(|p| p.name.len()).max().unwrap_or(0);
    let mut out = String::new();
    for p in specs {
        out.push_str(&format!(
            "  {:<width$}  default {}; {}\n",
            p.name,
            p.default,
            p.values(),
            width = width
        ));
        out.push_str(&format!("  {:<width$}  {}\n", "", p.doc, width = width));
    }
    out
}

struct Entry {
    name: String,
    value: ParamValue,
    origin: String,
    used: Cell<bool>,
}

/// Parameters for one integrator. Later entries override earlier ones of the same name
/// (so `--set` overrides the scene file).
#[derive(Default)]
pub struct Params {
    integrator: String,
    known: Vec<&'static str>,
    entries: Vec<Entry>,
}

impl Params {
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a value; `origin` says where it came from ("--set", "scene.xml:12:5").
    pub fn push(&mut self, name: &str, value: ParamValue, origin: impl Into<String>) {
        self.entries.push(Entry {
            name: name.to_string(),
            value,
            origin: origin.into(),
            used: Cell::new(false),
        });
    }

    pub fn set_integrator(&mut self, name: &str) {
        self.integrator = name.to_string();
    }

    fn lookup(&mut self, name: &'static str) -> Option<&Entry> {
        self.known.push(name);
        let mut found = None;
        for e in self.entries.iter().filter(|e| e.name == name) {
            e.used.set(true);
            found = Some(e);
        }
        found
    }

    pub fn integer(&mut self, name: &'static str, default: i64) -> Result<i64, ParamError> {
        match self.lookup(name) {
            None => Ok(default),
            Some(Entry { value: ParamValue::Integer(v), .. }) => Ok(*v),
            Some(e) => Err(ParamError::WrongType {
                origin: e.origin.clone(),
                name: name.into(),
                expected: "an integer",
                got: e.value.to_string(),
            }),
        }
    }

    pub fn float(&mut self, name: &'static str, default: f64) -> Result<f64, ParamError> {
        match self.lookup(name) {
            None => Ok(default),
            Some(Entry { value: ParamValue::Float(v), .. }) if v.is_finite() => Ok(*v),
            Some(Entry { value: ParamValue::Integer(v), .. }) => Ok(*v as f64),
            Some(e) => Err(ParamError::WrongType {
                origin: e.origin.clone(),
                name: name.into(),
                expected: "a finite number",
                got: e.value.to_string(),
            }),
        }
    }

    pub fn boolean(&mut self, name: &'static str, default: bool) -> Result<bool, ParamError> {
        match self.lookup(name) {
            None => Ok(default),
            Some(Entry { value: ParamValue::Boolean(v), .. }) => Ok(*v),
            Some(e) => Err(ParamError::WrongType {
                origin: e.origin.clone(),
                name: name.into(),
                expected: "true or false",
                got: e.value.to_string(),
            }),
        }
    }

    /// One of `options` (a string parameter with a fixed set of values).
    pub fn choice(
        &mut self,
        name: &'static str,
        options: &[&'static str],
        default: &'static str,
    ) -> Result<&'static str, ParamError> {
        match self.lookup(name) {
            None => Ok(default),
            Some(Entry { value: ParamValue::String(v), .. }) if options.contains(&v.as_str()) => {
                Ok(options.iter().find(|o| **o == v.as_str()).copied().unwrap_or(default))
            }
            Some(e) => Err(ParamError::WrongType {
                origin: e.origin.clone(),
                name: name.into(),
                expected: "one of the listed values",
                got: format!("{} (expected one of: {})", e.value, options.join(", ")),
            }),
        }
    }

    /// The value of `spec`'s parameter (its default when not given), checked against its
    /// type and range.
    pub fn read(&mut self, spec: &ParamSpec) -> Result<ParamValue, ParamError> {
        Ok(match spec.kind {
            ParamKind::Integer(_) => ParamValue::Integer(self.read_integer(spec)?),
            ParamKind::Float(_) => ParamValue::Float(self.read_float(spec)?),
            ParamKind::Boolean => ParamValue::Boolean(self.read_boolean(spec)?),
            ParamKind::Choice(_) => ParamValue::String(self.read_choice(spec)?.to_string()),
        })
    }

    /// An integer parameter read by its spec, within its range.
    pub fn read_integer(&mut self, spec: &ParamSpec) -> Result<i64, ParamError> {
        let (ParamKind::Integer(range), ParamValue::Integer(default)) = (&spec.kind, &spec.default) else {
            unreachable!("`{}` is not an integer parameter with an integer default", spec.name)
        };
        let v = self.integer(spec.name, *default)?;
        self.in_range(spec.name, range, v as f64)?;
        Ok(v)
    }

    /// A number parameter read by its spec, within its range.
    pub fn read_float(&mut self, spec: &ParamSpec) -> Result<f64, ParamError> {
        let (ParamKind::Float(range), ParamValue::Float(default)) = (&spec.kind, &spec.default) else {
            unreachable!("`{}` is not a number parameter with a number default", spec.name)
        };
        let v = self.float(spec.name, *default)?;
        self.in_range(spec.name, range, v)?;
        Ok(v)
    }

    /// A boolean parameter read by its spec.
    pub fn read_boolean(&mut self, spec: &ParamSpec) -> Result<bool, ParamError> {
        let (ParamKind::Boolean, ParamValue::Boolean(default)) = (&spec.kind, &spec.default) else {
            unreachable!("`{}` is not a boolean parameter with a boolean default", spec.name)
        };
        self.boolean(spec.name, *default)
    }

    /// A choice parameter read by its spec: one of its words.
    pub fn read_choice(&mut self, spec: &ParamSpec) -> Result<&'static str, ParamError> {
        let (ParamKind::Choice(options), ParamValue::String(default)) = (&spec.kind, &spec.default) else {
            unreachable!("`{}` is not a choice parameter with a word default", spec.name)
        };
        let default = options.iter().find(|o| **o == default.as_str()).copied().unwrap_or(options[0]);
        self.choice(spec.name, options, default)
    }

    fn in_range(&self, name: &'static str, range: &Range, v: f64) -> Result<(), ParamError> {
        if range.contains(v) {
            Ok(())
        } else {
            Err(self.out_of_range(name, format!("must be {}", range.describe())))
        }
    }

    /// The names read so far, in order (each once).
    pub fn known(&self) -> Vec<&'static str> {
        let mut seen = Vec::new();
        for k in &self.known {
            if !seen.contains(k) {
                seen.push(*k);
            }
        }
        seen
    }

    /// An error for a value that has the right type but is out of range.
    pub fn out_of_range(&self, name: &'static str, why: impl Into<String>) -> ParamError {
        let e = self.entries.iter().rev().find(|e| e.name == name);
        ParamError::OutOfRange {
            origin: e.map(|e| e.origin.clone()).unwrap_or_default(),
            name: name.into(),
            got: e.map(|e| e.value.to_string()).unwrap_or_default(),
            why: why.into(),
        }
    }

    /// Fails on the first parameter no one asked for.
    pub fn finish(&self) -> Result<(), ParamError> {
        match self.entries.iter().find(|e| !e.used.get()) {
            None => Ok(()),
            Some(e) => Err(ParamError::Unknown {
                origin: e.origin.clone(),
                name: e.name.clone(),
                integrator: self.integrator.clone(),
                known: self.known.join(", "),
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn later_values_override_and_unknown_names_fail() {
        let mut p = Params::new();
        p.push("max_depth", ParamValue::Integer(6), "scene.xml:3:4");
        p.push("max_depth", ParamValue::Integer(-1), "--set");
        p.push("max_deph", ParamValue::Integer(2), "--set");
        assert_eq!(p.integer("max_depth", 0).unwrap(), -1);
        let err = p.finish().unwrap_err().to_string();
        assert!(err.contains("max_deph") && err.contains("--set"), "{err}");
    }

    #[test]
    fn wrong_types_are_errors() {
        let mut p = Params::new();
        p.push("max_depth", ParamValue::parse_cli("abc"), "--set");
        assert!(p.integer("max_depth", 0).is_err());
        let mut p = Params::new();
        p.push("x", ParamValue::parse_cli("2"), "--set");
        assert_eq!(p.float("x", 0.0).unwrap(), 2.0);
    }

    #[test]
    fn choices_accept_only_their_options() {
        let mut p = Params::new();
        p.push("far_rays", ParamValue::parse_cli("skip"), "--set");
        assert_eq!(p.choice("far_rays", &["discard", "skip"], "discard").unwrap(), "skip");
        let mut p = Params::new();
        p.push("far_rays", ParamValue::parse_cli("sikp"), "--set");
        let err = p.choice("far_rays", &["discard", "skip"], "discard").unwrap_err().to_string();
        assert!(err.contains("sikp") && err.contains("discard, skip"), "{err}");
    }
}
