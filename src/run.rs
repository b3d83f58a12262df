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
use crate::scores::{instability, noise_verdict, prune_verdict, Scores, Status, WindowStats};
use crate::sph::eos::EquationOfState;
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
        3 => run_setup(config, cases::build::<3>(config)?, out, progress),
        _ => run_setup(config, cases::build::<2>(config)?, out, progress),
    }
}

/// Builds an equation of state for a run from its speed of sound `c` (m/s) and smoothing
/// length `h` (m).
pub type EosFactory<'a> = &'a dyn Fn(f64, f64) -> Box<dyn EquationOfState>;

/// [`run`] with the equation of state `eos` builds in place of the configured `eos.model`: a
/// model written outside this crate runs every case, instrument and score as the shipped ones
/// do (docs/extending.md). The rest of the configuration, and the run id it reports, are as
/// given.
pub fn run_with_equation_of_state(
    config: &Config,
    out: Option<&Path>,
    eos: EosFactory,
) -> Result<Scores> {
    fn with<const D: usize>(config: &Config, eos: EosFactory) -> Result<cases::Setup<D>> {
        let setup = cases::build::<D>(config)?;
        let (c, h) = (setup.sim.params.sound_speed, setup.sim.params.h);
        Ok(cases::Setup {
            sim: setup.sim.with_equation_of_state(eos(c, h)),
            observer: setup.observer,
        })
    }
    let report = match config.case.dimensions() {
        3 => run_setup(config, with::<3>(config, eos)?, out, None),
        _ => run_setup(config, with::<2>(config, eos)?, out, None),
    }?;
    Ok(report.scores)
}

/// Steps a built case to `numerics.end_time`: the time series and snapshots as it goes, the
/// verdicts, the case's scores and `summary.csv` at the end.
fn run_setup<const D: usize>(
    config: &Config,
    setup: cases::Setup<D>,
    out: Option<&Path>,
    progress: Option<Progress>,
) -> Result<RunReport> {
    let started = Instant::now();
    let cases::Setup {
        mut sim,
        mut observer,
    } = setup;
    let mut scores = Scores::empty();
    scores.particles = sim.particles().len() as u64;
    scores.integrator = sim.params.integrator.name().to_string();
    let mut record = Record::open(config, out, observer.as_ref())?;
    let mut window =
        WindowStats::new(config.numerics.end_time * (1.0 - config.scoring.window_fraction));
    record.snapshot(&sim)?;
    let initial = *sim.stats();
    record.row(&sim, &initial, observer.as_mut())?;
    record.schedule_next_row(sim.time);
    step_to_end(
        config,
        &mut sim,
        observer.as_mut(),
        &mut record,
        &mut window,
        &mut scores,
        (started, progress),
    )?;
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
    count_the_run(&sim, &mut scores);
    scores.wall_s = started.elapsed().as_secs_f64();
    record.finish(config, &scores)?;
    Ok(RunReport {
        scores,
        core: sim.times,
        rebuilds: sim.rebuilds,
    })
}

/// The step loop: steps until `numerics.end_time` or `numerics.max_steps`, or until a verdict
/// (unstable, timeout, pruned) ends the run, recording rows, snapshots, the scoring window and the
/// progress (`clock`: the run's start and where to report).
fn step_to_end<const D: usize>(
    config: &Config,
    sim: &mut Simulation<D>,
    observer: &mut dyn cases::CaseObserver<D>,
    record: &mut Record,
    window: &mut WindowStats,
    scores: &mut Scores,
    clock: (Instant, Option<Progress>),
) -> Result<()> {
    let (started, progress) = clock;
    let end = config.numerics.end_time;
    let max_steps = config.numerics.max_steps;
    let max_wall = config.numerics.max_wall_s;
    let pressure_scale = config.pressure_scale();
    let pruning = !config.scoring.prune.is_empty();
    let mut last_progress = Instant::now();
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
        if let Some(reason) = instability(config, sim, &stats) {
            scores.status = Status::Unstable;
            scores.status_reason = reason;
            scores.status_time = Some(sim.time);
            record.row(sim, &stats, observer)?;
            break;
        }
        window.add(sim.time, sim.dt, &stats);
        if pruning {
            if let Some(verdict) = prune_verdict(config, window, sim) {
                scores.status = Status::Pruned;
                scores.status_reason = verdict.reason;
                scores.pruned_excess = Some(verdict.excess);
                scores.status_time = Some(sim.time);
                record.row(sim, &stats, observer)?;
                break;
            }
        }
        observer.after_step(sim, record.out.as_deref())?;
        record.snapshot(sim)?;
        if record.row_due(sim.time) || sim.time >= end {
            if window.contains(sim.time) {
                if let Some((noise, _)) = crate::sph::pressure_noise::rms(sim) {
                    window.add_pressure_noise(noise / pressure_scale);
                }
            }
            record.row(sim, &stats, observer)?;
            record.schedule_next_row(sim.time);
        }
        if let Some(report) = progress {
            if last_progress.elapsed().as_millis() >= 200 {
                report(sim.time);
                last_progress = Instant::now();
            }
        }
    }
    Ok(())
}

