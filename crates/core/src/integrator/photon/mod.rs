//! Photon mapping with final gathering (Jensen 1996; Jensen 2001, ch. 9), YafaRay's
//! baseline: a global photon map (`crate::photon_map`) is built once per render, then each
//! camera path
//!
//! 1. follows delta (specular) lobes, adding emission it meets;
//! 2. at the first vertex with a non-delta component adds direct light by next-event
//!    estimation (`estimate_direct`, MIS-weighted; its BSDF-sampled complement comes from
//!    one BSDF sample, which also decides whether to continue through a delta lobe, e.g.
//!    the coating of `plastic`);
//! 3. adds indirect light by a final gather: `fg_samples` cosine-weighted rays whose hits
//!    read the photon map's outgoing-radiance estimate (Σ f Φ / πr²); a gather ray that
//!    meets a delta surface follows it (up to `GATHER_SPECULAR_BOUNCES`), adding emission
//!    seen through it, since next-event estimation cannot see lights behind glass. A
//!    near-mirror (rough conductor or dielectric with α < `bsdf::NEAR_MIRROR_ALPHA` = 0.1) is
//!    followed the same way, after next-event estimation there, instead of being read
//!    through the map, whose few photons in so narrow a lobe are fireflies.
//!    With `radiance_lookup = true` a gather hit on a `diffuse` surface reads instead the
//!    one nearest precomputed radiance photon (Christensen 1999; `crate::photon_map` module
//!    docs): ρ(uv)·E/π, falling back to the full estimate when no radiance photon with a
//!    compatible normal lies within the radius. Other (glossy, plastic) gather hits keep
//!    the full estimate.
//!
//! 4. adds caustics (light → one or more delta bounces → this vertex) from the caustic
//!    map (`crate::photon_map::caustic`), read directly with its cone filter. With a caustic
//!    map the gather rays of step 3 no longer add the emission (or escaped environment
//!    radiance) they see through delta bounces: those are exactly the caustic map's paths.
//!    The global map keeps caustic photons (a gather ray landing in a caustic must see
//!    it), and it is only read at gather hits, never at the camera vertex, so nothing is
//!    counted twice. `caustic_photons = 0` (or a preloaded global map, whose file has no
//!    caustic map yet) falls back to the gather rays seeing lights through glass.
//!
//! With `show_map = true` step 2–4 are replaced by the map's estimate at the first non-
//! delta camera vertex (plus emission), to inspect the coarse solution; it ignores
//! `component`, since the map mixes direct and indirect photons.
//!
//! `RenderSettings::component` (`render::component`) drops the other component's terms:
//! step 2 is direct light, steps 3 and 4 indirect. The gather is traced even for the
//! `direct` image, so that every later random number is the full render's.
//!
//! Parameters: [`PhotonIntegrator::param_specs`] (`parallax render --help-integrator photon`).
//!
//! Scene snippet: `<integrator type="photon"><integer name="photons" value="500000"/>
//! <integer name="fg_samples" value="32"/></integrator>` or
//! `--integrator photon --set photons=500000 --set lookup=50`.
//!

use std::sync::Arc;
use std::time::Instant;

use super::common::coarse::{CoarseRadiance, PhotonCoarse};
use super::common::direct::{bsdf_sampled_emission, escaped_radiance, estimate_direct_if, ShadingPoint};
use super::common::mask::MaskPassThroughs;
use super::common::photon_file::{load_photon_file, save_photon_file};
use super::common::PhotonMapParams;
use super::files::{CacheFiles, PhotonMapReport, Source};
use super::method::Integrator;
use super::params::{ParamError, ParamSpec, Params, Range};
use crate::cache_file::CacheFileError;
use crate::film::PixelSample;
use crate::geometry::ray::offset_origin;
use crate::geometry::Ray;
use crate::math::Frame;
use crate::photon_map::caustic::{CausticMap, CausticSettings};
use crate::photon_map::{PhotonMap, PhotonSettings};
use crate::render::{
    self, Cancel, Component, Entries, MethodCounts, PhaseReport, PixelEstimator, ProgressSink, RayCounters,
    RenderOutcome, RenderSettings, Tally,
};
use crate::sampling::warp::square_to_cosine_hemisphere;
use crate::sampling::Sampler;
use crate::scene::Scene;
use crate::Color;

/// Most delta bounces of a camera path before its first non-delta vertex.
const MAX_SPECULAR_DEPTH: u32 = 16;

