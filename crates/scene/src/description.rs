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

use glam::{Affine2, Mat4, Vec2, Vec3};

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
    /// Lights that are not emitting shapes (point, spot, directional, environment).
    pub emitters: Vec<EmitterDesc>,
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
    /// Mitsuba's crop window (x, y, width, height) in pixels of the full image.
    pub crop: Option<[u32; 4]>,
    /// An `ldrfilm`'s display mapping, applied to 8-bit outputs (PNG).
    pub tonemap: Option<ToneMapDesc>,
    pub loc: SourceLoc,
}

/// Exposure in stops and gamma (`None`: the sRGB curve) for 8-bit output.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ToneMapDesc {
    pub exposure: f32,
    pub gamma: Option<f32>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FilterDesc {
    /// One-pixel box: each pixel is the mean of the samples that land in it.
    Box,
    /// Mitsuba `tent`: 1 − |x|/radius per axis (radius in pixels, default 1).
    Tent { radius: f32 },
    /// Mitsuba `gaussian`: standard deviation in pixels (default 0.5), truncated at 4σ.
    Gaussian { stddev: f32 },
    /// Requested but not supported: rendered as `Box` (a warning was emitted).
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

/// How a bitmap's texels are filtered.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BitmapFilter {
    Bilinear,
    Nearest,
}

/// A colour (or scalar, as a grey colour) that may vary over a surface. Colours are linear
/// sRGB; `to_uv` maps the mesh's (u, v) to the texture's (Mitsuba 3 `to_uv`, or 0.x
/// `uscale`/`vscale`/`uoffset`/`voffset`).
#[derive(Clone, Debug, PartialEq)]
pub enum TextureDesc {
    Constant(Vec3),
    /// An image file: 8-bit PNG/JPEG are sRGB-decoded unless `raw`; EXR is linear.
    Bitmap {
        path: PathBuf,
        to_uv: Affine2,
        raw: bool,
        filter: BitmapFilter,
        loc: SourceLoc,
    },
    Checkerboard {
        color0: Vec3,
        color1: Vec3,
        to_uv: Affine2,
    },
    Scale {
        scale: f32,
        inner: Box<TextureDesc>,
    },
}

impl TextureDesc {
    /// The value if it does not vary.
    pub fn constant(&self) -> Option<Vec3> {
        match self {
            TextureDesc::Constant(c) => Some(*c),
            TextureDesc::Scale { scale, inner } => inner.constant().map(|c| c * *scale),
            _ => None,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DistributionDesc {
    Beckmann,
    Ggx,
}

/// Microfacet roughness (`alpha`, or `alpha_u`/`alpha_v`; scalar textures as grey colours).
#[derive(Clone, Debug, PartialEq)]
pub struct RoughnessDesc {
    pub distribution: DistributionDesc,
    pub alpha_u: TextureDesc,
    pub alpha_v: TextureDesc,
    pub sample_visible: bool,
}

/// What a surface is made of; the Mitsuba plugin of each variant has the same name
/// (see `crate::mitsuba::bsdf` for parameters and defaults). IORs are absolute; conductor
/// `eta`/`k` are relative to the outside.
#[derive(Clone, Debug)]
pub enum MaterialKind {
    /// Lambertian; `reflectance` is the albedo in linear sRGB.
    Diffuse {
        reflectance: TextureDesc,
    },
    Conductor {
        specular_reflectance: TextureDesc,
        eta: Vec3,
        k: Vec3,
    },
    RoughConductor {
        specular_reflectance: TextureDesc,
        eta: Vec3,
        k: Vec3,
        roughness: RoughnessDesc,
    },
    Dielectric {
        int_ior: f32,
        ext_ior: f32,
        specular_reflectance: TextureDesc,
        specular_transmittance: TextureDesc,
    },
    ThinDielectric {
        int_ior: f32,
        ext_ior: f32,
        specular_reflectance: TextureDesc,
        specular_transmittance: TextureDesc,
    },
    RoughDielectric {
        int_ior: f32,
        ext_ior: f32,
        specular_reflectance: TextureDesc,
        specular_transmittance: TextureDesc,
        roughness: RoughnessDesc,
    },
    Plastic {
        int_ior: f32,
        ext_ior: f32,
        diffuse_reflectance: TextureDesc,
        specular_reflectance: TextureDesc,
        nonlinear: bool,
    },
    /// Isotropic only (as Mitsuba); `alpha` is a number.
    RoughPlastic {
        int_ior: f32,
        ext_ior: f32,
        diffuse_reflectance: TextureDesc,
        specular_reflectance: TextureDesc,
        nonlinear: bool,
        distribution: DistributionDesc,
        alpha: f32,
        sample_visible: bool,
    },
}

#[derive(Clone, Debug)]
pub struct MaterialDesc {
    /// The `id` attribute or MTL name, for messages.
    pub name: Option<String>,
    pub kind: MaterialKind,
    /// Scatters on both sides (Mitsuba `twosided`, and every OBJ/MTL material).
    /// One-sided materials are black seen from the back, as in Mitsuba.
    pub two_sided: bool,
    /// Mitsuba `mask`: the probability that the surface is there (a grey texture).
    pub opacity: Option<TextureDesc>,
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
    /// For a `sphere` shape: its world-space centre and radius (the mesh tessellates it),
    /// so an emitting sphere can be sampled as a sphere.
    pub sphere: Option<(Vec3, f32)>,
    /// A texture multiplying `emission` over the surface (Mitsuba's textured `radiance`).
    pub emission_texture: Option<TextureDesc>,
    pub loc: SourceLoc,
}

/// A light that is not an emitting shape. Colours are linear sRGB; directions world space.
#[derive(Clone, Debug)]
pub enum EmitterKind {
    /// Intensity in W sr⁻¹.
    Point { position: Vec3, intensity: Vec3 },
    /// Shines along the local +z of `to_world`; angles are half-angles in degrees.
    Spot { to_world: Mat4, intensity: Vec3, cutoff_degrees: f32, beam_width_degrees: f32 },
    /// `direction` is where the light travels; irradiance in W m⁻².
    Directional { direction: Vec3, irradiance: Vec3 },
    /// Radiance in W m⁻² sr⁻¹ from every direction.
    Constant { radiance: Vec3 },
    /// A latitude–longitude map (Mitsuba's convention, +y up), `to_world` a rotation.
    Envmap { path: PathBuf, scale: f32, to_world: Mat4 },
    /// Mitsuba 3's analytic sun and sky (`mitsuba::sunsky`): `sun_local` points at the sun
    /// in the emitter's frame (+z up), `to_world` is a rotation, the aperture its full angle.
    SunSky {
        turbidity: f32,
        albedo: Vec3,
        sun_local: Vec3,
        sun_scale: f32,
        sky_scale: f32,
        sun_aperture_degrees: f32,
        to_world: glam::Mat3,
    },
}

#[derive(Clone, Debug)]
pub struct EmitterDesc {
    pub kind: EmitterKind,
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
