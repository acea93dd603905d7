//! Integrator `irrcache`: Ward irradiance caching with gradients (the cache and its
//! sources are `crate::integrator::irrcache`), the second baseline beside `photon`.
//!
//! **Preprocess**, each phase timed:
//! 1. `photons` (only for `gather = photon`): the global photon map, exactly as for
//!    `decomp` (its parameters pass through).
//! 2. `points`: one camera path per pixel of the film (or its crop), followed through
//!    delta and glossy vertices to its first diffuse vertex (`decomp`'s shading-point
//!    walk), listed coarse to fine (`build::coarse_to_fine`).
//! 3. `records`: the first pass places records over those points in batches, with
//!    sequential insertion decisions and parallel gathers (`build`); the cache
//!    is then frozen. A cache given by [`IrrCacheIntegrator::with_cache`] skips 2 and 3.
//!
//! For cache files (`crate::integrator::irrcache::io`), as `decomp` does with its far field: build
//! the map, run [`IrrCacheIntegrator::build_cache`] (phases 2–3, reported in a
//! `PhaseReport`), save it, then render with `with_cache(cache).with_map(map)`; or load a
//! cache and render with `with_cache`. The photon map is still needed with a loaded cache
//! when `gather = photon`: the render's own gathers (below) read it.
//!
//! **Render**: camera paths as in `decomp` (next-event estimation with MIS at every
//! vertex; delta and glossy vertices continue by BSDF sampling, Russian roulette); at
//! the first *diffuse* vertex the path stops and adds (ρ/π)·E_indirect with E_indirect
//! interpolated from the records, plus the MIS-weighted emission its BSDF sample finds.
//! Where no record may serve (a point the first pass did not foresee, e.g. behind a
//! glossy bounce), a full gather is made on the spot from the pixel sample's own random
//! stream and not kept (counted as `final_gathers`): the cache stays frozen, so the
//! image does not depend on the order in which threads reach pixels.
//!
//! Parameters: [`IrrCacheIntegrator::param_specs`] (`parallax render --help-integrator irrcache`).
//!
//! Meanings and sources in the `irrcache` module docs; the measurements behind the
//! defaults are in `docs/decisions/irrcache-settings.md`. A preloaded cache is interpolated with its own weight and accuracy (they
//! made its radii); `gradients`, `rays` and `gather` of the integrator apply to the
//! render (the final-pass gathers).
//!
//! Output layers: `irradiance` (E_indirect at the first diffuse vertex, W/m²) and
//! `records` (1 within a pixel of every record visible from the camera).
//!
//! Scene snippet: `<integrator type="irrcache"><float name="accuracy" value="0.2"/>
//! <integer name="rays" value="1024"/></integrator>` or
//! `--integrator irrcache --set accuracy=0.2 --set weight=tabellion`.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Instant;

use glam::Vec2;
use rayon::prelude::*;

use super::build::{self, coarse_to_fine, Candidate};
use super::hemisphere::{self, HemisphereLayout};
use super::io as irrcache_io;
use super::{CacheSettings, GatherKind, IrrCache, IrrCacheCounts, WeightKind, MAX_RAYS};
use crate::cache_file::CacheFileError;
use crate::film::AUX_LAYERS;
use crate::geometry::{Hit, Ray};
use crate::integrator::common::photon_file::{load_photon_file, save_photon_file};
use crate::integrator::common::{
    first_diffuse_vertex, visible_points_layer, CachedIndirectPaths, CoarseRadiance, DiffuseVertex,
    IndirectIrradiance, PathEstimator, PathSettings, PhotonCoarse, PhotonMapParams, PixelFootprint,
};
use crate::integrator::files::{
    CacheEntries, CacheFiles, CacheReport, PhotonMapReport, Source as FileSource,
};
use crate::integrator::method::Integrator;
use crate::integrator::params::{ParamError, ParamSpec, Params, Range};
use crate::photon_map::PhotonMap;
use crate::render::{
    self, Cancel, PhaseReport, PixelEstimator, ProgressSink, RayCounters, RenderOutcome, RenderSettings,
    NO_PIXEL,
};
use crate::sampling::Sampler;
use crate::scene::Scene;
use crate::Color;

/// Domain tag of the first pass's camera paths.
const POINTS_DOMAIN: u64 = 0x4943_5054; // "ICPT"