#[derive(Clone, Debug)]
pub struct PhotonIntegrator {
    /// The global map's parameters.
    pub map: PhotonMapParams,
    pub fg_samples: u32,
    /// Close gather hits shaded exactly before the map is read (YafaRay's `fg_bounces`).
    pub fg_bounces: u32,
    /// The distance below which a gather hit counts as close; 0 = the map's radius.
    pub fg_min_dist: f32,
    pub show_map: bool,
    /// Photons emitted for the caustic map; 0 = none.
    pub caustic_photons: u64,
    /// k of the caustic estimate.
    pub caustic_lookup: usize,
    /// A map to render with instead of shooting one (e.g. loaded by `photon_map::io`); the
    /// photon phase is skipped. Set by [`PhotonIntegrator::with_map`].
    pub preloaded: Option<Arc<PhotonMap>>,
    /// The caustic map to render with beside a preloaded global map (`with_caustic_map`).
    pub preloaded_caustic: Option<Arc<CausticMap>>,
    /// A photon map file to load instead of shooting photons, or to save the maps to.
    pub files: CacheFiles,
}

impl Default for PhotonIntegrator {
    fn default() -> Self {
        PhotonIntegrator {
            map: PhotonMapParams::default(),
            fg_samples: 4,
            fg_bounces: 0,
            fg_min_dist: 0.0,
            show_map: false,
            caustic_photons: 500_000,
            caustic_lookup: 50,
            preloaded: None,
            preloaded_caustic: None,
            files: CacheFiles::default(),
        }
    }
}

impl PhotonIntegrator {
    /// `photon`'s parameters: the global map's, then the final gather's and the caustic
    /// map's.
    pub fn param_specs() -> Vec<ParamSpec> {
        let d = Self::default();
        let mut specs = PhotonMapParams::param_specs(&d.map);
        specs.extend([
            ParamSpec::integer(
                "fg_samples",
                d.fg_samples as i64,
                Range::closed(1.0, 65_536.0),
                "final-gather rays per shading point",
            ),
            ParamSpec::integer(
                "fg_bounces",
                d.fg_bounces as i64,
                Range::closed(0.0, 16.0),
                "gather hits closer than `fg_min_dist` shaded exactly and continued, up to this many times (YafaRay's option)",
            ),
            ParamSpec::float(
                "fg_min_dist",
                d.fg_min_dist as f64,
                Range::below(0.0, f32::MAX as f64),
                "the distance below which a gather hit counts as close; 0 = the map's radius",
            ),
            ParamSpec::boolean(
                "show_map",
                d.show_map,
                "show the map's radiance estimate at the first non-delta vertex instead of gathering",
            ),
            ParamSpec::integer(
                "caustic_photons",
                d.caustic_photons as i64,
                Range::closed(0.0, 1e9),
                "photons emitted for the caustic map (YafaRay's `cPhotons`); 0 = no caustic map",
            ),
            ParamSpec::integer(
                "caustic_lookup",
                d.caustic_lookup as i64,
                Range::closed(2.0, 10_000.0),
                "k, photons per caustic estimate (cone filter)",
            ),
        ]);
        specs
    }

    pub fn from_params(params: &mut Params) -> Result<Self, ParamError> {
        params.set_integrator("photon");
        let d = Self::default();
        let map = PhotonMapParams::from_params_with(params, &d.map)?;
        let specs = Self::param_specs();
        let [fg_samples, fg_bounces, fg_min_dist, show_map, caustic_photons, caustic_lookup] =
            &specs[specs.len() - 6..]
        else {
            unreachable!("photon has six parameters of its own")
        };
        Ok(PhotonIntegrator {
            map,
            fg_samples: params.read_integer(fg_samples)? as u32,
            fg_bounces: params.read_integer(fg_bounces)? as u32,
            fg_min_dist: params.read_float(fg_min_dist)? as f32,
            show_map: params.read_boolean(show_map)?,
            caustic_photons: params.read_integer(caustic_photons)? as u64,
            caustic_lookup: params.read_integer(caustic_lookup)? as usize,
            ..d
        })
    }

    /// Renders with `map` (built or loaded beforehand) instead of shooting photons.
    pub fn with_map(mut self, map: PhotonMap) -> Self {
        self.preloaded = Some(Arc::new(map));
        self
    }

    /// With a preloaded global map, also render with this caustic map (else none).
    pub fn with_caustic_map(mut self, caustic: CausticMap) -> Self {
        self.preloaded_caustic = Some(Arc::new(caustic));
        self
    }

