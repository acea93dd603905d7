//! `decomp`'s preprocess: the shading points, the photon map with its automatic count,
//! and the far field; each a timed phase of a [`PhaseReport`].

use std::sync::Arc;

use glam::Vec2;
use rayon::prelude::*;

use super::params::{AUTO_PHOTONS_FIRST_ROUND, AUTO_PHOTON_FRACTION, AUTO_PHOTON_PROBES, AUTO_PHOTON_SPP};
use super::{DecompCounts, DecompIntegrator, FarField, FarSettings};
use crate::integrator::common::{first_diffuse_vertex, DiffuseVertex, OrientedPoint, PhotonCoarse};
use crate::photon_map::auto_count::{build_to_density, CountLimits, DensityGoal, Probe};
use crate::photon_map::{PhotonMap, PhotonSettings};
use crate::render::{PhaseReport, ProgressSink};
use crate::sampling::Sampler;
use crate::scene::Scene;

/// Domain tag of the shading-point pass's random streams.
const POINTS_DOMAIN: u64 = 0x5350_5453; // "SPTS"

impl DecompIntegrator {
    /// The far-field cache for `scene` over `map`: the shading-point pass and the set
    /// splitting, each a timed phase in `report`.
    pub fn build_far_field(
        &self,
        scene: &Scene,
        map: &PhotonMap,
        seed: u64,
        progress: &dyn ProgressSink,
        report: &mut PhaseReport<DecompCounts>,
    ) -> FarField {
        let mut points = self.shading_point_phase(scene, seed, progress, report);
        self.build_far_field_at(scene, map, &mut points, seed, progress, report)
    }

    /// The shading points the far field serves (and the automatic photon count probes),
    /// a timed phase in `report`.
    pub fn shading_point_phase(
        &self,
        scene: &Scene,
        seed: u64,
        progress: &dyn ProgressSink,
        report: &mut PhaseReport<DecompCounts>,
    ) -> Vec<OrientedPoint> {
        let points =
            report.phase(progress, "shading_points", || shading_points(scene, self.points_per_pixel, seed));
        report.rays += points.len() as u64;
        points
    }

    /// Whether the photon map is shot by the automatic count (`photons` = 0).
    pub fn automatic_photons(&self) -> bool {
        self.photon_map.photons == 0
    }

    /// The coarse solution's photon map for `spp` samples per pixel, a timed phase in
    /// `report`: `photons` photons, or with `photons` = 0 the automatic count
    /// (`photon_map::auto_count`): rounds until half of the probes taken from `points` see
    /// [`Self::auto_photon_goal`] photons within the map's radius, at most `max_photons`.
    /// Returns the map and the settings it was made with (`photons` = those shot).
    pub fn build_photon_map(
        &self,
        scene: &Scene,
        seed: u64,
        spp: u32,
        points: &[OrientedPoint],
        progress: &dyn ProgressSink,
        report: &mut PhaseReport<DecompCounts>,
    ) -> (PhotonMap, PhotonSettings) {
        let mut settings = self.photon_map.photon_settings(scene, seed);
        let (map, stats, rounds) = report.phase(progress, "photons", || {
            if !self.automatic_photons() {
                let (map, stats) = PhotonMap::build(scene, &settings);
                return (map, stats, None);
            }
            let step = points.len().div_ceil(AUTO_PHOTON_PROBES).max(1);
            let probes: Vec<Probe> = points.iter().step_by(step).map(|fp| Probe { p: fp.p, n: fp.n }).collect();
            let goal = DensityGoal {
                radius: settings.radius,
                photons: self.auto_photon_goal(spp),
                fraction: AUTO_PHOTON_FRACTION,
            };
            let limits = CountLimits { min: AUTO_PHOTONS_FIRST_ROUND.min(self.max_photons), max: self.max_photons };
            let (map, stats, auto) = build_to_density(scene, &settings, &probes, &goal, limits);
            tracing::info!(
                "photon map: automatic count {} in {} rounds: {:.0}% of {} probes see {} photons within the radius {:.4} ({} spp)",
                stats.emitted,
                auto.rounds,
                100.0 * auto.served,
                auto.probes,
                goal.photons,
                goal.radius,
                spp
            );
            if !auto.met {
                tracing::warn!(
                    "photon map: the automatic count stopped at max_photons = {} with {:.0}% of the shading points dense enough (the goal is {:.0}%); the coarse solution may be blurred",
                    self.max_photons,
                    100.0 * auto.served,
                    100.0 * AUTO_PHOTON_FRACTION
                );
            }
            (map, stats, Some(auto.rounds))
        });
        stats.log();
        report.counts.photons_emitted = Some(stats.emitted);
        if let Some(rounds) = rounds {
            report.counts.photon_rounds = Some(rounds as u64);
        }
        report.rays += stats.rays;
        settings.photons = stats.emitted;
        (map, settings)
    }

