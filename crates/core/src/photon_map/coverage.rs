//! How much of a density estimate's disc lies on the surface: the boundary-bias
//! correction of the photon map's estimates (photon-map setting `boundary_correction`).
//!
//! A k-nearest estimate divides the photons' power by the disc area π r². Where the
//! surface ends within r of the query point (a wall meeting the floor, the corner of a
//! room, the edge of a table) the photons come only from the part of the disc that is
//! surface, so the estimate is too dark: by half on a wall–floor edge, by three quarters in
//! a room's corner (the boundary bias of density estimation; Silverman 1986). Uncorrected,
//! it darkens the indirect light of every photon-based method here and draws dark lines
//! along every edge.
//!
//! [`DiscCoverage`] finds which part of the disc is surface: `COVERAGE_PROBES` points q of
//! the disc in the plane of (p, n), spread by Vogel's spiral (a sunflower pattern: the
//! cells of points nearest each have about equal areas). A point counts when (1) nothing
//! lies between p and q at `LIFT` × r above the plane (a box standing on the floor or the
//! wall of a corner hides what is behind it, and no photon lands there), and (2) a ray from
//! `PROBE_HEIGHT` × r above q down along −n, as far below the plane, meets a surface whose
//! geometric normal is within `NORMAL_COS` of ±n (a perpendicular wall's photons do not
//! count in the estimate either, `counts_on_side`; beyond a table's edge there is no
//! surface). The innermost point always counts. The estimate then sums only the photons
//! whose nearest probe point counted, over f π r², f the fraction of points that counted.
//! Leaving the other photons out matters as much as the area: they lie beyond a wall,
//! light leaking under it from the next room, which the area alone would double. The band
//! of ±r/2 keeps a curved surface covered while its sag across the disc stays below r/2.
//!
//! It costs 2 × `COVERAGE_PROBES` rays per estimate, so it serves estimates that are few
//! and reused: the radiance photons' irradiance (computed once each) and `decomp`'s
//! near-field radiosities. The full estimate at every ray hit, and the fallback where no
//! radiance photon serves, stay uncorrected.
//!
//! The correction is on by default for `decomp` only: the final-gather methods (`photon`,
//! `irrcache`), with their fixed photon counts, end too bright with it where estimates are
//! starved, and on a small test room it takes away `irrcache`'s gain from its gradients.
//! In a furnace (E = π everywhere) the probe cells' staircase leaves an estimate near a
//! floor's edge a little below the exact cut disc's value (a covered cell straddling the
//! edge counts area beyond it, an uncovered one loses its photons on the surface side).
//! Counting the photons of cells that are merely not surface, and tracing a ray to each
//! photon of a hidden cell, comes closer there but is worse on a real scene, so the simpler
//! rule stays (measured, with and without the correction per method:
//! `docs/decisions/boundary-correction.md`).

use glam::{Vec2, Vec3};

use crate::geometry::Ray;
use crate::math::Frame;
use crate::scene::Scene;

/// Probe points per disc (coverage in steps of 1/17).
pub const COVERAGE_PROBES: usize = 33;
/// Height above the disc, as a fraction of its radius, where the probe rays start (and
/// depth below it where they stop).
pub const PROBE_HEIGHT: f32 = 0.5;
/// Height above the disc, as a fraction of its radius, of the rays from p to the probes.
pub const LIFT: f32 = 0.25;

/// Which probe points of one estimate's disc lie on its surface.
#[derive(Clone, Debug)]
pub struct DiscCoverage {
    p: Vec3,
    frame: Frame,
    points: [Vec2; COVERAGE_PROBES],
    /// Bit j: probe point j is surface.
    covered: u64,
}

impl DiscCoverage {
    /// Probes the disc of radius `r` around `p` in the plane normal to `n` (unit) in
    /// `scene`: 2 rays per point but the innermost. For r ≤ 0 every point counts.
    pub fn probe(scene: &Scene, p: Vec3, n: Vec3, r: f32) -> Self {
        let frame = Frame::from_normal(n);
        let golden = std::f32::consts::PI * (3.0 - 5.0f32.sqrt());
        let points: [Vec2; COVERAGE_PROBES] = std::array::from_fn(|j| {
            let radius = r * ((j as f32 + 0.5) / COVERAGE_PROBES as f32).sqrt();
            let angle = golden * j as f32;
            Vec2::new(radius * angle.cos(), radius * angle.sin())
        });
        let mut coverage = DiscCoverage { p, frame, points, covered: 1 };
        if !(r > 0.0) {
            coverage.covered = u64::MAX >> (64 - COVERAGE_PROBES);
            return coverage;
        }
        let h = PROBE_HEIGHT * r;
        let lifted = p + n * (LIFT * r);
        for (j, q) in points.iter().enumerate().skip(1) {
            let offset = frame.to_world(q.extend(0.0));
            let target = p + offset + n * (LIFT * r);
            let to = target - lifted;
            let dist = to.length();
            if scene.occluded(&Ray::segment(lifted, to / dist, dist)) {
                continue;
            }
            let ray = Ray::segment(p + offset + n * h, -n, 2.0 * h);
            if scene
                .intersect(&ray)
                .is_some_and(|hit| scene.geometry.face_normal(hit.prim).dot(n).abs() > super::NORMAL_COS)
            {
                coverage.covered |= 1 << j;
            }
        }
        coverage
    }

    /// The fraction of the disc that is surface.
    pub fn fraction(&self) -> f32 {
        self.covered.count_ones() as f32 / COVERAGE_PROBES as f32
    }

    /// Whether a photon at `q` lies in the cell of a probe point that is surface (by its
    /// position projected into the disc's plane).
    pub fn covers(&self, q: Vec3) -> bool {
        let d = self.frame.to_local(q - self.p).truncate();
        let nearest = (0..COVERAGE_PROBES)
            .min_by(|&a, &b| {
                (self.points[a] - d).length_squared().total_cmp(&(self.points[b] - d).length_squared())
            })
            .unwrap_or(0);
        self.covered & (1 << nearest) != 0
    }
}
