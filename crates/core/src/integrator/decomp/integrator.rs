//! Integrator `decomp`: irradiance decomposition (Arikan, Forsyth & O'Brien 2005; the
//! method of `method.md`; its pieces are the modules of this folder).
//!
//! **Preprocess**, each phase timed and shown in the progress display:
//! 1. `shading_points`: `points_per_pixel` camera paths per pixel, each followed through
//!    delta and glossy vertices (by BSDF sampling) to its first diffuse vertex: the
//!    points the far field must serve, and where the photon count is judged.
//! 2. `photons`: the global photon map, the coarse solution (as for `photon`; its
//!    parameters pass through). By default its count is automatic
//!    (`photon_map::auto_count`): photons are shot in rounds until half of (up to 4096 of)
//!    the shading points see `lookup` photons within the map's `radius` (at 16 spp; the
//!    count asked for grows as √spp).
//! 3. `near_field`: the scene's triangles split to x/2 and each piece's radiosity
//!    B = ρ E_photon at its centroid (`near_field`).
//! 4. `far_field`: the seed's recursive bounding-sphere splitting and one SH sample per
//!    final set (`far_field`).
//! 5. `pixel_near` (when `near_reuse` > 0): the near sums at each pixel's first shading
//!    point, which the pixel's samples on the same triangle reuse (`integrator::decomp::pixel_near`).
//!
//! **Render**: camera paths as in the path tracer (next-event estimation with MIS at
//! every vertex, delta and glossy vertices continue by BSDF sampling, Russian roulette);
//! at the first *diffuse* vertex (a `diffuse` BSDF, one- or two-sided) the path stops and
//! adds (ρ/π)·E_indirect, E_indirect = `combine`(E_far, near sums) with E_far the
//! Ramamoorthi–Hanrahan irradiance of the interpolated SH for the shading normal, plus the
//! MIS-weighted emission its BSDF sample finds (the other half of direct light). Paths
//! that meet no diffuse surface within `MAX_DEPTH` vertices end there. The time spent in
//! that estimate (far-field lookups, and near sums for the samples no pixel sum serves) is
//! counted per sample and reported as `render_decomposition_seconds` (summed over threads
//! and divided by their number): the decomposition's share of the render phase, which the
//! bench takes out with the phases above when it bounds what a faster decomposition could
//! gain (`docs/decisions/decomp-time-profile.md`).
//!
//! Parameters: [`DecompIntegrator::param_specs`] (`parallax render --help-integrator decomp`);
//! every default was chosen by measurement against the Mitsuba references, and the numbers
//! and their history are in `docs/decisions/` (`docs/decisions/README.md` indexes them).
//!
//! Output layers: `far` and `near` (E_far and the net near term E_indirect − E_far at
//! the first diffuse vertex, W/m², signed), and `samples` (1 where a far-field sample
//! centre is visible from the camera, splatted 3×3, like the paper's figure).
//!
//! Scene snippet: `<integrator type="decomp"><float name="threshold" value="0.3"/>
//! <integer name="rays" value="128"/></integrator>` or `--integrator decomp --set rays=64`.
//!
//! The photon map and the far-field cache can be saved and loaded (`integrator::files`;
//! the far-field cache's format is `io`); a loaded cache's threshold overrides `threshold`.

use glam::Vec3;

use super::estimator::DecompEstimator;
use super::io as far_io;
use super::params::DecompMode;
use super::pixel_near::PixelNearSums;
use super::preprocess::pixel_shading_point;
use super::{DecompCounts, DecompIntegrator, FarField, NearField};
use crate::cache_file::CacheFileError;
use crate::integrator::common::photon_file::{load_photon_file, save_photon_file};
use crate::integrator::common::{visible_points_layer, CachedIndirectPaths};
use crate::integrator::files::{CacheEntries, CacheReport, PhotonMapReport, Source};
use crate::integrator::method::Integrator;
use crate::photon_map::{PhotonMap, PhotonSettings};
use crate::render::{self, Cancel, PhaseReport, ProgressSink, RenderOutcome, RenderSettings};
use crate::scene::Scene;