    /// Whether a caustic map is wanted for `scene`: caustic photons asked for, not
    /// `show_map`, and some material with a delta lobe (else no caustic path exists).
    pub fn wants_caustic_map(&self, scene: &Scene) -> bool {
        self.caustic_photons > 0 && !self.show_map && scene.materials.iter().any(|m| m.has_delta_lobe())
    }

    /// The caustic map's settings for `scene` (the same maximum radius as the global map).
    pub fn caustic_settings(&self, scene: &Scene, seed: u64) -> CausticSettings {
        let radius = self.photon_settings(scene, seed).radius;
        CausticSettings { photons: self.caustic_photons, lookup: self.caustic_lookup, radius, seed }
    }

    /// The map's settings for `scene` (resolving the automatic radius).
    pub fn photon_settings(&self, scene: &Scene, seed: u64) -> PhotonSettings {
        self.map.photon_settings(scene, seed)
    }
}

impl Integrator for PhotonIntegrator {
    fn name(&self) -> &'static str {
        "photon"
    }

    fn render(
        &self,
        scene: &Scene,
        settings: &RenderSettings,
        progress: &dyn ProgressSink,
        cancel: &Cancel,
    ) -> Result<RenderOutcome, CacheFileError> {
        let mut report = PhaseReport::<PhotonCounts>::default();
        let wanted = self.photon_settings(scene, settings.seed);
        let loaded = match &self.files.load_photons {
            Some(path) => Some(load_photon_file(path, scene, &wanted, false, &mut report)?),
            None => None,
        };
        let built;
        let (map, map_settings, caustic, source): (&PhotonMap, PhotonSettings, Option<&CausticMap>, Source) =
            match (&loaded, &self.preloaded) {
                (Some(file), _) => {
                    (&file.map, file.settings.clone(), file.caustic.as_ref().map(|(c, _)| c), Source::Loaded)
                }
                (None, Some(map)) => {
                    tracing::info!(
                        "photon map: preloaded ({} photons, {} radiance photons), photon phase skipped",
                        map.len(),
                        map.radiance_photon_count()
                    );
                    (map, wanted, self.preloaded_caustic.as_deref(), Source::Loaded)
                }
                (None, None) => {
                    built = self.build_maps(scene, settings.seed, progress, &mut report);
                    (&built.0, wanted, built.1.as_ref(), Source::Built)
                }
            };
        let saved = match &self.files.save_photons {
            Some(path) => {
                let caustic_settings = caustic.map(|c| (c, self.caustic_settings(scene, settings.seed)));
                let caustic = caustic_settings.as_ref().map(|(c, s)| (*c, s));
                Some(save_photon_file(path, scene, map, &map_settings, caustic, &mut report)?)
            }
            None => None,
        };
        let estimator = PhotonEstimator::new(self, map, caustic, settings.component);
        let (mut outcome, tally) = render::render_tiles(scene, &estimator, settings, progress, cancel);
        outcome.counters.rays += report.rays;
        if source == Source::Loaded {
            report.counts.photons_stored = map.len() as u64;
            report.counts.radiance_photons = map.radiance_photon_count() as u64;
        }
        report.counts.gather_rays = tally.gather_rays;
        if source == Source::Built {
            report.counts.radiance_photons_computed = Some(map.radiance_photons_computed() as u64);
        }
        report.phases.append(&mut outcome.phases);
        outcome.phases = report.phases;
        outcome.counts = Box::new(report.counts);
        outcome.photon_map = Some(PhotonMapReport {
            source,
            file: self.files.load_photons.clone(),
            saved,
            photons: map.len() as u64,
            radiance_photons: map.radiance_photon_count() as u64,
            caustic_photons: caustic.map_or(0, |c| c.len() as u64),
        });
        Ok(outcome)
    }
}

