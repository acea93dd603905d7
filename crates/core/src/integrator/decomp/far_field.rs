//! The far field (`method.md` §2): a sparse cache of spherical-harmonic radiance samples
//! built from the shading points the image needs, and its interpolation.
//!
//! **Sets** ([`FarField::build`]): all shading points start as one set. For a set S with
//! centroid c, radius r = max |p − c| and mean normal n̄, `rays` rays are traced, each
//! from a member point (stratified over S, or round-robin when S has fewer points) in a
//! direction over that point's hemisphere (a Hammersley pattern rotated per set, warped to
//! the mixed-cosine density p(ω) = (1 + 2 cos θ)/4π, `sampling::warp`), the pattern's
//! points dealt to the members in a shuffled order ([`ray_pattern`]): dealt in pattern
//! order, each of 2^m members would see one azimuth wedge and neighbouring members one band
//! of elevations.
//! S is split, at the median of its widest coordinate among (x, y, z, x·n_x, x·n_y,
//! x·n_z) (position and normal in one metric, as Pixie's 2-means distance
//! |ΔP| + x(1 − n·n')), and both halves recurse when
//!
//! * r > x and some ray hits a surface within `split_reach` × r of the centroid (the
//!   seed's rule is `split_reach` = 1: inside the bounding sphere; larger values also
//!   split large sets that see their surroundings at a few set radii, whose far field
//!   still changes across them), or
//! * `normal_split` is on and some member normal is more than 60° from n̄ (Pixie's rule,
//!   here also for small sets, so a sample never mixes a floor and a wall).
//! * `split_gradient` > 0 (with `gradients`), r > x, and the irradiance for n̄ that the
//!   set's rays give changes across it by more than that fraction of itself:
//!   |∇E(n̄)| · r > `split_gradient` · E(n̄). The rays are projected for this test (the
//!   leaf would project them anyway), so it costs the radiance reads of the sets it
//!   splits.
//!
//! Otherwise S becomes one sample at c with normal n̄ and radius max(r, x/4) (the floor
//! keeps one-point sets usable). Its coefficients are the Monte Carlo projection of the
//! rays' radiances read from the coarse solution, L_lm = (1/N) Σ L_i Y_lm(ω_i) / p(ω_i).
//! The mixed density, half uniform and half cosine-weighted, keeps every coefficient's
//! weight within 2/3–2 of the uniform one's while the irradiance the samples serve is
//! estimated with less noise (under uniform radiance a relative standard deviation per ray
//! of 0.31 instead of 0.58).
//!
//! **Rays per sample** ([`sample_rays`]): once every set is split or a sample, a sample
//! whose set holds n points, when sets hold n̄ on average, gets `rays` × √(n / n̄) rays,
//! rounded to a power-of-two multiple, between `rays` and `ray_growth` × `rays`. A
//! sample's noise is a blotch over the points it serves, so its share of the image error
//! is n·σ²/N; for a fixed total of rays that is least with N ∝ √n. A sample owed more than
//! the `rays` its split test traced is built again from one pattern of that many: two
//! rotated Hammersley patterns are not stratified as one.
//!
//! A hit closer than x on a surface the near field holds
//! (a scattering side of a non-delta material other than a near-mirror; a mirror, glass,
//! a near-mirror or the black back of a one-sided surface is seen as it is, since no near
//! sum adds it back) is, per `far_rays`:
//!
//! * `shared` (the default): discarded as by `discard` if it lies within x − r of the
//!   centroid, so within x of every member (a conservative test), otherwise kept as by
//!   `keep` (the fill is then the mean of every kept ray, near ones included). Every member
//!   then has such a surface in its own near sum, which replaces the fill; a smooth fill
//!   leaks less through the order-2 projection into the directions the near sum does not
//!   replace than the surface's own contrast would (a table's dark underside over a bright
//!   floor). A surface near some members only is far for others, which need its true
//!   radiance. The points a sample serves reach beyond its set (to `falloff` × its radius),
//!   and for them a discarded surface may still be far: a one-point set discards what
//!   `discard` does.
//! * `keep`: kept at its coarse radiance, like any other hit. At P the near sum replaces
//!   what the far field holds in the directions of P's own near pieces (E_far +
//!   Σ F (B − π L_far(ω_t))), whatever it holds there.
//! * `discard`, the seed's rule: dropped, its direction counting with the mean radiance of
//!   the kept rays (a neutral extrapolation of the far field behind near geometry, which
//!   the near field then subtracts). The points a sample serves do not share one near
//!   region, though: a surface within x of some members can be beyond x of the point being
//!   shaded, which no near sum corrects there and which gets the fill. Images brighten as
//!   x grows.
//! * `skip`: traced again from t = x on (the literal definition of L_far, the radiance of
//!   the first surface beyond x; in a closed room that is often the back of a wall).
//!
//! A kept near hit adds no gradient term: the 1/t falloff of a surface that close, carried
//! linearly over the sample's reach, overshoots where the near sum does not subtract it.
//! `near_combine = scale` assumes the far field holds about the mean radiance in the near
//! directions, which is `discard`'s fill; with `keep` or `shared` it keeps part of the near
//! surfaces' own radiance, so `decomp` then defaults to `discard`. The measurements behind
//! these choices are in `docs/decisions/` (`far-rays.md`, `far-ray-directions.md`,
//! `ray-growth.md`, `far-gradients.md`).
//!
//! A ray that escapes brings 0: the environment is direct light. Each set's random numbers
//! are keyed by its range in the (deterministically reordered) point array and the seed,
//! and halves are built with `rayon::join` and concatenated left before right: the cache
//! does not depend on the thread count.
//!
//! **Interpolation** ([`FarField::lookup`]): the samples whose influence sphere (radius
//! R = `falloff` × radius) contains P blend with Pixie's weight
//! w = exp(−3 d² / (R · max(n·n_s, 0.01))²), each carried to P by its translational
//! gradient when `gradients` is on (L_lm + ∇L_lm · δ, [`super::gradient`]: the kept far
//! hits' patch-model terms, summed and scaled like the coefficients), with δ = P − s
//! shortened to at most [`EXTRAPOLATION_REACH`] set radii; when none
//! does (Σw below 1e-6) the nearest sample facing the same way (or else the nearest)
//! serves alone, without its gradient (it may be far away). Samples are indexed in
//! kd-trees by radius class (influence radii within a factor 2), each queried with its own
//! largest radius, so one huge sample does not slow every lookup.

