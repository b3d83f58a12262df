//! The `pidsph` command line: parses arguments, calls the library, maps errors to exit codes
//! (0 success, 2 bad input, 1 anything else).

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use pidsph::config::{
    leaf_paths, param_docs, parse_setting, Config, Setting, CASE_NAMES, EOS_NAMES,
    INTEGRATOR_NAMES, VISCOSITY_NAMES,
};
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
        /// The case: hydrostatic or dambreak.
        case: String,
        /// Equation of state (shorthand for --set eos.model=NAME): tait or pid.
        #[arg(long)]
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
    },
    /// List cases, equations of state, viscosity models and every parameter with its default.
    List {
        /// Only this case's parameters.
        case: Option<String>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match dispatch(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            let input = e.downcast_ref::<Error>().is_some_and(Error::is_input);
            ExitCode::from(if input { 2 } else { 1 })
        }
    }
}

fn dispatch(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Simulate {
            case,
            eos,
            settings,
            out,
            threads,
            quiet,
        } => simulate(&case, eos, &settings, out, threads, quiet),
        Command::List { case } => list(case.as_deref()),
    }
}

fn thread_pool(threads: Option<usize>) -> anyhow::Result<rayon::ThreadPool> {
    if threads == Some(0) {
        return Err(input_error!("--threads must be at least 1").into());
    }
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        builder = builder.num_threads(n);
    }
    Ok(builder.build()?)
}

fn simulate(
    case: &str,
    eos: Option<String>,
    settings: &[String],
    out: Option<PathBuf>,
    threads: Option<usize>,
    quiet: bool,
) -> anyhow::Result<()> {
    let mut parsed: Vec<Setting> = Vec::new();
    if let Some(name) = eos {
        parsed.push(Setting::new("eos.model", name));
    }
    for s in settings {
        parsed.push(parse_setting(s)?);
    }
    let config = Config::resolve(case, &parsed)?;
    let run_id = config.run_id();
    let out = out.unwrap_or_else(|| {
        PathBuf::from("results/simulate").join(format!("{}-{run_id}", config.case.name()))
    });
    let pool = thread_pool(threads)?;
    let end = config.numerics.end_time;
    let show_progress = !quiet && std::io::stderr().is_terminal();
    let report = move |t: f64| {
        if show_progress {
            eprint!("\r  t = {t:.3} / {end} s");
        }
    };
    let scores = pool.install(|| pidsph::run::run(&config, Some(&out), Some(&report)))?;
    if show_progress {
        eprintln!();
    }
    if !quiet {
        let fmt = |v: Option<f64>| v.map(|x| format!("{x:.4e}")).unwrap_or_else(|| "-".into());
        println!(
            "{} with {:?} EOS: {} ({})",
            config.case.name(),
            config.eos.model,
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
            "  div_rms {} 1/s  density_oscillation {}",
            fmt(scores.div_rms),
            fmt(scores.density_oscillation),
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
        println!("  wrote {}", out.display());
    }
    Ok(())
}

fn list(case: Option<&str>) -> anyhow::Result<()> {
    let cases: Vec<&str> = match case {
        Some(c) => {
            Config::defaults(c)?;
            vec![c]
        }
        None => CASE_NAMES.to_vec(),
    };
    println!("cases:              {}", CASE_NAMES.join(", "));
    println!("equations of state: {}", EOS_NAMES.join(", "));
    println!("viscosity models:   {}", VISCOSITY_NAMES.join(", "));
    println!("integrators:        {}", INTEGRATOR_NAMES.join(", "));
    for case in cases {
        let defaults = leaf_paths(&Config::defaults(case)?.to_table());
        println!("\nparameters of `{case}` (path = default [unit]: meaning):");
        for doc in param_docs(case) {
            let default = defaults
                .iter()
                .find(|(p, _)| p == doc.path)
                .map(|(_, v)| v.to_string())
                .unwrap_or_default();
            println!(
                "  {:<28} = {:<12} [{}] {}",
                doc.path, default, doc.unit, doc.meaning
            );
        }
    }
    Ok(())
}
