//! Mitsuba scene files (XML, versions 0.4–0.6 and 2/3) to a [`SceneDescription`].
//!
//! The pipeline runs in stages, each in its own file, and every error names the file,
//! line and column it comes from:
//!
//! 1. [`xml`]: text → element tree with source locations (roxmltree).
//! 2. [`resolve`]: `<default>`, `$name` substitution (with `-D` overrides), `<include>`,
//!    and the 0.x → 3 upgrade (camelCase names, `lookAt`).
//! 3. [`tree`]: elements → typed objects and properties ([`transform`] for `<transform>`),
//!    ids and `<alias>`.
//! 4. [`build`]: objects → description, one plugin family per file ([`sensor`], [`bsdf`],
//!    [`shape`]), each parameter checked through [`params`] (unknown ones are errors).
//!
//! Spectra become linear sRGB exactly as Mitsuba 3's RGB variants do it: see
//! [`crate::spectrum`].
//!
//! ```xml
//! <scene version="3.0.0">
//!     <default name="spp" value="64"/>
//!     <sensor type="perspective">
//!         <float name="fov" value="40"/>
//!         <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
//!     </sensor>
//!     <shape type="rectangle">
//!         <emitter type="area"><spectrum name="radiance" value="400:0, 500:8, 600:15.6, 700:18.4"/></emitter>
//!     </shape>
//! </scene>
//! ```

pub(crate) mod bsdf;
#[cfg(test)]
mod bsdf_tests;
pub(crate) mod build;
pub(crate) mod emitter;
pub(crate) mod instance;
pub(crate) mod ior;
pub(crate) mod meshfile;
pub(crate) mod params;
pub(crate) mod resolve;
pub(crate) mod sensor;
pub(crate) mod shape;
pub(crate) mod sunsky;
#[cfg(test)]
mod tests;
pub(crate) mod texture;
pub(crate) mod transform;
pub(crate) mod tree;
pub(crate) mod xml;

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use crate::description::{LoadOptions, SceneDescription, SceneError};
use crate::source::FileSource;
use crate::warnings::Warnings;

/// Loads the Mitsuba scene at `path`.
pub(crate) fn load(
    files: &dyn FileSource,
    path: &Path,
    options: &LoadOptions,
) -> Result<SceneDescription, SceneError> {
    let resolved = resolve::resolve(files, path, &options.defines)?;
    let root = tree::build_tree(&resolved.root)?;
    let ids = tree::collect_ids(&root)?;
    let mut cx = build::Ctx {
        options,
        files,
        main_dir: path.parent().map(Path::to_path_buf).unwrap_or_default(),
        warnings: Warnings::default(),
        materials: Vec::new(),
        material_of: HashMap::new(),
        black_material: None,
        missing: Vec::new(),
        meshes: Default::default(),
    };
    for d in &resolved.unused_defines {
        cx.warnings.push(format!("{}: the define {d} is not used by the scene", path.display()));
    }
    let desc = build::build(&root, &ids, &mut cx, path.to_path_buf())?;
    tracing::debug!(
        path = %path.display(),
        shapes = desc.shapes.len(),
        materials = desc.materials.len(),
        warnings = desc.warnings.len(),
        "loaded Mitsuba scene"
    );
    Ok(desc)
}

/// A scene given as text, as if it were the file `virtual_path` (relative includes and
/// meshes are looked up next to it on disk).
pub(crate) fn load_str(
    xml: &str,
    virtual_path: &Path,
    options: &LoadOptions,
) -> Result<SceneDescription, SceneError> {
    struct Overlay<'a> {
        path: PathBuf,
        text: &'a str,
    }
    impl FileSource for Overlay<'_> {
        fn read_text(&self, path: &Path) -> std::io::Result<String> {
            if path == self.path {
                Ok(self.text.to_string())
            } else {
                crate::source::OsFiles.read_text(path)
            }
        }
        fn read_bytes(&self, path: &Path) -> std::io::Result<Vec<u8>> {
            if path == self.path {
                Ok(self.text.as_bytes().to_vec())
            } else {
                crate::source::OsFiles.read_bytes(path)
            }
        }
        fn is_file(&self, path: &Path) -> bool {
            path == self.path || crate::source::OsFiles.is_file(path)
        }
    }
    let overlay = Overlay { path: virtual_path.to_path_buf(), text: xml };
    load(&overlay, virtual_path, options)
}
