//! The near-field sums of `decomp` once per pixel (`near_reuse`), the ray tracer's form of
//! a REYES shading rate: Pixie, where the method was first built, evaluates the
//! decomposition at micropolygon vertices, about one per pixel at shading rate 1, not per
//! pixel sample.
//!
//! Before the image, each pixel's first shading point (the first diffuse vertex of its
//! first `shading_points` path, so the same jittered ray) gets its near sums
//! ([`crate::decomp::NearSum`]), computed in parallel and stored by pixel: a pure function
//! of the pixel, so the table does not depend on the thread count. A pixel sample whose
//! first diffuse vertex lies on the same surface (the same scene triangle, or another one
//! within `PLANE_TOLERANCE` of the reuse distance from the point's tangent plane: fine
//! meshes have triangles smaller than a pixel), within `near_reuse` pixel
//! footprints of that point (the footprint of `irrcache::PixelFootprint`, distance to the
//! eye times one pixel's angle, divided by the cosine between the view ray and the normal,
//! at most by 4, since a pixel covers more of a surface seen obliquely) and with a normal within `REUSE_NORMAL_COS` of its
//! normal, uses the stored sums; any other sample (another surface in the pixel, a vertex
//! seen through a mirror, a silhouette) sums on its own, as without reuse. The table
//! stores what its caller computes per point (`decomp` keeps the far field's interpolated
//! SH there too, evaluated at each sample's own normal: the far field varies over x,
//! not over a pixel).
//!
//! The error this adds is the change of the near sums across a pixel, which is below the
//! image's resolution; the time it saves is most of the render (veach-ajar at 16 spp spends
//! about 85% of its render in near sums: 917k sums of ~27 form factors each).

use glam::Vec3;
use rayon::prelude::*;

use super::cached_indirect::DiffuseVertex;
use crate::filter::CropWindow;
use crate::irrcache::PixelFootprint;
use crate::scene::Scene;

/// A sample reuses its pixel's sums only if its normal is within ~8° of the point's.
pub const REUSE_NORMAL_COS: f32 = 0.99;
/// A sample on another triangle reuses the sums only if it lies within this fraction of
/// the reuse distance from the point's tangent plane (the same surface, finely meshed).
pub const PLANE_TOLERANCE: f32 = 0.05;
/// The obliquity allowance 1/cos θ of the reuse distance stops at 4 (θ ≈ 76°).
pub const MIN_VIEW_COS: f32 = 0.25;

/// One pixel's shading point, what was computed there and how far it may be reused
/// (squared).
#[derive(Clone, Copy, Debug)]
struct PixelNear<T> {
    vertex: DiffuseVertex,
    sum: T,
    reach2: f32,
}

/// The sums (`T`) at every pixel's shading point of the film window.
#[derive(Debug)]
pub struct PixelNearSums<T> {
    window: CropWindow,
    width: u64,
    pixels: Vec<Option<PixelNear<T>>>,
}

impl<T: Send + Sync> PixelNearSums<T> {
    /// Sums at `point(x, y)` for every pixel of the film window (`None`: the pixel has no
    /// diffuse vertex), reusable within `reuse_pixels` footprints.
    pub fn build(
        scene: &Scene,
        reuse_pixels: f32,
        point: impl Fn(u32, u32) -> Option<DiffuseVertex> + Sync,
        sum_at: impl Fn(&DiffuseVertex) -> T + Sync,
    ) -> PixelNearSums<T> {
        let window = scene.film_window();
        let footprint = PixelFootprint::from_camera(&scene.camera);
        let pixels = (window.y..window.y + window.height)
            .into_par_iter()
            .flat_map_iter(|y| {
                let (point, sum_at) = (&point, &sum_at);
                (window.x..window.x + window.width).map(move |x| {
                    point(x, y).map(|vertex| {
                        // A pixel covers 1/cos more of a surface seen obliquely.
                        let view = (vertex.p - footprint.eye).normalize_or_zero();
                        let cos = view.dot(vertex.n).abs().max(MIN_VIEW_COS);
                        let reach = reuse_pixels * footprint.at(vertex.p) / cos;
                        PixelNear { vertex, sum: sum_at(&vertex), reach2: reach * reach }
                    })
                })
            })
            .collect();
        PixelNearSums { window, width: scene.camera.width as u64, pixels }
    }

    /// Pixels that have a shading point (each was summed once).
    pub fn len(&self) -> usize {
        self.pixels.iter().filter(|p| p.is_some()).count()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The stored sums of film pixel `pixel` (y·width + x) if `v` may use them, with the
    /// squared distance from `v` to the point they were computed at.
    pub fn get(&self, pixel: u64, v: &DiffuseVertex) -> Option<(&T, f32)> {
        let (x, y) = ((pixel % self.width) as u32, (pixel / self.width) as u32);
        let w = &self.window;
        if pixel == super::NO_PIXEL || x < w.x || y < w.y || x >= w.x + w.width || y >= w.y + w.height {
            return None;
        }
        let entry = self.pixels[((y - w.y) * w.width + (x - w.x)) as usize].as_ref()?;
        let d = v.p - entry.vertex.p;
        let d2 = d.length_squared();
        let close = d2 <= entry.reach2;
        let off_plane = entry.vertex.n.dot(d);
        let coplanar = off_plane * off_plane <= PLANE_TOLERANCE * PLANE_TOLERANCE * entry.reach2;
        let same = (entry.vertex.prim == v.prim || coplanar) && entry.vertex.n.dot(v.n) >= REUSE_NORMAL_COS;
        (close && same).then_some((&entry.sum, d2))
    }

    /// The shading points (for tests and layers).
    pub fn points(&self) -> impl Iterator<Item = Vec3> + '_ {
        self.pixels.iter().flatten().map(|e| e.vertex.p)
    }
}
