//! Runs a study: its runs fanned over a rayon pool, each row of `runs.csv` appended and flushed
//! as its run completes, resumable after any crash, one process per folder.
//!
//! Output folder (DESIGN.md): `study.toml` (the study as run), `runs.csv` (one row per run:
//! `run_id`, the varied parameters, the scores), `runs/<run_id>/` (each run's files), and for a
//! study with a reference run `reference/` (`super::reference`).

use std::collections::{BTreeMap, HashSet};
use std::fs;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;

use super::definition::{parse, Study};
use super::expand::{describe, expand, varied_paths, RunSpec};
use super::predict::write_predictions;
use super::progress::Reporter;
use super::reference::{self, Reference};
use super::table::{
    append_row, cells_of, open_table, read_existing, scores_from_cells, table_header, Lock,
};
use crate::config::compare::{config_differences, confounded_lines, Difference};
use crate::config::{fnv_hex, Config};
use crate::error::{Error, Result};
use crate::input_error;
use crate::output::{write_csv_atomic, write_text_atomic};
use crate::run::{run, thread_pool};
use crate::scores::{Scores, Status};

/// How to run a study.
#[derive(Debug, Clone, Default)]
pub struct Options {
    /// Output folder (default `results/<study name>`).
    pub out: Option<PathBuf>,
    /// Worker threads (default: all cores).
    pub threads: Option<usize>,
    /// List the runs and their estimated cost; run nothing.
    pub dry_run: bool,
    /// No progress lines.
    pub quiet: bool,
    /// Smoke mode: every run stops after this many steps (`numerics.max_steps`).
    pub max_steps: Option<u64>,
    /// Run only this shard's part of the study, into its own table (`--shard`, SLURM arrays).
    pub shard: Option<Shard>,
    /// Write into an output folder that is not one of ours ([`crate::output::claim_folder`]).
    pub force: bool,
    /// Run again the runs a previous invocation recorded as `failed`.
    pub retry_failed: bool,
}

/// The rows of a table without those of `failed` runs (`--retry-failed`), when `retry`.
pub(crate) fn retrying(
    rows: BTreeMap<String, Vec<String>>,
    header: &[String],
    retry: bool,
) -> BTreeMap<String, Vec<String>> {
    let status = header.iter().position(|h| h == "status");
    match (retry, status) {
        (true, Some(k)) => rows
            .into_iter()
            .filter(|(_, cells)| cells.get(k).map(String::as_str) != Some("failed"))
            .collect(),
        _ => rows,
    }
}

/// One of `count` deterministic, cost-balanced parts of a study (`index` from 0).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    /// `K/N` with `1 <= K <= N` (the option `--shard`).
    pub fn parse(text: &str) -> Result<Shard> {
        let parsed = text.split_once('/').and_then(|(k, n)| {
            Some((
                k.trim().parse::<usize>().ok()?,
                n.trim().parse::<usize>().ok()?,
            ))
        });
        match parsed {
            Some((k, n)) if n >= 1 && (1..=n).contains(&k) => Ok(Shard {
                index: k - 1,
                count: n,
            }),
            _ => Err(input_error!(
                "--shard {text}: expected K/N with 1 <= K <= N, for example 2/4"
            )),
        }
    }

    /// The shard of a SLURM array task: `SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN` of
    /// `SLURM_ARRAY_TASK_COUNT`, when those are set.
    pub fn from_slurm_env() -> Result<Option<Shard>> {
        let var = |name: &str| std::env::var(name).ok();
        let (Some(id), Some(count)) = (var("SLURM_ARRAY_TASK_ID"), var("SLURM_ARRAY_TASK_COUNT"))
        else {
            return Ok(None);
        };
        let number = |name: &str, v: &str| {
            v.trim()
                .parse::<usize>()
                .map_err(|_| input_error!("{name} = `{v}` is not a task number"))
        };
        let id = number("SLURM_ARRAY_TASK_ID", &id)?;
        let count = number("SLURM_ARRAY_TASK_COUNT", &count)?;
        let min = match var("SLURM_ARRAY_TASK_MIN") {
            Some(m) => number("SLURM_ARRAY_TASK_MIN", &m)?,
            None => 0,
        };
        match id.checked_sub(min) {
            Some(index) if index < count => Ok(Some(Shard { index, count })),
            _ => Err(input_error!(
                "SLURM_ARRAY_TASK_ID {id} is not within the array (min {min}, count {count}); pidsph slurm writes arrays 0..N-1"
            )),
        }
    }

    /// `K-of-N` (K from 1), for file names.
    pub fn tag(&self) -> String {
        format!("{}-of-{}", self.index + 1, self.count)
    }

    /// The shard's table inside the study folder.
    pub fn table(&self, out: &Path) -> PathBuf {
        out.join("shards").join(format!("runs-{}.csv", self.tag()))
    }
}

