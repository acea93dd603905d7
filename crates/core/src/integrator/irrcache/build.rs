//! The first pass: placing records, deterministically.
//!
//! Candidates (one camera path's first diffuse vertex per pixel) arrive in a fixed
//! coarse-to-fine order ([`coarse_to_fine`]) and are taken in batches of `BATCH`. For a
//! batch, rounds repeat until no candidate is left:
//!
//! 1. (parallel, read-only) keep the candidates the cache does not cover
//!    (Σw < `Weighting::cover_threshold`);
//! 2. (sequential) thin them: skip a candidate that an earlier kept one is sure to cover,
//!    i.e. that one's record at its smallest possible radius (min_spacing) would already
//!    weigh enough;
//! 3. (parallel) gather a record for every kept candidate, each with its own random
//!    stream keyed by the candidate's pixel and the seed;
//! 4. (sequential, in order) insert each gathered record unless the records inserted
//!    before it now cover its point (the gather is then wasted, and counted); the skipped
//!    candidates go to the next round.
//!
//! Every decision is sequential and every parallel step is a pure function of the state
//! at its start, so the records do not depend on the thread count. Each round inserts at
//! least its first kept candidate, so the rounds end.
//!
//! A record's radius (influence radius, `weight` module docs), in order:
//! scale × raw radius (`Weighting::radius_scale`), at most max_spacing; the gradient
//! limit R ≤ scale · E/|∇_t E| (luminance; Křivánek et al. 2006); neighbour clamping
//! R_i ≤ R_j + scale·|x_i − x_j| over the records whose spheres overlap it, and the same
//! bound the other way for those records (Křivánek et al. 2006; Mitsuba 0.6 clamps both);
//! last the clamp to [min_spacing, max_spacing] pixel footprints at the record (the
//! distance to the eye times the angle of one pixel at the image centre), which the
//! neighbours' update also respects.
//!
//! The min_spacing floor can raise a radius above the gradient limit. The translational
//! gradient of such a record is then scaled down to |∇_t E|·R = scale·E, so the
//! extrapolation still changes E by at most the accuracy's share within the record's
//! reach. Without that, records in corners and at contact shadows (short hit distances,
//! photon-map radiance noise divided by them) extrapolate to many times E, and gradients
//! then raise the error instead of lowering it (measured: `docs/decisions/irrcache-settings.md`).

use std::time::Instant;

use glam::Vec3;
use rayon::prelude::*;

use super::cache::{for_each_weighted, IrrCache};
use super::hemisphere::{self, Gathered, HemisphereLayout};
use super::index::Octree;
use super::record::Record;
use super::weight::Weighting;
use super::{CacheSettings, WeightKind};
use crate::integrator::common::{CoarseRadiance, OrientedPoint, PixelFootprint};
use crate::math::luminance;
use crate::render::{Cancel, ProgressSink, RayCounters};
use crate::sampling::Sampler;
use crate::scene::Scene;

/// Domain tag of the record gathers' random streams.
pub const RECORD_DOMAIN: u64 = 0x4952_4543; // "IREC"
/// Candidates per batch.
pub const BATCH: usize = 256;
/// The coarsest stride (pixels) of the coarse-to-fine order.
pub const COARSEST_STRIDE: u32 = 16;

/// A point that needs irradiance, with the key of its random stream (its pixel).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Candidate {
    pub key: u64,
    pub point: OrientedPoint,
}

/// What the first pass did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BuildStats {
    pub candidates: u64,
    pub records: u64,
    /// Gathers computed (records plus wasted ones).
    pub gathers: u64,
    /// Gathers whose point was covered by the time they were inserted.
    pub wasted_gathers: u64,
    /// Rays traced by the gathers (including the paths of `gather = path`).
    pub gather_rays: u64,
    pub shadow_rays: u64,
    /// Candidates skipped by thinning (and tested again in a later round).
    pub thinned: u64,
    pub rounds: u64,
    /// Records whose radius neighbour clamping reduced (new or old).
    pub neighbour_clamped: u64,
    /// Records whose translational gradient was scaled down to the gradient limit
    /// because min_spacing held their radius above it.
    pub gradient_limited: u64,
    /// Stopped by a cancel before every batch was done.
    pub cancelled: bool,
    pub seconds: f64,
}

