//! The global photon map (Jensen 1996, "Global illumination using photon maps"; Jensen
//! 2001, *Realistic Image Synthesis Using Photon Mapping*, ch. 5–7): the coarse global
//! solution that the `photon` integrator gathers from and irradiance decomposition reads
//! its radiances from.
//!
//! **Shooting** (`PhotonMap::build`): photon i is a pure function of (i, seed): its random
//! numbers come from `Sampler::for_domain(PHOTON_DOMAIN, i, seed)`. Photons are traced in
//! parallel in batches of `BATCH` and the batches are concatenated in index order, so the
//! map does not depend on the number of threads. Emission: [`emit`]. At every hit on a
//! surface whose BSDF has a non-delta component the photon is stored (all bounces,
//! including the first: the map holds direct light too), then it scatters by sampling the
//! BSDF with `wo` = the direction it came from (the adjoint BSDF; every BSDF here is
//! reciprocal except for refraction, see below) and survives Russian roulette with
//! probability min(1, max(Φ_new)/max(Φ)), which keeps a photon's power roughly constant
//! (Jensen 2001, §5.2.3). A path is cut after `MAX_BOUNCES` bounces as a safety net.
//!
//! *Adjoint corrections* (Veach 1997, §5.2–5.3): (1) our refractive BSDFs follow Mitsuba's
//! radiance transport and scale transmitted radiance by (η_wo / η_wi)²; importance
//! (photons) must not be scaled, so a transmitted photon is multiplied by (η_wi / η_wo)²
//! (`importance_scale`). (2) Shading normals: the photon weight is f·|ω_o·n_s||ω_i·n_g| /
//! (p·|ω_o·n_g|) instead of f·|ω_i·n_s|/p (Veach eq. 5.17).
//!
//! **Density estimation** (Jensen 2001, eq. 7.6): with the k nearest photons within the
//! maximum radius that lie on the front side (stored normal within `NORMAL_COS` of the
//! query normal, arriving from the front), irradiance E(p, n) ≈ Σ Φ_i / (π r²) and outgoing
//! radiance L(p, ω_o) ≈ Σ f(ω_o, ω_i) Φ_i / (π r²), which is ρE/π for a diffuse surface.
//! *Radius bias correction*: when all k are found, r is the distance of the k-th photon
//! and the sum runs over the k − 1 photons strictly inside it (the k-th, on the boundary,
//! is dropped). This is the k-nearest-neighbour density estimator (k−1)/(N π r_k²) of
//! Loftsgaarden & Quesenberry (1965) (Fukunaga 1990, §6.2), unbiased for a locally uniform
//! density, whereas Jensen's k/(N π r_k²) overestimates it by k/(k−1) (+2 % at k = 50).
//! When fewer than k photons lie within the maximum radius, all of them count over the
//! disc of the maximum radius (a fixed-radius estimate, unbiased as it is). With k = 1 the
//! one photon is kept.
//!
//! **Radiance photons** (Christensen 1999, "Faster photon map global illumination"): after
//! the map is built, every round(1/f)-th photon in tree order (f = `radiance_photons`, see
//! [`radiance_stride`]) becomes a radiance photon, its position and normal in a second
//! kd-tree. Its irradiance E (the full estimate above, from the map) is computed the first
//! time a lookup picks it and kept (Christensen precomputes them all; most are never read,
//! and computing them all can cost more than tracing the photons:
//! `docs/decisions/radiance-photons.md`). E is
//! a pure function of the photon, so which thread computes it first does not matter: the
//! result is deterministic. Saving a map computes the ones not yet read.
//! [`PhotonMap::fast_irradiance`] then reads the ONE nearest radiance photon within the
//! maximum radius whose normal is within `RADIANCE_NORMAL_COS` of the query normal (and
//! falls back to the full estimate when there is none), and
//! [`PhotonMap::fast_diffuse_radiance`] returns ρE/π from it: one 1-nearest search instead
//! of a k-nearest search and k BSDF evaluations.
//!
//! | setting | meaning |
//! |---|---|
//! | `photons` | photons emitted (all of them count in the 1/N of the estimate) |
//! | `lookup` | k, photons per density estimate |
//! | `radius` | maximum search radius, world units |
//! | `seed` | keys every photon's random numbers |
//! | `radiance_photons` | fraction f of the stored photons that become radiance photons (every round(1/f)-th, f in (0, 1]); 0 = none |
//!
//! The caustic map (light → delta bounces → non-delta surface, in its own sampler domain,
//! cone-filtered) is [`caustic`]; caustic photons are ALSO kept in this global map (see
//! [`caustic`] for why, and how the integrator avoids counting them twice).
//!
//! Estimates weigh photons by a [`Kernel`] (`kernel`: box, the default, or Epanechnikov).
//! Save/load: [`io`].