/// The runs of each of `count` shards: longest estimated cost first, each to the shard with the
/// least cost so far (ties to the lowest shard), so shards finish together; deterministic.
pub fn assign_shards(costs: &[f64], count: usize) -> Vec<Vec<usize>> {
    let mut order: Vec<usize> = (0..costs.len()).collect();
    order.sort_by(|&a, &b| costs[b].total_cmp(&costs[a]).then(a.cmp(&b)));
    let mut load = vec![0.0_f64; count];
    let mut shards = vec![Vec::new(); count];
    for k in order {
        let target = (0..count)
            .min_by(|&a, &b| load[a].total_cmp(&load[b]).then(a.cmp(&b)))
            .unwrap_or(0);
        load[target] += costs[k];
        shards[target].push(k);
    }
    for s in &mut shards {
        s.sort_unstable();
    }
    shards
}

/// One finished run, as in `runs.csv`.
#[derive(Debug, Clone)]
pub struct Row {
    pub index: usize,
    pub run_id: String,
    pub cells: Vec<String>,
    /// The study's objective, when the run has one (lower is better).
    pub objective: Option<f64>,
}

/// What a study run did.
#[derive(Debug, Clone)]
pub struct Outcome {
    pub out: PathBuf,
    /// The table written: `runs.csv`, or a shard's `shards/runs-K-of-N.csv`.
    pub table: PathBuf,
    pub total: usize,
    /// Runs already in `runs.csv` from an earlier, interrupted invocation.
    pub resumed: usize,
    /// The table, in study order.
    pub rows: Vec<Row>,
    pub header: Vec<String>,
    /// The parameters that change together across the study's runs, one line a group
    /// (`config::compare::confounded_lines`): comparisons along them are confounded.
    pub confounded: Vec<String>,
    /// The runs that differ only in parameters none of them reads, one line a group
    /// (`config::compare::same_physics`): the same physics under several run ids.
    pub same_physics: Vec<String>,
    /// The constraints some runs that finished `ok` have no score for, one line each with how
    /// many (`ScoringSpec::unscored_constraints`): those runs rank with the unfinished.
    pub unscored: Vec<String>,
}

/// The fingerprint of a study's expansion: its name, columns and run ids in order. A folder
/// holding another fingerprint belongs to another study definition.
fn fingerprint(study: &Study, runs: &[RunSpec], reference: Option<&str>) -> String {
    let mut text = study.file.name.get_ref().clone();
    if let Some(id) = reference {
        text.push_str("|reference ");
        text.push_str(id);
    }
    for c in varied_paths(study) {
        text.push('|');
        text.push_str(&c);
    }
    for r in runs {
        text.push('|');
        text.push_str(&r.run_id);
    }
    fnv_hex(&text)
}

