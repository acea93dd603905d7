//! Unidirectional path tracing: the ground truth every other method is measured against.
//! At each vertex, next-event estimation (one light sample) and BSDF sampling are combined
//! with the power heuristic; Russian roulette from `rr_depth` on with survival probability
//! min(max throughput, 0.95), as in Mitsuba 3, so images agree with its references.
//! A material with an opacity (Mitsuba `mask`) is passed through stochastically with
//! probability 1 − α without counting a bounce (Mitsuba counts its null lobe as one);
//! shadow rays treat masked surfaces as opaque, and light found behind one is not MIS-weighted.
//!
//! Parameters: [`PathIntegrator::param_specs`] (`parallax render --help-integrator path`).
//!
//! `RenderSettings::component` (`--component`) keeps only the direct or the indirect light
//! paths (`render::component`); `max_depth` still bounds them.
//!
//! Scene snippet: `<integrator type="path"><integer name="max_depth" value="-1"/></integrator>`

use super::common::{PathEstimator, PathSettings};
use super::method::Integrator;
use super::params::{ParamError, ParamSpec, Params, Range};
use crate::cache_file::CacheFileError;
use crate::render::{self, Cancel, ProgressSink, RenderOutcome, RenderSettings};
use crate::scene::Scene;

#[derive(Clone, Debug)]
pub struct PathIntegrator {
    pub max_depth: i32,
    pub rr_depth: u32,
    pub hide_emitters: bool,
    /// The name it was created under (`path`, or `direct` for the depth-2 variant).
    pub name: &'static str,
}

impl Default for PathIntegrator {
    fn default() -> Self {
        PathIntegrator { max_depth: -1, rr_depth: 5, hide_emitters: false, name: "path" }
    }
}

impl PathIntegrator {
    /// `path`'s parameters.
    pub fn param_specs() -> Vec<ParamSpec> {
        vec![
            ParamSpec::integer(
                "max_depth",
                -1,
                Range::closed(-1.0, i32::MAX as f64),
                "longest path in segments (1: emitters seen directly, 2: direct light); -1 unbounded",
            ),
            ParamSpec::integer(
                "rr_depth",
                5,
                Range::closed(1.0, u32::MAX as f64),
                "vertex from which Russian roulette may end paths",
            ),
            ParamSpec::boolean("hide_emitters", false, "emitters seen directly from the camera are black"),
            ParamSpec::boolean(
                "strict_normals",
                true,
                "accepted for Mitsuba 0.x scenes; Parallax is always strict",
            ),
        ]
    }

    pub fn from_params(params: &mut Params) -> Result<Self, ParamError> {
        params.set_integrator("path");
        let specs = Self::param_specs();
        let [max_depth, rr_depth, hide_emitters, strict_normals] = specs.as_slice() else {
            unreachable!("path has four parameters")
        };
        let max_depth = params.read_integer(max_depth)?;
        let rr_depth = params.read_integer(rr_depth)?;
        let hide_emitters = params.read_boolean(hide_emitters)?;
        // Mitsuba 0.x's `strictNormals`: Parallax always requires geometric and shading
        // normals to agree on the side of a direction (`ShadingPoint::sides_agree`).
        if !params.read_boolean(strict_normals)? {
            tracing::warn!(
                "path: strict_normals = false is not supported; normals are always treated strictly"
            );
        }
        Ok(PathIntegrator {
            max_depth: max_depth as i32,
            rr_depth: rr_depth as u32,
            hide_emitters,
            name: "path",
        })
    }

    /// `direct`'s parameters.
    pub fn direct_param_specs() -> Vec<ParamSpec> {
        let samples = Range::closed(0.0, i64::MAX as f64);
        vec![
            ParamSpec::integer(
                "emitter_samples",
                1,
                samples,
                "accepted; each pixel sample takes one light sample",
            ),
            ParamSpec::integer(
                "bsdf_samples",
                1,
                samples,
                "accepted; each pixel sample takes one BSDF sample",
            ),
            ParamSpec::integer("shading_samples", 1, samples, "accepted (Mitsuba 0.x); as `emitter_samples`"),
            ParamSpec::boolean("hide_emitters", false, "emitters seen directly from the camera are black"),
            ParamSpec::boolean(
                "strict_normals",
                true,
                "accepted for Mitsuba 0.x scenes; Parallax is always strict",
            ),
        ]
    }

    /// Mitsuba's `direct` integrator: emission plus one bounce of direct light, which is
    /// this path tracer stopped at depth 2. Its `emitter_samples` and `bsdf_samples` (how
    /// many of each per camera sample) change only the noise, not the expected image;
    /// they are accepted and each pixel sample takes one of each.
    pub fn direct_from_params(params: &mut Params) -> Result<Self, ParamError> {
        params.set_integrator("direct");
        let specs = Self::direct_param_specs();
        let [emitter, bsdf, shading, hide_emitters, strict_normals] = specs.as_slice() else {
            unreachable!("direct has five parameters")
        };
        for spec in [emitter, bsdf, shading] {
            params.read_integer(spec)?;
        }
        let hide_emitters = params.read_boolean(hide_emitters)?;
        params.read_boolean(strict_normals)?;
        Ok(PathIntegrator { max_depth: 2, rr_depth: u32::MAX, hide_emitters, name: "direct" })
    }
}

impl PathIntegrator {
    /// What its paths do.
    pub fn settings(&self) -> PathSettings {
        PathSettings { max_depth: self.max_depth, rr_depth: self.rr_depth, hide_emitters: self.hide_emitters }
    }
}

impl Integrator for PathIntegrator {
    fn name(&self) -> &'static str {
        self.name
    }

    fn render(
        &self,
        scene: &Scene,
        settings: &RenderSettings,
        progress: &dyn ProgressSink,
        cancel: &Cancel,
    ) -> Result<RenderOutcome, CacheFileError> {
        let estimator = PathEstimator { params: self.settings(), component: settings.component };
        Ok(render::render_tiles(scene, &estimator, settings, progress, cancel).0)
    }
}