pub mod auto_count;
pub mod caustic;
pub mod coverage;
pub mod emit;
pub mod io;
pub mod kdtree;

use std::f32::consts::PI;
use std::sync::OnceLock;
use std::time::Instant;

use glam::Vec3;
use rayon::prelude::*;

use crate::bsdf::{Bsdf, SurfaceBsdf};
use crate::geometry::ray::offset_origin;
use crate::geometry::Ray;
use crate::math::Frame;
use crate::sampling::Sampler;
use crate::scene::Scene;
use crate::Color;
use emit::{emit, BoundingSphere};
use kdtree::{KdTree, Neighbour};

/// Domain tag of photon random streams (see `Sampler::for_domain`).
pub const PHOTON_DOMAIN: u64 = 0x5048_4f54; // "PHOT"
/// Photons per parallel batch; fixed, so the map does not depend on the thread count.
/// The most photons a density estimate gathers (`lookup`): more would not be a local
/// estimate, and the kd-tree's search allocates this many slots.
pub const MAX_LOOKUP: usize = 10_000;
pub const BATCH: u64 = 4096;
/// Safety cap on the bounces of one photon (Russian roulette ends nearly all before).
pub const MAX_BOUNCES: u32 = 64;
/// A photon counts for a query with normal n only if dot(n, photon normal) exceeds this.
pub const NORMAL_COS: f32 = 0.8;
/// A radiance photon serves a query with normal n only if dot(n, its normal) exceeds this
/// (Christensen 1999 uses the same test).
pub const RADIANCE_NORMAL_COS: f32 = 0.9;

/// A precomputed irradiance sample (Christensen 1999).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RadiancePhoton {
    pub p: Vec3,
    /// The normal of the photon it was computed at (the side it is valid for).
    pub n: Vec3,
    /// Irradiance E(p, n) from the full map.
    pub e: Color,
}

/// Where a radiance photon sits and the side it serves.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct RadianceSite {
    pub(super) p: Vec3,
    pub(super) n: Vec3,
}

/// The radiance photons in their own kd-tree, each E computed on first use.
#[derive(Clone, Debug, Default)]
struct RadianceMap {
    sites: Vec<RadianceSite>,
    e: Vec<OnceLock<Color>>,
    tree: KdTree,
}

impl RadianceMap {
    /// A map read back whole (sites in tree order, the tree's axes, every E known).
    pub(super) fn from_parts(photons: Vec<RadiancePhoton>, tree: KdTree) -> RadianceMap {
        let sites = photons.iter().map(|rp| RadianceSite { p: rp.p, n: rp.n }).collect();
        let e = photons.iter().map(|rp| OnceLock::from(rp.e)).collect();
        RadianceMap { sites, e, tree }
    }

    pub(super) fn axes(&self) -> &[u8] {
        self.tree.axes()
    }
}

/// One stored photon.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Photon {
    pub p: Vec3,
    /// Unit direction toward where the photon came from.
    pub wi: Vec3,
    /// Power Φ (W, per channel), already divided by the number of emitted photons.
    pub power: Color,
    /// Geometric normal on the side the photon arrived from.
    pub n: Vec3,
}

