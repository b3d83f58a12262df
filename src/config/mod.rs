//! The run configuration: every parameter of one run, addressed by dotted paths
//! (`eos.ki_factor`, `case.dp`, `numerics.end_time`, ...).
//!
//! A configuration is resolved in one way for the command line and for studies alike
//! ([`Config::resolve`]): the chosen case's defaults, then `path = value` settings in order, then
//! deserialisation into the typed structs below (unknown keys refused) and range validation.
//! Every error names the parameter and what would be valid.

pub mod compare;
pub mod declaration;
pub mod eos_models;
mod locate;
pub mod model_name;
mod names;
pub mod params;
mod paths;
mod physics;
mod run_id;
mod shipped;
mod types;
mod validate;

use crate::error::Result;
use locate::{case_error, CaseError};
use shipped::{lobovsky, spheric2};

pub use declaration::Param;
pub use eos_models::EOS_NAMES;
pub(crate) use names::shown;
pub use names::{is_plain_name, MAX_NAME_LEN};
pub use params::{param_of, params};
pub use paths::{leaf_paths, parse_setting, Setting};
pub use run_id::{fnv_hex, is_run_id};
pub use shipped::{lobovsky_tank, CASE_NAMES};
pub use types::*;

impl Config {
    /// The defaults of a case, by name.
    pub fn defaults(case: &str) -> Result<Config> {
        match case {
            // Each parameter's default is declared once, with the parameter (`params.rs`).
            "hydrostatic" | "dambreak" => Config::from_table(&params::default_table(case)),
            "lobovsky" => Ok(lobovsky(Config::defaults("dambreak")?)),
            "spheric2" => Ok(spheric2(Config::defaults("dambreak")?)),
            other => Err(crate::input_error!(
                "unknown case `{other}`; valid cases: {}",
                CASE_NAMES.join(", ")
            )),
        }
    }

    /// The case's defaults with `settings` applied in order, checked. A setting of `case.name`
    /// chooses the case (whose defaults the other settings then modify).
    pub fn resolve(case: &str, settings: &[Setting]) -> Result<Config> {
        let case = settings
            .iter()
            .rev()
            .find(|s| s.path == "case.name")
            .map(|s| match &s.value {
                toml::Value::String(name) => Ok(name.as_str()),
                other => Err(crate::input_error!(
                    "parameter `case.name`: expected a case name ({}), got {other}",
                    CASE_NAMES.join(", ")
                )),
            })
            .transpose()?
            .unwrap_or(case);
        let defaults = Config::defaults(case)?;
        let mut table = defaults.to_table();
        for s in settings.iter().filter(|s| s.path != "case.name") {
            paths::set(&mut table, s)?;
        }
        let mut config = Config::from_table(&table)?;
        config.validate()?;
        config.resolve_integrator();
        Ok(config)
    }

    /// The settings of a configuration file, such as a run's resolved `config.toml`: its case
    /// (`case.name`) and every parameter it sets, as settings over that case's defaults. A run's
    /// `config.toml` is complete, so [`Config::resolve`] of these reproduces the run, run id
    /// included; a file that sets fewer parameters leaves the others at their defaults, and an
    /// unknown one is refused by name. Errors name the file.
    pub fn file_settings(path: &std::path::Path) -> Result<(String, Vec<Setting>)> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            crate::input_error!("{}: cannot be read as a configuration: {e}", path.display())
        })?;
        let table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
            crate::input_error!("{}: not TOML: {}", path.display(), e.to_string().trim())
        })?;
        let case = table
            .get("case")
            .and_then(|c| c.get("name"))
            .and_then(toml::Value::as_str)
            .ok_or_else(|| {
                crate::input_error!(
                    "{}: no `case.name` (one of {}): the file does not say which case it configures",
                    path.display(),
                    CASE_NAMES.join(", ")
                )
            })?
            .to_string();
        let settings = leaf_paths(&table)
            .into_iter()
            .filter(|(p, _)| p != "case.name")
            .map(|(p, v)| Setting::new(p, v))
            .collect();
        Ok((case, settings))
    }

    /// Deserialises a complete table. A type error is reported with the parameter path it is
    /// at, found through the span of the value in the table's TOML text.
    fn from_table(table: &toml::Table) -> Result<Config> {
        let text = toml::to_string(table).unwrap_or_default();
        toml::from_str::<Config>(&text).map_err(|e| {
            let message = e.message().trim().to_string();
            let located = e
                .span()
                .and_then(|span| paths::path_at(&text, span.start))
                .map(|path| CaseError {
                    path,
                    entry: None,
                    message: None,
                })
                .or_else(|| case_error(table));
            match located {
                Some(CaseError {
                    path,
                    entry,
                    message: own,
                }) => {
                    let entry = entry.map_or(String::new(), |e| format!(" ({e})"));
                    let message = own.unwrap_or(message);
                    crate::input_error!("parameter `{path}`{entry}: {message}")
                }
                None => crate::input_error!("{message}"),
            }
        })
    }

    /// The configuration as a TOML table (the form settings are applied to).
    pub fn to_table(&self) -> toml::Table {
        match toml::Table::try_from(self) {
            Ok(t) => t,
            Err(e) => unreachable!("a Config always serialises: {e}"),
        }
    }

    /// The configuration as TOML text, canonical: the same configuration gives the same text.
    pub fn to_toml(&self) -> String {
        toml::to_string(&self.to_table()).unwrap_or_default()
    }

    /// Smoothing length `h = coefh sqrt(D) dp` (m): `sqrt(2) dp` in 2D (the paper's),
    /// `sqrt(3) dp` in 3D (DualSPHysics' `h = coefh sqrt(3 dp^2)`).
    pub fn h(&self) -> f64 {
        self.numerics.coefh * (self.case.dimensions() as f64).sqrt() * self.case.dp()
    }
}
