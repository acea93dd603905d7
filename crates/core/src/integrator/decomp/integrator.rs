//! Integrator `decomp`: irradiance decomposition (Arikan, Forsyth & O'Brien 2005; the
//! method of `method.md`, pieces in `crate::decomp`).
//!
//! **Preprocess**, each phase timed and shown in the progress display:
//! 1. `shading_points`: `points_per_pixel` camera paths per pixel, each followed through
//!    delta and glossy vertices (by BSDF sampling) to its first diffuse vertex: the
//!    points the far field must serve, and where the photon count is judged.
//! 2. `photons`: the global photon map, the coarse solution (as for `photon`; its
//!    parameters pass through). By default its count is automatic
//!    (`photon::auto_count`): photons are shot in rounds until half of (up to 4096 of)
//!    the shading points see `lookup` photons within the map's `radius` (at 16 spp; the
//!    count asked for grows as √spp).
//! 3. `near_field`: the scene's triangles split to x/2 and each piece's radiosity
//!    B = ρ E_photon at its centroid (`decomp::near_field`).
//! 4. `far_field`: the seed's recursive bounding-sphere splitting and one SH sample per
//!    final set (`decomp::far_field`).
//! 5. `pixel_near` (when `near_reuse` > 0): the near sums at each pixel's first shading
//!    point, which the pixel's samples on the same triangle reuse (`integrator::pixel_near`).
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
//! | parameter | default | meaning |
//! |---|---|---|
//! | `threshold` | 0 | near/far distance x, world units; 0 = 1% (`DEFAULT_THRESHOLD_FRACTION`) of the scene's bounding-box diagonal (printed) |
//! | `rays` | 128 | rays per far-field sample (samples serving many shading points get more: `ray_growth`) |
//! | `far_rays` | `shared` (`discard` with `near_combine` = `scale`) | far-field rays' hits closer than x on surfaces the near field holds: `shared`, `keep`, `discard` (the seed's) or `skip` (`far_field::FarRays`) |
//! | `near_combine` | `subtract` | `subtract`: E_far + ΣF(B − πL_far(ω_t)) / max(1, ΣF); `scale`: ΣFB / max(1, ΣF) + max(0, 1 − ΣF)E_far (`combine`) |
//! | `normal_split` | true | also split far-field sets whose normals spread beyond 60° |
//! | `falloff` | 2.5 | far-field influence radius / set radius (Pixie uses 3) |
//! | `split_reach` | 4 | far-field sets larger than x split when a ray hits within this many set radii of the centroid (1: the seed's bounding-sphere rule) |
//! | `ray_growth` | 8 | the most rays a far-field sample gets, as a multiple of `rays`: `rays` × √(n / n̄) for a set of n shading points, n̄ on average (`far_field::sample_rays`) |
//! | `far_gradients` | true | far-field samples carry translational gradients of their SH coefficients (`gradient`), each carried at most one set radius (`far_field::EXTRAPOLATION_REACH`) |
//! | `split_gradient` | 0 (off) | with `far_gradients`, a set larger than x also splits where its irradiance changes by more than this fraction across its radius |
//! | `points_per_pixel` | 1 | shading points gathered per pixel for the far field |
//! | `near_lookup` | 16 | photons per radiosity estimate of a near-field piece |
//! | `near_reuse` | 1.5 | pixel footprints within which a sample on its pixel's shading-point surface reuses the near sums computed there (`pixel_near`; 0: every sample sums); within `FAR_REUSE_REACH` · x it reuses the far SH too |
//! | `mode` | `full` | `full`; `near`: direct light plus the near field only; `far`: direct light plus the far field only |
//! | `photons` | 0 | photons of the coarse solution; 0 = automatic: shot in rounds until half the shading points see `lookup` × √(spp/16) photons within the map's `radius` (`auto_photon_goal`) |
//! | `max_photons` | 8000000 | the most photons the automatic count shoots (a warning says when it stops there) |
//! | `radiance_photons` | 1/32 | fraction of the stored photons made radiance photons (the far-field rays read them) |
//! | `lookup`, `radius`, `radiance_lookup`, `kernel` | as `photon` | the coarse solution's lookups (`common::photon_params`) |
//! | `boundary_correction` | true | the photon map's estimates over the surface part of their disc (`photon_map::coverage`) |
//!
//! Every default was chosen by measurement against the Mitsuba references; the numbers and
//! their history are in `docs/decisions/` (`docs/decisions/README.md` indexes them).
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

