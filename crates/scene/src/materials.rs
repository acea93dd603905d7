//! Material descriptions to core materials: textures resolved to `parallax_core::texture`
//! (every distinct bitmap file decoded once, in parallel), IORs to relative ones, rough
//! coatings tabulated once per (distribution, α, η).
//!
//! Bitmaps are decoded as Mitsuba 3 does: PNG and JPEG (8 or 16 bit, grey or colour; alpha
//! dropped) are sRGB-decoded with the exact sRGB curve unless `raw`; EXR is linear.
//!
//! ```xml
//! <texture name="reflectance" type="bitmap"><string name="filename" value="wood.jpg"/></texture>
//! ```

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::Vec3;
use image::ColorType;
use parallax_core::bsdf::{MicrofacetKind, RoughCoating};
use parallax_core::material::{Material, MaterialModel, Roughness};
use parallax_core::texture::{Bitmap, Texture};
use rayon::prelude::*;

use crate::description::{
    BitmapFilter, DistributionDesc, MaterialDesc, MaterialKind, RoughnessDesc, SceneError, SourceLoc,
    TextureDesc,
};

/// sRGB transfer function to linear (IEC 61966-2-1), as Mitsuba's `srgb_to_linear`.
pub(crate) fn srgb_to_linear(v: f32) -> f32 {
    if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

/// Decodes one image file to linear RGB.
pub(crate) fn load_bitmap(path: &Path, raw: bool) -> Result<Bitmap, String> {
    let ext = path.extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase());
    if ext.as_deref() == Some("exr") {
        let img = parallax_core::image::Image::read(path).map_err(|e| e.to_string())?;
        return Ok(Bitmap { width: img.width, height: img.height, pixels: img.pixels });
    }
    let img = image::open(path).map_err(|e| format!("cannot decode {}: {e}", path.display()))?;
    let decode = |v: f32| if raw { v } else { srgb_to_linear(v) };
    if matches!(img.color(), ColorType::L8 | ColorType::La8 | ColorType::Rgb8 | ColorType::Rgba8) {
        // 8 bits per channel: one decode per code value instead of a powf per texel
        // (veach-ajar's scene load 1.09 -> 0.62 s, the same image bit for bit).
        let table: [f32; 256] = std::array::from_fn(|i| decode(i as f32 / 255.0));
        let rgb = img.to_rgb8();
        let (width, height) = rgb.dimensions();
        let pixels = rgb
            .pixels()
            .map(|p| Vec3::new(table[p[0] as usize], table[p[1] as usize], table[p[2] as usize]))
            .collect();
        return Ok(Bitmap { width, height, pixels });
    }
    let rgb = img.to_rgb32f();
    let (width, height) = rgb.dimensions();
    let pixels = rgb.pixels().map(|p| Vec3::new(decode(p[0]), decode(p[1]), decode(p[2]))).collect();
    Ok(Bitmap { width, height, pixels })
}

fn collect_bitmaps<'a>(t: &'a TextureDesc, out: &mut Vec<(&'a PathBuf, bool, &'a SourceLoc)>) {
    match t {
        TextureDesc::Bitmap { path, raw, loc, .. } => out.push((path, *raw, loc)),
        TextureDesc::Scale { inner, .. } => collect_bitmaps(inner, out),
        TextureDesc::Constant(_) | TextureDesc::Checkerboard { .. } => {}
    }
}

fn textures_of(kind: &MaterialKind) -> Vec<&TextureDesc> {
    match kind {
        MaterialKind::Diffuse { reflectance } => vec![reflectance],
        MaterialKind::Conductor { specular_reflectance, .. } => vec![specular_reflectance],
        MaterialKind::RoughConductor { specular_reflectance, roughness, .. } => {
            vec![specular_reflectance, &roughness.alpha_u, &roughness.alpha_v]
        }
        MaterialKind::Dielectric { specular_reflectance, specular_transmittance, .. }
        | MaterialKind::ThinDielectric { specular_reflectance, specular_transmittance, .. } => {
            vec![specular_reflectance, specular_transmittance]
        }
        MaterialKind::RoughDielectric { specular_reflectance, specular_transmittance, roughness, .. } => {
            vec![specular_reflectance, specular_transmittance, &roughness.alpha_u, &roughness.alpha_v]
        }
        MaterialKind::Plastic { diffuse_reflectance, specular_reflectance, .. }
        | MaterialKind::RoughPlastic { diffuse_reflectance, specular_reflectance, .. } => {
            vec![diffuse_reflectance, specular_reflectance]
        }
    }
}

type BitmapCache = HashMap<(PathBuf, bool), Arc<Bitmap>>;
type Loaded = Result<((PathBuf, bool), Arc<Bitmap>), SceneError>;

