//! An automatic photon count: photons are shot in rounds until the map is dense enough
//! where the camera looks, instead of a fixed number chosen per scene.
//!
//! A fixed count is either wasted or too small: a small, directly lit room needs far fewer
//! photons than one whose visible part gets light only through a door. What scenes have in
//! common at their good counts is that most estimates at the surfaces the camera sees are
//! k-nearest estimates with their k photons, not fixed-radius ones starved at the map's
//! maximum radius (measured: `docs/decisions/photon-count.md`).
//!
//! **The goal** ([`DensityGoal`]): at least `fraction` of the probes (points with the
//! normal of the side they shade) each see `photons` photons within `radius`, counted
//! with the same front-side test as every estimate (`NORMAL_COS`, arriving from the
//! front). For the k-nearest estimate at a probe this is the same as asking that its
//! disc of k photons have radius at most `radius`.
//!
//! **Rounds** ([`build_to_density`]): a first round of `min` photons; after each round
//! the counts at the probes, which grow in proportion to the photons shot, predict the
//! count that meets the goal; the next round shoots up to that prediction (at least
//! [`MIN_GROWTH`] and at most [`MAX_GROWTH`] times the photons so far), until the goal is
//! met or `max` photons are shot. A prediction just short costs one more small round; a
//! margin on it costs more, since it shoots photons beyond the goal on every render. The
//! prediction from a small median count is coarse, so a round grows by at most
//! [`MAX_GROWTH`], and such a round can still end well past the goal (measured:
//! `docs/decisions/photon-count.md`). Photon i is keyed by (i, seed) as in
//! [`super::PhotonMap::build`], so the rounds' photons are those of one shot of the final
//! count, and the count, the map and the image do not depend on the thread count.
//! The powers are divided by the final count once the last round is in.
//!
//! Each round's photons are counted against the probes in a uniform grid of cells at
//! least twice the radius wide, so that a photon's probes lie in at most 2×2×2 cells.
//! The photon kd-tree's range query (`KdTree::for_each_within`) over the probes does the
//! same, but is slower where most photons are far from every probe (measured:
//! `docs/decisions/photon-count.md`).
//!
//! *Limitation:* a probe that no light reaches counts as not dense enough however many
//! photons are shot, so a view in which most shading points are unlit drives the count to
//! `max`. Telling an unlit point from a sparsely lit one (a room lit through a door may
//! see about one photon per probe after the first round) would need more than the counts.

use std::time::Instant;

use glam::{IVec3, Vec3};
use rayon::prelude::*;

use super::{
    counts_on_side, shoot_range_with, trace_photon, Photon, PhotonMap, PhotonSettings, PhotonStats, BATCH,
    PHOTON_DOMAIN,
};
use crate::scene::Scene;

/// A round at least multiplies the photons shot so far by this (a prediction just short of
/// the goal would otherwise give rounds of a few photons).
pub const MIN_GROWTH: f64 = 1.1;
/// A round at most multiplies the photons shot so far by this (the prediction from few
/// counted photons is unreliable).
pub const MAX_GROWTH: f64 = 4.0;
/// The most cells of the probe grid; wider cells above it.
const MAX_CELLS: usize = 1 << 22;

/// What "dense enough" means (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DensityGoal {
    /// Distance within which photons count at a probe (world units).
    pub radius: f32,
    /// Photons a probe must see within `radius`.
    pub photons: usize,
    /// Fraction of the probes that must see them, in (0, 1].
    pub fraction: f32,
}

/// The bounds of the automatic count.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CountLimits {
    /// Photons of the first round.
    pub min: u64,
    /// Photons at most.
    pub max: u64,
}

/// How the automatic count went.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AutoCountReport {
    pub rounds: u32,
    pub probes: usize,
    /// Fraction of the probes that see the goal's photons at the final count.
    pub served: f32,
    /// Whether the goal was met (else `max` photons were shot).
    pub met: bool,
}

/// A probe: a point and the unit normal of the side it shades.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Probe {
    pub p: Vec3,
    pub n: Vec3,
}