/// Creates (or reopens) a study folder: takes the lock `lock_name`, refuses a folder of another
/// definition (`fingerprint`), and writes `study.toml` and `.study-runs` (the run ids in study
/// order, which `pidsph merge` checks the tables against).
#[allow(clippy::too_many_arguments)]
pub(crate) fn prepare_folder(
    out: &Path,
    name: &str,
    fp: &str,
    study_text: &str,
    lock_name: &str,
    run_ids: &[&str],
    force: bool,
) -> Result<Lock> {
    crate::output::claim_folder(out, force)?;
    let lock = Lock::take(out, lock_name)?;
    let fp_path = out.join(".study-fingerprint");
    match fs::read_to_string(&fp_path) {
        Ok(old) if old.trim() != fp => {
            return Err(input_error!(
                "{}: this folder holds the results of a different definition of study `{name}` (its runs differ); choose another --out or remove the folder",
                out.display()
            ))
        }
        Ok(_) => {}
        Err(_) => {
            if out.join("runs.csv").exists() {
                return Err(input_error!(
                    "{}: holds a runs.csv of unknown origin; choose another --out",
                    out.display()
                ));
            }
            write_text_atomic(&fp_path, &format!("{fp}\n"))?;
        }
    }
    write_text_atomic(&out.join("study.toml"), study_text)?;
    let mut ids = run_ids.join("\n");
    ids.push('\n');
    write_text_atomic(&out.join(".study-runs"), &ids)?;
    Ok(lock)
}

/// Runs one spec into `runs/<run_id>/`, catching panics and errors as `failed` runs.
/// Runs one spec into its folder. A panic or a failure of the run itself is its verdict
/// (`failed`, with the message); an I/O failure (a full disk, a folder that cannot be written) is
/// the environment's, never the run's verdict: it is returned as an error, so the study stops
/// with it and a resume runs the spec again.
pub(crate) fn run_caught(
    out: &Path,
    spec: &RunSpec,
    progress: Option<crate::run::Progress>,
) -> Result<Scores> {
    let dir = run_folder(out, spec);
    match catch_unwind(AssertUnwindSafe(|| run(&spec.config, Some(&dir), progress))) {
        Ok(Ok(s)) => Ok(s),
        Ok(Err(e @ (Error::Io { .. } | Error::Csv { .. }))) => Err(e),
        Ok(Err(e)) => Ok(failed(&e.to_string())),
        Err(payload) => Ok(failed(&panic_message(payload.as_ref()))),
    }
}

/// A run's folder in a study's output folder.
pub(crate) fn run_folder(out: &Path, spec: &RunSpec) -> PathBuf {
    out.join("runs").join(&spec.run_id)
}

/// [`run_caught`], then the scores against the study's reference run, if it has one.
pub(crate) fn run_scored(
    out: &Path,
    spec: &RunSpec,
    reference: Option<&Reference>,
    progress: Option<crate::run::Progress>,
) -> Result<Scores> {
    let mut scores = run_caught(out, spec, progress)?;
    if let Some(r) = reference {
        r.score(&spec.config, &run_folder(out, spec), &mut scores)?;
    }
    Ok(scores)
}

/// A panic's message.
pub(crate) fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "panic".to_string())
}

/// Estimated particle-steps of a run: particles times `end_time` over the time step's upper
/// bound (eq. 12's `CFL h / c` or the diffusive branch, whichever is smaller; so a lower bound
/// on the steps).
/// Also tells whether that bound is the diffusive branch's.
fn estimate(spec: &RunSpec) -> Result<(usize, f64, bool)> {
    let (particles, cap, diffusive) = crate::cases::time_step_bounds(&spec.config)?;
    let steps = spec.config.numerics.end_time / cap.min(diffusive);
    let steps = if spec.config.numerics.max_steps > 0 {
        steps.min(spec.config.numerics.max_steps as f64)
    } else {
        steps
    };
    Ok((particles, steps, diffusive < cap))
}

/// A run's estimated cost, particles times steps (0 where it cannot be estimated: the run
/// itself then says why).
fn estimated_cost(spec: &RunSpec) -> f64 {
    estimate(spec).map_or(0.0, |(particles, steps, _)| particles as f64 * steps)
}