use std::f32::consts::PI;
use std::time::Instant;

use glam::{Vec2, Vec3};
use rayon::prelude::*;

use super::gradient::ShGradient;
use super::sh::Sh9;
use crate::geometry::ray::offset_origin;
use crate::geometry::{Hit, Ray};
use crate::integrator::common::{CoarseRadiance, OrientedPoint};
use crate::math::{luminance, Frame};
use crate::photon_map::kdtree::KdTree;
use crate::render::RayCounters;
use crate::sampling::warp::{
    mixed_cosine_hemisphere_pdf, square_to_mixed_cosine_hemisphere, UNIFORM_HEMISPHERE_PDF,
};
use crate::sampling::Sampler;
use crate::scene::Scene;
use crate::Color;

/// Domain tag of the far-field sets' random streams.
pub const FAR_DOMAIN: u64 = 0x4641_5246; // "FARF"
/// Domain tag of the rays of a sample owed more than `rays`.
pub const FAR_GROWTH_DOMAIN: u64 = 0x4641_5247; // "FARG"
/// cos 60°: the normal spread beyond which `normal_split` splits a set.
pub const NORMAL_SPREAD_COS: f32 = 0.5;
/// A sample's radius is at least this fraction of the threshold.
pub const MIN_RADIUS_FRACTION: f32 = 0.25;
/// Sets at least this large are built on two threads.
const PARALLEL_SET: usize = 2048;
/// How far a sample's gradient carries it, in set radii: a point farther from the sample
/// gets the value at this distance along the way to it. The gradient is a tangent; the
/// irradiance between surfaces is concave, so the tangent overshoots more the farther it
/// reaches; unclamped it would reach the whole influence radius (`falloff` radii). The
/// clamp at one radius lowers the error against no clamp, and smaller reaches do not lower
/// it further at the default threshold (measured: `docs/decisions/far-gradients.md`).
pub const EXTRAPOLATION_REACH: f32 = 1.0;

/// One far-field cache sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FarSample {
    pub p: Vec3,
    pub n: Vec3,
    /// The set's radius (at least x/4).
    pub radius: f32,
    /// Radiance of the far field, world axes.
    pub sh: Sh9,
    /// Its translational gradient (zero unless `gradients` built it).
    pub gradient: ShGradient,
}

/// How far-field rays treat hits closer than the threshold.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FarRays {
    Discard,
    Skip,
    Keep,
    Shared,
}

impl FarRays {
    /// The parameter's values, in the enum's order.
    pub const NAMES: [&'static str; 4] = ["discard", "skip", "keep", "shared"];

    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }

