//! The `pidsph` command line: parses arguments, calls the library, maps errors to exit codes
//! (0 success, 2 bad input, 1 anything else).

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use pidsph::study::orchestrate::{Options, Shard};

use pidsph::config::eos_models::EQUATIONS_OF_STATE;
use pidsph::config::{
    leaf_paths, params, parse_setting, Config, Setting, CASE_NAMES, EOS_NAMES, INTEGRATOR_NAMES,
};
use pidsph::sph::{DensityDiffusion, Integrator, Viscosity};
use pidsph::{input_error, Error};

#[derive(Parser)]
#[command(
    name = "pidsph",
    version,
    about = "Weakly compressible SPH with a PID-controlled equation of state: simulate, study, tune",
    long_about = None
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run one simulation of a case and write its summary, time series and case files.
    Simulate {
        /// The case: hydrostatic (the paper's column), dambreak (the paper's 2D dam break),
        /// lobovsky (the dam break in the tank of Lobovsky et al. 2014) or spheric2 (SPHERIC
        /// test 2, the 3D dam break on a box); or a configuration file, such as a run's
        /// config.toml (or its run folder), which reproduces that run, run id included, with
        /// --eos and --set on top.
        case: String,
        /// Equation of state (shorthand for --set eos.model=NAME).
        #[arg(long, value_name = "NAME", long_help = eos_help())]
        eos: Option<String>,
        /// Set a parameter, `path=value` (TOML value; a bare word is a string). Repeatable.
        /// `pidsph list` shows every path.
        #[arg(long = "set", value_name = "PATH=VALUE")]
        settings: Vec<String>,
        /// Output folder (default results/simulate/<case>-<run_id>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads for the run (default: all cores). Results do not depend on it.
        #[arg(long)]
        threads: Option<usize>,
        /// Print nothing but errors.
        #[arg(long, short)]
        quiet: bool,
        /// Write into an --out folder of files pidsph did not write (overwriting its own names).
        #[arg(long)]
        force: bool,
    },
    /// Benchmark the core: particle-steps per second per core on the dam break and the
    /// hydrostatic column at several sizes, where the time goes, and memory per particle.
    Bench {
        /// Steps timed per configuration.
        #[arg(long, default_value_t = 300)]
        steps: u64,
        /// Steps run before timing (the dam break starts at rest).
        #[arg(long, default_value_t = 100)]
        warmup: u64,
        /// Equation of state to benchmark.
        #[arg(long, default_value = "pid")]
        eos: String,
        /// Only the default dam break, on 1 and 2 threads.
        #[arg(long)]
        quick: bool,
        /// The default dam break's whole run (to t = 1 s, as `pidsph simulate dambreak`) on 1
        /// and 2 threads: the figure a user sees, lists and rebuilds of the moving flow
        /// included (minutes a run).
        #[arg(long, conflicts_with_all = ["steps", "warmup", "quick", "case"])]
        whole_run: bool,
        /// Only this case's sizes: `dambreak` or `hydrostatic`.
        #[arg(long)]
        case: Option<String>,
        /// Repetitions of each measurement; the table gives the median and the best.
        #[arg(long, default_value_t = 3)]
        repeat: usize,
        /// 3: the three-dimensional core instead (columns of 10,000 to 1,000,000 particles and
        /// a 3D dam break; a step costs about eight times a 2D one: try `--steps 20 --warmup
        /// 5`).
        #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u8).range(2..=3))]
        dimensions: u8,
        /// Also measure the machine's ceilings (FMA loops in 4 and 8 lanes, a stream copy and
        /// triad, on one thread and two) and print each run's pair passes against them
        /// (docs/performance.md, "The roofline of the pair pass").
        #[arg(long)]
        roofline: bool,
    },
    /// Run a study (a sweep of many runs) from a study file; rerunning into the same folder
    /// resumes, skipping the runs already in its runs.csv.
    Run {
        /// The study file, e.g. studies/quick.toml.
        study: PathBuf,
        /// Output folder (default results/<study name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads (default: all cores). Results do not depend on it.
        #[arg(long)]
        threads: Option<usize>,
        /// Continue an interrupted study (the default behaviour; accepted for scripts).
        #[arg(long)]
        resume: bool,
        /// List the runs and their estimated cost without running them.
        #[arg(long)]
        dry_run: bool,
        /// Print nothing but errors and the final ranking.
        #[arg(long, short)]
        quiet: bool,
        /// Smoke mode: stop every run after this many steps.
        #[arg(long, value_name = "STEPS")]
        max_steps: Option<u64>,
        /// Do not draw the study's figures at the end.
        #[arg(long)]
        no_plots: bool,
        /// Write into an --out folder of files pidsph did not write (overwriting its own names).
        #[arg(long)]
        force: bool,
        /// Run again the runs that a previous invocation recorded as `failed`.
        #[arg(long)]
        retry_failed: bool,
        /// Run only shard K of N (1 <= K <= N) of the study, into shards/runs-K-of-N.csv; the
        /// runs are split deterministically, balanced by estimated cost. Inside a SLURM array task
        /// the shard comes from SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT.
        #[arg(long, value_name = "K/N")]
        shard: Option<String>,
    },
    /// Write a SLURM job-array script for a study (one shard per task) and a merge script that
    /// runs after it; with --submit, submit both with sbatch.
    Slurm {
        /// The study file.
        study: PathBuf,
        /// Output folder (default results/<study name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Array tasks (default: the number of runs, at most 16).
        #[arg(long)]
        shards: Option<usize>,
        /// SLURM partition.
        #[arg(long)]
        partition: Option<String>,
        /// Time limit of each task (SLURM format: 30, 02:00:00, 1-00, ...).
        #[arg(long)]
        time: Option<String>,
        /// CPUs per task: each task runs this many simulations at once.
        #[arg(long, default_value_t = 1)]
        cpus_per_task: usize,
        /// Submit the array and the merge with sbatch.
        #[arg(long)]
        submit: bool,
    },
    /// Combine the shard tables of a study folder into runs.csv; report missing and failed runs
    /// (exit code 1 while runs are missing: rerun the array to fill them).
    Merge {
        /// The study's output folder.
        folder: PathBuf,
        /// Do not draw the study's figures.
        #[arg(long)]
        no_plots: bool,
    },
    /// Follow the fluid particles that pass a point through a run's VTK snapshots (written with
    /// --set output.vtk_interval=...): each one's position, density, pressure and PID integral
    /// R_i at every snapshot, into <run>/trace-<name>.csv, and a figure of their K_i R_i (eq. 19)
    /// against time (trace-<name>.png/.svg).
    Trace {
        /// A run's folder (config.toml, particles.pvd, vtk/).
        run: PathBuf,
        /// The point (m, the particles' axes, z up in 3D), e.g. --at 2.35,0.5,0.021.
        #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
        at: Option<Vec<f64>>,
        /// Or a probe of the run's case by name: the point it samples (on a face, h into the
        /// fluid).
        #[arg(long, conflicts_with = "at")]
        probe: Option<String>,
        /// Trace the particles within this distance of the point (m; default the run's h).
        #[arg(long)]
        radius: Option<f64>,
        /// From this time (s)...
        #[arg(long)]
        from: f64,
        /// ...to this one (s): a particle is traced when it is near the point at a snapshot
        /// in between.
        #[arg(long)]
        to: f64,
        /// The name in the files written (default: the probe's name, or `point`).
        #[arg(long)]
        name: Option<String>,
        /// Trace the wall particles near the point instead of the fluid.
        #[arg(long)]
        walls: bool,
    },
    /// Draw the figures (PNG and SVG, into <folder>/figures) of a study folder or a run folder.
    Plot {
        /// A study's output folder (runs.csv) or one run's folder (timeseries.csv).
        folder: PathBuf,
    },
    /// Write <folder>/report.html: one self-contained page (works offline) with the study's
    /// definition, a summary, the runs table sortable by any column, a section per run and every
    /// figure; a damaged or partial folder gets a page that says what is missing.
    Report {
        /// A study's output folder (runs.csv, study.toml) or one run's folder (summary.csv).
        folder: PathBuf,
        /// Print nothing but errors.
        #[arg(long, short)]
        quiet: bool,
    },
    /// Predict where the PID equation of state is linearly stable (docs/stability.md): for a
    /// case, a map of the (K_i, K_d) plane written as CSV; for a study file, the prediction for
    /// every run of the sweep, written next to its runs.csv.
    Stability {
        /// A case (hydrostatic, dambreak, lobovsky) or a study file (*.toml).
        target: String,
        /// Equation of state, for a case (shorthand for --set eos.model=NAME).
        #[arg(long)]
        eos: Option<String>,
        /// Set a parameter of the case, `path=value`. Repeatable.
        #[arg(long = "set", value_name = "PATH=VALUE")]
        settings: Vec<String>,
        /// Range of eos.ki_factor of the map, MIN:MAX (log-spaced).
        #[arg(long, default_value = "0.01:100", value_name = "MIN:MAX")]
        ki: String,
        /// Range of eos.kd_factor of the map, MIN:MAX (log-spaced).
        #[arg(long, default_value = "0.01:100", value_name = "MIN:MAX")]
        kd: String,
        /// Points per axis of the map.
        #[arg(long, default_value_t = 41)]
        points: usize,
        /// Output folder (default results/stability-<case>, or the study's folder).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// List cases, equations of state, viscosity models and every parameter with its default.
    List {
        /// Only this case's parameters.
        case: Option<String>,
        /// Print the score columns of `summary.csv` and `runs.csv` (Markdown) instead.
        #[arg(long, conflicts_with = "markdown")]
        scores: bool,
        /// Print every case's parameters as Markdown (docs/parameters.md) instead.
        #[arg(long)]
        markdown: bool,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match dispatch(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // Our errors already carry their cause in their text; others show their chain.
            let ours = e.downcast_ref::<Error>();
            let text = match ours {
                Some(inner) => inner.to_string(),
                None => format!("{e:#}"),
            };
            eprintln!("error: {}", shortened_lines(&text));
            let input = ours.is_some_and(Error::is_input);
            ExitCode::from(if input { 2 } else { 1 })
        }
    }
}