/// `runs` longest first by [`estimated_cost`] (ties in study order), so that the last worker
/// is not left alone with the longest run: a greedy list schedule, within 4/3 of the best
/// (Graham 1969).
pub(crate) fn longest_first(runs: Vec<&RunSpec>) -> Vec<&RunSpec> {
    if runs.len() < 2 {
        return runs;
    }
    let mut costed: Vec<(f64, &RunSpec)> =
        runs.into_iter().map(|r| (estimated_cost(r), r)).collect();
    costed.sort_by(|a, b| b.0.total_cmp(&a.0));
    costed.into_iter().map(|(_, r)| r).collect()
}

/// `work` on every item, each worker of the current rayon pool taking the next item in order as
/// it comes free (rayon's own split of a list would give each worker a half, whatever the
/// order), until the items run out or `stop` is set; the results in the items' order.
pub(crate) fn in_order_on_every_worker<T: Sync, R: Send>(
    items: &[T],
    stop: &AtomicBool,
    work: impl Fn(&T) -> R + Sync,
) -> Vec<R> {
    let next = AtomicUsize::new(0);
    let done: Mutex<Vec<(usize, R)>> = Mutex::new(Vec::with_capacity(items.len()));
    rayon::scope(|scope| {
        for _ in 0..rayon::current_num_threads().min(items.len()) {
            scope.spawn(|_| {
                while !stop.load(Ordering::SeqCst) {
                    let k = next.fetch_add(1, Ordering::SeqCst);
                    let Some(item) = items.get(k) else { break };
                    let result = work(item);
                    done.lock()
                        .unwrap_or_else(|p| p.into_inner())
                        .push((k, result));
                }
            });
        }
    });
    let mut done = done.into_inner().unwrap_or_else(|p| p.into_inner());
    done.sort_by_key(|&(k, _)| k);
    done.into_iter().map(|(_, r)| r).collect()
}

/// Runs (or with `dry_run`, lists) the study in `path`.
pub fn run_study(path: &Path, options: &Options) -> Result<Outcome> {
    let text = fs::read_to_string(path)
        .map_err(|e| input_error!("{}: cannot read the study: {e}", path.display()))?;
    let study = parse(path, &text)?;
    run_parsed(&study, &text, options)
}

/// [`run_study`] for a study already read (`text`) and parsed: expands it into runs, claims its
/// folder, runs the reference, schedules the runs not yet done (of this shard), runs them and
/// records the table in study order.
pub fn run_parsed(study: &Study, text: &str, options: &Options) -> Result<Outcome> {
    let plan = Plan::of(study, text, options)?;
    if options.dry_run {
        return plan.list();
    }
    let _lock = plan.claim_folder(text, options)?;
    if !options.quiet {
        for line in plan.confounded() {
            eprintln!("confounded: {line} across this study's runs: their effects cannot be told apart here");
        }
        for line in plan.same_physics() {
            eprintln!("same physics: {line}");
        }
    }
    write_predictions(&plan.out, &plan.columns, &plan.runs)?;
    let schedule = plan.schedule(options)?;
    let pool = thread_pool(options.threads)?;
    let reference = plan.reference_run(&pool, options)?;
    let finished = plan.run_pending(&schedule, reference.as_ref(), &pool, options)?;
    plan.record(schedule, finished)
}

/// A study expanded: its runs, where they go and the table's columns.
struct Plan<'a> {
    study: &'a Study,
    runs: Vec<RunSpec>,
    out: PathBuf,
    /// The varied parameters' paths, the table's first columns after the run id.
    columns: Vec<String>,
    reference: Option<Config>,
    header: Vec<String>,
}

