//! `decomp`'s counts for its statistics.

use crate::render::{Entries, MethodCounts};

/// What a `decomp` render counted. The optional counts belong to phases a render may skip
/// (a loaded photon map or far-field cache, `mode`, `near_reuse` = 0).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DecompCounts {
    /// Photons emitted, when this render shot them, and the automatic count's rounds.
    pub photons_emitted: Option<u64>,
    pub photon_rounds: Option<u64>,
    pub photons_stored: u64,
    /// The far field's shading points, sets, samples and rays, when this render built it.
    pub shading_points: Option<u64>,
    pub far_sets: Option<u64>,
    /// Samples of the far field, built or loaded.
    pub far_samples: Option<u64>,
    pub far_probe_rays: Option<u64>,
    pub far_sample_rays: Option<u64>,
    /// Samples that got more than `rays` rays (`ray_growth`).
    pub far_grown_samples: Option<u64>,
    /// Pieces of the near-field mesh.
    pub near_triangles: Option<u64>,
    /// Pixels whose near sums were computed before the image (`near_reuse`).
    pub pixel_near_sums: Option<u64>,
    /// Near pieces whose radiosity a sum read (computed on first use).
    pub near_radiosities_read: u64,
    pub radiance_photons_computed: u64,
    /// Near sums the render pass computed (samples no pixel's sums served).
    pub near_sums: u64,
    /// The decomposition's share of the render pass, seconds (summed over threads over
    /// their number).
    pub render_decomposition_seconds: f64,
    /// Samples that used their pixel's near sums, and of those the pixel's far SH too.
    pub near_reused: u64,
    pub far_reused: u64,
    /// Per near sum of the render pass: pieces that passed every test, points examined.
    pub mean_viable_triangles: f64,
    pub mean_examined_points: f64,
}

impl MethodCounts for DecompCounts {
    fn entries(&self) -> Vec<(&'static str, f64)> {
        Entries::new()
            .optional_count("photons_emitted", self.photons_emitted)
            .optional_count("photon_rounds", self.photon_rounds)
            .count("photons_stored", self.photons_stored)
            .optional_count("shading_points", self.shading_points)
            .optional_count("far_sets", self.far_sets)
            .optional_count("far_samples", self.far_samples)
            .optional_count("far_probe_rays", self.far_probe_rays)
            .optional_count("far_sample_rays", self.far_sample_rays)
            .optional_count("far_grown_samples", self.far_grown_samples)
            .optional_count("near_triangles", self.near_triangles)
            .optional_count("pixel_near_sums", self.pixel_near_sums)
            .count("near_radiosities_read", self.near_radiosities_read)
            .count("radiance_photons_computed", self.radiance_photons_computed)
            .count("near_sums", self.near_sums)
            .number("render_decomposition_seconds", self.render_decomposition_seconds)
            .count("near_reused", self.near_reused)
            .count("far_reused", self.far_reused)
            .number("mean_viable_triangles", self.mean_viable_triangles)
            .number("mean_examined_points", self.mean_examined_points)
            .done()
    }
    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}
