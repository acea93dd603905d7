//! `decomp`'s parameters: the table (`param_specs`), the defaults and the integrator's
//! settings. What each parameter does is in the table; why each default is what it is, in
//! `docs/decisions/`.

use std::sync::Arc;

use super::{FarField, FarRays, NearCombine};
use crate::integrator::common::PhotonMapParams;
use crate::integrator::files::CacheFiles;
use crate::integrator::params::{ParamError, ParamSpec, ParamValue, Params, Range};
use crate::photon_map::PhotonMap;
use crate::scene::Scene;

/// The default threshold as a fraction of the scene's bounding-box diagonal.
pub const DEFAULT_THRESHOLD_FRACTION: f32 = 0.01;
/// Photons of the coarse solution by default: 0, the automatic count (`photon_map::auto_count`).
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
    /// Far-field samples carry translational gradients (`gradient`).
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
    /// `decomp`'s parameters: its own, then the coarse solution's photon map.
    pub fn param_specs() -> Vec<ParamSpec> {
        let d = Self::default();
        let mut specs = vec![
            ParamSpec::float(
                "threshold",
                d.threshold as f64,
                Range::below(0.0, f32::MAX as f64),
                "near/far distance x, world units; 0 = 1% of the scene's bounding-box diagonal (printed)",
            ),
            ParamSpec::integer(
                "rays",
                d.rays as i64,
                Range::closed(1.0, 1e6),
                "rays per far-field sample (samples serving many shading points get more: `ray_growth`)",
            ),
            ParamSpec::choice(
                "near_combine",
                "subtract",
                &["subtract", "scale"],
                "`subtract`: E_far + ΣF(B − πL_far(ω_t)) / max(1, ΣF); `scale`: ΣFB / max(1, ΣF) + max(0, 1 − ΣF)E_far",
            ),
            ParamSpec::choice(
                "far_rays",
                d.far_rays.name(),
                &FarRays::NAMES,
                "far-field rays' hits closer than x on surfaces the near field holds (default `discard` with `near_combine` = `scale`)",
            ),
            ParamSpec::boolean("normal_split", d.normal_split, "also split far-field sets whose normals spread beyond 60°"),
            ParamSpec::float(
                "falloff",
                d.falloff as f64,
                Range::closed(0.5, 100.0),
                "far-field influence radius / set radius (Pixie uses 3)",
            ),
            ParamSpec::float(
                "split_reach",
                d.split_reach as f64,
                Range::closed(1.0, 1000.0),
                "far-field sets larger than x split when a ray hits within this many set radii (1: the seed's rule)",
            ),
            ParamSpec::float(
                "ray_growth",
                d.ray_growth as f64,
                Range::closed(1.0, 1000.0),
                "the most rays a far-field sample gets, as a multiple of `rays` (`rays` × √(n / n̄))",
            ),
            ParamSpec::boolean(
                "far_gradients",
                d.far_gradients,
                "far-field samples carry translational gradients of their SH coefficients",
            ),
            ParamSpec::float(
                "split_gradient",
                d.split_gradient as f64,
                Range::closed(0.0, 1000.0),
                "with `far_gradients`, sets larger than x also split where their irradiance changes by more than this fraction; 0 = off",
            ),
            ParamSpec::integer(
                "points_per_pixel",
                d.points_per_pixel as i64,
                Range::closed(1.0, 64.0),
                "shading points gathered per pixel for the far field",
            ),
            ParamSpec::integer(
                "near_lookup",
                d.near_lookup as i64,
                Range::closed(1.0, 10_000.0),
                "photons per radiosity estimate of a near-field piece",
            ),
            ParamSpec::float(
                "near_reuse",
                d.near_reuse as f64,
                Range::closed(0.0, 1000.0),
                "pixel footprints within which a sample reuses its pixel's near sums; 0 = every sample sums",
            ),
            ParamSpec::integer(
                "max_photons",
                d.max_photons as i64,
                Range::closed(1.0, 1e9),
                "the most photons the automatic count shoots",
            ),
            ParamSpec::choice(
                "mode",
                "full",
                &["full", "near", "far"],
                "`near`: direct light and the near field only; `far`: direct light and the far field only",
            ),
        ];
        specs.extend(PhotonMapParams::param_specs(&d.photon_map));
        specs
    }

    pub fn from_params(params: &mut Params) -> Result<Self, ParamError> {
        params.set_integrator("decomp");
        let d = Self::default();
        let photon_map = PhotonMapParams::from_params_with(params, &d.photon_map)?;
        let specs = Self::param_specs();
        let [threshold, rays, near_combine, far_rays, normal_split, falloff, split_reach, ray_growth, far_gradients, split_gradient, points_per_pixel, near_lookup, near_reuse, max_photons, mode, ..] =
            specs.as_slice()
        else {
            unreachable!("decomp has fifteen parameters of its own")
        };
        let threshold = params.read_float(threshold)?;
        let rays = params.read_integer(rays)?;
        let near_combine = match params.read_choice(near_combine)? {
            "scale" => NearCombine::Scale,
            _ => NearCombine::Subtract,
        };
        // `scale` weighs the far field by the share the near pieces leave, which assumes it
        // holds about the mean radiance in their directions: `discard`'s fill.
        let far_rays_default = match near_combine {
            NearCombine::Scale => FarRays::Discard,
            NearCombine::Subtract => d.far_rays,
        };
        let far_rays = params.read_choice(
            &far_rays.clone().with_default(ParamValue::String(far_rays_default.name().into())),
        )?;
        let far_rays = FarRays::from_name(far_rays).unwrap_or(far_rays_default);
        let normal_split = params.read_boolean(normal_split)?;
        let falloff = params.read_float(falloff)?;
        let split_reach = params.read_float(split_reach)?;
        let ray_growth = params.read_float(ray_growth)?;
        let far_gradients = params.read_boolean(far_gradients)?;
        let split_gradient = params.read_float(split_gradient)?;
        if split_gradient > 0.0 && !far_gradients {
            return Err(params.out_of_range("split_gradient", "needs far_gradients = true"));
        }
        let points_per_pixel = params.read_integer(points_per_pixel)?;
        let near_lookup = params.read_integer(near_lookup)?;
        let near_reuse = params.read_float(near_reuse)?;
        let max_photons = params.read_integer(max_photons)?;
        let mode = match params.read_choice(mode)? {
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