/// The longest line of an error message; longer ones are cut with an ellipsis.
const MAX_ERROR_LINE: usize = 400;

/// `text` with every line longer than [`MAX_ERROR_LINE`] characters cut.
fn shortened_lines(text: &str) -> String {
    text.lines()
        .map(|line| {
            if line.chars().count() > MAX_ERROR_LINE {
                let cut: String = line.chars().take(MAX_ERROR_LINE).collect();
                format!("{cut}...")
            } else {
                line.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// One arm per command-line verb, each destructuring its options and handing them to the
/// function that does the work: long because the CLI has ten verbs, not because it does much.
fn dispatch(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Simulate {
            case,
            eos,
            settings,
            out,
            threads,
            quiet,
            force,
        } => simulate(&case, eos, &settings, out, threads, quiet, force),
        Command::List { scores: true, .. } => {
            print!("{}", pidsph::scores::columns::markdown_table());
            Ok(())
        }
        Command::List { markdown: true, .. } => {
            print!("{}", pidsph::config::params::markdown());
            Ok(())
        }
        Command::List { case, .. } => list(case.as_deref()),
        Command::Stability {
            target,
            eos,
            settings,
            ki,
            kd,
            points,
            out,
        } => stability(&target, eos, &settings, (&ki, &kd), points, out),
        Command::Run {
            study,
            out,
            threads,
            resume: _,
            dry_run,
            quiet,
            max_steps,
            no_plots,
            shard,
            force,
            retry_failed,
        } => run_command(
            &study,
            Options {
                out,
                threads,
                dry_run,
                quiet,
                max_steps,
                shard: None,
                force,
                retry_failed,
            },
            shard,
            no_plots,
        ),
        Command::Slurm {
            study,
            out,
            shards,
            partition,
            time,
            cpus_per_task,
            submit,
        } => slurm(&study, out, shards, partition, time, cpus_per_task, submit),
        Command::Merge { folder, no_plots } => merge(&folder, no_plots),
        Command::Plot { folder } => plot(&folder, false),
        Command::Trace {
            run,
            at,
            probe,
            radius,
            from,
            to,
            name,
            walls,
        } => trace(&run, at, probe, radius, (from, to), name, walls),
        Command::Report { folder, quiet } => write_report(&folder, quiet),
        Command::Bench {
            steps,
            warmup,
            eos,
            quick,
            whole_run,
            case,
            repeat,
            dimensions,
            roofline,
        } => {
            // The whole run: every step from the start, to the case's end time.
            let (warmup, steps) = if whole_run {
                (0, None)
            } else {
                (warmup, Some(steps))
            };
            Ok(pidsph::bench::run(&pidsph::bench::BenchOptions {
                steps,
                warmup,
                eos: &eos,
                quick: quick || whole_run,
                only_case: case.as_deref(),
                repeat,
                dimensions: usize::from(dimensions),
                roofline,
            })?)
        }
    }
}

/// `pidsph run`: the study (its shard from `--shard` or SLURM's environment), then its figures
/// and report unless `--no-plots` or a shard (whose figures would show a part of the study:
/// the merge draws them).
fn run_command(
    study: &std::path::Path,
    mut options: Options,
    shard: Option<String>,
    no_plots: bool,
) -> anyhow::Result<()> {
    check_threads(options.threads)?;
    options.shard = match shard {
        Some(text) => Some(Shard::parse(&text)?),
        None => Shard::from_slurm_env()?,
    };
    let sharded = options.shard.is_some();
    let quiet = options.quiet;
    match run_study(study, options)? {
        Some(folder) if !no_plots && !sharded => {
            plot(&folder, quiet)?;
            write_report(&folder, quiet)
        }
        _ => Ok(()),
    }
}

/// `pidsph trace`: the particles near a point or probe followed over a run's snapshots, and
/// what they carry at the point over `span`.
fn trace(
    run: &std::path::Path,
    at: Option<Vec<f64>>,
    probe: Option<String>,
    radius: Option<f64>,
    span: (f64, f64),
    name: Option<String>,
    walls: bool,
) -> anyhow::Result<()> {
    let name = name
        .or_else(|| probe.clone())
        .unwrap_or_else(|| "point".into());
    let traced = pidsph::trace::run(run, &name, at, probe.as_deref(), radius, span, walls)?;
    println!(
        "{} particles traced over {} snapshots: {}",
        traced.trace.samples.len(),
        traced.trace.times.len(),
        traced
            .written
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    if let Some(a) = traced.at_point {
        println!(
            "at the point from {} to {} s ({:.1} particles within the radius): pressure {:.0} Pa, of it K_i R {:.0} Pa; density error {:.3e}",
            span.0, span.1, a.particles, a.pressure, a.integral_pressure, a.density_error
        );
    }
    Ok(())
}

/// The most worker threads `--threads` may ask for.
const MAX_THREADS: usize = 1024;

/// The largest `pidsph stability --points` (the map has points^2 rows).
const MAX_MAP_POINTS: usize = 2000;

/// Checks `--threads`: at least 1, at most [`MAX_THREADS`].
fn check_threads(threads: Option<usize>) -> anyhow::Result<()> {
    match threads {
        Some(0) => Err(input_error!("--threads must be at least 1").into()),
        Some(n) if n > MAX_THREADS => {
            Err(input_error!("--threads {n} is more than the limit of {MAX_THREADS}").into())
        }
        _ => Ok(()),
    }
}

fn thread_pool(threads: Option<usize>) -> anyhow::Result<rayon::ThreadPool> {
    check_threads(threads)?;
    Ok(pidsph::run::thread_pool(threads)?)
}

/// The configuration of `case` with `--eos` and `--set` applied.
/// The configuration of `pidsph simulate CASE`: a case's defaults, or a configuration file's
/// settings where `case` names a `.toml` file (a run's `config.toml` reproduces the run), then
/// `--eos` and the `--set` list over them.
fn case_config(case: &str, eos: Option<String>, settings: &[String]) -> anyhow::Result<Config> {
    let mut parsed: Vec<Setting> = Vec::new();
    let mut case = case.to_string();
    let folder_config = Path::new(&case).join("config.toml");
    if case.ends_with(".toml") || Path::new(&case).is_file() || folder_config.is_file() {
        let path = if folder_config.is_file() {
            folder_config
        } else {
            PathBuf::from(&case)
        };
        let (name, from_file) = Config::file_settings(&path).map_err(|e| {
            input_error!(
                "{e} (give a case, {}, or a configuration file such as a run's config.toml)",
                CASE_NAMES.join(", ")
            )
        })?;
        case = name;
        parsed.extend(from_file);
    }
    if let Some(name) = eos {
        parsed.push(Setting::new("eos.model", name));
    }
    for s in settings {
        parsed.push(parse_setting(s)?);
    }
    Ok(Config::resolve(&case, &parsed)?)
}

fn simulate(
    case: &str,
    eos: Option<String>,
    settings: &[String],
    out: Option<PathBuf>,
    threads: Option<usize>,
    quiet: bool,
    force: bool,
) -> anyhow::Result<()> {
    let config = case_config(case, eos, settings)?;
    let run_id = config.run_id();
    let out = out.unwrap_or_else(|| {
        PathBuf::from("results/simulate").join(format!("{}-{run_id}", config.case.name()))
    });
    let pool = thread_pool(threads)?;
    pidsph::output::claim_folder(&out, force)?;
    if let Some(note) = config.integrator_note() {
        if !quiet || note.starts_with("warning") {
            eprintln!("{note}");
        }
    }
    let end = config.numerics.end_time;
    let show_progress = !quiet && std::io::stderr().is_terminal();
    let report = move |t: f64| {
        if show_progress {
            eprint!("\r  t = {t:.3} / {end} s");
        }
    };
    let run = pool.install(|| pidsph::run::run_with_report(&config, Some(&out), Some(&report)))?;
    if show_progress {
        eprintln!();
    }
    if !quiet {
        print_run(&config, &run);
        println!("  wrote {}", out.display());
    }
    Ok(())
}

/// A run's verdict, its main scores, its cost and where its time went, for a person.
fn print_run(config: &Config, run: &pidsph::run::RunReport) {
    let scores = &run.scores;
    let fmt = |v: Option<f64>| v.map(|x| format!("{x:.4e}")).unwrap_or_else(|| "-".into());
    println!(
        "{} with {} EOS: {} ({})",
        config.case.name(),
        config.eos.model.name(),
        scores.status.as_str(),
        if scores.status_reason.is_empty() {
            format!("t = {:.3} s", scores.sim_time)
        } else {
            scores.status_reason.clone()
        }
    );
    println!(
        "  mean_density_offset {}  density_error_mean {}  density_error_max {}",
        fmt(scores.mean_density_offset),
        fmt(scores.density_error_mean),
        fmt(scores.density_error_max)
    );
    println!(
        "  div_rms {} 1/s  density_oscillation {}  grid_noise {}",
        fmt(scores.div_rms),
        fmt(scores.density_oscillation),
        fmt(scores.grid_noise),
    );
    match config.case.name() {
        "hydrostatic" => println!("  pressure_error {}", fmt(scores.pressure_error)),
        _ => println!(
            "  front_error {} (Koshizuka & Oka 1996)  front_error_mm {} (Martin & Moyce 1952)",
            fmt(scores.front_error),
            fmt(scores.front_error_mm)
        ),
    }
    let particle_steps = scores.particles as f64 * scores.steps as f64;
    println!(
        "  {} particles, {} steps, mean dt {:.3e} s, {:.2} s wall, {:.3e} particle-steps/s",
        scores.particles,
        scores.steps,
        scores.mean_dt,
        scores.wall_s,
        particle_steps / scores.wall_s.max(1e-9)
    );
    println!(
        "  dt set by: acoustic CFL h/c {:.1}%, force CFL sqrt(h/|a|) {:.1}%, diffusive (K_d, viscosity) {:.1}% of steps",
        100.0 * scores.dt_acoustic_share,
        100.0 * scores.dt_force_share,
        100.0 * scores.dt_diffusive_share
    );
    if scores.particles_left > 0 {
        println!(
            "  {} fluid particle(s) left the tank over its walls (removed, not scored), the first at t = {:.3} s",
            scores.particles_left,
            scores.first_left_time.unwrap_or(0.0)
        );
    }
    let wall = scores.wall_s.max(1e-9);
    let share = |d: std::time::Duration| 100.0 * d.as_secs_f64() / wall;
    println!(
        "  time: neighbours {:.1}% ({} rebuilds), density {:.1}%, forces {:.1}%, integration {:.1}%, set-up/observers/output {:.1}%",
        share(run.core.neighbours),
        run.rebuilds,
        share(run.core.density_pass),
        share(run.core.force_pass),
        share(run.core.integration),
        100.0 * run.outside_core_s() / wall
    );
}

/// `MIN:MAX`, both positive, for the option `--{name}`.
fn parse_range(name: &str, text: &str) -> anyhow::Result<(f64, f64)> {
    let parsed = text
        .split_once(':')
        .and_then(|(a, b)| Some((a.trim().parse::<f64>().ok()?, b.trim().parse::<f64>().ok()?)));
    match parsed {
        Some((lo, hi)) if lo > 0.0 && hi >= lo && hi.is_finite() => Ok((lo, hi)),
        _ => Err(input_error!(
            "--{name} {text}: expected MIN:MAX with 0 < MIN <= MAX, for example 0.01:100"
        )
        .into()),
    }
}

fn stability(
    target: &str,
    eos: Option<String>,
    settings: &[String],
    (ki, kd): (&str, &str),
    points: usize,
    out: Option<PathBuf>,
) -> anyhow::Result<()> {
    use pidsph::stability::{map, map_columns, predict};
    let ki = parse_range("ki", ki)?;
    let kd = parse_range("kd", kd)?;
    if points == 0 || points > MAX_MAP_POINTS {
        return Err(input_error!(
            "--points {points} must be from 1 to {MAX_MAP_POINTS} (the map has points^2 rows)"
        )
        .into());
    }
    if target.ends_with(".toml") {
        if eos.is_some() || !settings.is_empty() {
            return Err(input_error!(
                "--eos and --set apply to a case; a study's runs come from its file"
            )
            .into());
        }
        let path = Path::new(target);
        let text = std::fs::read_to_string(path)
            .map_err(|e| input_error!("{}: cannot read the study: {e}", path.display()))?;
        let study = pidsph::study::definition::parse(path, &text)?;
        let out = out.unwrap_or_else(|| PathBuf::from("results").join(study.file.name.get_ref()));
        let runs = pidsph::study::expand(&study, &text)?;
        std::fs::create_dir_all(&out)?;
        let columns = pidsph::study::expand::varied_paths(&study);
        pidsph::study::predict::write_predictions(&out, &columns, &runs)?;
        let stable = runs.iter().filter(|r| predict(&r.config).stable()).count();
        println!(
            "{} of {} runs predicted stable; wrote {}",
            stable,
            runs.len(),
            out.join("stability.csv").display()
        );
        return Ok(());
    }
    let config = case_config(target, eos, settings)?;
    let p = predict(&config);
    println!(
        "{} (lowest mode k = {:.4} 1/m, c = {:.3} m/s, h = {:.4e} m, viscosity nu = {:.3e} m^2/s):",
        config.case.name(),
        p.k,
        p.c,
        p.h,
        p.nu
    );
    println!(
        "  {}: K_i = {:.4e} m^2/s^3, K_d = {:.4e} m^2/s; margin (a2 a1 / a0) {:.3}, growth rate {:.4e} 1/s: {}",
        config.eos.model.name(),
        p.ki,
        p.kd,
        p.margin,
        p.growth_rate,
        if p.stable() { "stable" } else { "UNSTABLE" }
    );
    println!(
        "  stable while eos.ki_factor < {:.4} at eos.kd_factor = {}; the integral removes an offset at {:.3} 1/s",
        p.ki_factor_critical(),
        config.eos.kd_factor,
        p.settling_rate
    );
    let out =
        out.unwrap_or_else(|| PathBuf::from(format!("results/stability-{}", config.case.name())));
    std::fs::create_dir_all(&out)?;
    let path = out.join("stability.csv");
    pidsph::output::write_csv_atomic(&path, &map_columns(), map(&config, ki, kd, points))?;
    println!(
        "  map of {points} x {points} gains written to {}",
        path.display()
    );
    Ok(())
}

/// `--eos`'s help: every equation of state of the list, with its meaning.
fn eos_help() -> String {
    let models: Vec<String> = EQUATIONS_OF_STATE
        .iter()
        .map(|m| format!("  {}: {}", m.name, m.meaning))
        .collect();
    format!(
        "Equation of state (shorthand for --set eos.model=NAME), one of:\n{}\n(docs/eos.md)",
        models.join("\n")
    )
}

fn list(case: Option<&str>) -> anyhow::Result<()> {
    use std::fmt::Write as _;
    let cases: Vec<&str> = match case {
        Some(c) => {
            Config::defaults(c)?;
            vec![c]
        }
        None => CASE_NAMES.to_vec(),
    };
    let mut text = String::new();
    writeln!(text, "cases:              {}", CASE_NAMES.join(", "))?;
    writeln!(text, "equations of state: {}", EOS_NAMES.join(", "))?;
    for model in EQUATIONS_OF_STATE {
        writeln!(text, "  {:<18}{}", model.name, model.meaning)?;
    }
    writeln!(text, "viscosity models:   {}", Viscosity::NAMES.join(", "))?;
    for &name in Viscosity::NAMES {
        let meaning = Viscosity::meaning_of(name).unwrap_or_default();
        writeln!(text, "  {name:<18}{meaning}")?;
    }
    writeln!(
        text,
        "density diffusion:  {}",
        DensityDiffusion::NAMES.join(", ")
    )?;
    for &name in DensityDiffusion::NAMES {
        let meaning = DensityDiffusion::meaning_of(name).unwrap_or_default();
        writeln!(text, "  {name:<18}{meaning}")?;
    }
    writeln!(text, "integrators:        {}", INTEGRATOR_NAMES.join(", "))?;
    for &integrator in Integrator::ALL {
        writeln!(text, "  {:<18}{}", integrator.name(), integrator.meaning())?;
    }
    for case in cases {
        let defaults = leaf_paths(&Config::defaults(case)?.to_table());
        writeln!(
            text,
            "\nparameters of `{case}` (path = default [unit]: meaning):"
        )?;
        for param in params(case) {
            let default = defaults
                .iter()
                .find(|(p, _)| p == param.path)
                .map(|(_, v)| v.to_string())
                .unwrap_or_default();
            let mut notes = Vec::new();
            let valid = param.bound.words();
            if !valid.is_empty() {
                notes.push(format!("valid: {valid}"));
            }
            let readers = param.readers();
            if !readers.is_empty() {
                notes.push(format!("read by: {readers}"));
            }
            let notes = if notes.is_empty() {
                String::new()
            } else {
                format!(" ({})", notes.join("; "))
            };
            writeln!(
                text,
                "  {:<28} = {:<12} [{}] {}{notes}",
                param.path, default, param.unit, param.meaning
            )?;
        }
    }
    print_to_pipe(&text)
}

/// Writes `text` to standard output; a reader that closed the pipe (`pidsph list | head`) has
/// taken what it wanted, so a broken pipe is not an error.
fn print_to_pipe(text: &str) -> anyhow::Result<()> {
    use std::io::Write as _;
    match std::io::stdout().lock().write_all(text.as_bytes()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e.into()),
        _ => Ok(()),
    }
}

fn plot(folder: &Path, quiet: bool) -> anyhow::Result<()> {
    if !folder.is_dir() {
        return Err(input_error!("{}: no such folder", folder.display()).into());
    }
    let written = pidsph::plot::plot_folder(folder)?;
    if !quiet {
        println!(
            "{} figures (PNG and SVG) in {}",
            written.len(),
            folder.join("figures").display()
        );
    }
    Ok(())
}

fn write_report(folder: &Path, quiet: bool) -> anyhow::Result<()> {
    let path = pidsph::report::write(folder)?;
    if !quiet {
        println!("report: {}", path.display());
    }
    Ok(())
}

fn slurm(
    study_path: &Path,
    out: Option<PathBuf>,
    shards: Option<usize>,
    partition: Option<String>,
    time: Option<String>,
    cpus_per_task: usize,
    submit: bool,
) -> anyhow::Result<()> {
    let text = std::fs::read_to_string(study_path)
        .map_err(|e| input_error!("{}: cannot read the study: {e}", study_path.display()))?;
    let study = pidsph::study::definition::parse(study_path, &text)?;
    if study.file.optimise.is_some() {
        return Err(input_error!(
            "{}: an optimisation runs its evaluations in sequence of generations; run it on one allocated node (README: cluster users)",
            study_path.display()
        )
        .into());
    }
    let runs = pidsph::study::expand(&study, &text)?;
    if let Some(n) = shards {
        if n > runs.len() {
            return Err(input_error!(
                "--shards {n} is more than the study's {} runs (a task would have nothing to do)",
                runs.len()
            )
            .into());
        }
    }
    let name = study.file.name.get_ref().clone();
    let out = out.unwrap_or_else(|| PathBuf::from("results").join(&name));
    let options = pidsph::study::slurm::SlurmOptions {
        out: out.clone(),
        shards: shards.unwrap_or(runs.len().clamp(1, 16)),
        partition,
        time,
        cpus_per_task,
    };
    let scripts = pidsph::study::slurm::write_scripts(study_path, &name, &options)?;
    println!(
        "study `{name}`: {} runs in {} array tasks; wrote {} and {}",
        runs.len(),
        options.shards,
        scripts.array.display(),
        scripts.merge.display()
    );
    if submit {
        let (array, merge) = pidsph::study::slurm::submit(&scripts)?;
        println!(
            "submitted array job {array} and merge job {merge} (after the array); results in {}",
            out.display()
        );
    } else {
        println!(
            "submit with: jobid=$(sbatch --parsable {}) && sbatch --dependency=afterany:$jobid {}",
            scripts.array.display(),
            scripts.merge.display()
        );
    }
    Ok(())
}

fn merge(folder: &Path, no_plots: bool) -> anyhow::Result<()> {
    let report = pidsph::study::merge::merge(folder)?;
    println!(
        "merged {} tables into {}: {} of {} runs ({} failed, {} unstable)",
        report.tables.len(),
        folder.join("runs.csv").display(),
        report.present,
        report.total,
        report.failed.len(),
        report.unstable
    );
    for (id, why) in &report.failed {
        println!("  failed {id}: {why}");
    }
    if !report.duplicates.is_empty() {
        println!(
            "  {} runs were in more than one shard table (kept once): {}",
            report.duplicates.len(),
            report.duplicates.join(" ")
        );
    }
    if !report.complete() {
        let list: Vec<String> = report
            .missing
            .iter()
            .map(|(k, id)| format!("#{k} {id}"))
            .collect();
        anyhow::bail!(
            "{} of {} runs missing ({}); rerun the array (or `pidsph run` into {}) to fill only those",
            report.missing.len(),
            report.total,
            list.join(", "),
            folder.display()
        );
    }
    if !no_plots {
        plot(folder, false)?;
        write_report(folder, false)?;
    }
    Ok(())
}

/// Runs a study; returns its output folder (none for a dry run).
fn run_study(study: &std::path::Path, options: Options) -> anyhow::Result<Option<PathBuf>> {
    use pidsph::study::orchestrate::{ranked, run_parsed};
    let dry_run = options.dry_run;
    let text = std::fs::read_to_string(study)
        .map_err(|e| input_error!("{}: cannot read the study: {e}", study.display()))?;
    let parsed = pidsph::study::definition::parse(study, &text)?;
    if parsed.file.optimise.is_some() {
        let outcome = pidsph::study::optimise::run_optimisation(&parsed, &text, &options)?;
        report_optimisation(&outcome, dry_run)?;
        return Ok((!dry_run).then_some(outcome.out));
    }
    let outcome = run_parsed(&parsed, &text, &options)?;
    if dry_run {
        return Ok(None);
    }
    let status = outcome.header.iter().position(|h| h == "status");
    let count = |s: &str| {
        outcome
            .rows
            .iter()
            .filter(|r| status.and_then(|k| r.cells.get(k)).map(String::as_str) == Some(s))
            .count()
    };
    println!(
        "{} runs ({} resumed): {} ok, {} noisy, {} unstable, {} timeout, {} failed, {} pruned; table {}",
        outcome.rows.len(),
        outcome.resumed,
        count("ok"),
        count("noisy"),
        count("unstable"),
        count("timeout"),
        count("failed"),
        count("pruned"),
        outcome.table.display()
    );
    let varied: Vec<&String> = outcome.header[1..]
        .iter()
        .take_while(|h| h.as_str() != "status")
        .collect();
    println!("best runs (objective, lower is better):");
    for row in ranked(&outcome.rows).into_iter().take(5) {
        let values: Vec<String> = varied
            .iter()
            .enumerate()
            .map(|(k, name)| format!("{name}={}", row.cells[k + 1]))
            .collect();
        println!(
            "  {}  {}  {}",
            row.objective
                .map(|o| format!("{o:.4e}"))
                .unwrap_or_else(|| "-".into()),
            row.run_id,
            values.join(" ")
        );
    }
    if let Some(best) = ranked(&outcome.rows).first() {
        print_against_reference(&outcome.out, &best.run_id);
    }
    for line in &outcome.confounded {
        println!("confounded: {line} across this study's runs");
    }
    for line in &outcome.same_physics {
        println!("same physics: {line}");
    }
    for line in &outcome.unscored {
        println!("unscored: {line}: a constraint of [scoring] those runs cannot be ranked on, so they rank last");
    }
    Ok(Some(outcome.out))
}

/// Prints every parameter in which a study's run differs from its reference run (from the two
/// folders' `config.toml`), when the study has one.
fn print_against_reference(out: &Path, run_id: &str) {
    let differences = pidsph::config::compare::folder_differences(
        &out.join("runs").join(run_id),
        &out.join("reference"),
    );
    if let Some(differences) = differences {
        println!(
            "best run {run_id} against the reference (run / reference): {}",
            pidsph::config::compare::describe(&differences)
        );
    }
}

fn report_optimisation(o: &pidsph::study::optimise::Outcome, dry_run: bool) -> anyhow::Result<()> {
    if dry_run {
        return Ok(());
    }
    let best = &o.history[o.best];
    let values = |v: &[f64]| {
        o.parameters
            .iter()
            .zip(v)
            .map(|(p, x)| format!("{p}={x:.4}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    println!(
        "{} evaluations ({} runs from the table); best objective {:.4e} at evaluation {}: {}",
        o.history.len(),
        o.cached_runs,
        best.objective,
        o.best + 1,
        values(&best.values)
    );
    let screened = o.history.iter().filter(|e| e.screened).count();
    if screened > 0 {
        println!(
            "screening: {screened} evaluations at the cheaper fidelity, {} confirmed at the study's; the best is a confirmed one",
            o.history.len() - screened
        );
    }
    match &o.baseline {
        Some(b) => println!(
            "base configuration ({}): objective {:.4e}; the optimum is {}",
            values(&b.values),
            b.objective,
            if best.objective < b.objective {
                format!(
                    "{:.3} times lower",
                    b.objective / best.objective.max(f64::MIN_POSITIVE)
                )
            } else {
                "no better: the base values are as good as any found".to_string()
            }
        ),
        None => println!("the base configuration's values lie outside the bounds"),
    }
    for id in &best.run_ids {
        print_against_reference(&o.out, id);
    }
    println!(
        "wrote {} (history.csv, best.toml, runs.csv)",
        o.out.display()
    );
    Ok(())
}
