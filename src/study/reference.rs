//! A dam-break study's reference run (`[reference]` in the study file): the case's defaults with
//! the reference's own settings (the study's base does not apply; e.g. the default resolution's
//! Tait run), run once before the study's runs into `<out>/reference/` (reused when its
//! `summary.csv` names the same run id) and compared with every run: `front_deviation`, the RMS
//! of the surge front's difference in units of the column's width until the run's front reaches
//! the far wall (within a spacing) (`scores::series::front_error` with the reference in place of an
//! experiment), and `probe_deviation`, the RMS difference of the first probe's moving mean over
//! [`PROBE_WINDOW`] `sqrt(H / g)` from the flow's arrival at the probe, in units of `rho0 g H`
//! (`scores::series::probe_deviation`). Both come from the runs' `timeseries.csv`.

use std::path::{Path, PathBuf};

use super::definition::{location, Study};
use crate::config::{CaseConfig, Config, DambreakCase, Setting};
use crate::error::Result;
use crate::input_error;
use crate::output::Csv;
use crate::scores::series::{front_error, probe_deviation};
use crate::scores::{Scores, Status};

/// The moving mean's width of `probe_deviation` in units of the column's time scale
/// `sqrt(H / g)`: the experiment scores' window, 4 ms in the Lobovsky tank. (It was 40 ms
/// until 2026-12-21, which smoothed the impact away: a history clipped to its post-impact
/// plateau scored 0.45 against the 0.6 bound of the search.)
pub const PROBE_WINDOW: f64 = crate::cases::lobovsky::EXPERIMENT_WINDOW;

/// The reference run's histories.
#[derive(Debug, Clone)]
pub struct Reference {
    /// The surge front (t in s, x in m).
    front: Vec<(f64, f64)>,
    /// The first probe's name and pressure (t in s, p in Pa).
    probe: Option<(String, Vec<(f64, f64)>)>,
    /// The reference's share of time within the experiment's band (`exp_band_share`), in the
    /// Lobovsky tank.
    band_share: Option<f64>,
}

/// The reference's configuration: the study's case with the `[reference]` settings, stopped
/// after `max_steps` steps in smoke mode. `None` when the study has no reference.
pub fn config(study: &Study, text: &str, max_steps: Option<u64>) -> Result<Option<Config>> {
    config_at(study, text, max_steps, &[])
}

/// The reference's configuration at a search's screening fidelity: [`config`]'s with
/// `fidelity` (`[optimise.screen]`'s settings) on top, so that a screened run is set against
/// the conventional run at its own resolution and length, not at the study's. (Against the
/// study's, a coarse run is judged for the resolution as well as its settings: measured in
/// docs/pruning.md, "What a screen is worth".)
pub fn config_at(
    study: &Study,
    text: &str,
    max_steps: Option<u64>,
    fidelity: &[Setting],
) -> Result<Option<Config>> {
    let Some(section) = &study.file.reference else {
        return Ok(None);
    };
    let here = location(&study.path, text, section.span().start);
    let mut settings = Vec::new();
    if let Some(case) = &study.file.case {
        settings.push(Setting::new("case.name", case.get_ref().clone()));
    }
    for (path, value) in section.get_ref() {
        settings.push(Setting::new(path.clone(), value.clone()));
    }
    settings.extend(fidelity.iter().cloned());
    let screened = if fidelity.is_empty() {
        ""
    } else {
        " with [optimise.screen]'s settings"
    };
    let mut config = Config::resolve("hydrostatic", &settings)
        .map_err(|e| input_error!("{here}: [reference]{screened}: {e}"))?;
    if !matches!(config.case, CaseConfig::Dambreak(_)) {
        return Err(input_error!(
            "{here}: [reference] compares surge fronts and probe pressures, which only a dam break has (the study's case is `{}`; give `case = \"dambreak\"` or `\"lobovsky\"`)",
            config.case.name()
        ));
    }
    if let Some(steps) = max_steps {
        config.numerics.max_steps = steps;
    }
    Ok(Some(config))
}

/// `(t, column)` pairs of a time series, `None` when it has no such column.
fn history(series: &Csv, column: &str, path: &Path) -> Result<Option<Vec<(f64, f64)>>> {
    let (Some(t), Some(k)) = (series.index("t"), series.index(column)) else {
        return Ok(None);
    };
    let mut out = Vec::with_capacity(series.rows.len());
    for (n, row) in series.rows.iter().enumerate() {
        let cell = |k: usize| {
            row.get(k)
                .and_then(|v| v.parse::<f64>().ok())
                .ok_or_else(|| {
                    input_error!(
                        "{}: row {} column `{}`: not a number",
                        path.display(),
                        n + 2,
                        series.header[k]
                    )
                })
        };
        out.push((cell(t)?, cell(k)?));
    }
    Ok(Some(out))
}

