//! The near field (`method.md` §3): the scene's triangles split to the threshold's scale,
//! each with a coarse radiosity, summed per shading point with analytic form factors.
//!
//! **Preprocess** ([`NearField::build`]): every triangle whose material has a non-delta
//! component is split until the largest distance from its centroid to a corner is below
//! x/2 (Pixie's `TRIANGLE_TO_ALPHA`; a centroid query of radius x then finds every piece
//! closer than about x/2 and none farther than 3x/2). Split rule (Pixie's, simplified): if
//! the longest edge exceeds 1.5× the second, halve it; otherwise split into four at the
//! edge midpoints. Pure-delta triangles (mirror, smooth glass) and near-mirrors (rough
//! conductors and dielectrics with α < `bsdf::NEAR_MIRROR_ALPHA`) are left out: their
//! light is a caustic, not diffuse radiosity, and the far field sees them as they are.
//! Each piece stores its corners, centroid, front normal (the winding's, which is the side
//! a one-sided material scatters on), its source triangle, the opacity and the BSDF's
//! albedo ρ at its centroid. Its radiosity on each side,
//!
//! ```text
//! B = ρ(uv_c) · E_photon(c, ±n)    (W/m², reflected exitance; emission excluded),
//! ```
//!
//! from the coarse solution at the centroid (the back side is black unless the material
//! is two-sided), is read the first time a sum needs that side of the piece and kept
//! (Pixie does the same per piece): most pieces of a large scene are never near a
//! shading point, and a photon lookup costs far more than a form factor. Sides are read
//! apart because the back of a two-sided wall is rarely seen and its lookup is the
//! dearest: with no photons behind it the k-nearest search cannot shrink its radius and
//! visits every photon within the map's maximum radius. The value is a pure function of the piece,
//! so the order in which threads fill the cache does not matter. Pieces are made in
//! parallel and collected in source order: deterministic.
//!
//! **Sum** ([`NearField::gather`]) at P with unit normal n (on the side being shaded):
//! the pieces whose centroid lies within x of P (a kd-tree range query, never a scan) that
//! are not cut from P's own triangle, that P sees from a scattering side, and that are
//! not entirely below P's tangent plane. No visibility is traced (the paper's heuristic).
//! Each gives F (clipped contour formula, [`super::form_factor`]) times its opacity, and
//!
//! ```text
//! Σ F B,   Σ F,   Σ F π L_far(ω_t)
//! ```
//!
//! with ω_t toward the clipped piece's centre; the integrator combines them
//! (`near_combine`). A piece whose radiosity has no estimate (the coarse solution finds no
//! photon on that side of its centroid within the map's radius: thin faces, slits) is left
//! out, its directions to the far field: a starved zero read as darkness would subtract the
//! far field there and leave black pixels where the reference is lit. Pieces whose estimate
//! rests on only a few photons are kept: a thin estimate is better than none (measured:
//! `docs/decisions/near-starved-pieces.md`).

use std::sync::OnceLock;
use std::time::Instant;

use glam::Vec3;
use rayon::prelude::*;

use super::form_factor::{clip_above, polygon_form_factor};
use crate::photon_map::kdtree::KdTree;
use crate::scene::Scene;
use crate::Color;

/// A piece is split until its centroid-to-corner distance is below this fraction of x.
pub const SPLIT_FRACTION: f32 = 0.5;
/// A piece whose plane is closer to P than this fraction of x is seen edge-on (or is P's
/// own surface) and is skipped.
const PLANE_EPSILON: f32 = 1e-4;
/// Safety cap on the pieces one source triangle may produce (a sliver triangle against a
/// tiny threshold); beyond it the piece is kept larger than asked.
const MAX_PIECES_PER_TRIANGLE: usize = 1 << 16;

/// One near-field piece.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NearTriangle {
    pub v: [Vec3; 3],
    pub centre: Vec3,
    /// Unit front normal (the winding's).
    pub n: Vec3,
    /// The BSDF's albedo at the centroid.
    pub albedo: Color,
    pub two_sided: bool,
    /// Mitsuba `mask` opacity at the centroid (1 without a mask).
    pub opacity: f32,
    /// The scene triangle it was cut from.
    pub source: u32,
}

/// The three sums of one near-field evaluation and what it cost.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NearSum {
    /// Σ F·B, W/m²: the near irradiance before the far field is subtracted.
    pub fb: Color,
    /// Σ F: the share of the hemisphere the near pieces cover.
    pub f: f32,
    /// Σ F·π·L_far(ω_t): the far-field irradiance the near pieces hide.
    pub f_far: Color,
    /// Pieces that passed every test.
    pub viable: u32,
    /// Points the range query examined (its cost).
    pub examined: u32,
}

#[derive(Clone, Copy, Debug, Default)]
pub struct NearStats {
    pub source_triangles: u64,
    pub triangles: u64,
    pub seconds: f64,
}