#[derive(Clone, Debug, Default)]
pub struct PhotonSettings {
    pub photons: u64,
    pub lookup: usize,
    pub radius: f32,
    pub seed: u64,
    /// Fraction of the stored photons at which irradiance is precomputed; 0 = none.
    pub radiance_photons: f32,
    pub kernel: Kernel,
    /// Radiance photons' irradiance over the part of their disc that is surface
    /// ([`coverage`]).
    pub boundary_correction: bool,
}

/// The density-estimation kernel over the disc of radius r that the photons of one
/// estimate cover (Silverman 1986, §4.2; Jensen 2001, §7.2), normalised so that Σ w Φ /
/// (π r²) estimates irradiance: `Box` weighs every photon 1; `Epanechnikov` weighs a
/// photon at distance d by 2 (1 − d²/r²), which has mean 1 over the disc, so the (k − 1)
/// correction of the box estimate carries over.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Kernel {
    #[default]
    Box,
    Epanechnikov,
}

impl Kernel {
    #[inline]
    pub fn weight(self, d2: f32, r2: f32) -> f32 {
        match self {
            Kernel::Box => 1.0,
            Kernel::Epanechnikov => 2.0 * (1.0 - d2 / r2).max(0.0),
        }
    }
}

/// Every how many photons (in tree order) one becomes a radiance photon for the fraction
/// `fraction`: round(1/f), at least 1; `None` for f ≤ 0 (or not a number).
pub fn radiance_stride(fraction: f32) -> Option<usize> {
    if fraction > 0.0 {
        Some(((1.0 / fraction.min(1.0)).round() as usize).max(1))
    } else {
        None
    }
}

/// What building the map cost.
#[derive(Clone, Copy, Debug, Default)]
pub struct PhotonStats {
    pub emitted: u64,
    pub stored: u64,
    pub rays: u64,
    pub trace_seconds: f64,
    pub build_seconds: f64,
    /// Radiance photons placed (their E is computed on first use), and the time placing
    /// them took (included in `build_seconds`).
    pub radiance_photons: u64,
    pub radiance_seconds: f64,
}

impl PhotonStats {
    /// Logs what building the map cost (one info line).
    pub fn log(&self) {
        tracing::info!(
            "photon map: {} emitted, {} stored, {:.2} s tracing, {:.2} s building, {} radiance photons",
            self.emitted,
            self.stored,
            self.trace_seconds,
            self.build_seconds,
            self.radiance_photons
        );
    }
}

/// The global photon map with its lookup settings.
#[derive(Clone, Debug)]
pub struct PhotonMap {
    photons: Vec<Photon>,
    tree: KdTree,
    lookup: usize,
    radius: f32,
    kernel: Kernel,
    radiance: Option<RadianceMap>,
    /// Whether radiance photons' E is boundary-corrected ([`coverage`]).
    boundary_correction: bool,
}

impl PhotonMap {
    /// Shoots `settings.photons` photons into `scene` and builds the map.
    pub fn build(scene: &Scene, settings: &PhotonSettings) -> (PhotonMap, PhotonStats) {
        let start = Instant::now();
        let (photons, rays) = shoot(scene, settings.photons, settings.seed);
        let trace_seconds = start.elapsed().as_secs_f64();
        PhotonMap::finish(
            photons,
            settings,
            PhotonStats { emitted: settings.photons, rays, trace_seconds, ..PhotonStats::default() },
        )
    }