/// Shoots photons in rounds until `goal` is met at `probes` or `limits.max` photons are
/// shot, and builds the map (`settings.photons` is ignored; the stats' `emitted` is the
/// final count). With no probes the first round is the map.
pub fn build_to_density(
    scene: &Scene,
    settings: &PhotonSettings,
    probes: &[Probe],
    goal: &DensityGoal,
    limits: CountLimits,
) -> (PhotonMap, PhotonStats, AutoCountReport) {
    let start = Instant::now();
    let grid = ProbeGrid::new(probes, goal.radius);
    let max = limits.max.max(1);
    let mut target = limits.min.clamp(1, max);
    let mut shot = 0u64;
    let mut rays = 0u64;
    let mut photons: Vec<Photon> = Vec::new();
    let mut counts = vec![0u32; probes.len()];
    let mut report = AutoCountReport { probes: probes.len(), ..AutoCountReport::default() };
    loop {
        let (round, round_rays) =
            shoot_range_with(scene, shot..target, 1.0, settings.seed, PHOTON_DOMAIN, trace_photon);
        grid.add_counts(&round, &mut counts);
        photons.extend(round);
        rays += round_rays;
        shot = target;
        report.rounds += 1;
        let reached = count_reached_by(&counts, goal.fraction);
        report.served = served_fraction(&counts, goal.photons);
        report.met = probes.is_empty() || reached >= goal.photons as u32;
        tracing::debug!(
            "photon count: round {} at {shot} photons: {:.1}% of the probes see {}, {:.0}% reach {reached}",
            report.rounds,
            100.0 * report.served,
            goal.photons,
            100.0 * goal.fraction
        );
        if report.met || shot >= max {
            break;
        }
        target = next_round_target(shot, reached, goal.photons, max);
    }
    let scale = (1.0 / shot as f64) as f32;
    for ph in &mut photons {
        ph.power *= scale;
    }
    let stats = PhotonStats {
        emitted: shot,
        rays,
        trace_seconds: start.elapsed().as_secs_f64(),
        ..PhotonStats::default()
    };
    let (map, stats) = PhotonMap::finish(photons, settings, stats);
    (map, stats, report)
}

/// The photon count of the next round after `shot` photons, when the probe count that
/// the goal's fraction of probes reaches is `reached` and the goal is `wanted`: the
/// prediction `shot` × wanted / reached, between [`MIN_GROWTH`] and [`MAX_GROWTH`] times
/// `shot`, at most `max`, rounded up to whole batches.
pub fn next_round_target(shot: u64, reached: u32, wanted: usize, max: u64) -> u64 {
    let growth = if reached == 0 { MAX_GROWTH } else { wanted as f64 / reached as f64 };
    let target = (shot as f64 * growth.clamp(MIN_GROWTH, MAX_GROWTH)).round() as u64;
    target.div_ceil(BATCH).saturating_mul(BATCH).clamp(shot + 1, max.max(shot + 1))
}

/// The largest count that at least `fraction` of the probes reach (0 without probes).
pub fn count_reached_by(counts: &[u32], fraction: f32) -> u32 {
    if counts.is_empty() {
        return 0;
    }
    let mut sorted = counts.to_vec();
    sorted.sort_unstable_by(|a, b| b.cmp(a));
    let needed =
        ((fraction.clamp(0.0, 1.0) as f64 * counts.len() as f64).ceil() as usize).clamp(1, counts.len());
    sorted[needed - 1]
}

/// The fraction of probes whose count is at least `wanted`.
fn served_fraction(counts: &[u32], wanted: usize) -> f32 {
    if counts.is_empty() {
        return 1.0;
    }
    counts.iter().filter(|&&c| c as usize >= wanted).count() as f32 / counts.len() as f32
}

/// Whether `ph` counts at a probe with normal `n` within squared distance `r2` of `p`.
#[inline]
fn counts_at(ph: &Photon, p: Vec3, n: Vec3, r2: f32) -> bool {
    ph.p.distance_squared(p) <= r2 && counts_on_side(ph, n)
}