/// The near-field mesh with its spatial index.
#[derive(Debug, Default)]
pub struct NearField {
    triangles: Vec<NearTriangle>,
    /// Radiosity leaving the front and the back of each piece, each side once read (`None`:
    /// the coarse solution has no estimate there).
    radiosity: Vec<[OnceLock<Option<Color>>; 2]>,
    tree: KdTree,
    threshold: f32,
}

/// The coarse solution's irradiance E(p, n) on the side `n` faces; `None` where it has no
/// estimate (no photon found).
pub type Irradiance<'a> = &'a (dyn Fn(Vec3, Vec3) -> Option<Color> + Sync);

impl NearField {
    /// Splits the scene's triangles to `threshold`.
    pub fn build(scene: &Scene, threshold: f32) -> (NearField, NearStats) {
        let start = Instant::now();
        let geometry = &scene.geometry;
        let max_corner = threshold * SPLIT_FRACTION;
        let count = geometry.triangle_count();
        let triangles: Vec<NearTriangle> = (0..count as u32)
            .into_par_iter()
            .flat_map_iter(|prim| {
                let material = scene.material(prim);
                let mut pieces = Vec::new();
                let probe = material.at(glam::Vec2::ZERO);
                let n = geometry.face_normal(prim);
                if holds(&probe.bsdf) && n != Vec3::ZERO {
                    split(geometry.vertices(prim), max_corner, &mut pieces);
                }
                let [ia, ib, ic] = geometry.triangles[prim as usize].map(|i| i as usize);
                let (pa, pb, pc) = (geometry.positions[ia], geometry.positions[ib], geometry.positions[ic]);
                let uv = |x: Vec3| {
                    let (b1, b2) = barycentric(x, pa, pb, pc);
                    geometry.uvs[ia] * (1.0 - b1 - b2) + geometry.uvs[ib] * b1 + geometry.uvs[ic] * b2
                };
                pieces
                    .into_iter()
                    .map(|v| {
                        let centre = (v[0] + v[1] + v[2]) / 3.0;
                        let uv_c = uv(centre);
                        NearTriangle {
                            v,
                            centre,
                            n,
                            albedo: material.at(uv_c).bsdf.albedo(),
                            two_sided: material.two_sided,
                            opacity: material.opacity_at(uv_c),
                            source: prim,
                        }
                    })
                    .collect::<Vec<_>>()
            })
            .collect();
        Self::from_triangles(triangles, threshold, count as u64, start)
    }

    fn from_triangles(
        mut triangles: Vec<NearTriangle>,
        threshold: f32,
        source_triangles: u64,
        start: Instant,
    ) -> (NearField, NearStats) {
        let tree = KdTree::build(&mut triangles, |t| t.centre);
        let stats = NearStats {
            source_triangles,
            triangles: triangles.len() as u64,
            seconds: start.elapsed().as_secs_f64(),
        };
        let radiosity = (0..triangles.len()).map(|_| [OnceLock::new(), OnceLock::new()]).collect();
        (NearField { triangles, radiosity, tree, threshold }, stats)
    }

    /// A near field over given pieces (for tests and tools).
    pub fn from_pieces(triangles: Vec<NearTriangle>, threshold: f32) -> NearField {
        Self::from_triangles(triangles, threshold, 0, Instant::now()).0
    }

    pub fn triangles(&self) -> &[NearTriangle] {
        &self.triangles
    }

    pub fn threshold(&self) -> f32 {
        self.threshold
    }

    /// Radiosity of piece `i` on its front (`back` false) or back, read from
    /// `irradiance` on first use of that side.
    pub fn radiosity(&self, i: usize, back: bool, irradiance: Irradiance<'_>) -> Option<Color> {
        *self.radiosity[i][back as usize].get_or_init(|| {
            let t = &self.triangles[i];
            match (back, t.two_sided) {
                (false, _) => irradiance(t.centre, t.n).map(|e| t.albedo * e),
                (true, true) => irradiance(t.centre, -t.n).map(|e| t.albedo * e),
                (true, false) => Some(Color::ZERO),
            }
        })
    }

    /// Pieces with at least one side's radiosity read so far.
    pub fn radiosities_read(&self) -> usize {
        self.radiosity.iter().filter(|r| r.iter().any(|side| side.get().is_some())).count()
    }

