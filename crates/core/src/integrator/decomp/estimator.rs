//! `decomp`'s per-sample estimate: E_indirect = `combine`(E_far, near sums) at a camera
//! path's first diffuse vertex, from the pixel's precomputed sums where they serve.

use std::time::Instant;

use super::near_field::Irradiance;
use super::params::{DecompMode, FAR_REUSE_REACH};
use super::pixel_near::PixelNearSums;
use super::{combine, DecompIntegrator, FarField, NearField, NearSum, Sh9};
use crate::film::AUX_LAYERS;
use crate::integrator::common::{DiffuseVertex, IndirectIrradiance};
use crate::render::{RayCounters, Tally};
use crate::sampling::Sampler;
use crate::scene::Scene;
use crate::Color;

/// The decomposition's indirect irradiance at diffuse vertices.
pub(super) struct DecompEstimator<'a> {
    pub(super) params: &'a DecompIntegrator,
    pub(super) near: &'a NearField,
    pub(super) far: &'a FarField,
    /// The coarse solution's irradiance, for the near pieces' radiosities.
    pub(super) irradiance: Irradiance<'a>,
    /// Near sums and far SH per pixel, when samples reuse them (`near_reuse`).
    pub(super) pixel_near: Option<&'a PixelNearSums<(NearSum, Sh9)>>,
}

impl DecompEstimator<'_> {
    /// The far field's interpolated SH at `v` (none in `near` mode).
    pub(super) fn far_sh(&self, v: &DiffuseVertex) -> Sh9 {
        if self.params.mode == DecompMode::Near {
            Sh9::ZERO
        } else {
            self.far.lookup(v.p, v.n)
        }
    }

    /// The near sums at `v`, with `sh` as the far field they subtract.
    pub(super) fn near_sum(&self, v: &DiffuseVertex, sh: &Sh9) -> NearSum {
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