impl Integrator for DecompIntegrator {
    fn name(&self) -> &'static str {
        "decomp"
    }

    fn render(
        &self,
        scene: &Scene,
        settings: &RenderSettings,
        progress: &dyn ProgressSink,
        cancel: &Cancel,
    ) -> Result<RenderOutcome, CacheFileError> {
        let mut report = PhaseReport::<DecompCounts>::default();
        let loaded_map = match &self.files.load_photons {
            Some(path) => {
                let wanted = self.photon_map.photon_settings(scene, settings.seed);
                Some(load_photon_file(path, scene, &wanted, self.automatic_photons(), &mut report)?.map)
            }
            None => None,
        };
        let loaded_far = match &self.files.load_cache {
            Some(path) => {
                let far = report.timed("cache_load", || far_io::load(path, scene))?;
                if far.is_empty() {
                    tracing::warn!(
                        "{}: the far-field cache holds no sample; the far field will be black",
                        path.display()
                    );
                }
                tracing::info!(
                    "loaded far-field cache {} ({} samples), shading-point and far-field phases skipped",
                    path.display(),
                    far.len()
                );
                Some(far)
            }
            None => None,
        };
        let preloaded_map = loaded_map.as_ref().or(self.preloaded_map.as_deref());
        let preloaded_far = loaded_far.as_ref().or(self.preloaded_far.as_deref());
        // A loaded cache was built for its own threshold; the near field must use the same.
        let x = preloaded_far
            .and_then(|f| f.settings())
            .map_or_else(|| self.threshold_for(scene), |s| s.threshold);
        let builds_far = preloaded_far.is_none() && self.mode != DecompMode::Near;
        let counts_photons = preloaded_map.is_none() && self.automatic_photons();
        let mut points = if builds_far || counts_photons {
            self.shading_point_phase(scene, settings.seed, progress, &mut report)
        } else {
            Vec::new()
        };
        let owned_map;
        let (map, map_settings): (&PhotonMap, PhotonSettings) = match preloaded_map {
            Some(map) => (map, self.photon_map.photon_settings(scene, settings.seed)),
            None => {
                let (map, made_with) =
                    self.build_photon_map(scene, settings.seed, settings.spp, &points, progress, &mut report);
                owned_map = map;
                (&owned_map, made_with)
            }
        };
        report.counts.photons_stored = map.len() as u64;
        let photons_saved = match &self.files.save_photons {
            Some(path) => Some(save_photon_file(path, scene, map, &map_settings, None, &mut report)?),
            None => None,
        };

        let owned_far;
        let far: &FarField = match (preloaded_far, self.mode) {
            (Some(far), _) => {
                report.counts.far_samples = Some(far.len() as u64);
                far
            }
            (None, DecompMode::Near) => {
                owned_far = FarField::default();
                &owned_far
            }
            (None, _) => {
                owned_far =
                    self.build_far_field_at(scene, map, &mut points, settings.seed, progress, &mut report);
                &owned_far
            }
        };
        let cache_saved = match &self.files.save_cache {
            Some(path) => {
                report.timed("cache_save", || far_io::save(path, scene, far))?;
                tracing::info!("saved far-field cache {} ({} samples)", path.display(), far.len());
                Some(path.clone())
            }
            None => None,
        };
        if self.threshold > 0.0 && self.threshold != x {
            tracing::warn!(
                "decomp: the far-field cache was built with threshold {x}, not {}; using {x}",
                self.threshold
            );
        }
        let (lo, hi) = scene.bounds();
        tracing::info!(
            "decomp: threshold x = {x:.4} ({:.2}% of the scene diagonal {:.4}), {} rays per far-field sample",
            100.0 * x / (hi - lo).length().max(1e-30),
            (hi - lo).length(),
            self.rays
        );

        let near = if self.mode == DecompMode::Far {
            NearField::default()
        } else {
            let (near, near_stats) = report.phase(progress, "near_field", || NearField::build(scene, x));
            tracing::info!(
                "near field: {} triangles from {} scene triangles",
                near_stats.triangles,
                near_stats.source_triangles
            );
            report.counts.near_triangles = Some(near_stats.triangles);
            near
        };

        let near_lookup = self.near_lookup;
        let irradiance = |p: Vec3, n: Vec3| map.irradiance_k_as_built_if_found(scene, p, n, near_lookup);
        let mut indirect =
            DecompEstimator { params: self, near: &near, far, irradiance: &irradiance, pixel_near: None };
        let pixel_near = (self.near_reuse > 0.0 && self.mode != DecompMode::Far).then(|| {
            let per_pixel = self.points_per_pixel;
            let table = report.phase(progress, "pixel_near", || {
                PixelNearSums::build(
                    scene,
                    self.near_reuse,
                    |x, y| pixel_shading_point(scene, x, y, 0, per_pixel, settings.seed),
                    |v| {
                        let sh = indirect.far_sh(v);
                        (indirect.near_sum(v, &sh), sh)
                    },
                )
            });
            report.counts.pixel_near_sums = Some(table.len() as u64);
            table
        });
        indirect.pixel_near = pixel_near.as_ref();
        let estimator = CachedIndirectPaths { indirect: &indirect, component: settings.component };
        let (mut outcome, tally) = render::render_tiles(scene, &estimator, settings, progress, cancel);
        report.counts.near_radiosities_read = near.radiosities_read() as u64;
        report.counts.radiance_photons_computed = map.radiance_photons_computed() as u64;
        outcome.counters.rays += report.rays;
        let c = tally;
        report.counts.near_sums = c.near_sums;
        // Wall-time equivalent, as if the render's threads shared the work evenly.
        let threads = rayon::current_num_threads().max(1) as f64;
        report.counts.render_decomposition_seconds = c.decomposition_nanos as f64 * 1e-9 / threads;
        report.counts.near_reused = c.near_reused;
        report.counts.far_reused = c.far_reused;
        report.counts.mean_viable_triangles = c.near_viable as f64 / c.near_sums.max(1) as f64;
        report.counts.mean_examined_points = c.near_examined as f64 / c.near_sums.max(1) as f64;
        report.phases.append(&mut outcome.phases);
        outcome.phases = report.phases;
        outcome.aux_names = vec!["far".into(), "near".into()];
        outcome
            .extra_layers
            .push(("samples".into(), visible_points_layer(scene, far.samples().iter().map(|s| s.p))));
        outcome.counts = Box::new(report.counts);
        outcome.photon_map = Some(PhotonMapReport {
            source: if preloaded_map.is_some() { Source::Loaded } else { Source::Built },
            file: self.files.load_photons.clone(),
            saved: photons_saved,
            photons: map.len() as u64,
            radiance_photons: map.radiance_photon_count() as u64,
            caustic_photons: 0,
        });
        outcome.cache = Some(CacheReport {
            source: if preloaded_far.is_some() { Source::Loaded } else { Source::Built },
            file: self.files.load_cache.clone(),
            saved: cache_saved,
            entries: CacheEntries::Samples(far.len() as u64),
        });
        Ok(outcome)
    }
}