use std::sync::Arc;
use std::time::Instant;

use glam::{Vec2, Vec3};
use rayon::prelude::*;

use super::io as far_io;
use super::near_field::Irradiance;
use super::pixel_near::PixelNearSums;
use super::{combine, FarField, FarRays, FarSettings, NearCombine, NearField, NearSum, Sh9};
use crate::cache_file::CacheFileError;
use crate::film::AUX_LAYERS;
use crate::integrator::common::photon_file::{load_photon_file, save_photon_file};
use crate::integrator::common::{
    first_diffuse_vertex, visible_points_layer, CachedIndirectPaths, DiffuseVertex, IndirectIrradiance,
    OrientedPoint, PhotonCoarse, PhotonMapParams,
};
use crate::integrator::files::{CacheFiles, CacheReport, PhotonMapReport, Source};
use crate::integrator::method::Integrator;
use crate::integrator::params::{ParamError, Params};
use crate::photon_map::auto_count::{build_to_density, CountLimits, DensityGoal, Probe};
use crate::photon_map::{PhotonMap, PhotonSettings};
use crate::render::{
    self, Cancel, PhaseReport, ProgressSink, RayCounters, RenderOutcome, RenderSettings, Tally,
};
use crate::sampling::Sampler;
use crate::scene::Scene;
use crate::Color;

/// The default threshold as a fraction of the scene's bounding-box diagonal.
pub const DEFAULT_THRESHOLD_FRACTION: f32 = 0.01;
/// Photons of the coarse solution by default: 0, the automatic count (`photon::auto_count`).
pub const DEFAULT_PHOTONS: u64 = 0;
/// The fraction of the probes that must meet the automatic count's goal: the median
/// (`docs/decisions/photon-count.md` says why not more).
pub const AUTO_PHOTON_FRACTION: f32 = 0.5;
/// At most this many shading points are the automatic count's probes (every m-th).
pub const AUTO_PHOTON_PROBES: usize = 4096;
/// The samples per pixel at which the automatic count asks for `lookup` photons within
/// the map's radius; at n spp it asks for √(n / AUTO_PHOTON_SPP) times as many.
pub const AUTO_PHOTON_SPP: u32 = 16;
/// Photons of the automatic count's first round (32 batches).
pub const AUTO_PHOTONS_FIRST_ROUND: u64 = 32 * crate::photon_map::BATCH;
/// The most photons the automatic count shoots by default (`max_photons`).
pub const DEFAULT_MAX_PHOTONS: u64 = 8_000_000;
/// Fraction of stored photons made radiance photons by default: 1/32 of a 1M map is about
/// as many as `photon`'s 1/8 of 200k.
pub const DEFAULT_RADIANCE_PHOTONS: f32 = 0.031_25;
/// Pixel footprints within which a sample reuses its pixel's near sums (`near_reuse`).
pub const DEFAULT_NEAR_REUSE: f32 = 1.5;
/// The default most rays a far-field sample gets, as a multiple of `rays`.
pub const DEFAULT_RAY_GROWTH: f32 = 8.0;
/// A sample that reuses its pixel's near sums reuses its far SH too if it lies within this
/// fraction of x of the pixel's point: the far field varies over x (its samples' radii),
/// which a pixel spans only in a coarse image (`docs/decisions/near-reuse.md`).
pub const FAR_REUSE_REACH: f32 = 0.5;
/// Domain tag of the shading-point pass's random streams.
const POINTS_DOMAIN: u64 = 0x5350_5453; // "SPTS"

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DecompMode {
    Full,
    Near,
    Far,
}