/// The runs of this invocation: the table they go to, the rows it (and for a shard the
/// merged `runs.csv`) already has, and those still to run.
struct Schedule<'p> {
    table_path: PathBuf,
    table: Mutex<fs::File>,
    /// This invocation's runs (a shard's part), in study order.
    runs_here: Vec<&'p RunSpec>,
    /// The runs not yet done, longest first ([`longest_first`]).
    pending: Vec<&'p RunSpec>,
    existing: BTreeMap<String, Vec<String>>,
    merged: BTreeMap<String, Vec<String>>,
}

impl<'a> Plan<'a> {
    /// Expands the study (with the smoke mode's step limit in every run id) and its reference.
    fn of(study: &'a Study, text: &str, options: &Options) -> Result<Self> {
        let mut runs = expand(study, text)?;
        if let Some(steps) = options.max_steps {
            for r in &mut runs {
                r.config.numerics.max_steps = steps;
                r.run_id = r.config.run_id();
            }
        }
        let out = options
            .out
            .clone()
            .unwrap_or_else(|| PathBuf::from("results").join(study.file.name.get_ref()));
        let columns = varied_paths(study);
        let reference = reference::config(study, text, options.max_steps)?;
        let header = table_header(&columns, reference.is_some());
        Ok(Plan {
            study,
            runs,
            out,
            columns,
            reference,
            header,
        })
    }

    /// `--dry-run`: the runs, their scheme, estimated cost and warnings; nothing is run.
    fn list(self) -> Result<Outcome> {
        println!(
            "{} runs of study `{}` ({}):",
            self.runs.len(),
            self.study.file.name.get_ref(),
            self.study.path.display()
        );
        let mut total = 0.0;
        let mut diffusive = 0;
        let mut warnings = Vec::new();
        for r in &self.runs {
            let (particles, steps, bound) = estimate(r)?;
            diffusive += bound as usize;
            total += particles as f64 * steps;
            println!(
                "  {:>4} {} {:>7} particles ~{:>9.0} steps {:<15}{}  {}",
                r.index + 1,
                r.run_id,
                particles,
                steps,
                r.config.integrator().name(),
                if bound { " (K_d-limited dt)" } else { "" },
                describe(&r.varied)
            );
            if let Some(note) = r.config.integrator_note() {
                if note.contains("warning") {
                    warnings.push(format!("  run {}: {note}", r.index + 1));
                }
            }
        }
        for warning in &warnings {
            println!("{warning}");
        }
        for line in self.confounded() {
            println!(
                "  confounded: {line} across these runs: their effects cannot be told apart here"
            );
        }
        for line in self.same_physics() {
            println!("  same physics: {line}");
        }
        if let Some(config) = &self.reference {
            println!(
                "  and first the reference run {} ([reference]), compared with every run",
                config.run_id()
            );
            for line in self.reference_lines() {
                println!("  {line}");
            }
        }
        if diffusive > 0 {
            println!(
                "{diffusive} run(s) have their step bound by the derivative term's limit (the diffusive branch of the time step, docs/stability.md)"
            );
        }
        println!(
            "estimated {:.3e} particle-steps, about {:.0} s on one core at 3e6 particle-steps/s",
            total,
            total / 3e6
        );
        Ok(Outcome {
            table: self.out.join("runs.csv"),
            total: self.runs.len(),
            confounded: self.confounded(),
            same_physics: self.same_physics(),
            out: self.out,
            resumed: 0,
            rows: Vec::new(),
            header: self.header,
            unscored: Vec::new(),
        })
    }

    /// The groups of parameters that change together across the runs (resolved
    /// configurations, so a setting that resolves differently with another counts).
    fn confounded(&self) -> Vec<String> {
        let tables: Vec<toml::Table> = self.runs.iter().map(|r| r.config.to_table()).collect();
        confounded_lines(&tables)
    }

    /// The runs that differ only in parameters none of them reads (`compare::same_physics`).
    fn same_physics(&self) -> Vec<String> {
        let runs: Vec<(&str, &crate::config::Config)> = self
            .runs
            .iter()
            .map(|r| (r.run_id.as_str(), &r.config))
            .collect();
        crate::config::compare::same_physics(&runs)
    }