impl PhotonIntegrator {
    /// The photon phase: the global map and, where the scene has delta lobes, the caustic
    /// map, their counts and rays added to `report`.
    fn build_maps(
        &self,
        scene: &Scene,
        seed: u64,
        progress: &dyn ProgressSink,
        report: &mut PhaseReport<PhotonCounts>,
    ) -> (PhotonMap, Option<CausticMap>) {
        let start = Instant::now();
        progress.begin("photons", self.map.photons);
        let (map, stats) = PhotonMap::build(scene, &self.photon_settings(scene, seed));
        progress.advance(self.map.photons);
        progress.end();
        tracing::info!(
            "photon map: {} emitted, {} stored, {:.2} s tracing, {:.2} s building \
             ({} radiance photons in {:.2} s)",
            stats.emitted,
            stats.stored,
            stats.trace_seconds,
            stats.build_seconds,
            stats.radiance_photons,
            stats.radiance_seconds
        );
        let caustic = self.wants_caustic_map(scene).then(|| {
            let (caustic, cstats) = CausticMap::build(scene, &self.caustic_settings(scene, seed));
            tracing::info!(
                "caustic map: {} emitted, {} stored, {:.2} s tracing, {:.2} s building",
                cstats.emitted,
                cstats.stored,
                cstats.trace_seconds,
                cstats.build_seconds
            );
            report.rays += cstats.rays;
            caustic
        });
        report.push("photons", start.elapsed().as_secs_f64());
        report.rays += stats.rays;
        report.counts.photons_emitted = Some(stats.emitted);
        report.counts.photons_stored = stats.stored;
        report.counts.radiance_photons = stats.radiance_photons;
        report.counts.photon_map_build_seconds = Some(stats.build_seconds);
        report.counts.caustic_photons_stored = caustic.as_ref().map(|c| c.len() as u64);
        (map, caustic)
    }
}

/// The photon method's per-ray estimator.
pub struct PhotonEstimator<'a> {
    pub params: &'a PhotonIntegrator,
    /// The global map as the gather rays read it.
    pub coarse: PhotonCoarse<'a>,
    pub caustic: Option<&'a CausticMap>,
    pub component: Component,
}

impl<'a> PhotonEstimator<'a> {
    pub fn new(
        params: &'a PhotonIntegrator,
        map: &'a PhotonMap,
        caustic: Option<&'a CausticMap>,
        component: Component,
    ) -> Self {
        let close_distance = if params.fg_min_dist > 0.0 { params.fg_min_dist } else { map.radius() };
        let coarse = PhotonCoarse {
            map,
            radiance_lookup: params.map.radiance_lookup,
            close_bounces: params.fg_bounces,
            close_distance,
            caustics_apart: caustic.is_some(),
        };
        PhotonEstimator { params, coarse, caustic, component }
    }
}

/// `photon`'s counts.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PhotonCounts {
    /// Photons emitted, when this render shot them.
    pub photons_emitted: Option<u64>,
    pub photons_stored: u64,
    pub radiance_photons: u64,
    pub photon_map_build_seconds: Option<f64>,
    /// With a caustic map.
    pub caustic_photons_stored: Option<u64>,
    /// Final-gather rays.
    pub gather_rays: u64,
    /// Radiance photons whose estimate a lookup computed (when this render built the map).
    pub radiance_photons_computed: Option<u64>,
}

impl MethodCounts for PhotonCounts {
    fn entries(&self) -> Vec<(&'static str, f64)> {
        Entries::new()
            .optional_count("photons_emitted", self.photons_emitted)
            .count("photons_stored", self.photons_stored)
            .count("radiance_photons", self.radiance_photons)
            .optional("photon_map_build_seconds", self.photon_map_build_seconds)
            .optional_count("caustic_photons_stored", self.caustic_photons_stored)
            .count("gather_rays", self.gather_rays)
            .optional_count("radiance_photons_computed", self.radiance_photons_computed)
            .done()
    }
    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}

/// Final-gather rays, counted apart from the rays they are part of.
#[derive(Clone, Copy, Debug, Default)]
pub struct PhotonTally {
    pub gather_rays: u64,
}

impl Tally for PhotonTally {
    fn merge(&mut self, other: &Self) {
        self.gather_rays += other.gather_rays;
    }
}