    /// The photons the automatic count asks half the shading points to see within the
    /// map's radius at `spp` samples per pixel: `lookup` at 16 spp, times √(spp / 16)
    /// (rounded, at least 1). The photon map's error is a fixed pattern that more samples
    /// do not average, so a render with more samples needs a denser map; growing the
    /// photons as √spp keeps the image converging as spp grows
    /// (`docs/decisions/photon-count.md`).
    pub fn auto_photon_goal(&self, spp: u32) -> usize {
        let scale = (spp.max(1) as f64 / AUTO_PHOTON_SPP as f64).sqrt();
        ((self.photon_map.lookup as f64 * scale).round() as usize).max(1)
    }

    /// The far-field cache over `points` (reordered), a timed phase in `report`.
    pub fn build_far_field_at(
        &self,
        scene: &Scene,
        map: &PhotonMap,
        points: &mut [OrientedPoint],
        seed: u64,
        progress: &dyn ProgressSink,
        report: &mut PhaseReport<DecompCounts>,
    ) -> FarField {
        let x = self.threshold_for(scene);
        let coarse = PhotonCoarse::at_hits(map, self.photon_map.radiance_lookup);
        let far_settings = FarSettings {
            threshold: x,
            rays: self.rays,
            far_rays: self.far_rays,
            normal_split: self.normal_split,
            falloff: self.falloff,
            split_reach: self.split_reach,
            ray_growth: self.ray_growth,
            gradients: self.far_gradients,
            split_gradient: self.split_gradient,
            seed,
        };
        let (far, stats) =
            report.phase(progress, "far_field", || FarField::build(scene, points, &far_settings, &coarse));
        tracing::info!(
            "far field: {} shading points, {} sets, {} samples ({} with more than {} rays), {} probe + {} sample rays ({} near hits)",
            stats.points,
            stats.sets,
            stats.samples,
            stats.grown_samples,
            self.rays,
            stats.probe_rays,
            stats.sample_rays,
            stats.near_hits
        );
        let c = &mut report.counts;
        c.shading_points = Some(stats.points);
        c.far_sets = Some(stats.sets);
        c.far_samples = Some(stats.samples);
        c.far_probe_rays = Some(stats.probe_rays);
        c.far_sample_rays = Some(stats.sample_rays);
        c.far_grown_samples = Some(stats.grown_samples);
        report.rays += stats.probe_rays + stats.sample_rays;
        far
    }

    /// Renders with a far-field cache built or loaded beforehand (its threshold wins).
    pub fn with_far_field(mut self, far: FarField) -> Self {
        self.preloaded_far = Some(Arc::new(far));
        self
    }
}

/// The first diffuse vertex of `per_pixel` camera paths through every pixel of the film
/// (or its crop), in pixel order: deterministic and independent of the thread count.
pub fn shading_points(scene: &Scene, per_pixel: u32, seed: u64) -> Vec<OrientedPoint> {
    let crop = scene.film_window();
    (crop.y..crop.y + crop.height)
        .into_par_iter()
        .flat_map_iter(|y| {
            let mut row = Vec::new();
            for x in crop.x..crop.x + crop.width {
                for s in 0..per_pixel {
                    if let Some(v) = pixel_shading_point(scene, x, y, s, per_pixel, seed) {
                        row.push(v.point());
                    }
                }
            }
            row
        })
        .collect()
}

/// The first diffuse vertex of shading-point path `s` (of `per_pixel`) through pixel
/// (x, y): its own jittered camera ray and random stream.
pub(super) fn pixel_shading_point(
    scene: &Scene,
    x: u32,
    y: u32,
    s: u32,
    per_pixel: u32,
    seed: u64,
) -> Option<DiffuseVertex> {
    let pixel = y as u64 * scene.camera.width as u64 + x as u64;
    let mut sampler = Sampler::for_domain(POINTS_DOMAIN, pixel * per_pixel as u64 + s as u64, seed);
    let offset = scene.film.filter.sample_offset(sampler.next_2d());
    let ray = scene.camera.generate_ray(Vec2::new(x as f32 + 0.5, y as f32 + 0.5) + offset);
    first_diffuse_vertex(scene, ray, &mut sampler)
}