    /// Each run's differences from the reference run, by run id.
    fn against_reference(&self) -> BTreeMap<String, Vec<Difference>> {
        let Some(reference) = &self.reference else {
            return BTreeMap::new();
        };
        self.runs
            .iter()
            .map(|r| (r.run_id.clone(), config_differences(&r.config, reference)))
            .collect()
    }

    /// The parameters in which the runs differ from the reference, each with how many runs
    /// differ there, as lines.
    fn reference_lines(&self) -> Vec<String> {
        let mut counts: BTreeMap<String, usize> = BTreeMap::new();
        for differences in self.against_reference().values() {
            for d in differences {
                *counts.entry(d.path.clone()).or_default() += 1;
            }
        }
        counts
            .into_iter()
            .map(|(path, n)| {
                format!(
                    "{n} of {} runs differ from the reference in {path}",
                    self.runs.len()
                )
            })
            .collect()
    }

    /// Makes the output folder this study's (fingerprint, the study as run, its run ids) and
    /// takes its lock (a shard's own).
    fn claim_folder(&self, text: &str, options: &Options) -> Result<Lock> {
        let run_ids: Vec<&str> = self.runs.iter().map(|r| r.run_id.as_str()).collect();
        let lock_name = match options.shard {
            Some(s) => format!(".lock-{}", s.tag()),
            None => ".lock".to_string(),
        };
        let reference_id = self.reference.as_ref().map(Config::run_id);
        prepare_folder(
            &self.out,
            self.study.file.name.get_ref(),
            &fingerprint(self.study, &self.runs, reference_id.as_deref()),
            &format!(
                "# The study as run by pidsph {} ({} runs).\n{text}",
                env!("CARGO_PKG_VERSION"),
                self.runs.len()
            ),
            &lock_name,
            &run_ids,
            options.force,
        )
    }