#[derive(Clone, Debug)]
pub struct IrrCacheIntegrator {
    /// The photon map's parameters (for `gather = photon`).
    pub photon_map: PhotonMapParams,
    /// A photon map to gather from instead of shooting one (`with_map`).
    pub preloaded_map: Option<Arc<PhotonMap>>,
    pub accuracy: f32,
    pub rays: u32,
    pub min_spacing: f32,
    pub max_spacing: f32,
    pub gradients: bool,
    pub weight: WeightKind,
    pub gather: GatherKind,
    /// A cache to render with instead of running the first pass.
    pub preloaded: Option<Arc<IrrCache>>,
    /// Photon map and cache files to load instead of building, or to save to.
    pub files: CacheFiles,
}

impl Default for IrrCacheIntegrator {
    fn default() -> Self {
        IrrCacheIntegrator {
            photon_map: PhotonMapParams::default(),
            preloaded_map: None,
            accuracy: 0.5,
            rays: 512,
            min_spacing: 3.0,
            max_spacing: 20.0,
            gradients: true,
            weight: WeightKind::Ward,
            gather: GatherKind::Photon,
            preloaded: None,
            files: CacheFiles::default(),
        }
    }
}

impl IrrCacheIntegrator {
    /// `irrcache`'s parameters: its own, then the photon map's (read by `gather = photon`).
    pub fn param_specs() -> Vec<ParamSpec> {
        let d = Self::default();
        let pixels = Range::below(0.0, 1e6);
        let mut specs = vec![
            ParamSpec::float(
                "accuracy",
                d.accuracy as f64,
                Range::above(0.0, 10.0),
                "Ward's a: smaller is more accurate, with more records",
            ),
            ParamSpec::integer(
                "rays",
                d.rays as i64,
                Range::closed(1.0, MAX_RAYS as f64),
                "gather rays per record",
            ),
            ParamSpec::float(
                "min_spacing",
                d.min_spacing as f64,
                Range { min_open: true, ..pixels },
                "smallest record radius, pixels",
            ),
            ParamSpec::float(
                "max_spacing",
                d.max_spacing as f64,
                pixels,
                "largest record radius, pixels (at least min_spacing)",
            ),
            ParamSpec::boolean(
                "gradients",
                d.gradients,
                "extrapolate by the records' gradients (Ward & Heckbert 1992; limited as `build` says)",
            ),
            ParamSpec::choice(
                "weight",
                "ward",
                &["ward", "tabellion"],
                "the weight that decides where records serve",
            ),
            ParamSpec::choice(
                "gather",
                "photon",
                &["photon", "path"],
                "what gather rays read: the photon map's radiance at their hits, or a path traced on",
            ),
        ];
        specs.extend(PhotonMapParams::param_specs(&d.photon_map));
        specs
    }

    pub fn from_params(params: &mut Params) -> Result<Self, ParamError> {
        params.set_integrator("irrcache");
        let d = Self::default();
        let photon_map = PhotonMapParams::from_params_with(params, &d.photon_map)?;
        let specs = Self::param_specs();
        let [accuracy, rays, min_spacing, max_spacing, gradients, weight, gather, ..] = specs.as_slice()
        else {
            unreachable!("irrcache has seven parameters of its own")
        };
        let accuracy = params.read_float(accuracy)?;
        let rays = params.read_integer(rays)?;
        let min_spacing = params.read_float(min_spacing)?;
        let max_spacing = params.read_float(max_spacing)?;
        if max_spacing < min_spacing {
            return Err(params.out_of_range("max_spacing", "must be at least min_spacing (pixels)"));
        }
        let gradients = params.read_boolean(gradients)?;
        let weight = match params.read_choice(weight)? {
            "tabellion" => WeightKind::Tabellion,
            _ => WeightKind::Ward,
        };
        let gather = match params.read_choice(gather)? {
            "path" => GatherKind::Path,
            _ => GatherKind::Photon,
        };
        Ok(IrrCacheIntegrator {
            photon_map,
            preloaded_map: None,
            accuracy: accuracy as f32,
            rays: rays as u32,
            min_spacing: min_spacing as f32,
            max_spacing: max_spacing as f32,
            gradients,
            weight,
            gather,
            preloaded: None,
            files: CacheFiles::default(),
        })
    }

    /// Renders with `cache` (built or loaded beforehand) instead of running the first
    /// pass; its own weight and accuracy are used.
    pub fn with_cache(mut self, cache: IrrCache) -> Self {
        self.preloaded = Some(Arc::new(cache));
        self
    }

