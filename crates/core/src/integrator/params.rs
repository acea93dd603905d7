//! Typed, validated integrator parameters. Values come from the scene file and from
//! `--set name=value`; each integrator takes the names it knows, and any left over is an
//! error naming where it came from (a misspelt parameter must never be ignored).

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