    /// The runs of this invocation and which of them are done. A shard runs its part (balanced
    /// by estimated cost) into its own table; runs already merged into `runs.csv` count as done.
    fn schedule(&self, options: &Options) -> Result<Schedule<'_>> {
        let header = &self.header;
        let (table_path, mine, merged) = match options.shard {
            Some(shard) => {
                let costs: Vec<f64> = self.runs.iter().map(estimated_cost).collect();
                let mine: HashSet<usize> = assign_shards(&costs, shard.count)
                    .swap_remove(shard.index)
                    .into_iter()
                    .collect();
                let path = shard.table(&self.out);
                if let Some(dir) = path.parent() {
                    fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
                }
                let merged = read_existing(&self.out.join("runs.csv"), header)?;
                (
                    path,
                    Some(mine),
                    retrying(merged, header, options.retry_failed),
                )
            }
            None => (self.out.join("runs.csv"), None, BTreeMap::new()),
        };
        let runs_here: Vec<&RunSpec> = self
            .runs
            .iter()
            .filter(|r| mine.as_ref().is_none_or(|m| m.contains(&r.index)))
            .collect();
        let existing = retrying(
            read_existing(&table_path, header)?,
            header,
            options.retry_failed,
        );
        let done: HashSet<&str> = existing
            .keys()
            .chain(merged.keys())
            .map(String::as_str)
            .collect();
        let pending = longest_first(
            runs_here
                .iter()
                .copied()
                .filter(|r| !done.contains(r.run_id.as_str()))
                .collect(),
        );
        let table = open_table(&table_path, header)?;
        if !options.quiet {
            let part = options
                .shard
                .map(|s| {
                    format!(
                        " (shard {} of {} of the study's {})",
                        s.index + 1,
                        s.count,
                        self.runs.len()
                    )
                })
                .unwrap_or_default();
            eprintln!(
                "study `{}`: {} runs{part}, {} already done, into {}",
                self.study.file.name.get_ref(),
                runs_here.len(),
                runs_here.len() - pending.len(),
                table_path.display()
            );
        }
        Ok(Schedule {
            table_path,
            table,
            runs_here,
            pending,
            existing,
            merged,
        })
    }

    /// The reference run (`[reference]`), first, on the study's threads; reused when done.
    fn reference_run(
        &self,
        pool: &rayon::ThreadPool,
        options: &Options,
    ) -> Result<Option<Reference>> {
        let Some(config) = self.reference.clone() else {
            return Ok(None);
        };
        let tag = options.shard.map(|s| s.tag());
        let dir = Reference::folder(&self.out, tag.as_deref());
        Ok(Some(pool.install(|| {
            Reference::prepare(config, &dir, options.quiet)
        })?))
    }

    /// Runs the pending runs across the pool, appending each row as it completes. An I/O
    /// failure (of the table or of a run's folder) stops the study: no run starts after it.
    fn run_pending(
        &self,
        schedule: &Schedule,
        reference: Option<&Reference>,
        pool: &rayon::ThreadPool,
        options: &Options,
    ) -> Result<Vec<(usize, Vec<String>)>> {
        let resumed = schedule.runs_here.len() - schedule.pending.len();
        let reporter = Reporter::new(schedule.runs_here.len(), resumed, "runs", options.quiet);
        let stop = AtomicBool::new(false);
        let one = |&spec: &&RunSpec| -> Result<(usize, Vec<String>)> {
            let stopping = |e: Error| {
                stop.store(true, Ordering::SeqCst);
                e
            };
            let line = reporter.start(&spec.run_id, spec.config.numerics.end_time);
            let report = |t: f64| line.update(t);
            let scores = run_scored(&self.out, spec, reference, Some(&report)).map_err(stopping)?;
            let cells = cells_of(spec, &scores, reference.is_some());
            append_row(&schedule.table, &schedule.table_path, &cells).map_err(stopping)?;
            line.finish(&format!(
                "{} {} ({:.1} s) {}",
                spec.run_id,
                scores.status.as_str(),
                scores.wall_s,
                describe(&spec.varied)
            ));
            Ok((spec.index, cells))
        };
        let results = pool.install(|| in_order_on_every_worker(&schedule.pending, &stop, one));
        results.into_iter().collect()
    }

    /// The finished table in study order (rows were appended in completion order), written
    /// whole in one atomic step, and the rows ranked by the study's objective.
    fn record(&self, schedule: Schedule, finished: Vec<(usize, Vec<String>)>) -> Result<Outcome> {
        let resumed = schedule.runs_here.len() - schedule.pending.len();
        let mut by_id = schedule.existing;
        for (id, cells) in schedule.merged {
            by_id.entry(id).or_insert(cells);
        }
        for (index, cells) in finished {
            by_id.insert(self.runs[index].run_id.clone(), cells);
        }
        let mut rows = Vec::with_capacity(schedule.runs_here.len());
        let mut unscored: BTreeMap<&str, usize> = BTreeMap::new();
        let mut finished = 0;
        for spec in &schedule.runs_here {
            if let Some(cells) = by_id.get(&spec.run_id) {
                let scores = scores_from_cells(&self.header, cells);
                finished += usize::from(scores.status == Status::Ok);
                for column in self.study.scoring.unscored_constraints(&scores) {
                    *unscored.entry(column).or_default() += 1;
                }
                rows.push(Row {
                    index: spec.index,
                    run_id: spec.run_id.clone(),
                    cells: cells.clone(),
                    objective: self.study.scoring.objective(&scores),
                });
            }
        }
        let ordered: Vec<Vec<String>> = rows.iter().map(|r| r.cells.clone()).collect();
        {
            let _guard = schedule.table.lock().unwrap_or_else(|p| p.into_inner());
            write_csv_atomic(&schedule.table_path, &self.header, &ordered)?;
        }
        Ok(Outcome {
            out: self.out.clone(),
            table: schedule.table_path,
            total: schedule.runs_here.len(),
            resumed,
            rows,
            header: self.header.clone(),
            confounded: self.confounded(),
            same_physics: self.same_physics(),
            unscored: unscored
                .into_iter()
                .map(|(column, n)| {
                    format!("`{column}` missing in {n} of the {finished} runs that finished `ok`")
                })
                .collect(),
        })
    }
}

