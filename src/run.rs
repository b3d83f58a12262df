//! One run: a pure function of its resolved [`Config`]. Builds the case, steps the simulation to
//! `numerics.end_time` under the stability watch, and feeds the observers: the time series, the
//! scoring window and the case's own measurements.

use std::path::Path;
use std::time::Instant;

use crate::cases;
use crate::config::Config;
use crate::error::{Error, Result};
use crate::output::vtk::VtkSeries;
use crate::output::{num, write_csv_atomic, write_text_atomic, Table};
use crate::scores::columns::{self, Group};
use crate::scores::{instability, noise_verdict, Scores, Status, WindowStats};
use crate::sph::{PhaseTimes, Simulation, StepStats};

/// The columns of `timeseries.csv` common to every case.
pub const TIMESERIES_COLUMNS: &[&str] = &[
    "t",
    "mean_density",
    "density_error_mean",
    "density_error_max",
    "div_rms",
    "kinetic_energy",
    "ki_scale",
];

/// Where a run reports its progress: called now and then with the simulated time (s).
pub type Progress<'a> = &'a (dyn Fn(f64) + Sync);

/// What a run reports beyond its scores: where its time went.
#[derive(Debug, Clone)]
pub struct RunReport {
    pub scores: Scores,
    /// Time inside the SPH core's step, by phase; the rest of `wall_s` is set-up, observers
    /// and output.
    pub core: PhaseTimes,
    /// Neighbour-list rebuilds.
    pub rebuilds: u64,
}

impl RunReport {
    /// Seconds of the run spent outside the core's steps (set-up, observers, output).
    pub fn outside_core_s(&self) -> f64 {
        let c = &self.core;
        let core = (c.neighbours + c.density_pass + c.force_pass + c.integration).as_secs_f64();
        (self.scores.wall_s - core).max(0.0)
    }
}

/// Runs one configuration. With `out`, writes `timeseries.csv` as it goes, the case's files at
/// the end and `summary.csv` last (so a folder without `summary.csv` is an incomplete run).
pub fn run(config: &Config, out: Option<&Path>, progress: Option<Progress>) -> Result<Scores> {
    run_with_report(config, out, progress).map(|r| r.scores)
}

/// [`run`], with the time spent per phase.
pub fn run_with_report(
    config: &Config,
    out: Option<&Path>,
    progress: Option<Progress>,
) -> Result<RunReport> {
    match config.case.dimensions() {
        3 => run_in::<3>(config, out, progress),
        _ => run_in::<2>(config, out, progress),
    }
}