    pub fn from_name(name: &str) -> Option<FarRays> {
        [FarRays::Discard, FarRays::Skip, FarRays::Keep, FarRays::Shared]
            .into_iter()
            .find(|v| v.name() == name)
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct FarSettings {
    pub threshold: f32,
    pub rays: u32,
    pub far_rays: FarRays,
    pub normal_split: bool,
    /// Influence radius / set radius.
    pub falloff: f32,
    /// A set larger than x splits when a ray hits within this many set radii of its
    /// centroid (the seed's rule is 1: inside the bounding sphere).
    pub split_reach: f32,
    /// The most rays a sample gets, as a multiple of `rays` (1: every sample gets `rays`).
    pub ray_growth: f32,
    /// Estimate each sample's translational gradient and interpolate with it
    /// ([`super::gradient`]).
    pub gradients: bool,
    /// A set larger than x that its rays' split test would keep also splits when the
    /// irradiance its rays give changes across it, by their gradient, by more than this
    /// fraction: |∇E(n̄)| · r > `split_gradient` · E(n̄) (0: off).
    pub split_gradient: f32,
    pub seed: u64,
}

/// What building the cache did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FarStats {
    pub points: u64,
    /// Sets examined (split or not).
    pub sets: u64,
    pub samples: u64,
    /// Rays traced by sets that then split (the split test's cost, including, for a set
    /// `split_gradient` splits, the radiance reads of its projection).
    pub probe_rays: u64,
    /// Rays that went into samples (including re-traced `skip` rays).
    pub sample_rays: u64,
    /// Rays that hit, closer than x, a surface the near field holds: dropped (`discard`,
    /// and `shared` where the whole set is near), re-traced (`skip`) or kept (`keep`, and
    /// `shared` otherwise). A grown sample's first `rays` count twice (its split test's and
    /// its own).
    pub near_hits: u64,
    /// Samples built from more than `rays` rays (see [`sample_rays`]); their split
    /// test's rays count in `sample_rays` too.
    pub grown_samples: u64,
    pub seconds: f64,
}

impl FarStats {
    fn merge(&mut self, o: &FarStats) {
        self.sets += o.sets;
        self.samples += o.samples;
        self.probe_rays += o.probe_rays;
        self.sample_rays += o.sample_rays;
        self.near_hits += o.near_hits;
        self.grown_samples += o.grown_samples;
    }
}

/// Samples of one radius class in their own kd-tree.
#[derive(Clone, Debug, Default)]
struct RadiusClass {
    samples: Vec<FarSample>,
    tree: KdTree,
    /// Largest influence radius in the class.
    reach: f32,
}

/// The far-field cache.
#[derive(Clone, Debug, Default)]
pub struct FarField {
    samples: Vec<FarSample>,
    /// The samples in `all`'s tree order.
    all_samples: Vec<FarSample>,
    all: KdTree,
    classes: Vec<RadiusClass>,
    /// What built it (the threshold and falloff also govern its use).
    settings: Option<FarSettings>,
}

struct Builder<'a> {
    scene: &'a Scene,
    settings: &'a FarSettings,
    coarse: &'a dyn CoarseRadiance,
    /// Per material: whether the near field holds it ([`super::near_field::holds`]), and
    /// whether the gradients' patch model does (held and not masked); decided once, not at
    /// every ray's hit.
    materials: Vec<MaterialRole>,
}

#[derive(Clone, Copy)]
struct MaterialRole {
    near_field_holds: bool,
    patch_model_holds: bool,
}

impl FarField {
    /// Builds the cache over `points` (reordered in place).
    pub fn build(
        scene: &Scene,
        points: &mut [OrientedPoint],
        settings: &FarSettings,
        coarse: &dyn CoarseRadiance,
    ) -> (FarField, FarStats) {
        let start = Instant::now();
        let materials = scene
            .materials
            .iter()
            .map(|m| {
                let held = super::near_field::holds(&m.at(Vec2::ZERO).bsdf);
                MaterialRole { near_field_holds: held, patch_model_holds: held && m.opacity.is_none() }
            })
            .collect();
        let builder = Builder { scene, settings, coarse, materials };
        let (leaves, mut stats) =
            if points.is_empty() { (Vec::new(), FarStats::default()) } else { builder.set(points, 0) };
        let mean_len = points.len() as f32 / leaves.len().max(1) as f32;
        let finished: Vec<(FarSample, FarStats)> =
            leaves.into_par_iter().map(|leaf| builder.finish(points, leaf, mean_len)).collect();
        let mut samples = Vec::with_capacity(finished.len());
        for (sample, sample_stats) in finished {
            samples.push(sample);
            stats.merge(&sample_stats);
        }
        stats.points = points.len() as u64;
        let field = FarField::from_samples(samples, settings.clone());
        stats.seconds = start.elapsed().as_secs_f64();
        (field, stats)
    }

