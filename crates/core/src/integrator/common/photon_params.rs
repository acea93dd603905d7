//! The global photon map's parameters, read by every method whose coarse solution is the
//! photon map (`photon`, `decomp`, `irrcache` with `gather = photon`).
//!
//! | parameter | default | meaning |
//! |---|---|---|
//! | `photons` | 200000 | photons emitted for the global map (`decomp`: 0, the automatic count) |
//! | `lookup` | 50 | k, photons per density estimate |
//! | `radius` | 0 | maximum search radius, world units; 0 = the scene's bounding radius / `AUTO_RADIUS_DIVISOR` |
//! | `radiance_lookup` | true | diffuse hits read the nearest precomputed radiance photon |
//! | `radiance_photons` | 0.125 | fraction of stored photons made radiance photons (`decomp`: 1/32) |
//! | `kernel` | `box` | density-estimation kernel: `box` or `epanechnikov` |
//! | `boundary_correction` | false | estimates over the surface part of their disc (`photon_map::coverage`; `decomp`: true) |

use crate::integrator::params::{ParamError, Params};
use crate::photon_map::{Kernel, PhotonSettings};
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
    /// Reads the map's parameters, with `defaults` for those not given; `photons` may be 0
    /// only where the default is 0 (the automatic count).
    pub fn from_params_with(params: &mut Params, defaults: &PhotonMapParams) -> Result<Self, ParamError> {
        let d = defaults;
        let photons = params.integer("photons", d.photons as i64)?;
        let (fewest, why) = match d.photons {
            0 => (0, "must be between 0 (automatic) and 10^9"),
            _ => (1, "must be between 1 and 10^9"),
        };
        if !(fewest..=1_000_000_000).contains(&photons) {
            return Err(params.out_of_range("photons", why));
        }
        let lookup = params.integer("lookup", d.lookup as i64)?;
        if !(1..=10_000).contains(&lookup) {
            return Err(params.out_of_range("lookup", "must be between 1 and 10000"));
        }
        let radius = params.float("radius", d.radius as f64)?;
        if !(radius >= 0.0 && radius < f32::MAX as f64) {
            return Err(params.out_of_range("radius", "must be non-negative (0 = automatic)"));
        }
        let radiance_lookup = params.boolean("radiance_lookup", d.radiance_lookup)?;
        let radiance_photons = params.float("radiance_photons", d.radiance_photons as f64)?;
        if !(radiance_photons > 0.0 && radiance_photons <= 1.0) {
            return Err(params.out_of_range("radiance_photons", "must be in (0, 1]"));
        }
        let kernel = match params.choice("kernel", &["box", "epanechnikov"], "box")? {
            "epanechnikov" => Kernel::Epanechnikov,
            _ => Kernel::Box,
        };
        let boundary_correction = params.boolean("boundary_correction", d.boundary_correction)?;
        Ok(PhotonMapParams {
            photons: photons as u64,
            lookup: lookup as usize,
            radius: radius as f32,
            radiance_lookup,
            radiance_photons: radiance_photons as f32,
            kernel,
            boundary_correction,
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