/// Crop-relative pixels (x, y) of a `width` × `height` image in coarse-to-fine order:
/// every `COARSEST_STRIDE`-th pixel of every such row, then each finer stride's new
/// pixels, row by row.
pub fn coarse_to_fine(width: u32, height: u32) -> Vec<(u32, u32)> {
    let mut out = Vec::with_capacity(width as usize * height as usize);
    let mut stride = COARSEST_STRIDE;
    loop {
        for y in (0..height).step_by(stride as usize) {
            for x in (0..width).step_by(stride as usize) {
                let coarser = stride < COARSEST_STRIDE && x % (2 * stride) == 0 && y % (2 * stride) == 0;
                if !coarser {
                    out.push((x, y));
                }
            }
        }
        if stride == 1 {
            return out;
        }
        stride /= 2;
    }
}

struct Builder<'a> {
    scene: &'a Scene,
    settings: &'a CacheSettings,
    footprint: PixelFootprint,
    source: &'a dyn CoarseRadiance,
    weighting: Weighting,
    layout: HemisphereLayout,
    records: Vec<Record>,
    /// Each record's smallest allowed radius (min_spacing at its position).
    min_radius: Vec<f32>,
    index: Octree,
}

/// Runs the first pass over `candidates` (in their order) and freezes the records.
pub fn build(
    scene: &Scene,
    candidates: &[Candidate],
    settings: &CacheSettings,
    footprint: &PixelFootprint,
    source: &dyn CoarseRadiance,
    progress: &dyn ProgressSink,
    cancel: &Cancel,
) -> (IrrCache, BuildStats) {
    let start = Instant::now();
    let (lo, hi) = scene.bounds();
    let mut b = Builder {
        scene,
        settings,
        footprint: *footprint,
        source,
        weighting: Weighting::new(settings.weight, settings.accuracy),
        layout: HemisphereLayout::for_rays(settings.rays),
        records: Vec::new(),
        min_radius: Vec::new(),
        index: Octree::new(lo, hi),
    };
    let cover = b.weighting.cover_threshold();
    let mut stats = BuildStats { candidates: candidates.len() as u64, ..Default::default() };
    progress.begin("records", candidates.len() as u64);
    for batch in candidates.chunks(BATCH) {
        if cancel.is_cancelled() {
            stats.cancelled = true;
            break;
        }
        let mut pending: Vec<Candidate> = batch.to_vec();
        while !pending.is_empty() {
            stats.rounds += 1;
            let uncovered: Vec<Candidate> =
                pending.par_iter().filter(|c| b.weight_sum(c) < cover).copied().collect();
            let mut keep: Vec<Candidate> = Vec::new();
            let mut skipped = Vec::new();
            for c in uncovered {
                if keep.iter().any(|k| b.guarantees(k, &c, cover)) {
                    skipped.push(c);
                } else {
                    keep.push(c);
                }
            }
            let gathered: Vec<(Gathered, RayCounters)> = keep.par_iter().map(|c| b.gather(c)).collect();
            for (c, (g, counters)) in keep.iter().zip(gathered) {
                stats.gathers += 1;
                stats.gather_rays += counters.rays;
                stats.shadow_rays += counters.shadow_rays;
                if b.weight_sum(c) >= cover {
                    stats.wasted_gathers += 1;
                    continue;
                }
                let (clamped, limited) = b.insert(c, &g);
                stats.neighbour_clamped += clamped;
                stats.gradient_limited += limited as u64;
            }
            stats.thinned += skipped.len() as u64;
            pending = skipped;
        }
        progress.advance(batch.len() as u64);
    }
    progress.end();
    stats.records = b.records.len() as u64;
    let cache = IrrCache::from_records(*settings, b.records);
    stats.seconds = start.elapsed().as_secs_f64();
    (cache, stats)
}