    /// The map over photons already shot (powers divided by the emitted count), its
    /// radiance photons placed; `stats` brings the shooting's figures and gets the build's.
    pub(crate) fn finish(
        photons: Vec<Photon>,
        settings: &PhotonSettings,
        mut stats: PhotonStats,
    ) -> (PhotonMap, PhotonStats) {
        let start = Instant::now();
        let mut map = PhotonMap::from_photons(photons, settings.lookup, settings.radius);
        map.kernel = settings.kernel;
        map.boundary_correction = settings.boundary_correction;
        let radiance_start = Instant::now();
        if let Some(stride) = radiance_stride(settings.radiance_photons) {
            map.precompute_radiance_photons(stride);
        }
        stats.stored = map.photons.len() as u64;
        stats.build_seconds = start.elapsed().as_secs_f64();
        stats.radiance_photons = map.radiance_photon_count() as u64;
        stats.radiance_seconds = radiance_start.elapsed().as_secs_f64();
        (map, stats)
    }

    /// A map over given photons (their powers already divided by the emitted count),
    /// without radiance photons.
    pub fn from_photons(mut photons: Vec<Photon>, lookup: usize, radius: f32) -> PhotonMap {
        let tree = KdTree::build(&mut photons, |ph| ph.p);
        PhotonMap {
            photons,
            tree,
            lookup: lookup.max(1),
            radius,
            kernel: Kernel::Box,
            radiance: None,
            boundary_correction: false,
        }
    }

    /// (Re)places the radiance photons at every `stride`-th photon in tree order; their E
    /// is computed on first use.
    pub fn precompute_radiance_photons(&mut self, stride: usize) {
        let stride = stride.max(1);
        let sites: Vec<RadianceSite> =
            self.photons.iter().step_by(stride).map(|ph| RadianceSite { p: ph.p, n: ph.n }).collect();
        let mut sites = sites;
        let tree = KdTree::build(&mut sites, |site| site.p);
        let e = (0..sites.len()).map(|_| OnceLock::new()).collect();
        self.radiance = Some(RadianceMap { sites, e, tree });
    }

    /// How many radiance photons the map has (whether or not their E was computed yet).
    pub fn radiance_photon_count(&self) -> usize {
        self.radiance.as_ref().map_or(0, |r| r.sites.len())
    }

    /// How many radiance photons have had their E computed so far.
    pub fn radiance_photons_computed(&self) -> usize {
        self.radiance.as_ref().map_or(0, |r| r.e.iter().filter(|e| e.get().is_some()).count())
    }

    /// E of radiance photon `i` (tree order), computed now if no lookup needed it yet.
    fn radiance_photon_e(&self, scene: &Scene, rm: &RadianceMap, i: usize) -> Color {
        *rm.e[i].get_or_init(|| self.irradiance_k_as_built(scene, rm.sites[i].p, rm.sites[i].n, self.lookup))
    }

    /// Every radiance photon with its E, in tree order (computes those not read yet).
    pub fn radiance_photons(&self, scene: &Scene) -> Vec<RadiancePhoton> {
        let Some(rm) = self.radiance.as_ref() else { return Vec::new() };
        (0..rm.sites.len())
            .into_par_iter()
            .map(|i| RadiancePhoton {
                p: rm.sites[i].p,
                n: rm.sites[i].n,
                e: self.radiance_photon_e(scene, rm, i),
            })
            .collect()
    }

    /// Irradiance of the one nearest radiance photon within the maximum radius whose
    /// normal agrees with `n` (dot > `RADIANCE_NORMAL_COS`); `None` if there is none.
    pub fn radiance_photon_irradiance(&self, scene: &Scene, p: Vec3, n: Vec3) -> Option<Color> {
        let rm = self.radiance.as_ref()?;
        let accept = |i: usize| rm.sites[i].n.dot(n) > RADIANCE_NORMAL_COS;
        let r2_max = self.radius * self.radius;
        rm.tree.nearest_one(p, r2_max, accept).map(|nb| self.radiance_photon_e(scene, rm, nb.index as usize))
    }

    /// Irradiance from the radiance photons, or the full estimate when none serves (or
    /// none were computed).
    pub fn fast_irradiance(&self, scene: &Scene, p: Vec3, n: Vec3) -> Color {
        self.radiance_photon_irradiance(scene, p, n).unwrap_or_else(|| self.irradiance(p, n))
    }