/// The run's counters into its scores: particles that left, evaluations, the time step's
/// branches, steps and simulated time.
fn count_the_run<const D: usize>(sim: &Simulation<D>, scores: &mut Scores) {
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
}

/// What a run writes as it goes: the rows of `timeseries.csv` (every `output.interval`; the
/// case samples its histories at every row whether or not rows are written, since its scores
/// come from them), the VTK snapshots (every `output.vtk_interval`) and, last, `summary.csv`.
struct Record {
    out: Option<std::path::PathBuf>,
    series: Option<Table>,
    vtk: Option<VtkSeries>,
    interval: f64,
    vtk_interval: f64,
    next_row: u64,
    next_vtk: u64,
    row: Vec<f64>,
}

impl Record {
    /// Opens the run's folder (when `out`): `config.toml`, and `timeseries.csv`'s header with
    /// the case's columns; an old `summary.csv` is removed first, so that a rerun into the same
    /// folder does not look finished.
    fn open<const D: usize>(
        config: &Config,
        out: Option<&Path>,
        observer: &dyn cases::CaseObserver<D>,
    ) -> Result<Self> {
        let series = match out {
            Some(dir) => {
                std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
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
        let vtk_interval = config.output.vtk_interval;
        let vtk = match out {
            Some(dir) if vtk_interval > 0.0 => Some(VtkSeries::new(dir, config.output.vtk_format)?),
            _ => None,
        };
        Ok(Self {
            out: out.map(Path::to_path_buf),
            series,
            vtk,
            interval: config.output.interval,
            vtk_interval,
            next_row: 0,
            next_vtk: 0,
            row: Vec::new(),
        })
    }

    /// Whether the next row of the time series is due at `t`.
    fn row_due(&self, t: f64) -> bool {
        t >= self.next_row as f64 * self.interval
    }

    /// A row of the time series at the current state (and the case's samples).
    fn row<const D: usize>(
        &mut self,
        sim: &Simulation<D>,
        stats: &StepStats,
        observer: &mut dyn cases::CaseObserver<D>,
    ) -> Result<()> {
        self.row.clear();
        self.row.extend([
            sim.time,
            stats.mean_density,
            stats.density_error_mean,
            stats.density_error_max,
            stats.div_rms,
            stats.kinetic_energy,
            sim.eos().gain_scale(),
        ]);
        observer.sample(sim, &mut self.row);
        if let Some(table) = &mut self.series {
            table.write_row(self.row.iter().map(|&v| num(v)))?;
        }
        Ok(())
    }

    /// The next row after one written at `t`: at the next whole interval.
    fn schedule_next_row(&mut self, t: f64) {
        self.next_row = (t / self.interval).floor() as u64 + 1;
    }

    /// A VTK snapshot when one is due.
    fn snapshot<const D: usize>(&mut self, sim: &Simulation<D>) -> Result<()> {
        if let Some(series) = &mut self.vtk {
            if sim.time >= self.next_vtk as f64 * self.vtk_interval {
                series.write(sim)?;
                self.next_vtk = (sim.time / self.vtk_interval).floor() as u64 + 1;
            }
        }
        Ok(())
    }

    /// The time series flushed and `summary.csv` written, last.
    fn finish(&mut self, config: &Config, scores: &Scores) -> Result<()> {
        let Some(dir) = &self.out else {
            return Ok(());
        };
        if let Some(table) = self.series.as_mut() {
            table.flush()?;
        }
        write_csv_atomic(
            &dir.join("summary.csv"),
            &summary_header(&[]),
            &[summary_row(&config.run_id(), &[], scores)],
        )
    }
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

/// The pool a run or a study runs on: `threads` workers (default: all cores).
pub fn thread_pool(threads: Option<usize>) -> Result<rayon::ThreadPool> {
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        b = b.num_threads(n);
    }
    b.build()
        .map_err(|e| crate::input_error!("cannot start the thread pool: {e}"))
}
