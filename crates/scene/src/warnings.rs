//! Warnings gathered while parsing, with "one warning per kind".
//!
//! A scene with 754 unsupported BSDFs should say so once, not 754 times: [`Warnings::once`]
//! keeps the first message of each kind and counts the rest, and [`Warnings::finish`]
//! appends "(N more like this)" to it.
//!
//! ```ignore
//! warnings.once("bsdf:roughplastic", || format!("{loc}: unsupported bsdf ..."));
//! ```

use std::collections::HashMap;

#[derive(Default)]
pub(crate) struct Warnings {
    list: Vec<String>,
    /// kind -> (index into `list`, number of further occurrences)
    kinds: HashMap<String, (usize, usize)>,
}

impl Warnings {
    /// A warning that is always reported.
    pub fn push(&mut self, message: impl Into<String>) {
        self.list.push(message.into());
    }

    /// A warning reported once per `kind`; later occurrences are only counted.
    pub fn once(&mut self, kind: &str, message: impl FnOnce() -> String) {
        if let Some(entry) = self.kinds.get_mut(kind) {
            entry.1 += 1;
            return;
        }
        self.kinds.insert(kind.to_string(), (self.list.len(), 0));
        self.list.push(message());
    }

    pub fn finish(mut self) -> Vec<String> {
        for (index, more) in self.kinds.values() {
            if *more > 0 {
                let s = &mut self.list[*index];
                s.push_str(&format!(" ({more} more like this)"));
            }
        }
        self.list
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn once_per_kind_counts_the_rest() {
        let mut w = Warnings::default();
        w.once("a", || "first a".into());
        w.push("plain");
        w.once("a", || "second a".into());
        w.once("a", || "third a".into());
        w.once("b", || "first b".into());
        assert_eq!(w.finish(), vec!["first a (2 more like this)", "plain", "first b"]);
    }
}
