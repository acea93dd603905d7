//! The film: per-pixel sums of sample values with a one-pixel box reconstruction filter
//! (each pixel is the mean of the samples that land in it, as in the Mitsuba references),
//! plus the albedo and normal layers denoisers want.

use glam::Vec3;

use crate::image::Image;
use crate::Color;

/// What one camera sample measured.
#[derive(Clone, Copy, Debug, Default)]
pub struct PixelSample {
    pub radiance: Color,
    /// Albedo of the first visible surface (zero on a miss).
    pub albedo: Color,
    /// Shading normal of the first visible surface, world space (zero on a miss).
    pub normal: Vec3,
    /// Method-specific layers (`RenderOutcome::aux_names` names them; e.g. `decomp`'s far
    /// and near irradiance).
    pub aux: [Color; AUX_LAYERS],
}

/// How many method-specific layers a film carries.
pub const AUX_LAYERS: usize = 2;

/// Running sums for one pixel.
#[derive(Clone, Copy, Debug, Default)]
pub struct PixelSums {
    pub radiance: Vec3,
    pub albedo: Vec3,
    pub normal: Vec3,
    pub aux: [Vec3; AUX_LAYERS],
    pub count: u32,
}

impl PixelSums {
    #[inline]
    pub fn add(&mut self, s: &PixelSample) {
        self.radiance += s.radiance;
        self.albedo += s.albedo;
        self.normal += s.normal;
        for (a, b) in self.aux.iter_mut().zip(&s.aux) {
            *a += *b;
        }
        self.count += 1;
    }

    #[inline]
    pub fn merge(&mut self, other: &PixelSums) {
        self.radiance += other.radiance;
        self.albedo += other.albedo;
        self.normal += other.normal;
        for (a, b) in self.aux.iter_mut().zip(&other.aux) {
            *a += *b;
        }
        self.count += other.count;
    }
}

#[derive(Clone, Debug)]
pub struct Film {
    pub width: u32,
    pub height: u32,
    pixels: Vec<PixelSums>,
}

/// The finished images of a render.
#[derive(Clone, Debug)]
pub struct FilmImages {
    pub beauty: Image,
    pub albedo: Image,
    pub normal: Image,
    /// Means of the method-specific layers.
    pub aux: [Image; AUX_LAYERS],
}

impl Film {
    pub fn new(width: u32, height: u32) -> Self {
        Film { width, height, pixels: vec![PixelSums::default(); width as usize * height as usize] }
    }

    #[inline]
    pub fn pixel_mut(&mut self, x: u32, y: u32) -> &mut PixelSums {
        &mut self.pixels[y as usize * self.width as usize + x as usize]
    }

    pub fn pixel(&self, x: u32, y: u32) -> &PixelSums {
        &self.pixels[y as usize * self.width as usize + x as usize]
    }

    /// Means per pixel; pixels without samples are black.
    pub fn develop(&self) -> FilmImages {
        let mean = |f: &dyn Fn(&PixelSums) -> Vec3| {
            let data = self
                .pixels
                .iter()
                .map(|p| if p.count > 0 { f(p) / p.count as f32 } else { Vec3::ZERO })
                .collect();
            Image::from_pixels(self.width, self.height, data)
        };
        let normal = {
            let data = self.pixels.iter().map(|p| p.normal.normalize_or_zero()).collect();
            Image::from_pixels(self.width, self.height, data)
        };
        FilmImages {
            beauty: mean(&|p| p.radiance),
            albedo: mean(&|p| p.albedo),
            normal,
            aux: std::array::from_fn(|k| mean(&|p| p.aux[k])),
        }
    }
}