pub(crate) fn failed(message: &str) -> Scores {
    let mut s = Scores::empty();
    s.status = Status::Failed;
    s.status_reason = message.replace(['\n', '\r'], " ");
    s
}

/// The rows ranked by objective, best first; runs without one last, in study order.
pub fn ranked(rows: &[Row]) -> Vec<&Row> {
    let mut v: Vec<&Row> = rows.iter().collect();
    v.sort_by(|a, b| match (a.objective, b.objective) {
        (Some(x), Some(y)) => x.total_cmp(&y).then(a.index.cmp(&b.index)),
        (Some(_), None) => std::cmp::Ordering::Less,
        (None, Some(_)) => std::cmp::Ordering::Greater,
        (None, None) => a.index.cmp(&b.index),
    });
    v
}

#[cfg(test)]
mod tests {
    use super::{in_order_on_every_worker, longest_first};
    use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

    /// The runs of a study go longest first by their estimated cost (particles times steps):
    /// the finer column first (halving dp quadruples a 2D column's particles and doubles its
    /// steps), runs that differ only in their output (the same cost) in study order.
    #[test]
    fn runs_go_longest_first() {
        let text = r#"
name = "order"
description = "the order of runs"
case = "hydrostatic"
[base]
"numerics.end_time" = 0.1
[[axes]]
path = "case.dp"
values = [0.02, 0.01, 0.005]
[[axes]]
path = "output.vtk_interval"
values = [0.0, 0.05]
"#;
        let study = super::super::definition::parse(std::path::Path::new("order.toml"), text)
            .expect("a study");
        let runs = super::super::expand::expand(&study, text).expect("runs");
        let dp = |k: usize| runs[k].config.case.dp();
        let mut expected: Vec<usize> = (0..runs.len()).collect();
        expected.sort_by(|&a, &b| dp(a).total_cmp(&dp(b)).then(a.cmp(&b)));
        let order: Vec<usize> = longest_first(runs.iter().collect())
            .iter()
            .map(|r| r.index)
            .collect();
        assert_eq!(order, expected);
        let (fine, coarse) = (
            super::estimated_cost(&runs[expected[0]]),
            super::estimated_cost(&runs[expected[2]]),
        );
        assert!((6.0..10.0).contains(&(fine / coarse)), "{fine} / {coarse}");
    }

    /// Every item is worked once, the workers take them in order (the first two taken are the
    /// first two items), the results come back in the items' order, and a stop ends the taking.
    #[test]
    fn workers_take_the_items_in_order() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .expect("a pool");
        let items: Vec<usize> = (0..40).collect();
        let taken = AtomicUsize::new(0);
        let stop = AtomicBool::new(false);
        let results = pool.install(|| {
            in_order_on_every_worker(&items, &stop, |&k| {
                let turn = taken.fetch_add(1, Ordering::SeqCst);
                std::thread::sleep(std::time::Duration::from_millis(1 + (k % 3) as u64));
                (k, turn)
            })
        });
        assert_eq!(results.iter().map(|r| r.0).collect::<Vec<_>>(), items);
        assert!(results[0].1 < 2 && results[1].1 < 2, "{results:?}");
        let stop = AtomicBool::new(false);
        let worked = pool.install(|| {
            in_order_on_every_worker(&items, &stop, |&k| {
                if k == 5 {
                    stop.store(true, Ordering::SeqCst);
                }
                k
            })
        });
        assert!(
            worked.len() < items.len() && worked.contains(&5),
            "{worked:?}"
        );
    }
}