    /// ρE/π with E from [`PhotonMap::fast_irradiance`].
    pub fn fast_diffuse_radiance(&self, scene: &Scene, p: Vec3, n: Vec3, rho: Color) -> Color {
        rho * self.fast_irradiance(scene, p, n) * (1.0 / PI)
    }

    /// The stored photons, in tree order.
    pub fn photons(&self) -> &[Photon] {
        &self.photons
    }

    pub fn len(&self) -> usize {
        self.photons.len()
    }

    /// The maximum search radius of its estimates.
    pub fn radius(&self) -> f32 {
        self.radius
    }

    /// The kernel of its estimates.
    pub fn kernel(&self) -> Kernel {
        self.kernel
    }

    /// The same map with estimates under `kernel` (radiance photons already computed
    /// keep the kernel they were computed with).
    pub fn with_kernel(mut self, kernel: Kernel) -> Self {
        self.kernel = kernel;
        self
    }

    pub fn is_empty(&self) -> bool {
        self.photons.is_empty()
    }

    /// The front-side photons nearest `p` and the squared radius of the disc they cover.
    fn gather(&self, p: Vec3, n: Vec3, out: &mut Vec<Neighbour>) -> f32 {
        self.gather_k(p, n, self.lookup, out)
    }

    /// The `k` front-side photons nearest `p` and the squared radius of their disc.
    fn gather_k(&self, p: Vec3, n: Vec3, k: usize, out: &mut Vec<Neighbour>) -> f32 {
        let r2_max = self.radius * self.radius;
        nearest_front(&self.photons, &self.tree, p, n, k, r2_max, out);
        if out.len() >= k {
            let far = (0..out.len()).max_by(|&a, &b| out[a].cmp(&out[b])).unwrap_or(0);
            let r2 = out[far].d2;
            // The (k−1) correction (module docs): the k-th photon sets r but is not counted.
            if k > 1 {
                out.swap_remove(far);
            }
            r2
        } else {
            r2_max
        }
    }

    /// Irradiance E(p, n) on the side `n` faces (n unit).
    pub fn irradiance(&self, p: Vec3, n: Vec3) -> Color {
        self.irradiance_k(p, n, self.lookup)
    }

    /// [`Self::irradiance`] from the `k` nearest photons instead of the map's `lookup`.
    pub fn irradiance_k(&self, p: Vec3, n: Vec3, k: usize) -> Color {
        self.irradiance_k_if_found(None, p, n, k).unwrap_or(Color::ZERO)
    }

    /// [`Self::irradiance_k`], boundary-corrected ([`Self::irradiance_k_covered`]) if the
    /// map was built (or saved) with `boundary_correction`: what the radiance photons and
    /// `decomp`'s near field read.
    pub fn irradiance_k_as_built(&self, scene: &Scene, p: Vec3, n: Vec3, k: usize) -> Color {
        self.irradiance_k_as_built_if_found(scene, p, n, k).unwrap_or(Color::ZERO)
    }

    /// [`Self::irradiance_k_as_built`], or `None` where the gather finds no photon on the
    /// side `n` faces within the map's radius: no estimate at all, rather than a zero that
    /// reads as darkness (thin faces and slits few photons reach).
    pub fn irradiance_k_as_built_if_found(&self, scene: &Scene, p: Vec3, n: Vec3, k: usize) -> Option<Color> {
        self.irradiance_k_if_found(self.boundary_correction.then_some(scene), p, n, k)
    }

    /// [`Self::irradiance_k`] with the boundary-bias correction: photons outside the
    /// disc's surface part are left out, and the rest divided by that part's area; if
    /// none of the photons found lies on it, the uncorrected estimate.
    pub fn irradiance_k_covered(&self, scene: &Scene, p: Vec3, n: Vec3, k: usize) -> Color {
        self.irradiance_k_if_found(Some(scene), p, n, k).unwrap_or(Color::ZERO)
    }