    /// The near sums at `p` with unit normal `n` on scene triangle `prim` (whose pieces
    /// are skipped); `far_radiance(ω)` is the far field's radiance toward ω (zero for the
    /// near-only mode); radiosities come from `irradiance` (see the module docs).
    pub fn gather(
        &self,
        p: Vec3,
        n: Vec3,
        prim: u32,
        far_radiance: &dyn Fn(Vec3) -> Color,
        irradiance: Irradiance<'_>,
    ) -> NearSum {
        let mut sum = NearSum::default();
        let x = self.threshold;
        let plane_eps = PLANE_EPSILON * x;
        let examined = self.tree.for_each_within(p, x * x, |i, _| {
            let t = &self.triangles[i];
            if t.source == prim {
                return;
            }
            let side = (p - t.centre).dot(t.n);
            let front = side > plane_eps;
            if !(front || (side < -plane_eps && t.two_sided)) {
                return;
            }
            let clipped = clip_above(&t.v, p, n);
            if clipped.len == 0 {
                return;
            }
            let f = polygon_form_factor(p, n, clipped.vertices()) * t.opacity;
            if !(f > 0.0) {
                return;
            }
            // A piece whose centroid no photon reaches has no radiosity estimate, and a
            // zero would subtract its share of the far field for darkness that is not
            // there: its directions are left to the far field.
            let Some(b) = self.radiosity(i, !front, irradiance) else {
                return;
            };
            let w = (clipped.centre() - p).normalize_or_zero();
            sum.fb += b * f;
            sum.f += f;
            sum.f_far += far_radiance(w) * (std::f32::consts::PI * f);
            sum.viable += 1;
        });
        sum.examined = examined as u32;
        sum
    }
}

/// Whether the near field represents surfaces of `bsdf`: it has a non-delta component
/// and is not a near-mirror (see the module docs).
pub fn holds(bsdf: &crate::bsdf::Bsdf) -> bool {
    bsdf.has_smooth_component() && !bsdf.is_near_mirror()
}

/// Barycentric (b1, b2) of `x` in triangle (a, b, c) (x in its plane).
fn barycentric(x: Vec3, a: Vec3, b: Vec3, c: Vec3) -> (f32, f32) {
    let (e1, e2, d) = (b - a, c - a, x - a);
    let (d11, d12, d22) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
    let (d1, d2) = (d.dot(e1), d.dot(e2));
    let det = d11 * d22 - d12 * d12;
    if !(det.abs() > 0.0) {
        return (1.0 / 3.0, 1.0 / 3.0);
    }
    ((d22 * d1 - d12 * d2) / det, (d11 * d2 - d12 * d1) / det)
}

/// Appends the pieces of `v` whose centroid-to-corner distance is below `max_corner`.
fn split(v: [Vec3; 3], max_corner: f32, out: &mut Vec<[Vec3; 3]>) {
    let start = out.len();
    let mut stack = vec![v];
    while let Some(t) = stack.pop() {
        let c = (t[0] + t[1] + t[2]) / 3.0;
        let reach = t.iter().map(|x| (*x - c).length()).fold(0.0f32, f32::max);
        if !(reach >= max_corner) || out.len() - start + stack.len() >= MAX_PIECES_PER_TRIANGLE {
            out.push(t);
            continue;
        }
        // Edges i: from corner i to corner i+1.
        let len2 = [0, 1, 2].map(|i| (t[(i + 1) % 3] - t[i]).length_squared());
        let longest = (0..3).max_by(|&a, &b| len2[a].total_cmp(&len2[b])).unwrap_or(0);
        let second = (0..3).filter(|&i| i != longest).map(|i| len2[i]).fold(0.0f32, f32::max);
        if len2[longest] > 2.25 * second {
            let (a, b, o) = (t[longest], t[(longest + 1) % 3], t[(longest + 2) % 3]);
            let m = (a + b) * 0.5;
            stack.push([a, m, o]);
            stack.push([m, b, o]);
        } else {
            let m01 = (t[0] + t[1]) * 0.5;
            let m12 = (t[1] + t[2]) * 0.5;
            let m20 = (t[2] + t[0]) * 0.5;
            stack.extend([[t[0], m01, m20], [m01, t[1], m12], [m20, m12, t[2]], [m01, m12, m20]]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitting_keeps_area_orientation_and_size() {
        let v = [Vec3::ZERO, Vec3::new(4.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0)];
        let n = (v[1] - v[0]).cross(v[2] - v[0]).normalize();
        let area = |t: &[Vec3; 3]| 0.5 * (t[1] - t[0]).cross(t[2] - t[0]).length();
        let mut pieces = Vec::new();
        split(v, 0.25, &mut pieces);
        assert!(pieces.len() > 10);
        let total: f32 = pieces.iter().map(area).sum();
        assert!((total - area(&v)).abs() < 1e-4 * area(&v));
        for t in &pieces {
            let c = (t[0] + t[1] + t[2]) / 3.0;
            assert!(t.iter().all(|x| (*x - c).length() < 0.25));
            let nt = (t[1] - t[0]).cross(t[2] - t[0]).normalize();
            assert!(nt.dot(n) > 0.999, "a piece flipped its winding");
        }
    }

    #[test]
    fn barycentric_round_trips() {
        let (a, b, c) = (Vec3::new(0.0, 0.0, 1.0), Vec3::new(2.0, 0.0, 1.0), Vec3::new(0.0, 3.0, 1.0));
        let x = a * 0.2 + b * 0.5 + c * 0.3;
        let (b1, b2) = barycentric(x, a, b, c);
        assert!((b1 - 0.5).abs() < 1e-5 && (b2 - 0.3).abs() < 1e-5);
    }
}
