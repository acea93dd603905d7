//! The ladders of settings each method runs, cheapest first (the table in the [`super`]
//! module docs), and decomp's default `threshold` they scale.

use parallax_core::integrator::decomp::DecompIntegrator;
use parallax_job::LoadedScene;

/// The methods in the order they run (`path` first: it may set the noise floor).
pub const METHODS: [&str; 4] = ["path", "decomp", "irrcache", "photon"];

/// Photons for every photon map in `--quick` ladders.
const QUICK_PHOTONS: &str = "20000";

/// One ladder step: a method with its spp and `--set` parameters.
#[derive(Clone, Debug)]
pub(super) struct Step {
    pub(super) method: &'static str,
    /// What the step varies, for people: "spp 16", "rays 64", "threshold 0.5x".
    pub(super) variant: String,
    pub(super) spp: u32,
    pub(super) set: Vec<(String, String)>,
}

impl Step {
    pub(super) fn new(
        method: &'static str,
        variant: impl Into<String>,
        spp: u32,
        set: &[(&str, String)],
    ) -> Self {
        Step {
            method,
            variant: variant.into(),
            spp,
            set: set.iter().map(|(k, v)| (k.to_string(), v.clone())).collect(),
        }
    }

    /// `spp=16 accuracy=0.5`: every setting that differs from the method's defaults.
    pub(super) fn settings(&self) -> String {
        std::iter::once(format!("spp={}", self.spp))
            .chain(self.set.iter().map(|(k, v)| format!("{k}={v}")))
            .collect::<Vec<_>>()
            .join(" ")
    }
}

/// The ladder of `method`; `threshold` is decomp's default near/far distance for the scene.
pub(super) fn ladder(method: &'static str, quick: bool, threshold: f32) -> Vec<Step> {
    let q = || ("photons", QUICK_PHOTONS.to_string());
    let spp = |spps: &[u32], extra: &[(&str, String)]| -> Vec<Step> {
        spps.iter().map(|&s| Step::new(method, format!("spp {s}"), s, extra)).collect()
    };
    match (method, quick) {
        ("path", false) => spp(&[16, 64, 256], &[]),
        ("path", true) => spp(&[2, 8], &[]),
        ("photon", false) => spp(&[4, 16, 64], &[]),
        ("photon", true) => spp(&[1, 4], &[q()]),
        ("irrcache", false) => {
            // The photon map's boundary correction is off by default but helps irrcache on
            // some scenes (`docs/decisions/boundary-correction.md`), so the ladder has it
            // too: the bench measures against the best irrcache.
            let corrected = |s: u32| {
                Step::new(
                    method,
                    format!("spp {s}, boundary correction"),
                    s,
                    &[("boundary_correction", "true".into())],
                )
            };
            // 4 spp brackets decomp's cheapest step from below.
            let mut steps = spp(&[4], &[]);
            steps.push(corrected(4));
            steps.extend(
                ["0.5", "0.25", "0.125"]
                    .iter()
                    .map(|a| Step::new(method, format!("accuracy {a}"), 16, &[("accuracy", a.to_string())])),
            );
            steps.push(corrected(16));
            // Below 16 spp's direct-light noise only more samples help.
            steps.extend(spp(&[64], &[]));
            steps
        }
        ("irrcache", true) => ["0.5", "0.25"]
            .iter()
            .map(|a| {
                Step::new(
                    method,
                    format!("accuracy {a}"),
                    2,
                    &[("accuracy", a.to_string()), q(), ("rays", "128".into())],
                )
            })
            .collect(),
        ("decomp", false) => {
            let mut steps = spp(&[4, 16], &[]);
            for r in ["64", "256"] {
                steps.push(Step::new(method, format!("rays {r}"), 16, &[("rays", r.to_string())]));
            }
            for (label, f) in [("0.5x", 0.5f32), ("2x", 2.0)] {
                steps.push(Step::new(
                    method,
                    format!("threshold {label}"),
                    16,
                    &[("threshold", format!("{}", threshold * f))],
                ));
            }
            steps.extend(spp(&[64], &[]));
            steps
        }
        ("decomp", true) => spp(&[1, 4], &[q(), ("rays", "32".into())]),
        _ => Vec::new(),
    }
}

/// decomp's default `threshold` for the scene, as `decomp` itself decides it.
pub(super) fn default_threshold(scene: &LoadedScene) -> f32 {
    DecompIntegrator::default().threshold_for(&scene.built.scene)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ladders_have_the_documented_steps() {
        let d = ladder("decomp", false, 0.1);
        assert_eq!(d.len(), 7);
        assert!(d.iter().any(|s| s.settings() == "spp=16 threshold=0.05"));
        assert!(d.iter().any(|s| s.settings() == "spp=16 threshold=0.2"));
        assert_eq!(ladder("path", false, 0.1).iter().map(|s| s.spp).collect::<Vec<_>>(), [16, 64, 256]);
        assert_eq!(
            ladder("irrcache", false, 0.1).iter().map(|s| s.spp).collect::<Vec<_>>(),
            [4, 4, 16, 16, 16, 16, 64]
        );
        assert!(ladder("irrcache", false, 0.1)
            .iter()
            .any(|s| s.settings() == "spp=16 boundary_correction=true"));
        for m in METHODS {
            assert_eq!(ladder(m, true, 0.1).len(), 2, "{m}");
        }
    }
}