    /// The k-nearest estimate, boundary-corrected against `covered` when given; `None`
    /// when no photon is found.
    fn irradiance_k_if_found(&self, covered: Option<&Scene>, p: Vec3, n: Vec3, k: usize) -> Option<Color> {
        let k = k.max(1);
        with_neighbours(|out| {
            let r2 = self.gather_k(p, n, k, out);
            if out.is_empty() {
                return None;
            }
            if !(r2 > 0.0) {
                return Some(Color::ZERO);
            }
            let plain = |out: &[Neighbour]| -> Color {
                let sum: Color = out
                    .iter()
                    .map(|nb| self.photons[nb.index as usize].power * self.kernel.weight(nb.d2, r2))
                    .sum();
                sum / (PI * r2)
            };
            let Some(scene) = covered else {
                return Some(plain(out));
            };
            let cover = coverage::DiscCoverage::probe(scene, p, n, r2.sqrt());
            let mut on_surface = 0usize;
            let sum: Color = out
                .iter()
                .map(|nb| (&self.photons[nb.index as usize], nb.d2))
                .filter(|(ph, _)| cover.covers(ph.p))
                .inspect(|_| on_surface += 1)
                .map(|(ph, d2)| ph.power * self.kernel.weight(d2, r2))
                .sum();
            // Photons were found, but none on the disc's surface part: with nothing to
            // correct, the plain estimate stands. A zero would read as darkness that no
            // photon showed: near-field pieces on thin faces (a door frame) would turn
            // pixels black where the reference is lit. Leaving such pieces to the far field
            // instead overshoots in the same crevices (measured:
            // `docs/decisions/near-starved-pieces.md`).
            if on_surface == 0 {
                return Some(plain(out));
            }
            Some(sum / (PI * r2 * cover.fraction()))
        })
    }

    /// Radiance reflected by a diffuse surface of albedo `rho` at (p, n): ρE/π.
    pub fn diffuse_radiance(&self, p: Vec3, n: Vec3, rho: Color) -> Color {
        rho * self.irradiance(p, n) * (1.0 / PI)
    }

    /// Outgoing radiance toward `wo` (world, unit) at `p` with geometric normal `ng`
    /// (either side) and shading frame `frame` for `bsdf`: Σ f(ω_o, ω_k) Φ_k / (π r²).
    pub fn radiance(&self, p: Vec3, ng: Vec3, frame: &Frame, bsdf: &SurfaceBsdf, wo: Vec3) -> Color {
        let n = if ng.dot(wo) >= 0.0 { ng } else { -ng };
        let wo_local = frame.to_local(wo);
        with_neighbours(|out| {
            let r2 = self.gather(p, n, out);
            let mut sum = Color::ZERO;
            for nb in out.iter() {
                let ph = &self.photons[nb.index as usize];
                let wi_local = frame.to_local(ph.wi);
                if wi_local.z * wo_local.z > 0.0 {
                    sum += bsdf.eval(wo_local, wi_local) * ph.power * self.kernel.weight(nb.d2, r2);
                }
            }
            if r2 > 0.0 {
                sum / (PI * r2)
            } else {
                Color::ZERO
            }
        })
    }
}

thread_local! {
    /// Per-thread neighbour buffer, so lookups do not allocate.
    static NEIGHBOURS: std::cell::Cell<Vec<Neighbour>> = const { std::cell::Cell::new(Vec::new()) };
}

/// Runs `f` with this thread's reusable neighbour buffer (shared by every photon map).
pub(crate) fn with_neighbours<R>(f: impl FnOnce(&mut Vec<Neighbour>) -> R) -> R {
    NEIGHBOURS.with(|cell| {
        let mut out = cell.take();
        let r = f(&mut out);
        cell.set(out);
        r
    })
}

