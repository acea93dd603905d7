//! The scene description: what a scene file says, in plain data, with the place in the
//! file each piece came from. Parsers (`mitsuba`, `obj`) produce it; `instantiate` turns it
//! into a renderable `parallax_core::scene::Scene`. Nothing here knows about rendering.
//!
//! Conventions, fixed here so every parser agrees:
//! - Positions and normals are in world space (shape `to_world` already applied; normals
//!   transformed by the inverse transpose and renormalised).
//! - Colours are linear sRGB (Rec.709 primaries); spectra are converted at parse time.
//! - The camera frame is Mitsuba's: local +z looks forward, +y is up, +x is to the *left*
//!   of the image; `to_world` maps that frame to world space (it may contain a mirror).

use std::fmt;
use std::path::PathBuf;
use std::sync::Arc;

use glam::{Mat4, Vec2, Vec3};

/// A place in a scene file: 1-based line and column, as editors show them.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SourceLoc {
    pub file: Arc<PathBuf>,
    pub line: u32,
    pub column: u32,
}

impl SourceLoc {
    /// A location for data that has no line of its own (a whole file, a generated default).
    pub fn file_only(file: Arc<PathBuf>) -> Self {
        Self { file, line: 0, column: 0 }
    }
}

impl fmt::Display for SourceLoc {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line == 0 {
            write!(f, "{}", self.file.display())
        } else {
            write!(f, "{}:{}:{}", self.file.display(), self.line, self.column)
        }
    }
}

/// How a parser should treat the input.
#[derive(Clone, Debug, Default)]
pub struct LoadOptions {
    /// `-D name=value` overrides for Mitsuba `<default>` / `$name` parameters.
    pub defines: Vec<(String, String)>,
    /// Downgrade unsupported plugins and parameters to one warning per kind, with the
    /// documented fallback, instead of an error.
    pub allow_unsupported: bool,
    /// Skip shapes whose mesh file is missing (one warning that lists them all) instead of
    /// failing.
    pub skip_missing: bool,
}

#[derive(Clone, Debug)]
pub struct SceneDescription {
    /// The file the scene was read from.
    pub source: PathBuf,
    /// `None` when the file has no camera (plain OBJ): the builder frames the scene.
    pub camera: Option<CameraDesc>,
    pub integrator: Option<IntegratorDesc>,
    /// Indexed by `ShapeDesc::material`.
    pub materials: Vec<MaterialDesc>,
    pub shapes: Vec<ShapeDesc>,
    /// Human-readable warnings gathered while parsing (fallbacks taken, skipped files).
    pub warnings: Vec<String>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FovAxis {
    X,
    Y,
    Diagonal,
    Smaller,
    Larger,
}

#[derive(Clone, Debug)]
pub struct CameraDesc {
    /// Camera-to-world, Mitsuba's camera frame (see the module docs).
    pub to_world: Mat4,
    pub fov_degrees: f32,
    pub fov_axis: FovAxis,
    pub near_clip: f32,
    pub far_clip: f32,
    pub film: FilmDesc,
    pub sampler: SamplerDesc,
    pub loc: SourceLoc,
}

#[derive(Clone, Debug)]
pub struct FilmDesc {
    pub width: u32,
    pub height: u32,
    pub filter: FilterDesc,
    pub loc: SourceLoc,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FilterDesc {
    /// One-pixel box: each pixel is the mean of the samples that land in it.
    Box,
    /// Requested but not yet supported: rendered as `Box` (a warning was emitted).
    FallbackToBox,
}

#[derive(Clone, Debug, Default)]
pub struct SamplerDesc {
    pub sample_count: Option<u32>,
    pub seed: Option<u64>,
}

#[derive(Clone, Debug, PartialEq)]
pub enum ParamValue {
    Integer(i64),
    Float(f64),
    Boolean(bool),
    String(String),
    Rgb(Vec3),
}

#[derive(Clone, Debug)]
pub struct IntegratorDesc {
    /// Plugin name as written (`path`, `direct`, ...).
    pub kind: String,
    /// Parameters in the order written, snake_case names (0.x camelCase already mapped).
    pub params: Vec<(String, ParamValue, SourceLoc)>,
    pub loc: SourceLoc,
}

#[derive(Clone, Debug)]
pub enum MaterialKind {
    /// Lambertian; `reflectance` is the albedo in linear sRGB.
    Diffuse { reflectance: Vec3 },
}

#[derive(Clone, Debug)]
pub struct MaterialDesc {
    /// The `id` attribute or MTL name, for messages.
    pub name: Option<String>,
    pub kind: MaterialKind,
    /// Scatters on both sides (Mitsuba `twosided`, and every OBJ/MTL material).
    /// One-sided materials are black seen from the back, as in Mitsuba.
    pub two_sided: bool,
    pub loc: SourceLoc,
}

#[derive(Clone, Debug, Default)]
pub struct MeshDesc {
    pub positions: Vec<Vec3>,
    /// Per-vertex shading normals, same length as `positions`, or empty for face normals.
    pub normals: Vec<Vec3>,
    /// Per-vertex texture coordinates, same length as `positions`, or empty.
    pub uvs: Vec<Vec2>,
    pub indices: Vec<[u32; 3]>,
}

#[derive(Clone, Debug)]
pub struct ShapeDesc {
    /// Shape id, or file name, or plugin name: for messages and `parallax info`.
    pub name: String,
    pub mesh: MeshDesc,
    /// Index into `SceneDescription::materials`; `None` means Mitsuba's default
    /// (diffuse, reflectance 0.5, one-sided).
    pub material: Option<usize>,
    /// Area emitter radiance (W m⁻² sr⁻¹, linear sRGB), emitted on the front side only
    /// (the side the geometric normal, from the winding order, points to).
    pub emission: Option<Vec3>,
    pub loc: SourceLoc,
}

/// A scene input error: where, and what was expected.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("{loc}: {message}")]
    At { loc: SourceLoc, message: String },
    #[error("{path}: {message}")]
    File { path: PathBuf, message: String },
}

impl SceneError {
    pub fn at(loc: &SourceLoc, message: impl Into<String>) -> Self {
        SceneError::At { loc: loc.clone(), message: message.into() }
    }
    pub fn file(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        SceneError::File { path: path.into(), message: message.into() }
    }
}