    /// A cache over given samples (in the order `build` made them), indexed; the same
    /// samples give the same cache.
    pub fn from_samples(mut samples: Vec<FarSample>, settings: FarSettings) -> FarField {
        let falloff = settings.falloff;
        let mut by_class: Vec<(i32, Vec<FarSample>)> = Vec::new();
        for s in &samples {
            let class = (s.radius * falloff).max(1e-30).log2().floor() as i32;
            match by_class.iter_mut().find(|(c, _)| *c == class) {
                Some((_, v)) => v.push(*s),
                None => by_class.push((class, vec![*s])),
            }
        }
        by_class.sort_by_key(|(c, _)| *c);
        let classes = by_class
            .into_iter()
            .map(|(_, mut samples)| {
                let reach = samples.iter().map(|s| s.radius * falloff).fold(0.0f32, f32::max);
                let tree = KdTree::build(&mut samples, |s| s.p);
                RadiusClass { samples, tree, reach }
            })
            .collect();
        let ordered = samples.clone();
        let all = KdTree::build(&mut samples, |s| s.p);
        FarField { samples: ordered, all_samples: samples, all, classes, settings: Some(settings) }
    }

    /// The samples in the order they were made.
    pub fn samples(&self) -> &[FarSample] {
        &self.samples
    }

    /// The settings that built the cache (`None` for the empty default).
    pub fn settings(&self) -> Option<&FarSettings> {
        self.settings.as_ref()
    }

    pub fn len(&self) -> usize {
        self.samples.len()
    }

    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// The interpolated far-field radiance at `p` with unit normal `n`; zero without
    /// samples.
    pub fn lookup(&self, p: Vec3, n: Vec3) -> Sh9 {
        let Some(settings) = self.settings.as_ref() else {
            return Sh9::ZERO;
        };
        let falloff = settings.falloff;
        let gradients = settings.gradients;
        let mut acc = Sh9::ZERO;
        let mut total = 0.0f32;
        for class in &self.classes {
            class.tree.for_each_within(p, class.reach * class.reach, |i, d2| {
                let s = &class.samples[i];
                let r = s.radius * falloff;
                if d2 > r * r {
                    return;
                }
                let t = r * n.dot(s.n).max(0.01);
                let w = (-3.0 * d2 / (t * t)).exp();
                if w > 0.0 {
                    if gradients {
                        let d = (p - s.p).clamp_length_max(s.radius * EXTRAPOLATION_REACH);
                        s.gradient.add_extrapolated(&mut acc, &s.sh, d, w);
                    } else {
                        acc.add_scaled(&s.sh, w);
                    }
                    total += w;
                }
            });
        }
        if total > 1e-6 {
            return acc.scaled(1.0 / total);
        }
        let nearest = self
            .all
            .nearest_one(p, f32::INFINITY, |i| self.all_samples[i].n.dot(n) > 0.0)
            .or_else(|| self.all.nearest_one(p, f32::INFINITY, |_| true));
        nearest.map_or(Sh9::ZERO, |nb| self.all_samples[nb.index as usize].sh)
    }
}

/// Radical inverse in base 2 of `i` (the Hammersley second coordinate).
fn radical_inverse_2(i: u32) -> f32 {
    (i.reverse_bits() as f64 / 4_294_967_296.0) as f32
}

/// The member and the unit-square point of each of a set's `n_rays` rays, in tracing
/// order: members stratified over the set's `len` points (jittered; round robin when it has
/// fewer), points a Hammersley pattern ((k + ½)/n, radical inverse of k) rotated by the
/// sampler, dealt to the rays in a shuffled order. In pattern order, round robin over 2^m
/// members would give each an azimuth wedge of 2π/2^m (the radical inverse's top bits are
/// the index's low ones), and consecutive members (neighbours in the point array) a band
/// of elevations: a set on a room's ceiling would see the walls from one part of it and
/// the floor from another.
fn ray_pattern(len: usize, n_rays: usize, sampler: &mut Sampler) -> Vec<(usize, Vec2)> {
    let rotation = sampler.next_2d();
    let jitter = sampler.next_1d();
    let mut order: Vec<u32> = (0..n_rays as u32).collect();
    for i in (1..order.len()).rev() {
        let k = ((sampler.next_1d() * (i + 1) as f32) as usize).min(i);
        order.swap(i, k);
    }
    order
        .iter()
        .enumerate()
        .map(|(j, &k)| {
            let member = if len >= n_rays {
                (((j as f32 + jitter) * len as f32 / n_rays as f32) as usize).min(len - 1)
            } else {
                j % len
            };
            let u = Vec2::new(
                ((k as f32 + 0.5) / n_rays as f32 + rotation.x).fract(),
                (radical_inverse_2(k) + rotation.y).fract(),
            );
            (member, u)
        })
        .collect()
}

/// A set's bounding sphere: its centroid and the largest distance of a member from it.
#[derive(Clone, Copy)]
struct SetSphere {
    centre: Vec3,
    radius: f32,
}