/// The probes sorted into a uniform grid of cells at least 2 × radius wide.
pub struct ProbeGrid<'a> {
    probes: &'a [Probe],
    radius: f32,
    origin: Vec3,
    cell: f32,
    dims: IVec3,
    /// Probe indices by cell; cell c's are `order[starts[c]..starts[c + 1]]`.
    starts: Vec<u32>,
    order: Vec<u32>,
}

impl<'a> ProbeGrid<'a> {
    pub fn new(probes: &'a [Probe], radius: f32) -> Self {
        let radius = if radius.is_finite() { radius.max(0.0) } else { 0.0 };
        let (lo, hi) = probes.iter().fold((Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)), |(lo, hi), pr| {
            (lo.min(pr.p), hi.max(pr.p))
        });
        if probes.is_empty() || !lo.is_finite() || !hi.is_finite() {
            return ProbeGrid {
                probes,
                radius,
                origin: Vec3::ZERO,
                cell: 1.0,
                dims: IVec3::ONE,
                starts: vec![0, 0],
                order: Vec::new(),
            };
        }
        let extent = (hi - lo).max(Vec3::splat(1e-6));
        let mut cell = (2.0 * radius).max(extent.max_element() * 1e-6);
        let dims_for = |cell: f32| (extent / cell).floor().as_ivec3() + IVec3::ONE;
        while {
            let d = dims_for(cell);
            (d.x as usize).saturating_mul(d.y as usize).saturating_mul(d.z as usize) > MAX_CELLS
        } {
            cell *= 2.0;
        }
        let dims = dims_for(cell);
        let mut grid =
            ProbeGrid { probes, radius, origin: lo, cell, dims, starts: Vec::new(), order: Vec::new() };
        let cells: Vec<usize> = probes.iter().map(|pr| grid.cell_index(grid.cell_of(pr.p))).collect();
        let n_cells = (dims.x * dims.y * dims.z) as usize;
        let mut starts = vec![0u32; n_cells + 1];
        for &c in &cells {
            starts[c + 1] += 1;
        }
        for c in 0..n_cells {
            starts[c + 1] += starts[c];
        }
        let mut next = starts.clone();
        let mut order = vec![0u32; probes.len()];
        for (i, &c) in cells.iter().enumerate() {
            order[next[c] as usize] = i as u32;
            next[c] += 1;
        }
        grid.starts = starts;
        grid.order = order;
        grid
    }

    fn cell_of(&self, p: Vec3) -> IVec3 {
        ((p - self.origin) / self.cell).floor().as_ivec3()
    }

    fn cell_index(&self, c: IVec3) -> usize {
        let c = c.clamp(IVec3::ZERO, self.dims - IVec3::ONE);
        (c.x + self.dims.x * (c.y + self.dims.y * c.z)) as usize
    }

    /// Calls `f` with every probe within `radius` of `ph` that it counts at.
    fn for_probes_of(&self, ph: &Photon, mut f: impl FnMut(usize)) {
        let r2 = self.radius * self.radius;
        // Clamped so that far-away photons stay in i32 range; they find no cell.
        let rel = ((ph.p - self.origin) / self.cell).clamp(Vec3::splat(-2.0), (self.dims + 1).as_vec3());
        let base = rel.floor().as_ivec3();
        let mut lo = base;
        let mut hi = base;
        let frac = rel - rel.floor();
        let reach = self.radius / self.cell;
        for axis in 0..3 {
            // Cells are at least 2 × radius wide, so the disc reaches one neighbour per axis.
            if frac[axis] < reach {
                lo[axis] -= 1;
            }
            if frac[axis] > 1.0 - reach {
                hi[axis] += 1;
            }
        }
        let lo = lo.max(IVec3::ZERO);
        let hi = hi.min(self.dims - IVec3::ONE);
        for z in lo.z..=hi.z {
            for y in lo.y..=hi.y {
                for x in lo.x..=hi.x {
                    let c = self.cell_index(IVec3::new(x, y, z));
                    for &i in &self.order[self.starts[c] as usize..self.starts[c + 1] as usize] {
                        let pr = &self.probes[i as usize];
                        if counts_at(ph, pr.p, pr.n, r2) {
                            f(i as usize);
                        }
                    }
                }
            }
        }
    }

    /// Adds to `counts` (one per probe) the photons of `photons` each probe sees.
    pub fn add_counts(&self, photons: &[Photon], counts: &mut [u32]) {
        if self.probes.is_empty() {
            return;
        }
        let n = self.probes.len();
        let partial = photons
            .par_chunks(1 << 16)
            .map(|chunk| {
                let mut local = vec![0u32; n];
                for ph in chunk {
                    self.for_probes_of(ph, |i| local[i] += 1);
                }
                local
            })
            .reduce(
                || vec![0u32; n],
                |mut a, b| {
                    a.iter_mut().zip(&b).for_each(|(x, y)| *x += y);
                    a
                },
            );
        counts.iter_mut().zip(&partial).for_each(|(c, p)| *c += p);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Color;

    fn lcg(state: &mut u64) -> f32 {
        *state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((*state >> 40) as f32) / (1u64 << 24) as f32
    }

    #[test]
    fn grid_counts_match_a_brute_force_count() {
        let mut s = 7u64;
        let point = |s: &mut u64| Vec3::new(lcg(s), lcg(s) * 0.5, lcg(s) * 2.0);
        let probes: Vec<Probe> = (0..500)
            .map(|i| Probe {
                p: point(&mut s),
                n: if i % 3 == 0 { Vec3::Y } else { Vec3::new(0.6, 0.8, 0.0) },
            })
            .collect();
        let photons: Vec<Photon> = (0..20_000)
            .map(|i| {
                let n = if i % 2 == 0 { Vec3::Y } else { Vec3::new(0.6, 0.8, 0.0) };
                let wi = if i % 5 == 0 { -n } else { n };
                // Some photons outside the probes' box, which the grid must clamp or skip.
                let p = point(&mut s) * 1.2 - Vec3::splat(0.1);
                Photon { p, wi, power: Color::ONE, n }
            })
            .collect();
        for radius in [0.01, 0.07, 0.3, 5.0] {
            let grid = ProbeGrid::new(&probes, radius);
            let mut counts = vec![0u32; probes.len()];
            grid.add_counts(&photons[..7_000], &mut counts);
            grid.add_counts(&photons[7_000..], &mut counts);
            let brute: Vec<u32> = probes
                .iter()
                .map(|pr| {
                    photons.iter().filter(|ph| counts_at(ph, pr.p, pr.n, radius * radius)).count() as u32
                })
                .collect();
            assert_eq!(counts, brute, "radius {radius}");
            assert!(brute.iter().any(|&c| c > 0));
        }
    }

    #[test]
    fn the_count_reached_by_a_fraction_is_that_quantile_from_the_top() {
        let counts = [5, 1, 9, 3, 7, 0];
        assert_eq!(count_reached_by(&counts, 0.5), 5);
        assert_eq!(count_reached_by(&counts, 1.0), 0);
        assert_eq!(count_reached_by(&counts, 0.01), 9);
        assert_eq!(count_reached_by(&[], 0.5), 0);
        assert!((served_fraction(&counts, 5) - 0.5).abs() < 1e-6);
    }

    #[test]
    fn rounds_grow_by_the_prediction_within_bounds_in_whole_batches() {
        let b = BATCH;
        // Half the wanted count: twice the photons; a third: three times.
        assert_eq!(next_round_target(100 * b, 8, 16, u64::MAX), 200 * b);
        assert_eq!(next_round_target(100 * b + 1, 5, 15, u64::MAX), 301 * b);
        // Nothing counted yet: the largest growth.
        assert_eq!(next_round_target(10 * b, 0, 16, u64::MAX), 40 * b);
        // Nearly there: at least the smallest growth.
        assert_eq!(next_round_target(100 * b, 15, 16, u64::MAX), 110 * b);
        // Never beyond the cap, and always more than what was shot below it.
        assert_eq!(next_round_target(100 * b, 1, 16, 150 * b), 150 * b);
        assert_eq!(next_round_target(3, 1, 16, 5), 5);
    }
}