impl Builder<'_> {
    fn weight_sum(&self, c: &Candidate) -> f32 {
        let mut total = 0.0;
        for_each_weighted(&self.records, &self.index, &self.weighting, c.point.p, c.point.n, |_, w| {
            total += w
        });
        total
    }

    /// [min_spacing, max_spacing] pixel footprints at `p`, world units.
    fn radius_bounds(&self, p: Vec3) -> (f32, f32) {
        let fp = self.footprint.at(p);
        // A floor far below any scene scale keeps a record at the eye usable.
        let floor = 1e-6 * (1.0 + p.abs().max_element());
        let lo = (self.settings.min_spacing * fp).max(floor);
        (lo, (self.settings.max_spacing * fp).max(lo))
    }

    /// Whether `k`'s record, whatever its radius, will cover `c` on its own.
    fn guarantees(&self, k: &Candidate, c: &Candidate, cover: f32) -> bool {
        let (r_min, _) = self.radius_bounds(k.point.p);
        self.weighting.weight(c.point.p, c.point.n, k.point.p, k.point.n, r_min) >= cover
    }

    fn gather(&self, c: &Candidate) -> (Gathered, RayCounters) {
        let mut sampler = Sampler::for_domain(RECORD_DOMAIN, c.key, self.settings.seed);
        let mut counters = RayCounters::default();
        let q = &c.point;
        let g = hemisphere::gather(
            self.scene,
            q.p,
            q.n,
            q.ng,
            self.layout,
            self.source,
            true,
            &mut sampler,
            &mut counters,
        );
        (g, counters)
    }

    /// Adds the record gathered at `c` (radius rules in the module docs); returns how
    /// many radii neighbour clamping reduced and whether its gradient was limited.
    fn insert(&mut self, c: &Candidate, g: &Gathered) -> (u64, bool) {
        let p = c.point.p;
        let s = self.weighting.radius_scale();
        let raw = match self.settings.weight {
            WeightKind::Ward => g.harmonic_distance,
            WeightKind::Tabellion => g.min_distance,
        };
        let (r_lo, r_hi) = self.radius_bounds(p);
        let mut r = (s * raw).min(r_hi);
        let slope = Record::luminance_grad_t(&g.grad_t).length();
        let level = luminance(g.e);
        if slope > 0.0 && level.is_finite() {
            r = r.min(s * level / slope);
        }
        let mut clamped = 0;
        // The final radius is at most max(r, r_lo): every neighbour it can overlap.
        let reach = r.max(r_lo);
        let neighbours = self.index.overlapping(p - Vec3::splat(reach), p + Vec3::splat(reach));
        let before = r;
        for &j in &neighbours {
            let o = &self.records[j as usize];
            let d = (p - o.p).length();
            if d < r + o.radius {
                r = r.min(o.radius + s * d);
            }
        }
        clamped += (r < before) as u64;
        r = r.clamp(r_lo, r_hi);
        if !(r > 0.0) {
            r = r_lo;
        }
        for &j in &neighbours {
            let (o, floor) = (&mut self.records[j as usize], self.min_radius[j as usize]);
            let d = (p - o.p).length();
            if d < r + o.radius {
                let bound = (r + s * d).max(floor);
                if bound < o.radius {
                    o.radius = bound;
                    clamped += 1;
                }
            }
        }
        // Neighbours met later only shrink r, so the bound set here holds for good.
        let mut grad_t = g.grad_t;
        let limited = slope * r > s * level && level.is_finite();
        if limited {
            let k = s * level / (slope * r);
            grad_t = grad_t.map(|v| v * k);
        }
        let id = self.records.len() as u32;
        self.records.push(Record { p, n: c.point.n, e: g.e, radius: r, grad_r: g.grad_r, grad_t });
        self.min_radius.push(r_lo);
        self.index.insert(id, p, r);
        (clamped, limited)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coarse_to_fine_visits_every_pixel_once_coarse_first() {
        for (w, h) in [(1, 1), (37, 20), (64, 64)] {
            let order = coarse_to_fine(w, h);
            assert_eq!(order.len(), (w * h) as usize);
            let mut seen = vec![false; (w * h) as usize];
            for &(x, y) in &order {
                assert!(!seen[(y * w + x) as usize]);
                seen[(y * w + x) as usize] = true;
            }
            let first_fine = order.iter().position(|&(x, y)| x % 2 == 1 || y % 2 == 1).unwrap_or(order.len());
            assert!(order[..first_fine].iter().all(|&(x, y)| x % 2 == 0 && y % 2 == 0));
            assert_eq!(order[0], (0, 0));
        }
    }
}