fn texture(t: &TextureDesc, bitmaps: &BitmapCache) -> Texture {
    match t {
        TextureDesc::Constant(c) => Texture::Constant(*c),
        TextureDesc::Bitmap { path, to_uv, raw, filter, .. } => match bitmaps.get(&(path.clone(), *raw)) {
            Some(b) => Texture::Bitmap {
                bitmap: b.clone(),
                to_uv: *to_uv,
                nearest: *filter == BitmapFilter::Nearest,
            },
            None => Texture::Constant(Vec3::splat(0.5)),
        },
        TextureDesc::Checkerboard { color0, color1, to_uv } => {
            Texture::Checkerboard { color0: *color0, color1: *color1, to_uv: *to_uv }
        }
        TextureDesc::Scale { scale, inner } => {
            Texture::Scale { scale: *scale, inner: Box::new(texture(inner, bitmaps)) }
        }
    }
}

fn kind(d: DistributionDesc) -> MicrofacetKind {
    match d {
        DistributionDesc::Beckmann => MicrofacetKind::Beckmann,
        DistributionDesc::Ggx => MicrofacetKind::Ggx,
    }
}

fn roughness(r: &RoughnessDesc, bitmaps: &BitmapCache) -> Roughness {
    Roughness {
        kind: kind(r.distribution),
        alpha_u: texture(&r.alpha_u, bitmaps),
        alpha_v: texture(&r.alpha_v, bitmaps),
        sample_visible: r.sample_visible,
    }
}

fn scalar_mean(t: &Texture) -> f32 {
    let m = t.mean();
    (m.x + m.y + m.z) / 3.0
}

/// Builds every material; bitmaps are loaded once per (file, raw), in parallel.
/// Decodes every bitmap the given textures use, each distinct file once, in parallel.
fn load_bitmaps<'a>(textures: impl Iterator<Item = &'a TextureDesc>) -> Result<BitmapCache, SceneError> {
    let mut wanted = Vec::new();
    for t in textures {
        collect_bitmaps(t, &mut wanted);
    }
    let mut unique: Vec<(&PathBuf, bool, &SourceLoc)> = Vec::new();
    for w in wanted {
        if !unique.iter().any(|u| u.0 == w.0 && u.1 == w.1) {
            unique.push(w);
        }
    }
    let loaded: Vec<Loaded> = unique
        .par_iter()
        .map(|(path, raw, loc)| {
            let b = load_bitmap(path, *raw).map_err(|e| SceneError::at(loc, format!("bitmap: {e}")))?;
            Ok((((*path).clone(), *raw), Arc::new(b)))
        })
        .collect();
    let mut bitmaps = BitmapCache::new();
    for r in loaded {
        let (k, v) = r?;
        bitmaps.insert(k, v);
    }
    Ok(bitmaps)
}

/// Core textures for optional texture descriptions (area lights' textured radiance).
pub(crate) fn build_textures(descs: &[Option<&TextureDesc>]) -> Result<Vec<Option<Texture>>, SceneError> {
    let bitmaps = load_bitmaps(descs.iter().flatten().copied())?;
    Ok(descs.iter().map(|d| d.map(|t| texture(t, &bitmaps))).collect())
}