#[derive(Clone, Debug)]
pub struct DecompIntegrator {
    /// The coarse solution's parameters.
    pub photon_map: PhotonMapParams,
    /// A photon map to render with instead of shooting one (`with_map`).
    pub preloaded_map: Option<Arc<PhotonMap>>,
    /// 0: automatic.
    pub threshold: f32,
    pub rays: u32,
    pub far_rays: FarRays,
    pub near_combine: NearCombine,
    pub normal_split: bool,
    pub falloff: f32,
    /// Far-field sets split when a ray hits within this many set radii (seed: 1).
    pub split_reach: f32,
    /// The most rays a far-field sample gets, as a multiple of `rays`.
    pub ray_growth: f32,
    /// Far-field samples carry translational gradients (`decomp::gradient`).
    pub far_gradients: bool,
    /// Far-field sets larger than x also split where their irradiance changes by more than
    /// this fraction across them (0: off).
    pub split_gradient: f32,
    pub points_per_pixel: u32,
    /// Photons per radiosity estimate of a near-field piece (k).
    pub near_lookup: usize,
    /// Pixel footprints within which a sample reuses its pixel's near sums (0: never).
    pub near_reuse: f32,
    /// The most photons the automatic count shoots.
    pub max_photons: u64,
    pub mode: DecompMode,
    /// A far-field cache to render with instead of building one (`with_far_field`).
    pub preloaded_far: Option<Arc<FarField>>,
    /// Photon map and far-field cache files to load instead of building, or to save to.
    pub files: CacheFiles,
}

impl Default for DecompIntegrator {
    fn default() -> Self {
        DecompIntegrator {
            photon_map: PhotonMapParams {
                photons: DEFAULT_PHOTONS,
                radiance_photons: DEFAULT_RADIANCE_PHOTONS,
                boundary_correction: true,
                ..PhotonMapParams::default()
            },
            preloaded_map: None,
            threshold: 0.0,
            rays: 128,
            far_rays: FarRays::Shared,
            near_combine: NearCombine::Subtract,
            normal_split: true,
            falloff: 2.5,
            split_reach: 4.0,
            ray_growth: DEFAULT_RAY_GROWTH,
            far_gradients: true,
            split_gradient: 0.0,
            points_per_pixel: 1,
            near_lookup: 16,
            near_reuse: DEFAULT_NEAR_REUSE,
            max_photons: DEFAULT_MAX_PHOTONS,
            mode: DecompMode::Full,
            preloaded_far: None,
            files: CacheFiles::default(),
        }
    }
}

