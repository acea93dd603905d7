//! Where scene files come from.
//!
//! Parsers never call `std::fs` directly: they read through a [`FileSource`], so the whole
//! pipeline (includes, meshes, material libraries) can run from memory in unit tests.
//! [`OsFiles`] is the real file system.
//!
//! ```ignore
//! let text = files.read_text(Path::new("scene.xml"))?;
//! ```

use std::io;
use std::path::{Path, PathBuf};

/// Read-only access to the files a scene refers to (`Sync`: mesh files are read in parallel).
pub(crate) trait FileSource: Sync {
    /// The whole file as text (invalid UTF-8 is replaced, so binary garbage fails later
    /// in the parser with a located error instead of here).
    fn read_text(&self, path: &Path) -> io::Result<String>;
    /// The whole file as bytes (binary meshes: PLY, `.serialized`).
    fn read_bytes(&self, path: &Path) -> io::Result<Vec<u8>>;
    /// Whether a regular file exists at `path`.
    fn is_file(&self, path: &Path) -> bool;
}

/// The operating system's file system.
pub(crate) struct OsFiles;

impl FileSource for OsFiles {
    fn read_text(&self, path: &Path) -> io::Result<String> {
        let bytes = std::fs::read(path)?;
        Ok(match String::from_utf8(bytes) {
            Ok(s) => s,
            Err(e) => String::from_utf8_lossy(e.as_bytes()).into_owned(),
        })
    }

    fn read_bytes(&self, path: &Path) -> io::Result<Vec<u8>> {
        std::fs::read(path)
    }

    fn is_file(&self, path: &Path) -> bool {
        path.is_file()
    }
}

/// Resolves `name` against `dirs` in order (the first existing file wins); absolute names
/// are taken as they are. Returns the candidates tried when none exists.
pub(crate) fn resolve(files: &dyn FileSource, name: &str, dirs: &[&Path]) -> Result<PathBuf, Vec<PathBuf>> {
    let p = Path::new(name);
    if p.is_absolute() {
        return if files.is_file(p) { Ok(p.to_path_buf()) } else { Err(vec![p.to_path_buf()]) };
    }
    let mut tried: Vec<PathBuf> = Vec::new();
    for dir in dirs {
        let candidate = dir.join(p);
        if tried.contains(&candidate) {
            continue;
        }
        if files.is_file(&candidate) {
            return Ok(candidate);
        }
        tried.push(candidate);
    }
    Err(tried)
}

/// An in-memory file system for tests.
#[cfg(test)]
#[derive(Default)]
pub(crate) struct MemFiles {
    pub files: std::collections::HashMap<PathBuf, String>,
    pub binary: std::collections::HashMap<PathBuf, Vec<u8>>,
}

#[cfg(test)]
impl MemFiles {
    pub fn with(mut self, path: &str, text: &str) -> Self {
        self.files.insert(PathBuf::from(path), text.to_string());
        self
    }

    pub fn with_bytes(mut self, path: &str, bytes: &[u8]) -> Self {
        self.binary.insert(PathBuf::from(path), bytes.to_vec());
        self
    }
}

#[cfg(test)]
impl FileSource for MemFiles {
    fn read_text(&self, path: &Path) -> io::Result<String> {
        self.files.get(path).cloned().ok_or_else(|| io::Error::new(io::ErrorKind::NotFound, "no such file"))
    }

    fn read_bytes(&self, path: &Path) -> io::Result<Vec<u8>> {
        match self.binary.get(path) {
            Some(b) => Ok(b.clone()),
            None => self.read_text(path).map(String::into_bytes),
        }
    }

    fn is_file(&self, path: &Path) -> bool {
        self.files.contains_key(path) || self.binary.contains_key(path)
    }
}