/// The up to `k` photons nearest `p` within `r2_max` that lie on the side `n` faces and
/// arrived from it: the front-side filter of every photon estimate.
pub(crate) fn nearest_front(
    photons: &[Photon],
    tree: &KdTree,
    p: Vec3,
    n: Vec3,
    k: usize,
    r2_max: f32,
    out: &mut Vec<Neighbour>,
) {
    tree.nearest(p, k, r2_max, |i: usize| counts_on_side(&photons[i], n), out);
}

/// Whether `ph` counts for an estimate on the side `n` faces: its stored normal within
/// `NORMAL_COS` of `n` and arriving from that side (the front-side filter of every estimate).
#[inline]
pub(crate) fn counts_on_side(ph: &Photon, n: Vec3) -> bool {
    ph.n.dot(n) > NORMAL_COS && ph.wi.dot(n) > 0.0
}

/// A photon leaving a surface after one scattering event.
pub(crate) struct Scattered {
    pub ray: Ray,
    /// Its power after the event and Russian roulette.
    pub beta: Color,
    pub is_delta: bool,
}

/// One scattering event of a photon of power `beta` that arrived along `wo_local`
/// (shading frame `frame` at `p`, geometric normal `ng`, cos_o_g = ω_o·n_g): samples the
/// BSDF with the adjoint weight f |ωo·ns| |ωi·ng| / (p |ωo·ng|) (Veach eq. 5.17) and the
/// refraction correction, then Russian roulette with probability min(1, max Φ'/max Φ).
/// Draws 4 sampler dimensions; `None` ends the photon.
#[allow(clippy::too_many_arguments)]
pub(crate) fn scatter(
    bsdf: &SurfaceBsdf,
    frame: &Frame,
    p: Vec3,
    ng: Vec3,
    wo_local: Vec3,
    cos_o_g: f32,
    beta: Color,
    sampler: &mut Sampler,
) -> Option<Scattered> {
    let u_lobe = sampler.next_1d();
    let u = sampler.next_2d();
    let u_rr = sampler.next_1d();
    let bs = bsdf.sample(wo_local, u_lobe, u)?;
    let wi = frame.to_world(bs.wi);
    let cos_i_g = wi.dot(ng);
    if !(cos_i_g * bs.wi.z > 0.0 && bs.pdf > 0.0) {
        return None;
    }
    let weight = bs.f
        * (wo_local.z.abs() * cos_i_g.abs() / (bs.pdf * cos_o_g.abs()))
        * importance_scale(&bsdf.bsdf, wo_local.z, bs.wi.z);
    let next = beta * weight;
    let survive = (next.max_element() / beta.max_element()).min(1.0);
    if !(u_rr < survive) || !next.is_finite() {
        return None;
    }
    Some(Scattered {
        ray: Ray::new(offset_origin(p, ng, wi), wi),
        beta: next / survive,
        is_delta: bs.is_delta,
    })
}

/// Traces photons 0..count in parallel batches; returns the stored photons in index order
/// and the number of rays traced.
pub fn shoot(scene: &Scene, count: u64, seed: u64) -> (Vec<Photon>, u64) {
    shoot_with(scene, count, seed, PHOTON_DOMAIN, trace_photon)
}

/// The batch driver shared by every map: photon i is traced by `trace` with the sampler
/// keyed by (`domain`, i, seed); batches of `BATCH` run in parallel and are concatenated
/// in order, so the result does not depend on the thread count.
pub(crate) fn shoot_with<F>(scene: &Scene, count: u64, seed: u64, domain: u64, trace: F) -> (Vec<Photon>, u64)
where
    F: Fn(&Scene, &BoundingSphere, &mut Sampler, f32, &mut Vec<Photon>) -> u64 + Sync,
{
    let inv_count = if count > 0 { 1.0 / count as f64 } else { 0.0 } as f32;
    shoot_range_with(scene, 0..count, inv_count, seed, domain, trace)
}