impl DecompIntegrator {
    pub fn from_params(params: &mut Params) -> Result<Self, ParamError> {
        params.set_integrator("decomp");
        let d = Self::default();
        let photon_map = PhotonMapParams::from_params_with(params, &d.photon_map)?;
        let threshold = params.float("threshold", d.threshold as f64)?;
        if !(threshold >= 0.0 && threshold < f32::MAX as f64) {
            return Err(params.out_of_range("threshold", "must be positive (or 0 = automatic)"));
        }
        // An explicit 0 is the automatic value; a negative or NaN one was refused above.
        let rays = params.integer("rays", d.rays as i64)?;
        if !(1..=1_000_000).contains(&rays) {
            return Err(params.out_of_range("rays", "must be between 1 and 10^6"));
        }
        let near_combine = match params.choice("near_combine", &["subtract", "scale"], "subtract")? {
            "scale" => NearCombine::Scale,
            _ => NearCombine::Subtract,
        };
        // `scale` weighs the far field by the share the near pieces leave, which assumes it
        // holds about the mean radiance in their directions: `discard`'s fill.
        let far_rays_default = match near_combine {
            NearCombine::Scale => FarRays::Discard,
            NearCombine::Subtract => d.far_rays,
        };
        let far_rays = params.choice("far_rays", &FarRays::NAMES, far_rays_default.name())?;
        let far_rays = FarRays::from_name(far_rays).unwrap_or(far_rays_default);
        let normal_split = params.boolean("normal_split", d.normal_split)?;
        let falloff = params.float("falloff", d.falloff as f64)?;
        if !(0.5..=100.0).contains(&falloff) {
            return Err(params.out_of_range("falloff", "must be between 0.5 and 100"));
        }
        let split_reach = params.float("split_reach", d.split_reach as f64)?;
        if !(1.0..=1000.0).contains(&split_reach) {
            return Err(params.out_of_range("split_reach", "must be between 1 and 1000"));
        }
        let ray_growth = params.float("ray_growth", d.ray_growth as f64)?;
        if !(1.0..=1000.0).contains(&ray_growth) {
            return Err(params.out_of_range("ray_growth", "must be between 1 and 1000"));
        }
        let far_gradients = params.boolean("far_gradients", d.far_gradients)?;
        let split_gradient = params.float("split_gradient", d.split_gradient as f64)?;
        if !(0.0..=1000.0).contains(&split_gradient) {
            return Err(params.out_of_range("split_gradient", "must be between 0 (off) and 1000"));
        }
        if split_gradient > 0.0 && !far_gradients {
            return Err(params.out_of_range("split_gradient", "needs far_gradients = true"));
        }
        let points_per_pixel = params.integer("points_per_pixel", d.points_per_pixel as i64)?;
        if !(1..=64).contains(&points_per_pixel) {
            return Err(params.out_of_range("points_per_pixel", "must be between 1 and 64"));
        }
        let near_lookup = params.integer("near_lookup", d.near_lookup as i64)?;
        if !(1..=10_000).contains(&near_lookup) {
            return Err(params.out_of_range("near_lookup", "must be between 1 and 10000"));
        }
        let near_reuse = params.float("near_reuse", d.near_reuse as f64)?;
        if !(0.0..=1000.0).contains(&near_reuse) {
            return Err(params.out_of_range("near_reuse", "must be between 0 and 1000 pixels"));
        }
        let max_photons = params.integer("max_photons", d.max_photons as i64)?;
        if !(1..=1_000_000_000).contains(&max_photons) {
            return Err(params.out_of_range("max_photons", "must be between 1 and 10^9"));
        }
        let mode = match params.choice("mode", &["full", "near", "far"], "full")? {
            "near" => DecompMode::Near,
            "far" => DecompMode::Far,
            _ => DecompMode::Full,
        };
        Ok(DecompIntegrator {
            photon_map,
            preloaded_map: None,
            threshold: threshold as f32,
            rays: rays as u32,
            far_rays,
            near_combine,
            normal_split,
            falloff: falloff as f32,
            split_reach: split_reach as f32,
            ray_growth: ray_growth as f32,
            far_gradients,
            split_gradient: split_gradient as f32,
            points_per_pixel: points_per_pixel as u32,
            near_lookup: near_lookup as usize,
            near_reuse: near_reuse as f32,
            max_photons: max_photons as u64,
            mode,
            preloaded_far: None,
            files: CacheFiles::default(),
        })
    }

    /// The threshold for `scene` (resolving the automatic value).
    pub fn threshold_for(&self, scene: &Scene) -> f32 {
        if self.threshold > 0.0 {
            return self.threshold;
        }
        let (lo, hi) = scene.bounds();
        let diagonal = (hi - lo).length();
        if diagonal.is_finite() && diagonal > 0.0 {
            diagonal * DEFAULT_THRESHOLD_FRACTION
        } else {
            1.0
        }
    }

    /// Renders with `map` (built or loaded beforehand) instead of shooting photons.
    pub fn with_map(mut self, map: PhotonMap) -> Self {
        self.preloaded_map = Some(Arc::new(map));
        self
    }
}

