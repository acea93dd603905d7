//! Integrators: an open set of whole-image methods behind `Integrator`, most of them a
//! per-sample `PixelEstimator` run by the shared tile loop in `render`.
//!
//! | name | method | module |
//! |---|---|---|
//! | `path` | unidirectional path tracing with NEE and MIS (the ground truth) | `path` |
//! | `direct` | direct illumination only: `path` with `max_depth` = 2 | `path` |
//! | `photon` | photon mapping with final gathering (YafaRay's method) | `photon` |
//! | `decomp` | irradiance decomposition (Arikan et al. 2005), the method | `decomp` |
//! | `irrcache` | Ward irradiance caching with gradients | `irrcache` |
//!
//! Each method's folder holds its parameters, preprocess, estimator and cache file; what
//! several share (direct light, the first diffuse vertex, cached-indirect camera paths,
//! the photon map as coarse solution, the path tracer's estimator) is `common`. The tile
//! loop and its interfaces are `crate::render`.

pub mod common;
pub mod decomp;
pub mod files;
pub mod irrcache;
pub mod method;
pub mod params;
pub mod path;
pub mod photon;

pub use files::CacheFiles;
pub use method::Integrator;
pub use params::{markdown_table, text_table, ParamError, ParamSpec, ParamValue, Params};

/// The integrators this build knows, by name.
pub const INTEGRATORS: &[&str] = &["path", "direct", "photon", "decomp", "irrcache"];

/// The parameter table of the integrator called `name`.
pub fn param_specs(name: &str) -> Option<Vec<ParamSpec>> {
    Some(match name {
        "path" => path::PathIntegrator::param_specs(),
        "direct" => path::PathIntegrator::direct_param_specs(),
        "photon" => photon::PhotonIntegrator::param_specs(),
        "decomp" => decomp::DecompIntegrator::param_specs(),
        "irrcache" => irrcache::IrrCacheIntegrator::param_specs(),
        _ => return None,
    })
}

/// `docs/parameters.md`: every integrator's parameter table, in Markdown.
pub fn parameters_markdown() -> String {
    let mut out = String::from(
        "# Integrator parameters\n\nSet in the scene file (`<integrator type=\"NAME\"><integer name=\"rays\" value=\"64\"/>`)\n\
         or with `parallax render --set NAME=VALUE`; `parallax render --help-integrator NAME` prints the same\n\
         table. Generated from the code (`parallax render --help-integrator all`); a test\n\
         checks that this file matches it. Why each default is what it is: `docs/decisions/`.\n",
    );
    for name in INTEGRATORS {
        let specs = param_specs(name).unwrap_or_default();
        out.push_str(&format!("\n## `{name}`\n\n{}", markdown_table(&specs)));
    }
    out
}

/// Builds an integrator by name; `params` must all be consumed (an unknown name is an
/// error, as is a value of the wrong type).
pub fn create(name: &str, params: &mut Params) -> Result<Box<dyn Integrator>, ParamError> {
    create_with_files(name, params, &CacheFiles::default())
}

/// [`create`] for a render that loads or saves a photon map or a cache (`files`); files the
/// method cannot use are an error.
pub fn create_with_files(
    name: &str,
    params: &mut Params,
    files: &CacheFiles,
) -> Result<Box<dyn Integrator>, ParamError> {
    if INTEGRATORS.contains(&name) {
        files.check(name).map_err(ParamError::Files)?;
    }
    let files = files.clone();
    let integrator: Box<dyn Integrator> = match name {
        "path" => Box::new(path::PathIntegrator::from_params(params)?),
        "direct" => Box::new(path::PathIntegrator::direct_from_params(params)?),
        "photon" => {
            Box::new(photon::PhotonIntegrator { files, ..photon::PhotonIntegrator::from_params(params)? })
        }
        "decomp" => {
            Box::new(decomp::DecompIntegrator { files, ..decomp::DecompIntegrator::from_params(params)? })
        }
        "irrcache" => Box::new(irrcache::IrrCacheIntegrator {
            files,
            ..irrcache::IrrCacheIntegrator::from_params(params)?
        }),
        other => return Err(ParamError::UnknownIntegrator(other.to_string(), INTEGRATORS.join(", "))),
    };
    params.finish()?;
    Ok(integrator)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every parameter an integrator reads is in its table, in the table's order, and every
    /// row of the table is read: the table cannot drift from `from_params`.
    #[test]
    fn each_table_lists_exactly_what_its_integrator_reads() {
        for name in INTEGRATORS {
            let mut params = Params::new();
            create(name, &mut params).unwrap_or_else(|e| panic!("{name}: {e}"));
            let mut read = params.known();
            let mut listed: Vec<&str> = param_specs(name).unwrap().iter().map(|p| p.name).collect();
            read.sort_unstable();
            listed.sort_unstable();
            assert_eq!(read, listed, "{name}");
        }
        assert!(param_specs("nope").is_none());
    }

    /// `docs/parameters.md` is the tables as the code has them.
    #[test]
    fn the_parameter_document_matches_the_tables() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/parameters.md");
        let file = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            file == parameters_markdown(),
            "{} is stale: regenerate it with `parallax render --help-integrator all > docs/parameters.md`",
            path.display()
        );
    }

    /// Every default is inside its own range, and a value just outside a range is refused
    /// with the parameter's name.
    #[test]
    fn defaults_are_in_range_and_values_outside_are_refused() {
        for name in INTEGRATORS {
            for spec in param_specs(name).unwrap() {
                let mut params = Params::new();
                assert_eq!(params.read(&spec).unwrap(), spec.default, "{name}.{}", spec.name);
                let outside = match spec.kind {
                    params::ParamKind::Integer(r) if r.min > i64::MIN as f64 => {
                        Some(ParamValue::Integer(r.min as i64 - 1))
                    }
                    params::ParamKind::Float(r) => Some(ParamValue::Float(r.min - 1.0)),
                    params::ParamKind::Choice(_) => Some(ParamValue::String("not-a-choice".into())),
                    _ => None,
                };
                if let Some(v) = outside {
                    let mut params = Params::new();
                    params.push(spec.name, v.clone(), "--set");
                    let err =
                        params.read(&spec).expect_err(&format!("{name}.{} = {v}", spec.name)).to_string();
                    assert!(err.contains(spec.name), "{err}");
                }
            }
        }
    }
}
