//! The near-field sums of `decomp` once per pixel (`near_reuse`), the ray tracer's form of
//! a REYES shading rate: Pixie, where the method was first built, evaluates the
//! decomposition at micropolygon vertices, about one per pixel at shading rate 1, not per
//! pixel sample.
//!
//! Before the image, each pixel's first shading point (the first diffuse vertex of its
//! first `shading_points` path, so the same jittered ray) gets its near sums
//! ([`crate::integrator::decomp::NearSum`]), computed in parallel and stored by pixel: a pure function
//! of the pixel, so the table does not depend on the thread count. A pixel sample whose
//! first diffuse vertex lies on the same surface (the same scene triangle, or another one
//! within `PLANE_TOLERANCE` of the reuse distance from the point's tangent plane: fine
//! meshes have triangles smaller than a pixel), within `near_reuse` pixel
//! footprints of that point (the footprint of `common::PixelFootprint`, distance to the
//! eye times one pixel's angle, divided by the cosine between the view ray and the normal,
//! at most by 4, since a pixel covers more of a surface seen obliquely) and with a normal within `REUSE_NORMAL_COS` of its
//! normal, uses the stored sums. A sample its own pixel's point does not serve (another
//! surface in the pixel, a vertex seen through a glossy reflection) tries the 8
//! neighbouring pixels' points by the same test and uses the closest that serves it; only
//! a sample none serves sums on its own, as without reuse. The neighbours serve many of
//! the samples their own pixel's point does not, without raising the error (measured:
//! `docs/decisions/near-reuse.md`). The table stores what its caller computes per point
//! (`decomp` keeps the far field's interpolated SH there too, evaluated at each sample's
//! own normal: the far field varies over x, not over a pixel).
//!
//! The error this adds is the change of the near sums across a pixel, which is below the
//! image's resolution; the time it saves can be most of the render, whose cost the near
//! sums can dominate (measured: `docs/decisions/near-reuse.md`).

use glam::Vec3;
use rayon::prelude::*;

use crate::filter::CropWindow;
use crate::integrator::common::{DiffuseVertex, PixelFootprint};
use crate::scene::Scene;

/// A sample reuses its pixel's sums only if its normal is within ~8° of the point's.
pub const REUSE_NORMAL_COS: f32 = 0.99;
/// A sample on another triangle reuses the sums only if it lies within this fraction of
/// the reuse distance from the point's tangent plane (the same surface, finely meshed).
pub const PLANE_TOLERANCE: f32 = 0.05;
/// The obliquity allowance 1/cos θ of the reuse distance stops at 4 (θ ≈ 76°).
pub const MIN_VIEW_COS: f32 = 0.25;

/// The pixels around a pixel, tried when its own point does not serve a sample.
const NEIGHBOURS: [(i64, i64); 8] = [(-1, -1), (0, -1), (1, -1), (-1, 0), (1, 0), (-1, 1), (0, 1), (1, 1)];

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

    /// The stored sums of film pixel `pixel` (y·width + x) if `v` may use them, else the
    /// closest of its neighbours' that `v` may use, with the squared distance from `v` to
    /// the point they were computed at.
    pub fn get(&self, pixel: u64, v: &DiffuseVertex) -> Option<(&T, f32)> {
        let (x, y) = ((pixel % self.width) as u32, (pixel / self.width) as u32);
        let w = &self.window;
        if pixel == crate::render::NO_PIXEL || x < w.x || y < w.y || x >= w.x + w.width || y >= w.y + w.height
        {
            return None;
        }
        let (cx, cy) = (x - w.x, y - w.y);
        if let Some(found) = self.serves(cx, cy, v) {
            return Some(found);
        }
        let mut best: Option<(&T, f32)> = None;
        for (dx, dy) in NEIGHBOURS {
            let (nx, ny) = (cx as i64 + dx, cy as i64 + dy);
            if nx < 0 || ny < 0 || nx >= w.width as i64 || ny >= w.height as i64 {
                continue;
            }
            if let Some(found) = self.serves(nx as u32, ny as u32, v) {
                if best.is_none_or(|b| found.1 < b.1) {
                    best = Some(found);
                }
            }
        }
        best
    }

    /// The sums of the window pixel (cx, cy) if `v` may use them (see the module docs).
    fn serves(&self, cx: u32, cy: u32, v: &DiffuseVertex) -> Option<(&T, f32)> {
        let entry = self.pixels[(cy * self.window.width + cx) as usize].as_ref()?;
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

#[cfg(test)]
mod tests {
    use super::*;

    fn vertex(x: f32, prim: u32) -> DiffuseVertex {
        DiffuseVertex { p: Vec3::new(x, 0.0, 0.0), n: Vec3::Z, ng: Vec3::Z, prim }
    }

    /// A 3x1 window: pixel 0 has no point, pixel 1 a point at x = 0 on triangle 1, pixel 2
    /// a point at x = 1 on triangle 2 (a different surface: one unit above the plane).
    fn table() -> PixelNearSums<&'static str> {
        let at = |p: Vec3, prim: u32, sum| {
            Some(PixelNear { vertex: DiffuseVertex { p, n: Vec3::Z, ng: Vec3::Z, prim }, sum, reach2: 0.25 })
        };
        PixelNearSums {
            window: CropWindow { x: 0, y: 0, width: 3, height: 1 },
            width: 3,
            pixels: vec![None, at(Vec3::ZERO, 1, "one"), at(Vec3::new(1.0, 0.0, 1.0), 2, "two")],
        }
    }

    #[test]
    fn a_sample_its_pixel_does_not_serve_takes_a_neighbours_sums() {
        let t = table();
        // Its own pixel's point serves it.
        assert_eq!(t.get(1, &vertex(0.1, 1)).map(|(s, _)| *s), Some("one"));
        // Pixel 0 has no point and pixel 2's is on another surface: the neighbour serves.
        assert_eq!(t.get(0, &vertex(0.2, 1)).map(|(s, _)| *s), Some("one"));
        assert_eq!(t.get(2, &vertex(0.2, 1)).map(|(s, _)| *s), Some("one"));
        let (_, d2) = t.get(2, &vertex(0.2, 1)).unwrap();
        assert!((d2 - 0.04).abs() < 1e-6);
        // Beyond every reach, or facing another way, nothing serves: the sample sums alone.
        assert!(t.get(0, &vertex(0.6, 1)).is_none());
        let tilted = DiffuseVertex { n: Vec3::X, ..vertex(0.1, 1) };
        assert!(t.get(1, &tilted).is_none());
        // A pixel outside the window or no pixel at all is never served.
        assert!(t.get(crate::render::NO_PIXEL, &vertex(0.1, 1)).is_none());
    }
}