impl DecompIntegrator {
    /// The far-field cache for `scene` over `map`: the shading-point pass and the set
    /// splitting, each a timed phase in `report`.
    pub fn build_far_field(
        &self,
        scene: &Scene,
        map: &PhotonMap,
        seed: u64,
        progress: &dyn ProgressSink,
        report: &mut PhaseReport,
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
        report: &mut PhaseReport,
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
    /// (`photon::auto_count`): rounds until half of the probes taken from `points` see
    /// [`Self::auto_photon_goal`] photons within the map's radius, at most `max_photons`.
    /// Returns the map and the settings it was made with (`photons` = those shot).
    pub fn build_photon_map(
        &self,
        scene: &Scene,
        seed: u64,
        spp: u32,
        points: &[OrientedPoint],
        progress: &dyn ProgressSink,
        report: &mut PhaseReport,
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
        report.count("photons_emitted", stats.emitted as f64);
        if let Some(rounds) = rounds {
            report.count("photon_rounds", rounds as f64);
        }
        report.rays += stats.rays;
        settings.photons = stats.emitted;
        (map, settings)
    }

    /// The photons the automatic count asks half the shading points to see within the
    /// map's radius at `spp` samples per pixel: `lookup` at 16 spp, times √(spp / 16)
    /// (rounded, at least 1). The photon map's error is a fixed pattern that more samples
    /// do not average, so a render with more samples needs a denser map; growing the
    /// photons as √spp keeps the image converging as spp grows. Measured at 64 spp (fixed
    /// counts): Cornell box relMSE / robust 0.000507 / 0.000136 at 180k photons, 0.000484 /
    /// 0.000113 at 400k, 0.000461 / 0.000097 at 1M; veach-ajar 0.01817 / 0.00470 at 1M,
    /// 0.01843 / 0.00456 at 2M (mean luminance 0.9918 → 1.0006), 2.2 s more.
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
        report: &mut PhaseReport,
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
        report.count("shading_points", stats.points as f64);
        report.count("far_sets", stats.sets as f64);
        report.count("far_samples", stats.samples as f64);
        report.count("far_probe_rays", stats.probe_rays as f64);
        report.count("far_sample_rays", stats.sample_rays as f64);
        report.count("far_grown_samples", stats.grown_samples as f64);
        report.rays += stats.probe_rays + stats.sample_rays;
        far
    }

    /// Renders with a far-field cache built or loaded beforehand (its threshold wins).
    pub fn with_far_field(mut self, far: FarField) -> Self {
        self.preloaded_far = Some(Arc::new(far));
        self
    }
}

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
        let mut report = PhaseReport::default();
        let loaded_map = match &self.files.load_photons {
            Some(path) => {
                let wanted = self.photon_map.photon_settings(scene, settings.seed);
                Some(load_photon_file(path, scene, &wanted, self.automatic_photons(), &mut report)?.map)
            }
            None => None,
        };
        let loaded_far = match &self.files.load_cache {
            Some(path) => {
                let start = Instant::now();
                let far = far_io::load(path, scene)?;
                report.push("cache_load", start.elapsed().as_secs_f64());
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
        report.count("photons_stored", map.len() as f64);
        let photons_saved = match &self.files.save_photons {
            Some(path) => Some(save_photon_file(path, scene, map, &map_settings, None, &mut report)?),
            None => None,
        };

        let owned_far;
        let far: &FarField = match (preloaded_far, self.mode) {
            (Some(far), _) => {
                report.count("far_samples", far.len() as f64);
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
                let start = Instant::now();
                far_io::save(path, scene, far)?;
                report.push("cache_save", start.elapsed().as_secs_f64());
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
            report.count("near_triangles", near_stats.triangles as f64);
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
            report.count("pixel_near_sums", table.len() as f64);
            table
        });
        indirect.pixel_near = pixel_near.as_ref();
        let estimator = CachedIndirectPaths { indirect: &indirect, component: settings.component };
        let (mut outcome, tally) = render::render_tiles(scene, &estimator, settings, progress, cancel);
        report.count("near_radiosities_read", near.radiosities_read() as f64);
        report.count("radiance_photons_computed", map.radiance_photons_computed() as f64);
        outcome.counters.rays += report.rays;
        let c = tally;
        report.count("near_sums", c.near_sums as f64);
        // Wall-time equivalent, as if the render's threads shared the work evenly.
        let threads = rayon::current_num_threads().max(1) as f64;
        report.count("render_decomposition_seconds", c.decomposition_nanos as f64 * 1e-9 / threads);
        report.count("near_reused", c.near_reused as f64);
        report.count("far_reused", c.far_reused as f64);
        report.count("mean_viable_triangles", c.near_viable as f64 / c.near_sums.max(1) as f64);
        report.count("mean_examined_points", c.near_examined as f64 / c.near_sums.max(1) as f64);
        report.phases.append(&mut outcome.phases);
        outcome.phases = report.phases;
        outcome.aux_names = vec!["far".into(), "near".into()];
        outcome
            .extra_layers
            .push(("samples".into(), visible_points_layer(scene, far.samples().iter().map(|s| s.p))));
        outcome.counts = report.counts;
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
            entries: far.len() as u64,
            entry_name: "samples",
        });
        Ok(outcome)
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
pub(crate) fn pixel_shading_point(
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

/// The decomposition's indirect irradiance at diffuse vertices.
struct DecompEstimator<'a> {
    params: &'a DecompIntegrator,
    near: &'a NearField,
    far: &'a FarField,
    /// The coarse solution's irradiance, for the near pieces' radiosities.
    irradiance: Irradiance<'a>,
    /// Near sums and far SH per pixel, when samples reuse them (`near_reuse`).
    pixel_near: Option<&'a PixelNearSums<(NearSum, Sh9)>>,
}