impl SetSphere {
    /// Whether `p` lies within `x` of every point of the sphere, so of every member.
    fn within_x_of_all(&self, p: Vec3, x: f32) -> bool {
        let reach = x - self.radius;
        reach > 0.0 && (p - self.centre).length_squared() < reach * reach
    }
}

/// A set that became a sample, with its split test's rays projected.
struct Leaf {
    /// Its range in the (reordered) point array.
    offset: usize,
    len: usize,
    centroid: Vec3,
    normal: Vec3,
    radius: f32,
    projection: Projection,
}

impl Leaf {
    fn sphere(&self) -> SetSphere {
        SetSphere { centre: self.centroid, radius: self.radius }
    }
}

/// One traced far-field ray: its hit and its weight, (1/2π) / pdf.
#[derive(Clone, Copy)]
struct TracedRay {
    ray: Ray,
    hit: Option<Hit>,
    weight: f32,
}

/// The running Monte Carlo projection of one sample's rays.
#[derive(Clone, Default)]
struct Projection {
    /// Σ w_i L_i Y_lm(ω_i) over the kept rays, w_i = (1/2π) / pdf(ω_i).
    sh: Sh9,
    kept: u32,
    /// Σ w_i L_i and Σ w_i over the kept rays (their weighted mean fills discarded ones).
    kept_sum: Color,
    kept_weight: f32,
    /// Directions and weights of the discarded near hits (`discard`, `shared`).
    discarded: Vec<(Vec3, f32)>,
    /// Σ of the kept hits' patch-model gradient terms (when `gradients` is on).
    gradient: ShGradient,
}

impl Projection {
    /// L_lm = (2π/N) Σ w_i L_i Y_lm(ω_i) over all N directions, a discarded one counting
    /// as the (weighted) mean of the kept ones: a neutral guess for the far radiance behind
    /// near geometry. Leaving it out would tilt the order-2 fit away from the near geometry,
    /// and the near field would then subtract too little there (measured in a furnace:
    /// `docs/decisions/far-rays.md`).
    /// The gradient is scaled alike; a discarded direction adds none to it.
    fn finish(mut self) -> (Sh9, ShGradient) {
        if self.kept == 0 || self.kept_weight <= 0.0 {
            return (Sh9::ZERO, ShGradient::ZERO);
        }
        let fill = self.kept_sum / self.kept_weight;
        for (d, w) in &self.discarded {
            self.sh.add_sample(*d, fill, *w);
        }
        let scale = 2.0 * PI / (self.kept as usize + self.discarded.len()) as f32;
        (self.sh.scaled(scale), self.gradient.scaled(scale))
    }
}

/// The number of rays of a sample whose set holds `len` points when sets hold `mean_len`
/// on average: `rays` × √(len / mean_len) rounded to `rays` × a power of two (a Hammersley
/// pattern of 2^k points is stratified in both coordinates; one of 1.2 × 2^k is not, and
/// can be worse than 2^k), between `rays` and `rays` × `ray_growth` (rounded down to a
/// power of two).
pub fn sample_rays(rays: u32, ray_growth: f32, len: usize, mean_len: f32) -> u32 {
    let most = ray_growth.max(1.0).log2().floor();
    let doublings = (0.5 * (len as f32 / mean_len).log2()).round().clamp(0.0, most) as u32;
    rays << doublings
}

