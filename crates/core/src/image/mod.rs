//! RGB float images: reading and writing EXR, PFM and PNG, and the error metrics used to
//! compare renders with references. Every write goes to a temporary file in the target
//! folder and is renamed into place, so an output is either whole or absent.

pub mod exr_io;
pub mod metrics;
pub mod pfm;
pub mod png;

use std::path::{Path, PathBuf};

use glam::Vec3;

/// A linear RGB image, row-major from the top-left pixel.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<Vec3>,
}

#[derive(Debug, thiserror::Error)]
pub enum ImageError {
    #[error("{path}: {message}")]
    Io { path: PathBuf, message: String },
    #[error("{path}: unsupported image format (expected .exr, .pfm or .png)")]
    UnknownFormat { path: PathBuf },
    #[error("images differ in size: {0}x{1} and {2}x{3}")]
    SizeMismatch(u32, u32, u32, u32),
}

impl ImageError {
    pub(crate) fn io(path: &Path, message: impl ToString) -> Self {
        ImageError::Io { path: path.to_path_buf(), message: message.to_string() }
    }
}

impl Image {
    pub fn new(width: u32, height: u32) -> Self {
        Image { width, height, pixels: vec![Vec3::ZERO; width as usize * height as usize] }
    }

    pub fn from_pixels(width: u32, height: u32, pixels: Vec<Vec3>) -> Self {
        assert_eq!(pixels.len(), width as usize * height as usize, "pixel count must match the size");
        Image { width, height, pixels }
    }

    #[inline]
    pub fn get(&self, x: u32, y: u32) -> Vec3 {
        self.pixels[y as usize * self.width as usize + x as usize]
    }

    pub fn mean(&self) -> Vec3 {
        let sum = self
            .pixels
            .iter()
            .fold([0.0f64; 3], |a, p| [a[0] + p.x as f64, a[1] + p.y as f64, a[2] + p.z as f64]);
        let n = self.pixels.len().max(1) as f64;
        Vec3::new((sum[0] / n) as f32, (sum[1] / n) as f32, (sum[2] / n) as f32)
    }

    /// Box-downsamples by an integer factor (partial blocks at the edges are dropped).
    pub fn downsample(&self, factor: u32) -> Image {
        let (w, h) = (self.width / factor, self.height / factor);
        let mut out = Image::new(w, h);
        let norm = 1.0 / (factor * factor) as f32;
        for y in 0..h {
            for x in 0..w {
                let mut s = Vec3::ZERO;
                for dy in 0..factor {
                    for dx in 0..factor {
                        s += self.get(x * factor + dx, y * factor + dy);
                    }
                }
                out.pixels[(y * w + x) as usize] = s * norm;
            }
        }
        out
    }

    /// Reads an EXR (its R, G, B channels) or a PFM, by extension.
    pub fn read(path: &Path) -> Result<Image, ImageError> {
        match extension(path).as_deref() {
            Some("exr") => exr_io::read(path),
            Some("pfm") => pfm::read(path),
            _ => Err(ImageError::UnknownFormat { path: path.to_path_buf() }),
        }
    }
}

/// Extra layers written beside the beauty image where the format allows (EXR), and how
/// 8-bit formats (PNG) map linear values to display values.
#[derive(Default)]
pub struct Layers<'a> {
    pub named: Vec<(&'a str, &'a Image)>,
    pub tonemap: ToneMap,
}

/// Display mapping for 8-bit output (Mitsuba's `ldrfilm`): scale by 2^`exposure`, then the
/// sRGB curve (`gamma` = None) or a plain power 1/`gamma`; values clamp to [0, 1].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ToneMap {
    pub exposure: f32,
    pub gamma: Option<f32>,
}

/// Writes `beauty` (and, for EXR, the named layers) by extension, atomically.
pub fn write(path: &Path, beauty: &Image, layers: &Layers<'_>) -> Result<(), ImageError> {
    match extension(path).as_deref() {
        Some("exr") => atomic_write(path, |tmp| exr_io::write(tmp, beauty, layers)),
        Some("pfm") => atomic_write(path, |tmp| pfm::write(tmp, beauty)),
        Some("png") => atomic_write(path, |tmp| png::write(tmp, beauty, &layers.tonemap)),
        _ => Err(ImageError::UnknownFormat { path: path.to_path_buf() }),
    }
}

fn extension(path: &Path) -> Option<String> {
    path.extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase())
}

/// Runs `write` on a temporary sibling of `path`, then renames it over `path`.
pub fn atomic_write(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), ImageError>,
) -> Result<(), ImageError> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let name = path.file_name().ok_or_else(|| ImageError::io(path, "not a file path"))?;
    // Keep the extension last: some writers pick the format from it.
    let tmp = dir.join(format!(
        ".{}.{}.tmp.{}",
        name.to_string_lossy(),
        std::process::id(),
        extension(path).unwrap_or_default()
    ));
    let result = write(&tmp).and_then(|_| std::fs::rename(&tmp, path).map_err(|e| ImageError::io(path, e)));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}