impl DecompEstimator<'_> {
    /// The far field's interpolated SH at `v` (none in `near` mode).
    fn far_sh(&self, v: &DiffuseVertex) -> Sh9 {
        if self.params.mode == DecompMode::Near {
            Sh9::ZERO
        } else {
            self.far.lookup(v.p, v.n)
        }
    }

    /// The near sums at `v`, with `sh` as the far field they subtract.
    fn near_sum(&self, v: &DiffuseVertex, sh: &Sh9) -> NearSum {
        self.near.gather(v.p, v.n, v.prim, &|w| sh.radiance(w), self.irradiance)
    }
}

/// What `decomp`'s render pass counts per tile.
#[derive(Clone, Copy, Debug, Default)]
pub struct DecompTally {
    /// Near-field sums evaluated, the pieces that passed every test, and the points their
    /// range queries examined.
    pub near_sums: u64,
    pub near_viable: u64,
    pub near_examined: u64,
    /// Samples that used their pixel's near sums instead (`near_reuse`).
    pub near_reused: u64,
    /// Of those, samples that used their pixel's far-field SH too.
    pub far_reused: u64,
    /// Nanoseconds spent in the per-sample estimate (far-field lookups and the near sums no
    /// pixel served), summed over threads: the decomposition's share of the render pass,
    /// which its phases do not show.
    pub decomposition_nanos: u64,
}

impl Tally for DecompTally {
    fn merge(&mut self, other: &Self) {
        self.near_sums += other.near_sums;
        self.near_viable += other.near_viable;
        self.near_examined += other.near_examined;
        self.near_reused += other.near_reused;
        self.far_reused += other.far_reused;
        self.decomposition_nanos += other.decomposition_nanos;
    }
}

impl IndirectIrradiance for DecompEstimator<'_> {
    type Tally = DecompTally;

    /// E_far + E_near, with the layers (E_far, E_indirect − E_far).
    fn indirect(
        &self,
        _scene: &Scene,
        pixel: u64,
        v: &DiffuseVertex,
        _sampler: &mut Sampler,
        _counters: &mut RayCounters,
        counters: &mut DecompTally,
    ) -> (Color, [Color; AUX_LAYERS]) {
        let start = Instant::now();
        let (near, sh) = match self.pixel_near.and_then(|table| table.get(pixel, v)) {
            Some((&(near, sh), d2)) => {
                counters.near_reused += 1;
                let reach = FAR_REUSE_REACH * self.near.threshold();
                if d2 <= reach * reach {
                    counters.far_reused += 1;
                    (near, sh)
                } else {
                    (near, self.far_sh(v))
                }
            }
            None => {
                let sh = self.far_sh(v);
                let near = self.near_sum(v, &sh);
                counters.near_sums += 1;
                counters.near_viable += near.viable as u64;
                counters.near_examined += near.examined as u64;
                (near, sh)
            }
        };
        let e_far = sh.irradiance(v.n);
        let e = combine(self.params.near_combine, e_far, &near);
        counters.decomposition_nanos += start.elapsed().as_nanos() as u64;
        (e, [e_far, e - e_far])
    }
}
