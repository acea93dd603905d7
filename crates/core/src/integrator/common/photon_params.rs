//! The global photon map's parameters, read by every method whose coarse solution is the
//! photon map (`photon`, `decomp`, `irrcache` with `gather = photon`).
//!
//! Parameters: [`PhotonMapParams::param_specs`], part of each method's table
//! (`parallax render --help-integrator photon`).

use crate::integrator::params::{ParamError, ParamSpec, Params, Range};
use crate::photon_map::{Kernel, PhotonSettings, MAX_LOOKUP};
use crate::scene::Scene;

/// The automatic maximum search radius is the scene's bounding radius over this.
pub const AUTO_RADIUS_DIVISOR: f32 = 40.0;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhotonMapParams {
    /// Photons emitted; 0 = automatic, for the methods that have an automatic count.
    pub photons: u64,
    pub lookup: usize,
    /// 0: automatic.
    pub radius: f32,
    /// Read radiance photons at diffuse hits.
    pub radiance_lookup: bool,
    /// Fraction of stored photons made radiance photons (when `radiance_lookup`).
    pub radiance_photons: f32,
    pub kernel: Kernel,
    /// Estimates over the surface part of their disc (`photon_map::coverage`).
    pub boundary_correction: bool,
}

impl Default for PhotonMapParams {
    fn default() -> Self {
        PhotonMapParams {
            photons: 200_000,
            lookup: 50,
            radius: 0.0,
            radiance_lookup: true,
            radiance_photons: 0.125,
            kernel: Kernel::Box,
            boundary_correction: false,
        }
    }
}

impl PhotonMapParams {
    /// The map's parameters with `defaults` (a method's own) as their defaults. `photons`
    /// may be 0 only where the default is 0 (the automatic count).
    pub fn param_specs(defaults: &PhotonMapParams) -> Vec<ParamSpec> {
        let d = defaults;
        let (fewest, photons_doc) = match d.photons {
            0 => (0.0, "photons of the global map; 0 = automatic (the method's own count)"),
            _ => (1.0, "photons emitted for the global map"),
        };
        vec![
            ParamSpec::integer("photons", d.photons as i64, Range::closed(fewest, 1e9), photons_doc),
            ParamSpec::integer(
                "lookup",
                d.lookup as i64,
                Range::closed(1.0, MAX_LOOKUP as f64),
                "k, photons per density estimate",
            ),
            ParamSpec::float(
                "radius",
                d.radius as f64,
                Range::below(0.0, f32::MAX as f64),
                "maximum search radius, world units; 0 = the scene's bounding radius / 40",
            ),
            ParamSpec::boolean(
                "radiance_lookup",
                d.radiance_lookup,
                "diffuse hits read the nearest precomputed radiance photon (Christensen 1999)",
            ),
            ParamSpec::float(
                "radiance_photons",
                d.radiance_photons as f64,
                Range::above(0.0, 1.0),
                "fraction of stored photons made radiance photons (with `radiance_lookup`)",
            ),
            ParamSpec::choice("kernel", "box", &["box", "epanechnikov"], "density-estimation kernel"),
            ParamSpec::boolean(
                "boundary_correction",
                d.boundary_correction,
                "estimates over the surface part of their disc (`photon_map::coverage`)",
            ),
        ]
    }

    /// Reads the map's parameters, with `defaults` for those not given.
    pub fn from_params_with(params: &mut Params, defaults: &PhotonMapParams) -> Result<Self, ParamError> {
        let specs = Self::param_specs(defaults);
        let [photons, lookup, radius, radiance_lookup, radiance_photons, kernel, boundary_correction] =
            specs.as_slice()
        else {
            unreachable!("the photon map has seven parameters")
        };
        Ok(PhotonMapParams {
            photons: params.read_integer(photons)? as u64,
            lookup: params.read_integer(lookup)? as usize,
            radius: params.read_float(radius)? as f32,
            radiance_lookup: params.read_boolean(radiance_lookup)?,
            radiance_photons: params.read_float(radiance_photons)? as f32,
            kernel: match params.read_choice(kernel)? {
                "epanechnikov" => Kernel::Epanechnikov,
                _ => Kernel::Box,
            },
            boundary_correction: params.read_boolean(boundary_correction)?,
        })
    }

    /// The photon map's build settings for `scene` (the automatic radius resolved).
    pub fn photon_settings(&self, scene: &Scene, seed: u64) -> PhotonSettings {
        let radius =
            if self.radius > 0.0 { self.radius } else { scene.lights.scene_radius() / AUTO_RADIUS_DIVISOR };
        let radiance_photons = if self.radiance_lookup { self.radiance_photons } else { 0.0 };
        PhotonSettings {
            photons: self.photons,
            lookup: self.lookup,
            radius,
            seed,
            radiance_photons,
            kernel: self.kernel,
            boundary_correction: self.boundary_correction,
        }
    }
}