pub(crate) fn build_materials(materials: &[MaterialDesc]) -> Result<Vec<Material>, SceneError> {
    let bitmaps = load_bitmaps(
        materials.iter().flat_map(|m| textures_of(&m.kind).into_iter().chain(m.opacity.as_ref())),
    )?;

    let mut coatings: HashMap<(u8, u32, u32), RoughCoating> = HashMap::new();
    let mut out = Vec::with_capacity(materials.len());
    for m in materials {
        let tex = |t: &TextureDesc| texture(t, &bitmaps);
        let model = match &m.kind {
            MaterialKind::Diffuse { reflectance } => MaterialModel::Diffuse { reflectance: tex(reflectance) },
            MaterialKind::Conductor { specular_reflectance, eta, k } => {
                MaterialModel::Conductor { specular_reflectance: tex(specular_reflectance), eta: *eta, k: *k }
            }
            MaterialKind::RoughConductor { specular_reflectance, eta, k, roughness: r } => {
                MaterialModel::RoughConductor {
                    specular_reflectance: tex(specular_reflectance),
                    eta: *eta,
                    k: *k,
                    roughness: roughness(r, &bitmaps),
                }
            }
            MaterialKind::Dielectric { int_ior, ext_ior, specular_reflectance, specular_transmittance } => {
                MaterialModel::Dielectric {
                    eta: int_ior / ext_ior,
                    specular_reflectance: tex(specular_reflectance),
                    specular_transmittance: tex(specular_transmittance),
                }
            }
            MaterialKind::ThinDielectric {
                int_ior,
                ext_ior,
                specular_reflectance,
                specular_transmittance,
            } => MaterialModel::ThinDielectric {
                eta: int_ior / ext_ior,
                specular_reflectance: tex(specular_reflectance),
                specular_transmittance: tex(specular_transmittance),
            },
            MaterialKind::RoughDielectric {
                int_ior,
                ext_ior,
                specular_reflectance,
                specular_transmittance,
                roughness: r,
            } => MaterialModel::RoughDielectric {
                eta: int_ior / ext_ior,
                specular_reflectance: tex(specular_reflectance),
                specular_transmittance: tex(specular_transmittance),
                roughness: roughness(r, &bitmaps),
            },
            MaterialKind::Plastic {
                int_ior,
                ext_ior,
                diffuse_reflectance,
                specular_reflectance,
                nonlinear,
            } => MaterialModel::plastic(
                tex(diffuse_reflectance),
                tex(specular_reflectance),
                int_ior / ext_ior,
                *nonlinear,
            ),
            MaterialKind::RoughPlastic {
                int_ior,
                ext_ior,
                diffuse_reflectance,
                specular_reflectance,
                nonlinear,
                distribution,
                alpha,
                sample_visible,
            } => {
                let (kd, ks) = (tex(diffuse_reflectance), tex(specular_reflectance));
                let eta = int_ior / ext_ior;
                let key = (*distribution as u8, alpha.to_bits(), eta.to_bits());
                let (d_mean, s_mean) = (scalar_mean(&kd), scalar_mean(&ks));
                let base = coatings.entry(key).or_insert_with(|| {
                    RoughCoating::new(kind(*distribution), *alpha, true, eta, false, 0.5, 1.0)
                });
                let coating = RoughCoating::new_like(base, *sample_visible, *nonlinear, d_mean, s_mean);
                MaterialModel::RoughPlastic {
                    diffuse_reflectance: kd,
                    specular_reflectance: ks,
                    coating: Arc::new(coating),
                }
            }
        };
        let mut material = Material::new(model, m.two_sided);
        material.opacity = m.opacity.as_ref().map(|t| texture(t, &bitmaps));
        out.push(material);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_curve() {
        assert_eq!(srgb_to_linear(0.0), 0.0);
        assert!((srgb_to_linear(1.0) - 1.0).abs() < 1e-6);
        assert!((srgb_to_linear(0.5) - 0.214041).abs() < 1e-5);
        assert!((srgb_to_linear(0.04) - 0.04 / 12.92).abs() < 1e-9);
    }

    #[test]
    fn png_is_srgb_decoded_unless_raw() {
        let dir = std::env::temp_dir().join(format!("parallax-bitmap-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("t.png");
        let img = image::RgbImage::from_fn(2, 1, |x, _| {
            if x == 0 {
                image::Rgb([128, 0, 255])
            } else {
                image::Rgb([0; 3])
            }
        });
        img.save(&path).unwrap();
        let b = load_bitmap(&path, false).unwrap();
        assert_eq!((b.width, b.height), (2, 1));
        assert!((b.pixels[0].x - srgb_to_linear(128.0 / 255.0)).abs() < 1e-6);
        assert!((b.pixels[0].z - 1.0).abs() < 1e-6);
        let raw = load_bitmap(&path, true).unwrap();
        assert!((raw.pixels[0].x - 128.0 / 255.0).abs() < 1e-6);
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn eight_bit_table_decodes_every_code_as_the_float_path() {
        // Every 8-bit code through the table, against the same code stored in 16 bits
        // (v·257, which the float path reads as exactly v/255) decoded texel by texel.
        let dir = std::env::temp_dir().join(format!("parallax-bitmap8-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (p8, p16) = (dir.join("8.png"), dir.join("16.png"));
        image::GrayImage::from_fn(256, 1, |x, _| image::Luma([x as u8])).save(&p8).unwrap();
        image::ImageBuffer::<image::Luma<u16>, _>::from_fn(256, 1, |x, _| image::Luma([x as u16 * 257]))
            .save(&p16)
            .unwrap();
        for raw in [false, true] {
            let (a, b) = (load_bitmap(&p8, raw).unwrap(), load_bitmap(&p16, raw).unwrap());
            for (i, (x, y)) in a.pixels.iter().zip(&b.pixels).enumerate() {
                let want = if raw { i as f32 / 255.0 } else { srgb_to_linear(i as f32 / 255.0) };
                assert!((x.x - want).abs() <= 1e-7 && x.x == x.z, "code {i}: {} vs {want}", x.x);
                assert!((x.x - y.x).abs() <= 1e-6, "code {i}: 8-bit {} vs 16-bit {}", x.x, y.x);
            }
        }
        std::fs::remove_dir_all(&dir).ok();
    }
}
