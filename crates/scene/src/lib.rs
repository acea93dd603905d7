//! Scene input for Parallax.
//!
//! Parsing is kept apart from rendering: a parser reads a file into a
//! [`SceneDescription`] (plain data with source locations), and `instantiate` builds the
//! renderable scene from it.
//!
//! | extension | reader |
//! |---|---|
//! | `.xml` | Mitsuba 0.4–0.6 and 3 scenes (`mitsuba`): parse → resolve → build |
//! | `.obj` | a Wavefront OBJ with its MTL libraries as a whole scene (`obj`) |
//!
//! ```no_run
//! use std::path::Path;
//! use parallax_scene::{load, LoadOptions};
//!
//! let options = LoadOptions { defines: vec![("spp".into(), "64".into())], ..Default::default() };
//! let scene = load(Path::new("scenes/cbox.xml"), &options)?;
//! for w in &scene.warnings {
//!     eprintln!("warning: {w}");
//! }
//! # Ok::<(), parallax_scene::SceneError>(())
//! ```
//!
//! Spectra are converted to linear sRGB exactly as Mitsuba 3's RGB variants do it (the
//! `spectrum` module documents the procedure); the CIE tables are in `cie_tables`.

#![forbid(unsafe_code)]
// `!(a < b)` is deliberate throughout: it rejects NaN together with out-of-range values.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod cie_tables;
pub mod description;
mod instantiate;
mod lights;
mod materials;
mod mesh;
mod mitsuba;
mod obj;
mod source;
mod spectrum;
mod warnings;

use std::path::Path;

pub use description::*;
pub use instantiate::{instantiate, Instantiated, DEFAULT_FRAMING_SIZE};

use source::{FileSource, OsFiles};

/// Loads a scene file, choosing the reader by extension (`.xml`: Mitsuba, `.obj`: OBJ/MTL).
pub fn load(path: &Path, options: &LoadOptions) -> Result<SceneDescription, SceneError> {
    load_from(&OsFiles, path, options)
}

/// Loads Mitsuba XML given as text, as if it were the file `virtual_path`: relative
/// `<include>`s and mesh files are looked up next to that path on disk. Handy for tests
/// that write small scenes inline.
pub fn load_mitsuba_str(
    xml: &str,
    virtual_path: &Path,
    options: &LoadOptions,
) -> Result<SceneDescription, SceneError> {
    mitsuba::load_str(xml, virtual_path, options)
}

fn load_from(
    files: &dyn FileSource,
    path: &Path,
    options: &LoadOptions,
) -> Result<SceneDescription, SceneError> {
    if !files.is_file(path) {
        return Err(SceneError::file(path, "no such scene file"));
    }
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("xml") => mitsuba::load(files, path, options),
        Some("obj") => obj::load(files, path, options),
        other => Err(SceneError::file(
            path,
            format!(
                "unsupported scene format{} (expected .xml for Mitsuba or .obj for Wavefront OBJ)",
                other.map(|e| format!(" '.{e}'")).unwrap_or_default()
            ),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::source::MemFiles;

    #[test]
    fn dispatch_on_extension() {
        let files = MemFiles::default().with("/a/scene.gltf", "{}").with("/a/noext", "");
        let err =
            load_from(&files, Path::new("/a/scene.gltf"), &LoadOptions::default()).unwrap_err().to_string();
        assert!(err.contains("unsupported scene format '.gltf'"), "{err}");
        assert!(load_from(&files, Path::new("/a/noext"), &LoadOptions::default()).is_err());
        let err =
            load_from(&files, Path::new("/a/missing.xml"), &LoadOptions::default()).unwrap_err().to_string();
        assert!(err.contains("no such scene file"), "{err}");
    }
}
