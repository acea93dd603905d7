//! `irrcache`'s counts for its statistics.

use super::BuildStats;
use crate::render::{Entries, MethodCounts};

/// What an `irrcache` render counted.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct IrrCacheCounts {
    /// Photons emitted when this render shot the map (`gather = photon`), and stored.
    pub photons_emitted: Option<u64>,
    pub photons_stored: Option<u64>,
    /// The first pass, when this render made the cache.
    pub first_pass: Option<BuildStats>,
    pub records: u64,
    /// Mean record radius in pixels at the record.
    pub mean_radius_pixels: f64,
    /// Interpolations the render pass asked for, and the gathers made where no record served.
    pub lookups: u64,
    pub final_gathers: u64,
}

impl MethodCounts for IrrCacheCounts {
    fn entries(&self) -> Vec<(&'static str, f64)> {
        let pass = self.first_pass.as_ref();
        Entries::new()
            .optional_count("photons_emitted", self.photons_emitted)
            .optional_count("photons_stored", self.photons_stored)
            .optional_count("candidates", pass.map(|p| p.candidates))
            .optional_count("record_gathers", pass.map(|p| p.gathers))
            .optional_count("wasted_gathers", pass.map(|p| p.wasted_gathers))
            .optional_count("gather_rays", pass.map(|p| p.gather_rays))
            .optional_count("gather_shadow_rays", pass.map(|p| p.shadow_rays))
            .optional_count("thinned", pass.map(|p| p.thinned))
            .optional_count("neighbour_clamped", pass.map(|p| p.neighbour_clamped))
            .optional_count("gradient_limited", pass.map(|p| p.gradient_limited))
            .count("records", self.records)
            .number("mean_radius_pixels", self.mean_radius_pixels)
            .count("lookups", self.lookups)
            .count("final_gathers", self.final_gathers)
            .done()
    }
    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}
