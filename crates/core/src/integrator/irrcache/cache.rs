//! The frozen cache: records, the settings that made them, and their octree; weighted
//! interpolation (Ward et al. 1988, eq. for E(x) as Σ w_i E_i(x) / Σ w_i with Ward &
//! Heckbert's extrapolated E_i(x)).

use glam::Vec3;

use super::index::Octree;
use super::record::Record;
use super::weight::Weighting;
use super::CacheSettings;
use crate::Color;

/// A finished irradiance cache. The index is built from the records in their order, so a
/// cache made by the first pass and the same records loaded from a file interpolate
/// bit for bit alike.
#[derive(Clone, Debug)]
pub struct IrrCache {
    settings: CacheSettings,
    records: Vec<Record>,
    index: Octree,
}

/// Calls `visit(record, w)` for every record of `records` (indexed by `index`) with a
/// positive weight at (x, n), in the index's deterministic order.
pub(crate) fn for_each_weighted(
    records: &[Record],
    index: &Octree,
    weighting: &Weighting,
    x: Vec3,
    n: Vec3,
    mut visit: impl FnMut(&Record, f32),
) {
    index.for_each_at(x, |i| {
        let r = &records[i as usize];
        let w = weighting.weight(x, n, r.p, r.n, r.radius);
        if w > 0.0 {
            visit(r, w);
        }
    });
}

impl IrrCache {
    /// A cache over `records` (in this order) made with `settings`.
    pub fn from_records(settings: CacheSettings, records: Vec<Record>) -> IrrCache {
        let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        for r in &records {
            lo = lo.min(r.p - Vec3::splat(r.radius));
            hi = hi.max(r.p + Vec3::splat(r.radius));
        }
        if records.is_empty() {
            (lo, hi) = (Vec3::ZERO, Vec3::ZERO);
        }
        let mut index = Octree::new(lo, hi);
        for (i, r) in records.iter().enumerate() {
            index.insert(i as u32, r.p, r.radius);
        }
        IrrCache { settings, records, index }
    }

    pub fn settings(&self) -> &CacheSettings {
        &self.settings
    }

    pub fn weighting(&self) -> Weighting {
        Weighting::new(self.settings.weight, self.settings.accuracy)
    }

    pub fn records(&self) -> &[Record] {
        &self.records
    }

    pub fn len(&self) -> usize {
        self.records.len()
    }

    pub fn is_empty(&self) -> bool {
        self.records.is_empty()
    }

    /// Σw of the records usable at `x` with unit normal `n`.
    pub fn weight_sum(&self, x: Vec3, n: Vec3) -> f32 {
        let mut total = 0.0;
        for_each_weighted(&self.records, &self.index, &self.weighting(), x, n, |_, w| total += w);
        total
    }

    /// The interpolated indirect irradiance at `x` with unit normal `n` (extrapolating
    /// each record by its gradients when `gradients`), or `None` when no record may serve.
    pub fn interpolate(&self, x: Vec3, n: Vec3, gradients: bool) -> Option<Color> {
        let mut sum = Color::ZERO;
        let mut total = 0.0f32;
        for_each_weighted(&self.records, &self.index, &self.weighting(), x, n, |r, w| {
            sum += r.extrapolate(x, n, gradients) * w;
            total += w;
        });
        (total > 0.0).then(|| sum / total)
    }
}