    /// Gathers read `map` instead of a photon map shot for the render.
    pub fn with_map(mut self, map: PhotonMap) -> Self {
        self.preloaded_map = Some(Arc::new(map));
        self
    }

    /// The settings a first pass with `seed` builds the cache with.
    pub fn cache_settings(&self, seed: u64) -> CacheSettings {
        CacheSettings {
            weight: self.weight,
            accuracy: self.accuracy,
            rays: self.rays,
            gather: self.gather,
            min_spacing: self.min_spacing,
            max_spacing: self.max_spacing,
            seed,
        }
    }

    /// The first pass over `scene`'s camera: the `points` and `records` phases, their
    /// times, counts and rays added to `report`, and the frozen cache. `map` is what the
    /// gathers read with `gather = photon` (without one they bring nothing, and a warning
    /// says so); `gather = path` ignores it.
    pub fn build_cache(
        &self,
        scene: &Scene,
        map: Option<&PhotonMap>,
        seed: u64,
        progress: &dyn ProgressSink,
        cancel: &Cancel,
        report: &mut PhaseReport<IrrCacheCounts>,
    ) -> IrrCache {
        if self.gather == GatherKind::Photon && map.is_none() {
            tracing::warn!("irradiance cache: gather = photon without a photon map; gathers bring no light");
        }
        let start = Instant::now();
        progress.begin("points", 1);
        let candidates = candidates(scene, seed);
        progress.advance(1);
        progress.end();
        report.phases.push(("points".to_string(), start.elapsed().as_secs_f64()));
        report.rays += candidates.len() as u64;
        let footprint = PixelFootprint::from_camera(&scene.camera);
        let source = GatherSource::new(self, map);
        let (cache, stats) = build::build(
            scene,
            &candidates,
            &self.cache_settings(seed),
            &footprint,
            &source,
            progress,
            cancel,
        );
        report.phases.push(("records".to_string(), stats.seconds));
        let layout = HemisphereLayout::for_rays(self.rays);
        tracing::info!(
            "irradiance cache: {} records from {} points ({} gathers of {}x{} rays, {} wasted, {} thinned, \
             {} radii clamped by neighbours, {} gradients limited) in {:.2} s",
            stats.records,
            stats.candidates,
            stats.gathers,
            layout.m,
            layout.n,
            stats.wasted_gathers,
            stats.thinned,
            stats.neighbour_clamped,
            stats.gradient_limited,
            stats.seconds
        );
        report.counts.first_pass = Some(stats);
        report.rays += stats.gather_rays;
        cache
    }