impl Builder<'_> {
    /// Traces `n_rays` rays from `points` ([`ray_pattern`]: which member, and which point
    /// of a rotated Hammersley pattern warped to the mixed-cosine density over its
    /// hemisphere, module docs).
    /// `visit` sees each ray, its hit and its weight (1/2π over its pdf) and returns
    /// whether to go on.
    fn trace_rays(
        &self,
        points: &[OrientedPoint],
        n_rays: usize,
        sampler: &mut Sampler,
        counters: &mut RayCounters,
        mut visit: impl FnMut(TracedRay) -> bool,
    ) {
        for (member, u) in ray_pattern(points.len(), n_rays, sampler) {
            let q = &points[member];
            let local = square_to_mixed_cosine_hemisphere(u);
            let weight = UNIFORM_HEMISPHERE_PDF / mixed_cosine_hemisphere_pdf(local.z).max(1e-6);
            let d = Frame::from_normal(q.ng).to_world(local);
            let ray = Ray::new(offset_origin(q.p, q.ng, d), d);
            let hit = self.scene.intersect(&ray);
            counters.rays += 1;
            if !visit(TracedRay { ray, hit, weight }) {
                break;
            }
        }
    }

    /// Adds one ray's radiance, read from the coarse solution at its hit, to `projection`.
    fn project(
        &self,
        projection: &mut Projection,
        traced: TracedRay,
        set: SetSphere,
        sampler: &mut Sampler,
        counters: &mut RayCounters,
        stats: &mut FarStats,
    ) {
        let TracedRay { ray, hit, weight } = traced;
        let x = self.settings.threshold;
        let Some(h) = hit else {
            projection.kept += 1;
            projection.kept_weight += weight;
            return;
        };
        // Only what the near field adds back can be left out of the far field: a
        // pure-delta surface or the black back of a one-sided one is seen as it is.
        // A kept near hit's parallax is the near sums' to handle, at the points it is near
        // for; its patch-model term would carry that surface's steep 1/t falloff linearly
        // over the sample's reach (module docs).
        let (ray, hit, kept_near) = if h.t < x && self.near_field_holds(&ray, &h) {
            stats.near_hits += 1;
            match self.settings.far_rays {
                FarRays::Discard => {
                    projection.discarded.push((ray.d, weight));
                    return;
                }
                FarRays::Shared if set.within_x_of_all(ray.at(h.t), x) => {
                    projection.discarded.push((ray.d, weight));
                    return;
                }
                FarRays::Skip => {
                    let far = Ray { t_min: x, ..ray };
                    counters.rays += 1;
                    match self.scene.intersect(&far) {
                        Some(h2) => (far, h2, false),
                        None => {
                            projection.kept += 1;
                            projection.kept_weight += weight;
                            return;
                        }
                    }
                }
                FarRays::Keep | FarRays::Shared => (ray, h, true),
            }
        } else {
            (ray, h, false)
        };
        projection.kept += 1;
        projection.kept_weight += weight;
        let l = self.coarse.incident(self.scene, &ray, hit, sampler, counters);
        if l.is_finite() {
            projection.sh.add_sample(ray.d, l, weight);
            projection.kept_sum += l * weight;
            if self.settings.gradients && !kept_near && self.patch_model_holds(&hit) {
                // t ≥ x bounds the 1/t of a kept hit the near field does not hold (a black
                // back face, say), whose patch is as close as it is.
                let normal = self.scene.geometry.face_normal(hit.prim);
                projection.gradient.add_ray(ray.d, hit.t.max(x), normal, l, weight);
            }
        }
    }

    /// Splits the set `points` (at `offset` in the whole array) and returns its leaves,
    /// each with its first `rays` rays projected.
    fn set(&self, points: &mut [OrientedPoint], offset: usize) -> (Vec<Leaf>, FarStats) {
        let x = self.settings.threshold;
        let len = points.len();
        let inv = 1.0 / len as f32;
        let c = points.iter().map(|q| q.p).sum::<Vec3>() * inv;
        let n_sum: Vec3 = points.iter().map(|q| q.n).sum();
        let n_mean = n_sum.try_normalize().unwrap_or(points[0].n);
        let r = points.iter().map(|q| (q.p - c).length()).fold(0.0f32, f32::max);
        let spread = points.iter().map(|q| q.n.dot(n_mean)).fold(1.0f32, f32::min);
        let sphere = SetSphere { centre: c, radius: r };
        let mut stats = FarStats { sets: 1, ..Default::default() };

        let mut split = len > 1 && self.settings.normal_split && spread < NORMAL_SPREAD_COS;
        let mut rays: Vec<TracedRay> = Vec::new();
        let mut sampler =
            Sampler::for_domain(FAR_DOMAIN, ((offset as u64) << 32) | len as u64, self.settings.seed);
        let mut counters = RayCounters::default();
        if !split {
            let test_inside = len > 1 && r > x;
            let reach = r * self.settings.split_reach;
            self.trace_rays(points, self.settings.rays as usize, &mut sampler, &mut counters, |traced| {
                let TracedRay { ray, hit, .. } = traced;
                if test_inside && hit.is_some_and(|h| (ray.at(h.t) - c).length_squared() < reach * reach) {
                    split = true;
                    return false;
                }
                rays.push(traced);
                true
            });
        }
        if split && len > 1 {
            stats.probe_rays += counters.rays;
            return self.split_set(points, offset, x, stats);
        }

        let mut projection = Projection::default();
        for traced in rays {
            self.project(&mut projection, traced, sphere, &mut sampler, &mut counters, &mut stats);
        }
        if len > 1 && r > x && self.changes_across(&projection, n_mean, r) {
            stats.probe_rays += counters.rays;
            return self.split_set(points, offset, x, stats);
        }
        stats.sample_rays += counters.rays;
        let leaf = Leaf { offset, len, centroid: c, normal: n_mean, radius: r, projection };
        (vec![leaf], stats)
    }

    /// Splits `points` at the median of its widest coordinate and recurses into both halves.
    fn split_set(
        &self,
        points: &mut [OrientedPoint],
        offset: usize,
        x: f32,
        mut stats: FarStats,
    ) -> (Vec<Leaf>, FarStats) {
        let len = points.len();
        let axis = widest_axis(points, x);
        let mid = len / 2;
        points.select_nth_unstable_by(mid, |a, b| coordinate(a, axis, x).total_cmp(&coordinate(b, axis, x)));
        let (left, right) = points.split_at_mut(mid);
        let ((mut leaves, left_stats), (right_leaves, right_stats)) = if len >= PARALLEL_SET {
            rayon::join(|| self.set(left, offset), || self.set(right, offset + mid))
        } else {
            (self.set(left, offset), self.set(right, offset + mid))
        };
        leaves.extend(right_leaves);
        stats.merge(&left_stats);
        stats.merge(&right_stats);
        (leaves, stats)
    }

    /// Whether the irradiance `projection` gives for the normal `n` changes by more than
    /// `split_gradient` of itself across the radius `r`, by its gradient.
    fn changes_across(&self, projection: &Projection, n: Vec3, r: f32) -> bool {
        let threshold = self.settings.split_gradient;
        if !(threshold > 0.0 && self.settings.gradients) {
            return false;
        }
        let (sh, gradient) = projection.clone().finish();
        let e = luminance(sh.irradiance(n));
        let g = gradient.irradiance_gradient(n).map(luminance);
        Vec3::from(g).length() * r > threshold * e.max(1e-12)
    }

    /// Makes `leaf` a sample; one that is owed more rays than its split test traced (see
    /// [`sample_rays`]) is built again from one pattern of that many.
    fn finish(&self, points: &[OrientedPoint], leaf: Leaf, mean_len: f32) -> (FarSample, FarStats) {
        let x = self.settings.threshold;
        let mut stats = FarStats { samples: 1, ..Default::default() };
        let rays = self.settings.rays;
        let total = sample_rays(rays, self.settings.ray_growth, leaf.len, mean_len);
        let sphere = leaf.sphere();
        let mut projection = leaf.projection;
        if total > rays {
            stats.grown_samples = 1;
            let key = ((leaf.offset as u64) << 32) | leaf.len as u64;
            let mut sampler = Sampler::for_domain(FAR_GROWTH_DOMAIN, key, self.settings.seed);
            let mut counters = RayCounters::default();
            let members = &points[leaf.offset..leaf.offset + leaf.len];
            let mut batch = Vec::with_capacity(total as usize);
            self.trace_rays(members, total as usize, &mut sampler, &mut counters, |traced| {
                batch.push(traced);
                true
            });
            projection = Projection::default();
            for traced in batch {
                self.project(&mut projection, traced, sphere, &mut sampler, &mut counters, &mut stats);
            }
            stats.sample_rays += counters.rays;
        }
        let (sh, gradient) = projection.finish();
        let sample = FarSample {
            p: leaf.centroid,
            n: leaf.normal,
            radius: leaf.radius.max(x * MIN_RADIUS_FRACTION),
            sh,
            gradient,
        };
        (sample, stats)
    }
}