/// Traces photons `range` (their powers multiplied by `scale`) as [`shoot_with`] does:
/// photon i's stream depends only on (`domain`, i, `seed`), so shooting 0..a then a..b
/// gives the photons of shooting 0..b (up to the rounding of where `scale` is applied).
pub(crate) fn shoot_range_with<F>(
    scene: &Scene,
    range: std::ops::Range<u64>,
    scale: f32,
    seed: u64,
    domain: u64,
    trace: F,
) -> (Vec<Photon>, u64)
where
    F: Fn(&Scene, &BoundingSphere, &mut Sampler, f32, &mut Vec<Photon>) -> u64 + Sync,
{
    let bounds = BoundingSphere::of_scene(scene);
    let (start, end) = (range.start, range.end.max(range.start));
    let batches = (end - start).div_ceil(BATCH);
    let results: Vec<(Vec<Photon>, u64)> = (0..batches)
        .into_par_iter()
        .map(|b| {
            let mut out = Vec::new();
            let mut rays = 0;
            for i in start + b * BATCH..(start + (b + 1) * BATCH).min(end) {
                let mut sampler = Sampler::for_domain(domain, i, seed);
                rays += trace(scene, &bounds, &mut sampler, scale, &mut out);
            }
            (out, rays)
        })
        .collect();
    let total = results.iter().map(|r| r.0.len()).sum();
    let mut photons = Vec::with_capacity(total);
    let mut rays = 0;
    for (batch, r) in results {
        photons.extend(batch);
        rays += r;
    }
    (photons, rays)
}

/// Traces one photon, appending what it deposits; returns the rays traced.
fn trace_photon(
    scene: &Scene,
    bounds: &BoundingSphere,
    sampler: &mut Sampler,
    scale: f32,
    out: &mut Vec<Photon>,
) -> u64 {
    let Some(e) = emit(scene, bounds, sampler) else {
        return 0;
    };
    let mut ray = e.ray;
    let mut beta = e.power * scale;
    let mut rays = 0;
    for _ in 0..MAX_BOUNCES {
        rays += 1;
        let Some(hit) = scene.intersect(&ray) else {
            break;
        };
        let si = scene.geometry.surface(&hit);
        let wo = -ray.d;
        let material = scene.material(si.prim);
        if material.opacity.is_some() && sampler.next_1d() >= material.opacity_at(si.uv) {
            ray = Ray::new(offset_origin(si.p, si.ng, ray.d), ray.d);
            continue;
        }
        let bsdf = material.at(si.uv);
        let frame = Frame::from_normal(si.ns);
        let wo_local = frame.to_local(wo);
        let cos_o_g = wo.dot(si.ng);
        if !(cos_o_g * wo_local.z > 0.0) {
            break;
        }
        if bsdf.bsdf.has_smooth_component() {
            let n = if cos_o_g > 0.0 { si.ng } else { -si.ng };
            out.push(Photon { p: si.p, wi: wo, power: beta, n });
        }
        let Some(next) = scatter(&bsdf, &frame, si.p, si.ng, wo_local, cos_o_g, beta, sampler) else {
            break;
        };
        (ray, beta) = (next.ray, next.beta);
    }
    rays
}

/// Undoes the radiance scaling (η_wo/η_wi)² of refraction for a photon going from the
/// side of `wo_z` to the side of `wi_z` (1 for reflection and thin sheets).
pub(crate) fn importance_scale(bsdf: &Bsdf, wo_z: f32, wi_z: f32) -> f32 {
    let eta = match bsdf {
        Bsdf::Dielectric(b) => b.eta,
        Bsdf::RoughDielectric(b) => b.eta,
        _ => return 1.0,
    };
    if wo_z * wi_z >= 0.0 || !(eta > 0.0) {
        1.0
    } else if wo_z > 0.0 {
        // Outside (η_ext) into the inside (η_int): (η_int/η_ext)² = η².
        eta * eta
    } else {
        1.0 / (eta * eta)
    }
}