impl PixelEstimator for PhotonEstimator<'_> {
    type Tally = PhotonTally;

    fn estimate(
        &self,
        scene: &Scene,
        _pixel: u64,
        mut ray: Ray,
        sampler: &mut Sampler,
        counters: &mut RayCounters,
        tally: &mut PhotonTally,
    ) -> PixelSample {
        let mut out = PixelSample::default();
        let mut radiance = Color::ZERO;
        let mut throughput = Color::ONE;
        let mut depth = 0u32;
        let mut masks = MaskPassThroughs::default();
        while depth <= MAX_SPECULAR_DEPTH {
            counters.rays += 1;
            let Some(hit) = scene.intersect(&ray) else {
                if self.component.keeps(depth + 1) {
                    radiance += throughput * escaped_radiance(scene, ray.d, 0.0, true);
                }
                break;
            };
            let si = scene.geometry.surface(&hit);
            let wo = -ray.d;
            // Only the camera and delta vertices reach here: emission counts unweighted.
            if let Some((_, le)) = scene.emitted(si.prim, si.ng, wo, si.uv) {
                if self.component.keeps(depth + 1) {
                    radiance += throughput * le;
                }
            }
            let material = scene.material(si.prim);
            if let Some(beyond) = masks.pass(material, &si, &ray, sampler) {
                ray = beyond;
                continue;
            }
            let bsdf = material.at(si.uv);
            if depth == 0 {
                out.albedo = bsdf.bsdf.albedo();
                out.normal = si.ns;
            }
            depth += 1;
            let frame = Frame::from_normal(si.ns);
            let wo_local = frame.to_local(wo);
            let sp = ShadingPoint { p: si.p, ng: si.ng, frame, wo_local, bsdf: &bsdf };
            if !sp.sides_agree(wo, wo_local) {
                break;
            }
            let smooth = bsdf.bsdf.has_smooth_component();
            if smooth && self.params.show_map {
                radiance += throughput * self.coarse.map_radiance(scene, si.p, si.ng, &frame, &bsdf, wo);
                break;
            }
            // Paths from here have at least depth + 1 segments: a light sample exactly that,
            // the gather and the caustic map at least depth + 2.
            let direct_here = self.component.keeps(depth + 1);
            if smooth {
                radiance += throughput * estimate_direct_if(direct_here, scene, &sp, sampler, counters);
                // Computed even when dropped: the numbers after it must stay a full render's.
                let gathered = self.gather(scene, &sp, sampler, counters, tally);
                radiance += throughput * self.component.weight(depth + 2) * gathered;
                if let Some(caustic) = self.caustic.filter(|_| self.component.keeps(depth + 2)) {
                    radiance += throughput * caustic.radiance(si.p, si.ng, &frame, &bsdf, wo);
                }
            }
            let u_lobe = sampler.next_1d();
            let u = sampler.next_2d();
            let Some(bs) = bsdf.sample(wo_local, u_lobe, u) else {
                break;
            };
            let wi = frame.to_world(bs.wi);
            if !sp.sides_agree(wi, bs.wi) {
                break;
            }
            let weight = bs.f * (bs.wi.z.abs() / bs.pdf);
            let next = Ray::new(offset_origin(si.p, si.ng, wi), wi);
            if bs.is_delta {
                throughput *= weight;
                ray = next;
                continue;
            }
            // A non-delta sample only supplies the BSDF-sampled half of the MIS direct
            // light; indirect light came from the gather.
            if direct_here {
                radiance += bsdf_sampled_emission(scene, si.p, &next, bs.pdf, throughput * weight, counters);
            }
            break;
        }
        out.radiance = radiance;
        out
    }
}

impl PhotonEstimator<'_> {
    /// Indirect radiance toward `sp.wo_local` by `fg_samples` cosine-weighted gather rays
    /// on the side of `wo` (reflection only), each reading the photon map where it lands:
    /// (1/N) Σ f(ωo, ωi) π L_map (the cosine cancels against the pdf cos/π).
    fn gather(
        &self,
        scene: &Scene,
        sp: &ShadingPoint<'_>,
        sampler: &mut Sampler,
        counters: &mut RayCounters,
        tally: &mut PhotonTally,
    ) -> Color {
        let n = self.params.fg_samples;
        let side = if sp.wo_local.z >= 0.0 { 1.0 } else { -1.0 };
        let mut sum = Color::ZERO;
        for _ in 0..n {
            let mut wi_local = square_to_cosine_hemisphere(sampler.next_2d());
            wi_local.z *= side;
            let wi = sp.frame.to_world(wi_local);
            if !sp.sides_agree(wi, wi_local) {
                continue;
            }
            let f = sp.bsdf.eval(sp.wo_local, wi_local);
            if f == Color::ZERO {
                continue;
            }
            let ray = Ray::new(offset_origin(sp.p, sp.ng, wi), wi);
            tally.gather_rays += 1;
            sum += f * std::f32::consts::PI * self.gather_ray(scene, ray, sampler, counters);
        }
        sum / n as f32
    }

    /// Radiance arriving along a gather ray: the coarse solution where it lands.
    fn gather_ray(
        &self,
        scene: &Scene,
        ray: Ray,
        sampler: &mut Sampler,
        counters: &mut RayCounters,
    ) -> Color {
        counters.rays += 1;
        match scene.intersect(&ray) {
            Some(hit) => self.coarse.incident(scene, &ray, hit, sampler, counters),
            None => Color::ZERO,
        }
    }
}