impl Builder<'_> {
    /// Whether the radiance read at `hit` is that surface's own, as the patch model of the
    /// gradients assumes: not a delta surface, a near-mirror or a masked one, through which
    /// the coarse solution reads what lies beyond.
    fn patch_model_holds(&self, hit: &Hit) -> bool {
        self.role(hit.prim).patch_model_holds
    }

    fn role(&self, prim: u32) -> MaterialRole {
        self.materials[self.scene.triangle_material[prim as usize] as usize]
    }

    /// Whether the near field represents the surface `ray` meets at `hit`: the side hit
    /// scatters (front, or either side of a two-sided material) and the near field holds
    /// the material ([`super::near_field::holds`]).
    fn near_field_holds(&self, ray: &Ray, hit: &Hit) -> bool {
        let front = ray.d.dot(self.scene.geometry.face_normal(hit.prim)) < 0.0;
        (front || self.scene.material(hit.prim).two_sided) && self.role(hit.prim).near_field_holds
    }
}

/// Coordinate `axis` of a point in the split metric: position, then normal × x.
#[inline]
fn coordinate(q: &OrientedPoint, axis: usize, x: f32) -> f32 {
    if axis < 3 {
        q.p[axis]
    } else {
        q.n[axis - 3] * x
    }
}

fn widest_axis(points: &[OrientedPoint], x: f32) -> usize {
    let mut lo = [f32::INFINITY; 6];
    let mut hi = [f32::NEG_INFINITY; 6];
    for q in points {
        for a in 0..6 {
            let v = coordinate(q, a, x);
            lo[a] = lo[a].min(v);
            hi[a] = hi[a].max(v);
        }
    }
    (0..6).max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b]))).unwrap_or(0)
}