    /// Everything before the image: the photon map (`gather = photon`, unless preloaded),
    /// then the first pass (unless a cache was preloaded).
    fn preprocess(
        &self,
        scene: &Scene,
        settings: &RenderSettings,
        progress: &dyn ProgressSink,
        cancel: &Cancel,
        report: &mut PhaseReport<IrrCacheCounts>,
    ) -> Result<Preprocessed, CacheFileError> {
        let loaded_map = match &self.files.load_photons {
            Some(path) => {
                let wanted = self.photon_map.photon_settings(scene, settings.seed);
                Some(Arc::new(load_photon_file(path, scene, &wanted, false, report)?.map))
            }
            None => None,
        };
        let preloaded_map = loaded_map.or_else(|| self.preloaded_map.clone());
        let map = match (self.gather, &preloaded_map) {
            (GatherKind::Path, _) => None,
            (GatherKind::Photon, Some(map)) => Some(map.clone()),
            (GatherKind::Photon, None) => {
                let start = Instant::now();
                progress.begin("photons", 1);
                let (map, stats) =
                    PhotonMap::build(scene, &self.photon_map.photon_settings(scene, settings.seed));
                progress.advance(1);
                progress.end();
                report.phases.push(("photons".to_string(), start.elapsed().as_secs_f64()));
                stats.log();
                report.counts.photons_emitted = Some(stats.emitted);
                report.rays += stats.rays;
                Some(Arc::new(map))
            }
        };
        if let Some(map) = &map {
            report.counts.photons_stored = Some(map.len() as u64);
        }
        let photons_saved = match (&self.files.save_photons, &map) {
            (Some(path), Some(map)) => {
                let made_with = self.photon_map.photon_settings(scene, settings.seed);
                Some(save_photon_file(path, scene, map, &made_with, None, report)?)
            }
            _ => None,
        };
        let loaded_cache = match &self.files.load_cache {
            Some(path) => {
                let cache = report.timed("cache_load", || irrcache_io::load(path, scene))?;
                tracing::info!(
                    "loaded irradiance cache {} ({} records), first pass skipped",
                    path.display(),
                    cache.len()
                );
                Some(Arc::new(cache))
            }
            None => None,
        };
        let preloaded_cache = loaded_cache.or_else(|| self.preloaded.clone());
        let cache = match &preloaded_cache {
            Some(cache) => {
                tracing::info!("irradiance cache: {} records preloaded, first pass skipped", cache.len());
                let s = cache.settings();
                if (s.weight, s.accuracy) != (self.weight, self.accuracy) {
                    tracing::warn!(
                        "irradiance cache: the preloaded cache was built with weight {:?}, accuracy {}; \
                         those are used, not {:?}, {}",
                        s.weight,
                        s.accuracy,
                        self.weight,
                        self.accuracy
                    );
                }
                cache.clone()
            }
            None => {
                Arc::new(self.build_cache(scene, map.as_deref(), settings.seed, progress, cancel, report))
            }
        };
        let mut cache_saved = None;
        if let Some(path) = self.files.save_cache.as_ref().filter(|_| !cancel.is_cancelled()) {
            report.timed("cache_save", || irrcache_io::save(path, scene, &cache))?;
            tracing::info!("saved irradiance cache {} ({} records)", path.display(), cache.len());
            cache_saved = Some(path.clone());
        }
        report.counts.records = cache.len() as u64;
        let footprint = PixelFootprint::from_camera(&scene.camera);
        let mean_px = cache.records().iter().map(|r| (r.radius / footprint.at(r.p)) as f64).sum::<f64>()
            / cache.len().max(1) as f64;
        report.counts.mean_radius_pixels = mean_px;
        let photon_map = map.as_ref().map(|map| PhotonMapReport {
            source: if preloaded_map.is_some() { FileSource::Loaded } else { FileSource::Built },
            file: self.files.load_photons.clone(),
            saved: photons_saved,
            photons: map.len() as u64,
            radiance_photons: map.radiance_photon_count() as u64,
            caustic_photons: 0,
        });
        let cache_report = CacheReport {
            source: if preloaded_cache.is_some() { FileSource::Loaded } else { FileSource::Built },
            file: self.files.load_cache.clone(),
            saved: cache_saved,
            entries: CacheEntries::Records(cache.len() as u64),
        };
        Ok(Preprocessed { map, cache, photon_map, cache_report })
    }
}

impl Integrator for IrrCacheIntegrator {
    fn name(&self) -> &'static str {
        "irrcache"
    }

    fn render(
        &self,
        scene: &Scene,
        settings: &RenderSettings,
        progress: &dyn ProgressSink,
        cancel: &Cancel,
    ) -> Result<RenderOutcome, CacheFileError> {
        let mut report = PhaseReport::<IrrCacheCounts>::default();
        let Preprocessed { map, cache, photon_map, cache_report } =
            self.preprocess(scene, settings, progress, cancel, &mut report)?;
        let source = GatherSource::new(self, map.as_deref());
        let estimator = IrrCacheEstimator {
            gradients: self.gradients,
            cache: &cache,
            source: &source,
            layout: HemisphereLayout::for_rays(self.rays),
            lookups: AtomicU64::new(0),
            final_gathers: AtomicU64::new(0),
        };
        let paths = CachedIndirectPaths { indirect: &estimator, component: settings.component };
        let (mut outcome, ()) = render::render_tiles(scene, &paths, settings, progress, cancel);
        outcome.counters.rays += report.rays;
        let mut counts = report.counts;
        counts.lookups = estimator.lookups.load(Ordering::Relaxed);
        counts.final_gathers = estimator.final_gathers.load(Ordering::Relaxed);
        report.phases.append(&mut outcome.phases);
        outcome.phases = report.phases;
        outcome.aux_names = vec!["irradiance".into()];
        outcome
            .extra_layers
            .push(("records".into(), visible_points_layer(scene, cache.records().iter().map(|r| r.p))));
        outcome.counts = Box::new(counts);
        outcome.photon_map = photon_map;
        outcome.cache = Some(cache_report);
        Ok(outcome)
    }
}

/// What the preprocess leaves for the render: the map the gathers read, the frozen cache,
/// and what became of their files.
struct Preprocessed {
    map: Option<Arc<PhotonMap>>,
    cache: Arc<IrrCache>,
    photon_map: Option<PhotonMapReport>,
    cache_report: CacheReport,
}