fn dambreak(config: &Config) -> Option<&DambreakCase> {
    match &config.case {
        CaseConfig::Dambreak(c) => Some(c),
        CaseConfig::Hydrostatic(_) => None,
    }
}

/// The first probe's column in a time series.
fn probe_column(config: &Config) -> Option<String> {
    dambreak(config)?
        .probes
        .first()
        .map(|p| format!("probe_{}", p.name))
}

impl Reference {
    /// Where a study keeps its reference run (a shard its own, so shards never write one
    /// folder at once).
    /// Where a screened search keeps the reference at its screening fidelity ([`config_at`]).
    pub fn screen_folder(out: &Path) -> PathBuf {
        out.join("reference-screen")
    }

    pub fn folder(out: &Path, shard: Option<&str>) -> PathBuf {
        match shard {
            Some(tag) => out.join("shards").join(format!("reference-{tag}")),
            None => out.join("reference"),
        }
    }

    /// Runs the reference into `dir`, or reuses the run there when its `summary.csv` names the
    /// same run id, and reads its histories. A reference that does not finish `ok` is an
    /// error: nothing can be compared with it.
    pub fn prepare(config: Config, dir: &Path, quiet: bool) -> Result<Reference> {
        let run_id = config.run_id();
        let summary = dir.join("summary.csv");
        let done = Csv::read(&summary).ok().and_then(|s| {
            let (k, status) = (s.index("run_id")?, s.index("status")?);
            let row = s.rows.first()?;
            (row.get(k)? == &run_id).then(|| row.get(status).cloned().unwrap_or_default())
        });
        let status = match done {
            Some(status) => status,
            None => {
                if !quiet {
                    eprintln!("reference run {run_id} into {}", dir.display());
                }
                let scores = crate::run::run(&config, Some(dir), None)?;
                if !quiet {
                    eprintln!(
                        "reference run {run_id}: {} in {:.1} s",
                        scores.status.as_str(),
                        scores.wall_s
                    );
                }
                scores.status.as_str().to_string()
            }
        };
        if status != Status::Ok.as_str() {
            return Err(input_error!(
                "the reference run {run_id} ({}) finished `{status}`: no run can be compared with it; change the settings of [reference]",
                dir.display()
            ));
        }
        let path = dir.join("timeseries.csv");
        let series = Csv::read(&path)?;
        let front = history(&series, "front_x", &path)?
            .ok_or_else(|| input_error!("{}: no `front_x` column", path.display()))?;
        let probe = match probe_column(&config) {
            Some(column) => history(&series, &column, &path)?.map(|h| (column, h)),
            None => None,
        };
        let band_share = Csv::read(&summary).ok().and_then(|s| {
            let k = s.index("exp_band_share")?;
            s.rows.first()?.get(k)?.parse().ok()
        });
        Ok(Reference {
            front,
            probe,
            band_share,
        })
    }

    /// Scores a run (its folder `dir`) against the reference. A run that did not finish `ok`
    /// is left unscored, as is a probe the run does not share with the reference.
    pub fn score(&self, config: &Config, dir: &Path, scores: &mut Scores) -> Result<()> {
        if scores.status != Status::Ok {
            return Ok(());
        }
        let Some(case) = dambreak(config) else {
            return Ok(());
        };
        let path = dir.join("timeseries.csv");
        let series = Csv::read(&path)?;
        if let Some(front) = history(&series, "front_x", &path)? {
            // A front parks within a spacing of the wall it reached (1.6106 m in a 1.611 m
            // tank): from there on the two fronts agree by construction and are not compared.
            let wall = crate::cases::dambreak::inner_length(case) - case.dp;
            scores.front_deviation = front_error(&front, &self.front, case.column_width, wall);
        }
        if let (Some(reference), Some(run)) = (self.band_share, scores.exp_band_share) {
            scores.exp_band_share_deficit = Some(reference - run);
        }
        if let Some((column, reference)) = &self.probe {
            if probe_column(config).as_ref() == Some(column) {
                if let Some(run) = history(&series, column, &path)? {
                    let time_scale = (case.column_height / case.gravity).sqrt();
                    scores.probe_deviation = probe_deviation(
                        &run,
                        reference,
                        PROBE_WINDOW * time_scale,
                        config.pressure_scale(),
                    );
                }
            }
        }
        Ok(())
    }
}