/// [`run_with_report`] of a case in `D` dimensions (`case.dimensions`).
fn run_in<const D: usize>(
    config: &Config,
    out: Option<&Path>,
    progress: Option<Progress>,
) -> Result<RunReport> {
    let started = Instant::now();
    let cases::Setup {
        mut sim,
        mut observer,
    } = cases::build::<D>(config)?;
    let mut scores = Scores::empty();
    scores.particles = sim.particles().len() as u64;
    scores.integrator = sim.params.integrator.name().to_string();

    let mut series = match out {
        Some(dir) => {
            std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
            // A rerun into the same folder must not leave an old summary looking current.
            let summary = dir.join("summary.csv");
            if summary.exists() {
                std::fs::remove_file(&summary).map_err(|e| Error::io(&summary, e))?;
            }
            write_text_atomic(&dir.join("config.toml"), &config.to_toml())?;
            let mut header: Vec<String> =
                TIMESERIES_COLUMNS.iter().map(|s| s.to_string()).collect();
            header.extend(observer.columns());
            Some(Table::create(&dir.join("timeseries.csv"), &header)?)
        }
        None => None,
    };

    let end = config.numerics.end_time;
    let interval = config.output.interval;
    let max_steps = config.numerics.max_steps;
    let mut window = WindowStats::new(end * (1.0 - config.scoring.window_fraction));
    let pressure_scale = config.pressure_scale();
    let mut next_row = 0u64;
    let mut row = Vec::new();
    let mut write_row = |sim: &Simulation<D>,
                         stats: &StepStats,
                         observer: &mut dyn cases::CaseObserver<D>,
                         series: &mut Option<Table>|
     -> Result<()> {
        // The case samples its histories (fronts, probes, gauges) at every row whether or not
        // the rows are written: its scores come from them.
        row.clear();
        row.extend([
            sim.time,
            stats.mean_density,
            stats.density_error_mean,
            stats.density_error_max,
            stats.div_rms,
            stats.kinetic_energy,
            sim.eos().gain_scale(),
        ]);
        observer.sample(sim, &mut row);
        if let Some(table) = series {
            table.write_row(row.iter().map(|&v| num(v)))?;
        }
        Ok(())
    };
    let vtk_interval = config.output.vtk_interval;
    let mut vtk = match out {
        Some(dir) if vtk_interval > 0.0 => Some(VtkSeries::new(dir, config.output.vtk_format)?),
        _ => None,
    };
    let mut next_vtk = 0u64;
    let mut write_vtk = |sim: &Simulation<D>, vtk: &mut Option<VtkSeries>| -> Result<()> {
        if let Some(series) = vtk {
            if sim.time >= next_vtk as f64 * vtk_interval {
                series.write(sim)?;
                next_vtk = (sim.time / vtk_interval).floor() as u64 + 1;
            }
        }
        Ok(())
    };
    write_vtk(&sim, &mut vtk)?;
    let initial = *sim.stats();
    write_row(&sim, &initial, observer.as_mut(), &mut series)?;
    next_row += 1;
    let mut last_progress = Instant::now();

    let max_wall = config.numerics.max_wall_s;
    while sim.time < end && (max_steps == 0 || sim.steps < max_steps) {
        if max_wall > 0.0 && started.elapsed().as_secs_f64() > max_wall {
            scores.status = Status::Timeout;
            scores.status_reason = format!(
                "wall-clock limit numerics.max_wall_s = {max_wall} s reached at t = {:.4} s of {end} s",
                sim.time
            );
            scores.status_time = Some(sim.time);
            break;
        }
        let stats = sim.step();
        if let Some(reason) = instability(config, &sim, &stats) {
            scores.status = Status::Unstable;
            scores.status_reason = reason;
            scores.status_time = Some(sim.time);
            write_row(&sim, &stats, observer.as_mut(), &mut series)?;
            break;
        }
        window.add(sim.time, sim.dt, &stats);
        observer.after_step(&sim, out)?;
        write_vtk(&sim, &mut vtk)?;
        if sim.time >= next_row as f64 * interval || sim.time >= end {
            if window.contains(sim.time) {
                if let Some((noise, _)) = crate::sph::pressure_noise::rms(&sim) {
                    window.add_pressure_noise(noise / pressure_scale);
                }
            }
            write_row(&sim, &stats, observer.as_mut(), &mut series)?;
            next_row = (sim.time / interval).floor() as u64 + 1;
        }
        if let Some(report) = progress {
            if last_progress.elapsed().as_millis() >= 200 {
                report(sim.time);
                last_progress = Instant::now();
            }
        }
    }
    if scores.status == Status::Ok {
        scores.status_time = Some(sim.time);
    }
    window.fill(&mut scores, config.h());
    if scores.status == Status::Ok {
        if let Some(reason) = noise_verdict(config, &scores) {
            scores.status = Status::Noisy;
            scores.status_reason = reason;
        }
    }
    if matches!(scores.status, Status::Ok | Status::Noisy) {
        observer.finish(&mut sim, &mut scores, out)?;
    }
    scores.particles_left = sim.escaped as u64;
    scores.evaluations = sim.evaluations;
    scores.first_left_time = sim.first_escape_time;
    [
        scores.dt_acoustic_share,
        scores.dt_force_share,
        scores.dt_diffusive_share,
    ] = sim.dt_branches.shares();
    scores.steps = sim.steps;
    scores.sim_time = sim.time;
    scores.mean_dt = if sim.steps > 0 {
        sim.time / sim.steps as f64
    } else {
        0.0
    };
    scores.wall_s = started.elapsed().as_secs_f64();
    if let Some(dir) = out {
        if let Some(table) = series.as_mut() {
            table.flush()?;
        }
        write_csv_atomic(
            &dir.join("summary.csv"),
            &summary_header(&[]),
            &[summary_row(&config.run_id(), &[], &scores)],
        )?;
    }
    Ok(RunReport {
        scores,
        core: sim.times,
        rebuilds: sim.rebuilds,
    })
}

/// Header of a summary or runs table: `run_id`, the varied parameters, the run's score columns
/// ([`Group::Run`]).
pub fn summary_header(varied: &[String]) -> Vec<String> {
    std::iter::once("run_id".to_string())
        .chain(varied.iter().cloned())
        .chain(columns::names(Group::Run).into_iter().map(String::from))
        .collect()
}

/// One row of a summary or runs table.
pub fn summary_row(run_id: &str, varied_values: &[String], scores: &Scores) -> Vec<String> {
    std::iter::once(run_id.to_string())
        .chain(varied_values.iter().cloned())
        .chain(columns::cells(scores, Group::Run))
        .collect()
}