/// The first diffuse vertex of one camera path through every pixel of the film (or its
/// crop), in coarse-to-fine order, each keyed by its pixel.
fn candidates(scene: &Scene, seed: u64) -> Vec<Candidate> {
    let crop = scene.film_window();
    let width = scene.camera.width as u64;
    let pixel = |x: u32, y: u32| (y + crop.y) as u64 * width + (x + crop.x) as u64;
    let points: Vec<Option<Candidate>> = (0..crop.height)
        .into_par_iter()
        .flat_map_iter(|y| {
            (0..crop.width).map(move |x| {
                let key = pixel(x, y);
                let mut sampler = Sampler::for_domain(POINTS_DOMAIN, key, seed);
                let offset = scene.film.filter.sample_offset(sampler.next_2d());
                let film = Vec2::new((x + crop.x) as f32 + 0.5, (y + crop.y) as f32 + 0.5) + offset;
                let ray = scene.camera.generate_ray(film);
                first_diffuse_vertex(scene, ray, &mut sampler).map(|v| Candidate { key, point: v.point() })
            })
        })
        .collect();
    coarse_to_fine(crop.width, crop.height)
        .into_iter()
        .filter_map(|(x, y)| points[y as usize * crop.width as usize + x as usize])
        .collect()
}

/// A path traced on from a gather ray's hit: the radiance leaving it toward the ray's
/// origin, its own emission excluded (`hide_emitters` hides emission and the escaped
/// environment at depth 0). The first segment is traced again by the path tracer.
struct PathGather {
    path: PathSettings,
}

impl CoarseRadiance for PathGather {
    fn incident(
        &self,
        scene: &Scene,
        ray: &Ray,
        _hit: Hit,
        sampler: &mut Sampler,
        counters: &mut RayCounters,
    ) -> Color {
        PathEstimator::all(self.path).estimate(scene, NO_PIXEL, *ray, sampler, counters, &mut ()).radiance
    }
}

/// What gather rays read: the photon map or a path.
enum GatherSource<'a> {
    Photon(PhotonCoarse<'a>),
    Path(PathGather),
    /// `gather = photon` without a map (cannot happen through `preprocess`).
    Nothing,
}

impl<'a> GatherSource<'a> {
    fn new(integrator: &'a IrrCacheIntegrator, map: Option<&'a PhotonMap>) -> Self {
        match (integrator.gather, map) {
            (GatherKind::Path, _) => GatherSource::Path(PathGather {
                path: PathSettings { hide_emitters: true, ..Default::default() },
            }),
            (GatherKind::Photon, Some(map)) => {
                GatherSource::Photon(PhotonCoarse::at_hits(map, integrator.photon_map.radiance_lookup))
            }
            (GatherKind::Photon, None) => GatherSource::Nothing,
        }
    }
}

impl CoarseRadiance for GatherSource<'_> {
    fn incident(
        &self,
        scene: &Scene,
        ray: &Ray,
        hit: Hit,
        sampler: &mut Sampler,
        counters: &mut RayCounters,
    ) -> Color {
        match self {
            GatherSource::Photon(p) => p.incident(scene, ray, hit, sampler, counters),
            GatherSource::Path(p) => p.incident(scene, ray, hit, sampler, counters),
            GatherSource::Nothing => Color::ZERO,
        }
    }
}

/// The frozen cache's indirect irradiance at diffuse vertices.
struct IrrCacheEstimator<'a> {
    gradients: bool,
    cache: &'a IrrCache,
    source: &'a dyn CoarseRadiance,
    layout: HemisphereLayout,
    lookups: AtomicU64,
    final_gathers: AtomicU64,
}

impl IndirectIrradiance for IrrCacheEstimator<'_> {
    type Tally = ();

    /// The interpolated irradiance, or a fresh gather (not kept) where no record serves;
    /// the first layer is E_indirect.
    fn indirect(
        &self,
        scene: &Scene,
        _pixel: u64,
        v: &DiffuseVertex,
        sampler: &mut Sampler,
        counters: &mut RayCounters,
        _: &mut (),
    ) -> (Color, [Color; AUX_LAYERS]) {
        self.lookups.fetch_add(1, Ordering::Relaxed);
        let e = match self.cache.interpolate(v.p, v.n, self.gradients) {
            Some(e) => e,
            None => {
                self.final_gathers.fetch_add(1, Ordering::Relaxed);
                hemisphere::gather(scene, v.p, v.n, v.ng, self.layout, self.source, false, sampler, counters)
                    .e
            }
        };
        (e, [e, Color::ZERO])
    }
}