#[cfg(test)]
impl FarSettings {
    /// Settings for unit tests: threshold 0.1, 16 rays, `shared`, falloff 2.5, no gradients.
    pub(crate) fn for_tests() -> FarSettings {
        FarSettings {
            threshold: 0.1,
            rays: 16,
            far_rays: FarRays::Shared,
            normal_split: true,
            falloff: 2.5,
            split_reach: 4.0,
            ray_growth: 8.0,
            gradients: false,
            split_gradient: 0.0,
            seed: 1,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_gradient_carries_its_sample_at_most_one_set_radius() {
        let settings = FarSettings { gradients: true, ..FarSettings::for_tests() };
        // Constant radiance 1 that grows by 0.1 per unit along x.
        let mut sh = Sh9::ZERO;
        sh.c[0] = Color::ONE;
        let mut gradient = ShGradient::ZERO;
        gradient.axes[0].c[0] = Color::splat(0.1);
        let sample = FarSample { p: Vec3::ZERO, n: Vec3::Y, radius: 1.0, sh, gradient };
        let far = FarField::from_samples(vec![sample], settings);
        let dc = |x: f32| far.lookup(Vec3::new(x, 0.0, 0.0), Vec3::Y).c[0].x;
        // Within the set's radius the tangent holds; beyond it, its value at the radius.
        assert!((dc(0.5) - 1.05).abs() < 1e-6, "{}", dc(0.5));
        assert!((dc(-1.0) - 0.9).abs() < 1e-6, "{}", dc(-1.0));
        assert!((dc(2.0) - 1.1).abs() < 1e-6, "{}", dc(2.0));
        assert!((dc(-2.4) - 0.9).abs() < 1e-6, "{}", dc(-2.4));
    }

    #[test]
    fn far_rays_names_round_trip() {
        for rule in [FarRays::Discard, FarRays::Skip, FarRays::Keep, FarRays::Shared] {
            assert_eq!(FarRays::from_name(rule.name()), Some(rule));
        }
        assert_eq!(FarRays::from_name("sometimes"), None);
    }

    fn pattern(len: usize, n_rays: usize, seed: u64) -> Vec<(usize, Vec2)> {
        ray_pattern(len, n_rays, &mut Sampler::for_domain(FAR_DOMAIN, 7, seed))
    }

    /// |mean of exp(2πi t)| over `t`: rotation-invariant, about 1/√n for spread values.
    fn circular_spread(t: impl Iterator<Item = f32>) -> f32 {
        let (sum, n) = t.fold((Vec2::ZERO, 0), |(s, n), t| (s + Vec2::from_angle(2.0 * PI * t), n + 1));
        (sum / n as f32).length()
    }

    #[test]
    fn the_pattern_stays_stratified_whoever_shoots_it() {
        // 128 = 2^7 points: both coordinates, rotated, are spaced 1/128 apart.
        for seed in 0..4 {
            let rays = pattern(4, 128, seed);
            for coordinate in [|u: Vec2| u.x, |u: Vec2| u.y] {
                let mut t: Vec<f32> = rays.iter().map(|(_, u)| coordinate(*u)).collect();
                t.sort_by(f32::total_cmp);
                for pair in t.windows(2) {
                    assert!((pair[1] - pair[0] - 1.0 / 128.0).abs() < 1e-4, "seed {seed}: {pair:?}");
                }
            }
        }
    }

    #[test]
    fn each_member_sees_every_azimuth_and_elevation() {
        // Four members, 32 rays each: the mean of a member's azimuth unit vectors is about
        // 1/√32 = 0.18 long for spread directions, 0.90 for a quarter-circle wedge.
        for seed in 0..4 {
            let rays = pattern(4, 128, seed);
            for m in 0..4 {
                let mean: Vec2 = rays
                    .iter()
                    .filter(|(member, _)| *member == m)
                    .map(|(_, u)| Vec2::from_angle(2.0 * PI * u.y))
                    .sum::<Vec2>()
                    / 32.0;
                assert!(mean.length() < 0.5, "seed {seed}, member {m}: azimuths bunched ({})", mean.length());
            }
        }
        // 1000 members, 128 rays: each half of the array shoots elevations spread over the
        // whole (rotated) range; a band of half the range would give a spread of 2/π = 0.64.
        for seed in 0..4 {
            let rays = pattern(1000, 128, seed);
            for first in [true, false] {
                let spread =
                    circular_spread(rays.iter().filter(|(m, _)| (*m < 500) == first).map(|(_, u)| u.x));
                assert!(spread < 0.35, "seed {seed}, first half {first}: elevations bunched ({spread})");
            }
        }
    }
}
