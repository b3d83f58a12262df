//! Optimisation studies: argmin (Nelder-Mead or particle swarm) chooses the parameters that
//! minimise the study's scoring, summed over one or several cases with their weights.
//!
//! - The solver works in the unit cube; each coordinate is clamped to [0, 1] and mapped to its
//!   parameter's bounds (linearly or logarithmically), so no run is ever outside the bounds.
//! - Every run is cached by `run_id` in the study's `runs.csv`: no configuration runs twice, and
//!   an optimisation killed part-way, run again, replays its solver (same seed) through the cache
//!   to where it stopped and goes on: the same history, the same result.
//! - Particle swarm evaluates each generation in parallel; Nelder-Mead asks for one point at a
//!   time, so the cases of a multi-case objective run in parallel instead.
//! - Output: `runs.csv` and `runs/<run_id>/` as for sweeps, `history.csv` (every evaluation in
//!   order), `best.toml` (the best parameters, with the `simulate --set` command line).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use argmin::core::observers::{Observe, ObserverMode};
use argmin::core::{CostFunction, Executor, State, KV};
use argmin::solver::neldermead::NelderMead;
use argmin::solver::particleswarm::ParticleSwarm;
use rand::SeedableRng;

use super::definition::{Optimise, SampleRange, Scale, SolverName, Study, UnstableRank};
use super::expand::{base_settings, RunSpec};
use super::orchestrate::{
    in_order_on_every_worker, longest_first, prepare_folder, retrying, run_scored, Options,
};
use super::progress::Reporter;
use super::reference::{self, Reference};
use super::table::{
    append_row, cells_of, open_table, read_existing, scores_from_cells, table_header,
};
use crate::config::{fnv_hex, Config, Setting};
use crate::error::{Error, Result};
use crate::input_error;
use crate::output::write_text_atomic;
use crate::run::thread_pool;
use crate::scores::columns::{self, Group};

/// The objective of a run that did not finish `ok` when the scoring sets no penalty: above
/// every run that finished, even one that breaks a constraint.
pub const UNSTABLE_OBJECTIVE: f64 = 10.0 * super::definition::CONSTRAINT_PENALTY;

/// One objective evaluation.
#[derive(Debug, Clone)]
pub struct Evaluation {
    /// Parameter values, in the order of `optimise.parameters`.
    pub values: Vec<f64>,
    pub objective: f64,
    /// The run of each case.
    pub run_ids: Vec<String>,
    /// Run at the screening fidelity (`[optimise.screen]`), not the study's own.
    pub screened: bool,
}

/// What an optimisation did.
#[derive(Debug, Clone)]
pub struct Outcome {
    pub out: PathBuf,
    pub parameters: Vec<String>,
    pub history: Vec<Evaluation>,
    /// Index into `history` of the best evaluation.
    pub best: usize,
    /// The objective at the base configuration's values of the parameters (for PID gains: the
    /// paper's), when they lie within the bounds.
    pub baseline: Option<Evaluation>,
    /// Runs taken from the table instead of run.
    pub cached_runs: usize,
}

/// The value of a parameter at unit coordinate `u` (clamped to [0, 1]), within its bounds
/// even where `exp(ln(...))` rounds past them.
pub fn to_value(range: &SampleRange, u: f64) -> f64 {
    let u = if u.is_nan() { 0.5 } else { u.clamp(0.0, 1.0) };
    let v = match range.scale {
        Scale::Linear => range.min + u * (range.max - range.min),
        Scale::Log => (range.min.ln() + u * (range.max.ln() - range.min.ln())).exp(),
    };
    v.clamp(range.min, range.max)
}

/// The unit coordinate of a value.
pub fn to_unit(range: &SampleRange, v: f64) -> f64 {
    match range.scale {
        Scale::Linear => (v - range.min) / (range.max - range.min),
        Scale::Log => (v.ln() - range.min.ln()) / (range.max.ln() - range.min.ln()),
    }
}

/// The indices of the `count` best points (lowest objective first, the earlier on a tie), each
/// more than `separation` from every one chosen before it in at least one unit coordinate.
/// Fewer when fewer points are that far apart.
fn distinct_best(
    objectives: &[f64],
    units: &[Vec<f64>],
    count: usize,
    separation: f64,
) -> Vec<usize> {
    let mut order: Vec<usize> = (0..objectives.len()).collect();
    order.sort_by(|&a, &b| objectives[a].total_cmp(&objectives[b]).then(a.cmp(&b)));
    let apart = |a: &[f64], b: &[f64]| a.iter().zip(b).any(|(x, y)| (x - y).abs() > separation);
    let mut chosen: Vec<usize> = Vec::new();
    for k in order {
        if chosen.len() == count {
            break;
        }
        if chosen.iter().all(|&c| apart(&units[c], &units[k])) {
            chosen.push(k);
        }
    }
    chosen
}

struct Case {
    name: String,
    weight: f64,
    settings: Vec<Setting>,
}

/// The argmin problem: parameters in the unit cube to the weighted objective.
struct Problem<'a> {
    study: &'a Study,
    spec: &'a Optimise,
    cases: Vec<Case>,
    out: PathBuf,
    header: Vec<String>,
    table_path: PathBuf,
    table: Mutex<std::fs::File>,
    cache: Mutex<BTreeMap<String, Vec<String>>>,
    history: Mutex<Vec<Evaluation>>,
    history_path: PathBuf,
    history_table: Mutex<std::fs::File>,
    exhausted: AtomicBool,
    cached_runs: Mutex<usize>,
    reporter: Reporter,
    max_steps: Option<u64>,
    /// The study's reference run, if it has one.
    reference: Option<Reference>,
    /// The reference at the screening fidelity, when the study screens and has a reference:
    /// what a screened run is set against.
    screen_reference: Option<Reference>,
    /// The score columns of `history.csv`: [`HISTORY_SCORES`], and the reference's.
    history_scores: Vec<&'static str>,
    /// The solver iteration under way (0: the initial simplex or swarm), set by [`Iterations`].
    iteration: Arc<AtomicU64>,
    /// The first I/O failure (of the table or a run's folder): it ends the optimisation and is
    /// what the study reports (the solver only sees its message).
    environment: Mutex<Option<Error>>,
    /// Whether evaluations run at the screening fidelity now (during the search, when the
    /// study screens).
    screening: AtomicBool,
    /// The constraints already warned of as missing from a finished run's scores.
    unscored: Mutex<std::collections::BTreeSet<String>>,
}

impl Problem<'_> {
    /// Keeps the first I/O failure and gives the solver an error with its message.
    fn environment_failure(&self, e: Error) -> Error {
        let message = e.to_string();
        lock(&self.environment).get_or_insert(e);
        input_error!("{message}")
    }
}

/// The parameter settings of an evaluation, for progress lines.
fn specs_varied(values: &[f64], spec: &Optimise) -> Vec<Setting> {
    spec.parameters
        .iter()
        .zip(values)
        .map(|(r, &v)| Setting::new(r.path.clone(), v))
        .collect()
}

/// The score columns of each case repeated in `history.csv` (the full rows are in `runs.csv`).
const HISTORY_SCORES: &[&str] = &[
    "status",
    "density_error_mean",
    "mean_density_offset",
    "div_rms",
    "density_oscillation",
    "pressure_error",
    "front_error",
];

/// An argmin observer that publishes the iteration under way to the cost function.
struct Iterations(Arc<AtomicU64>);

impl<I: State> Observe<I> for Iterations {
    fn observe_init(
        &mut self,
        _: &str,
        _: &I,
        _: &KV,
    ) -> std::result::Result<(), argmin::core::Error> {
        self.0.store(1, Ordering::SeqCst);
        Ok(())
    }

    fn observe_iter(&mut self, state: &I, _: &KV) -> std::result::Result<(), argmin::core::Error> {
        self.0.store(state.get_iter() + 1, Ordering::SeqCst);
        Ok(())
    }
}

/// The runs of one evaluation: each case at the parameter `values` (each run stopped after
/// `max_steps` steps in smoke mode).
fn case_specs(
    study: &Study,
    spec: &Optimise,
    cases: &[Case],
    values: &[f64],
    max_steps: Option<u64>,
    overlay: &[Setting],
) -> Result<Vec<RunSpec>> {
    let base = base_settings(study);
    cases
        .iter()
        .enumerate()
        .map(|(k, case)| {
            let mut settings = base.clone();
            settings.extend(case.settings.iter().cloned());
            settings.extend(overlay.iter().cloned());
            let varied: Vec<Setting> = spec
                .parameters
                .iter()
                .zip(values)
                .map(|(r, &v)| Setting::new(r.path.clone(), v))
                .collect();
            settings.extend(varied.iter().cloned());
            let mut config = Config::resolve("hydrostatic", &settings).map_err(|e| {
                input_error!(
                    "{}: optimise case `{}` at {}: {e}",
                    study.path.display(),
                    case.name,
                    super::expand::describe(&varied)
                )
            })?;
            if let Some(steps) = max_steps {
                config.numerics.max_steps = steps;
            }
            let run_id = config.run_id();
            let mut varied = varied;
            if cases.len() > 1 {
                varied.push(Setting::new("objective_case", case.name.clone()));
            }
            Ok(RunSpec {
                index: k,
                varied,
                config,
                run_id,
            })
        })
        .collect()
}

impl Problem<'_> {
    /// The runs of an evaluation at `values`, at the screening fidelity while screening.
    fn specs(&self, values: &[f64]) -> Result<Vec<RunSpec>> {
        let overlay = match &self.spec.screen {
            Some(screen) if self.screening.load(Ordering::SeqCst) => screen.settings(),
            _ => Vec::new(),
        };
        case_specs(
            self.study,
            self.spec,
            &self.cases,
            values,
            self.max_steps,
            &overlay,
        )
    }

    /// Coarse screening's second stage: the `confirm` best distinct screened settings (lowest
    /// objective first, earlier first on a tie) run at the study's fidelity, recorded after the
    /// search under an iteration of their own. Nothing without `[optimise.screen]`.
    fn confirm(&self) -> Result<()> {
        let Some(screen) = &self.spec.screen else {
            return Ok(());
        };
        let screened: Vec<Evaluation> = lock(&self.history).clone();
        let objectives: Vec<f64> = screened.iter().map(|e| e.objective).collect();
        let units: Vec<Vec<f64>> = screened
            .iter()
            .map(|e| {
                self.spec
                    .parameters
                    .iter()
                    .zip(&e.values)
                    .map(|(r, &v)| to_unit(r, v))
                    .collect()
            })
            .collect();
        let chosen: Vec<Vec<f64>> =
            distinct_best(&objectives, &units, screen.confirm, screen.separation)
                .into_iter()
                .map(|k| screened[k].values.clone())
                .collect();
        self.screening.store(false, Ordering::SeqCst);
        self.iteration.fetch_add(1, Ordering::SeqCst);
        let specs: Vec<Vec<RunSpec>> = chosen
            .iter()
            .map(|v| self.specs(v))
            .collect::<Result<_>>()?;
        self.run_pending(&specs)?;
        for (values, case_specs) in chosen.into_iter().zip(&specs) {
            self.record(values, case_specs)?;
        }
        Ok(())
    }

    /// The objective of each parameter set (unit coordinates), evaluating the new runs in
    /// parallel and recording the evaluations in order. Stops at the evaluation budget.
    fn evaluate(&self, points: &[Vec<f64>]) -> Result<Vec<f64>> {
        let done = lock(&self.history).len();
        let room = self.spec.max_evaluations.saturating_sub(done);
        let take = points.len().min(room);
        if take < points.len() {
            self.exhausted.store(true, Ordering::SeqCst);
        }
        let values: Vec<Vec<f64>> = points[..take]
            .iter()
            .map(|u| {
                self.spec
                    .parameters
                    .iter()
                    .zip(u)
                    .map(|(r, &x)| to_value(r, x))
                    .collect()
            })
            .collect();
        let specs: Vec<Vec<RunSpec>> = values
            .iter()
            .map(|v| self.specs(v))
            .collect::<Result<_>>()?;
        self.run_pending(&specs)?;
        let objectives = values
            .into_iter()
            .zip(&specs)
            .map(|(v, case_specs)| self.record(v, case_specs))
            .collect::<Result<Vec<f64>>>()?;
        if take < points.len() {
            return Err(input_error!("evaluation budget reached"));
        }
        Ok(objectives)
    }

    /// Says, once a search for each constraint, that a run finished `ok` without the
    /// constraint's score ([`super::definition::ScoringSpec::unscored_constraints`]): the search ranks it with
    /// the runs that did not finish. At the screening fidelity that is the sign of a screen too
    /// coarse for the instrument the constraint reads (measured: docs/pruning.md, "What a
    /// screen is worth").
    fn warn_unscored(&self, run_id: &str, cells: &[String]) {
        let scores = scores_from_cells(&self.header, cells);
        let missing = self.study.scoring.unscored_constraints(&scores);
        let mut warned = lock(&self.unscored);
        for column in missing {
            if !warned.insert(column.to_string()) {
                continue;
            }
            let hint = match &self.spec.screen {
                Some(screen) if self.screening.load(Ordering::SeqCst) => format!(
                    " at the screening fidelity ({}), which may not resolve what it reads: a finer [optimise.screen] would",
                    super::expand::describe(&screen.settings())
                ),
                _ => String::new(),
            };
            self.reporter.warn(&format!(
                "warning: run {run_id} finished `ok` without `{column}`, a constraint of [scoring], so it ranks with the runs that did not finish{hint}"
            ));
        }
    }

    /// The reference the runs under way are set against: the one at the screening fidelity
    /// while screening (there whenever the study has a reference), the study's otherwise.
    fn reference_now(&self) -> Option<&Reference> {
        if self.screening.load(Ordering::SeqCst) {
            self.screen_reference.as_ref()
        } else {
            self.reference.as_ref()
        }
    }

    /// Runs every run of `specs` not in the table yet, once, in parallel; each run's row goes
    /// into the table and the cache as it finishes.
    fn run_pending(&self, specs: &[Vec<RunSpec>]) -> Result<()> {
        // Every run not in the table yet, once.
        let mut pending: Vec<&RunSpec> = Vec::new();
        {
            let cache = lock(&self.cache);
            let mut seen = std::collections::HashSet::new();
            for s in specs.iter().flatten() {
                if cache.contains_key(&s.run_id) {
                    *lock(&self.cached_runs) += 1;
                } else if seen.insert(s.run_id.clone()) {
                    pending.push(s);
                }
            }
        }
        let stop = std::sync::atomic::AtomicBool::new(false);
        in_order_on_every_worker(&longest_first(pending), &stop, |&spec| {
            let line = self
                .reporter
                .start(&spec.run_id, spec.config.numerics.end_time);
            let report = |t: f64| line.update(t);
            let scores = run_scored(&self.out, spec, self.reference_now(), Some(&report));
            line.close();
            let scores = scores.map_err(|e| self.environment_failure(e))?;
            let cells = cells_of(spec, &scores, self.reference.is_some());
            append_row(&self.table, &self.table_path, &cells)
                .map_err(|e| self.environment_failure(e))?;
            lock(&self.cache).insert(spec.run_id.clone(), cells);
            Ok(())
        })
        .into_iter()
        .collect::<Result<Vec<()>>>()?;
        Ok(())
    }

    /// One evaluation at parameter `values` from its runs' rows: its weighted objective, its
    /// row of `history.csv` and its progress line.
    fn record(&self, v: Vec<f64>, case_specs: &[RunSpec]) -> Result<f64> {
        let mut total = 0.0;
        let mut case_scores: Vec<String> = Vec::new();
        for (case, spec) in self.cases.iter().zip(case_specs) {
            let cells = lock(&self.cache)
                .get(&spec.run_id)
                .cloned()
                .unwrap_or_default();
            for column in &self.history_scores {
                let k = self.header.iter().position(|h| h == column);
                case_scores.push(k.and_then(|k| cells.get(k)).cloned().unwrap_or_default());
            }
            total += case.weight * self.objective_of(&cells);
            self.warn_unscored(&spec.run_id, &cells);
        }
        let screened = self.screening.load(Ordering::SeqCst);
        let eval = Evaluation {
            values: v,
            objective: total,
            run_ids: case_specs.iter().map(|s| s.run_id.clone()).collect(),
            screened,
        };
        let mut history = lock(&self.history);
        // The best so far at this evaluation's fidelity: a screened objective is not comparable
        // with one at the study's own.
        let best = history
            .iter()
            .filter(|e| e.screened == screened)
            .map(|e| e.objective)
            .fold(f64::INFINITY, f64::min)
            .min(total);
        let mut row = vec![
            (history.len() + 1).to_string(),
            self.iteration.load(Ordering::SeqCst).to_string(),
        ];
        // Which fidelity the evaluation ran at, only when the study screens.
        let fidelity = self
            .spec
            .screen
            .as_ref()
            .map(|_| if screened { "screen" } else { "target" });
        row.extend(fidelity.map(String::from));
        row.extend(eval.values.iter().map(|x| format!("{x:e}")));
        row.extend(case_scores);
        row.push(format!("{total:e}"));
        row.push(format!("{best:e}"));
        row.push(eval.run_ids.join(" "));
        append_row(&self.history_table, &self.history_path, &row)?;
        let at = fidelity.map_or(String::new(), |f| format!("[{f}] "));
        self.reporter.advance(
            &format!(
                "{at}objective {total:.4e}, best {best:.4e}  {}",
                super::expand::describe(&specs_varied(&eval.values, self.spec))
            ),
            &format!("{at}best {best:.4e}"),
        );
        history.push(eval);
        Ok(total)
    }
}

/// The reference run's configurations: at the study's fidelity, and at the screening one when
/// the study screens ([`reference::config_at`]); both `None` without `[reference]`.
struct ReferenceConfigs {
    target: Option<Config>,
    screen: Option<Config>,
}

impl<'a> Problem<'a> {
    /// The problem of a claimed folder: the runs table (its rows the cache), `history.csv`
    /// started anew (it is replayed from the cache on every invocation), the reference run
    /// prepared first on the study's threads.
    fn open(
        study: &'a Study,
        spec: &'a Optimise,
        cases: Vec<Case>,
        out: &Path,
        references: ReferenceConfigs,
        options: &Options,
        pool: &rayon::ThreadPool,
    ) -> Result<Self> {
        let parameters: Vec<String> = spec.parameters.iter().map(|r| r.path.clone()).collect();
        let mut columns = parameters.clone();
        if cases.len() > 1 {
            columns.push("objective_case".into());
        }
        let header = table_header(&columns, references.target.is_some());
        let table_path = out.join("runs.csv");
        let cache = retrying(
            read_existing(&table_path, &header)?,
            &header,
            options.retry_failed,
        );
        let table = open_table(&table_path, &header)?;
        let history_path = out.join("history.csv");
        let _ = std::fs::remove_file(&history_path);
        let mut history_scores = HISTORY_SCORES.to_vec();
        if references.target.is_some() {
            history_scores.extend(columns::names(Group::Reference));
        }
        let mut history_header = vec!["evaluation".to_string(), "iteration".to_string()];
        if spec.screen.is_some() {
            history_header.push("fidelity".to_string());
        }
        history_header.extend(parameters);
        for case in &cases {
            let prefix = if cases.len() > 1 {
                format!("{}.", case.name)
            } else {
                String::new()
            };
            history_header.extend(history_scores.iter().map(|c| format!("{prefix}{c}")));
        }
        history_header.extend(["objective", "best_so_far", "run_ids"].map(String::from));
        let history_table = open_table(&history_path, &history_header)?;
        let reference = match references.target {
            Some(config) => Some(pool.install(|| {
                Reference::prepare(config, &Reference::folder(out, None), options.quiet)
            })?),
            None => None,
        };
        let screen_reference = match references.screen {
            Some(config) => Some(pool.install(|| {
                Reference::prepare(config, &Reference::screen_folder(out), options.quiet)
            })?),
            None => None,
        };
        Ok(Problem {
            study,
            spec,
            cases,
            out: out.to_path_buf(),
            header,
            table_path,
            table,
            cache: Mutex::new(cache),
            history: Mutex::new(Vec::new()),
            history_path,
            history_table,
            exhausted: AtomicBool::new(false),
            cached_runs: Mutex::new(0),
            reporter: Reporter::new(
                spec.max_evaluations + spec.screen.as_ref().map_or(0, |s| s.confirm),
                0,
                "evaluations",
                options.quiet,
            ),
            max_steps: options.max_steps,
            reference,
            screen_reference,
            history_scores,
            iteration: Arc::new(AtomicU64::new(0)),
            environment: Mutex::new(None),
            screening: AtomicBool::new(spec.screen.is_some()),
            unscored: Mutex::new(Default::default()),
        })
    }

    /// An evaluation's weighted objective and its constraints' largest margins over its
    /// cases (`ScoringSpec::parts`), from its runs' rows; `None` if a run did not finish `ok`.
    fn parts_of(&self, run_ids: &[String]) -> super::bayesian::Outcome {
        let mut total = 0.0;
        let mut margins = vec![f64::NEG_INFINITY; self.study.scoring.constraints.len()];
        for (case, id) in self.cases.iter().zip(run_ids) {
            let cells = lock(&self.cache).get(id).cloned()?;
            let (objective, case_margins) = self
                .study
                .scoring
                .parts(&scores_from_cells(&self.header, &cells))?;
            total += case.weight * objective;
            for (m, c) in margins.iter_mut().zip(case_margins) {
                *m = m.max(c);
            }
        }
        Some((total, margins))
    }

    /// The surrogate maps of the search (`surrogate.csv`, `surrogate-points.csv`;
    /// [`super::surrogate`]): the evaluations at the search's fidelity (the screening one when
    /// the study screens), mapped through the best evaluation at the study's fidelity. Nothing
    /// is written with too few finished evaluations to learn from; a map that cannot be
    /// written is said on standard error, as the search's results stand without it.
    fn write_surrogate(&self, spec: &Optimise) {
        use super::surrogate::{Sample, Surrogate};
        let history = lock(&self.history).clone();
        let unit = |values: &[f64]| -> Vec<f64> {
            spec.parameters
                .iter()
                .zip(values)
                .map(|(r, &v)| to_unit(r, v))
                .collect()
        };
        let searched: Vec<(usize, Sample)> = history
            .iter()
            .enumerate()
            .filter(|(_, e)| e.screened == spec.screen.is_some())
            .map(|(k, e)| {
                let sample = Sample {
                    unit: unit(&e.values),
                    outcome: self.parts_of(&e.run_ids),
                };
                (k + 1, sample)
            })
            .collect();
        let samples: Vec<Sample> = searched.iter().map(|(_, s)| s.clone()).collect();
        let (Some(best), Some(surrogate)) = (best_of(&history), Surrogate::fit(&samples)) else {
            return;
        };
        let through = unit(&history[best].values);
        if let Err(e) = write_maps(&self.out, spec, &surrogate, &searched, &through) {
            eprintln!("warning: the surrogate maps were not written: {e}");
        }
    }

    /// The objective of a run's table cells: the study's, or its rank for a run that did not
    /// finish `ok`.
    fn objective_of(&self, cells: &[String]) -> f64 {
        let scores = scores_from_cells(&self.header, cells);
        self.study
            .scoring
            .objective(&scores)
            .unwrap_or(match self.study.scoring.unstable {
                UnstableRank::Penalty(p) => p,
                UnstableRank::Last => UNSTABLE_OBJECTIVE,
            })
    }

    /// The evaluation at the base configuration's values of the parameters (for PID gains: the
    /// paper's), for comparison, when they lie within the bounds: from the table, or run now.
    fn baseline(&self) -> Result<Option<Evaluation>> {
        let Some(values) = base_values(self.study, self.spec).filter(|v| {
            v.iter()
                .zip(&self.spec.parameters)
                .all(|(&x, r)| x >= r.min && x <= r.max)
        }) else {
            return Ok(None);
        };
        let specs = self.specs(&values)?;
        let mut total = 0.0;
        for (case, s) in self.cases.iter().zip(&specs) {
            let cached = lock(&self.cache).get(&s.run_id).cloned();
            let cells = match cached {
                Some(c) => c,
                None => {
                    let scores = run_scored(&self.out, s, self.reference.as_ref(), None)?;
                    let cells = cells_of(s, &scores, self.reference.is_some());
                    append_row(&self.table, &self.table_path, &cells)?;
                    cells
                }
            };
            total += case.weight * self.objective_of(&cells);
        }
        Ok(Some(Evaluation {
            values,
            objective: total,
            run_ids: specs.iter().map(|s| s.run_id.clone()).collect(),
            screened: self.screening.load(Ordering::SeqCst),
        }))
    }
}

fn to_argmin(e: Error) -> argmin::core::Error {
    argmin::core::Error::msg(e.to_string())
}

/// The problem as argmin sees it (borrowed, so its cache and history outlive the solver).
struct Objective<'p, 'a>(&'p Problem<'a>);

impl CostFunction for Objective<'_, '_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, u: &Vec<f64>) -> std::result::Result<f64, argmin::core::Error> {
        self.0
            .evaluate(std::slice::from_ref(u))
            .map(|v| v[0])
            .map_err(to_argmin)
    }

    fn bulk_cost<P>(&self, params: &[P]) -> std::result::Result<Vec<f64>, argmin::core::Error>
    where
        P: std::borrow::Borrow<Vec<f64>> + argmin::core::SyncAlias,
    {
        let points: Vec<Vec<f64>> = params.iter().map(|p| p.borrow().clone()).collect();
        self.0.evaluate(&points).map_err(to_argmin)
    }
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// The base configuration's value of each parameter path, when numeric.
fn base_values(study: &Study, spec: &Optimise) -> Option<Vec<f64>> {
    let config = Config::resolve("hydrostatic", &base_settings(study)).ok()?;
    let table = crate::config::leaf_paths(&config.to_table());
    spec.parameters
        .iter()
        .map(|r| {
            table
                .iter()
                .find(|(p, _)| *p == r.path)
                .and_then(|(_, v)| v.as_float().or(v.as_integer().map(|i| i as f64)))
        })
        .collect()
}

/// Runs the optimisation of `study` (whose text is `text`).
pub fn run_optimisation(study: &Study, text: &str, options: &Options) -> Result<Outcome> {
    let spec = optimise_spec(study)?;
    let out = options
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(study.file.name.get_ref()));
    let cases = cases_of(&spec);
    let parameters: Vec<String> = spec.parameters.iter().map(|r| r.path.clone()).collect();
    let references = ReferenceConfigs {
        target: reference::config(study, text, options.max_steps)?,
        screen: match &spec.screen {
            Some(screen) => {
                reference::config_at(study, text, options.max_steps, &screen.settings())?
            }
            None => None,
        },
    };
    check_before_running(study, &spec, &cases, options.max_steps)?;
    if options.dry_run {
        println!(
            "optimisation `{}`: {:?}, at most {} evaluations of {} case(s), parameters {}",
            study.file.name.get_ref(),
            spec.solver,
            spec.max_evaluations,
            cases.len(),
            parameters.join(", ")
        );
        return Ok(Outcome {
            out,
            parameters,
            history: Vec::new(),
            best: 0,
            baseline: None,
            cached_runs: 0,
        });
    }
    let _lock = prepare_folder(
        &out,
        study.file.name.get_ref(),
        &fnv_hex(&resume_key(study, &spec, &references)),
        &format!(
            "# The optimisation as run by pidsph {}.\n{text}",
            env!("CARGO_PKG_VERSION")
        ),
        ".lock",
        &[],
        options.force,
    )?;
    let pool = thread_pool(options.threads)?;
    let problem = Problem::open(study, &spec, cases, &out, references, options, &pool)?;
    solve(&problem, &pool)?;
    problem.confirm()?;
    let baseline = problem.baseline()?;
    problem.write_surrogate(&spec);
    let cached_runs = *lock(&problem.cached_runs);
    let history = problem
        .history
        .into_inner()
        .unwrap_or_else(|p| p.into_inner());
    let best = best_of(&history)
        .ok_or_else(|| input_error!("{}: no evaluation was made", study.path.display()))?;
    write_best(&out, study, &problem.cases, &spec, &history[best])?;
    Ok(Outcome {
        out,
        parameters,
        history,
        best,
        baseline,
        cached_runs,
    })
}

/// The index of the best evaluation: the lowest objective (the earlier on a tie) among those
/// at the study's own fidelity, so that with screening the best reported is always one run at
/// the study's fidelity.
fn best_of(history: &[Evaluation]) -> Option<usize> {
    history
        .iter()
        .enumerate()
        .filter(|(_, e)| !e.screened)
        .min_by(|a, b| a.1.objective.total_cmp(&b.1.objective).then(a.0.cmp(&b.0)))
        .map(|(k, _)| k)
}

/// `surrogate.csv` (each pair of parameters' map: the cells' unit coordinates and parameter
/// values, the predicted objective and feasibility) and `surrogate-points.csv` (each searched
/// evaluation's unit coordinates and what it was: `feasible`, `infeasible` or `not ok`; the
/// through point, the best, last as `best`).
fn write_maps(
    out: &Path,
    spec: &Optimise,
    surrogate: &super::surrogate::Surrogate,
    searched: &[(usize, super::surrogate::Sample)],
    through: &[f64],
) -> Result<()> {
    let ranges = &spec.parameters;
    let mut maps =
        String::from("x_parameter,y_parameter,x_unit,y_unit,x,y,objective,feasibility\n");
    for x in 0..ranges.len() {
        for y in x + 1..ranges.len() {
            let cells = surrogate
                .map(x, y, through)
                .ok_or_else(|| input_error!("the surrogate cannot predict"))?;
            for ((ux, uy), p) in cells {
                maps.push_str(&format!(
                    "{},{},{ux},{uy},{},{},{:e},{}\n",
                    ranges[x].path,
                    ranges[y].path,
                    to_value(&ranges[x], ux),
                    to_value(&ranges[y], uy),
                    p.objective,
                    p.feasibility
                ));
            }
        }
    }
    write_text_atomic(&out.join("surrogate.csv"), &maps)?;
    let mut points = String::from("evaluation,outcome");
    for r in ranges {
        points.push_str(&format!(",{}", r.path));
    }
    points.push('\n');
    let row = |evaluation: &str, outcome: &str, unit: &[f64]| {
        let mut line = format!("{evaluation},{outcome}");
        for u in unit {
            line.push_str(&format!(",{u}"));
        }
        line + "\n"
    };
    for (evaluation, sample) in searched {
        let outcome = match &sample.outcome {
            None => "not ok",
            Some((_, margins)) if margins.iter().all(|&m| m <= 0.0) => "feasible",
            Some(_) => "infeasible",
        };
        points.push_str(&row(&evaluation.to_string(), outcome, &sample.unit));
    }
    points.push_str(&row("", "best", through));
    write_text_atomic(&out.join("surrogate-points.csv"), &points)
}

/// The study's `[optimise]` section.
fn optimise_spec(study: &Study) -> Result<Optimise> {
    study
        .file
        .optimise
        .as_ref()
        .map(|o| o.get_ref().clone())
        .ok_or_else(|| input_error!("{}: no [optimise] section", study.path.display()))
}

/// The cases whose weighted objectives an evaluation sums: `[[optimise.cases]]`, or the base
/// configuration alone.
fn cases_of(spec: &Optimise) -> Vec<Case> {
    if spec.cases.is_empty() {
        return vec![Case {
            name: "base".into(),
            weight: 1.0,
            settings: Vec::new(),
        }];
    }
    spec.cases
        .iter()
        .map(|c| Case {
            name: c.name.clone(),
            weight: c.weight,
            settings: c
                .settings
                .iter()
                .map(|(p, v)| Setting::new(p.clone(), v.clone()))
                .collect(),
        })
        .collect()
}

/// The definition, canonical: what must match for a folder to be resumed.
fn resume_key(study: &Study, spec: &Optimise, references: &ReferenceConfigs) -> String {
    let mut definition = format!(
        "{}|{:?}|{:?}|{}",
        study.file.name.get_ref(),
        base_settings(study),
        study.scoring,
        toml::to_string(spec).unwrap_or_default()
    );
    if let Some(config) = &references.target {
        definition.push_str("|reference ");
        definition.push_str(&config.run_id());
    }
    if let Some(config) = &references.screen {
        definition.push_str("|screened reference ");
        definition.push_str(&config.run_id());
    }
    definition
}

/// What can be refused before anything runs: every case resolves at both corners of the box
/// (at the screening fidelity too, when the study screens), and Nelder-Mead's budget holds its
/// first simplex.
fn check_before_running(
    study: &Study,
    spec: &Optimise,
    cases: &[Case],
    max_steps: Option<u64>,
) -> Result<()> {
    for corner in [0.0, 1.0] {
        let values: Vec<f64> = spec
            .parameters
            .iter()
            .map(|r| to_value(r, corner))
            .collect();
        case_specs(study, spec, cases, &values, max_steps, &[])?;
        if let Some(screen) = &spec.screen {
            case_specs(study, spec, cases, &values, max_steps, &screen.settings())?;
        }
    }
    if spec.solver == SolverName::NelderMead && spec.max_evaluations <= spec.parameters.len() {
        return Err(input_error!(
            "{}: Nelder-Mead needs max_evaluations > {} (its first simplex has one point more than there are parameters)",
            study.path.display(),
            spec.parameters.len()
        ));
    }
    Ok(())
}

/// Runs argmin's executor of `$solver` on the problem, publishing the iteration under way.
macro_rules! execute {
    ($problem:expr, $solver:expr, $max_iters:expr) => {
        Executor::new(Objective($problem), $solver)
            .configure(|s| s.max_iters($max_iters))
            .add_observer(Iterations($problem.iteration.clone()), ObserverMode::Always)
            .run()
            .map(|_| ())
    };
}

/// The search, on the study's threads, from the base configuration's values (the box's centre
/// where it has none): until the budget of evaluations or iterations. The first I/O failure
/// of a run ends it as that failure; a solver's own error is bad input, unless the budget
/// stopped it.
fn solve(problem: &Problem, pool: &rayon::ThreadPool) -> Result<()> {
    let spec = problem.spec;
    let d = spec.parameters.len();
    let start: Vec<f64> = base_values(problem.study, spec)
        .map(|v| {
            v.iter()
                .zip(&spec.parameters)
                .map(|(&x, r)| to_unit(r, x).clamp(0.0, 1.0))
                .collect()
        })
        .unwrap_or_else(|| vec![0.5; d]);
    if spec.solver == SolverName::Bayesian {
        return pool.install(|| search_bayesian(problem));
    }
    let max_iters = spec.max_iterations.unwrap_or(u64::MAX);
    let search = || -> std::result::Result<(), argmin::core::Error> {
        match spec.solver {
            SolverName::Bayesian => unreachable!("searched above"),
            SolverName::NelderMead => {
                // A simplex around the start, half the box along each axis: a wide first
                // look, as the objective of a PID study is rarely convex.
                let mut simplex = vec![start.clone()];
                for k in 0..d {
                    let mut v = start.clone();
                    v[k] = if v[k] + 0.5 <= 1.0 {
                        v[k] + 0.5
                    } else {
                        v[k] - 0.5
                    };
                    simplex.push(v);
                }
                // No tolerance on the spread of the objective (its scale is the study's): the
                // budget ends the search.
                let solver = NelderMead::new(simplex).with_sd_tolerance(0.0)?;
                execute!(problem, solver, max_iters)
            }
            SolverName::ParticleSwarm => {
                let rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(spec.seed);
                let solver =
                    ParticleSwarm::new((vec![0.0; d], vec![1.0; d]), spec.particles.unwrap_or(8))
                        .with_rng_generator(rng);
                execute!(problem, solver, max_iters)
            }
        }
    };
    // argmin unwraps some cost errors (Nelder-Mead's first simplex): a panic is an error too.
    let result = pool.install(|| {
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(search)).unwrap_or_else(|p| {
            Err(argmin::core::Error::msg(super::orchestrate::panic_message(
                p.as_ref(),
            )))
        })
    });
    if let Some(e) = lock(&problem.environment).take() {
        return Err(e);
    }
    match result {
        Err(e) if !problem.exhausted.load(Ordering::SeqCst) => Err(input_error!(
            "{}: the solver stopped: {e}",
            problem.study.path.display()
        )),
        _ => Ok(()),
    }
}

/// The constrained Bayesian search (`study/bayesian.rs`) of the problem: each batch evaluated
/// as argmin's are (runs cached by run id, every evaluation in `history.csv`), the search
/// told each evaluation's objective and constraint margins, or that a run did not finish `ok`.
fn search_bayesian(problem: &Problem) -> Result<()> {
    let spec = problem.spec;
    let plan = super::bayesian::Plan {
        dimensions: spec.parameters.len(),
        constraints: problem.study.scoring.constraints.len(),
        evaluations: spec.max_evaluations,
        batch: spec.batch_size(),
        seed: spec.seed,
        strategy: super::bayesian::Strategy {
            batch_belief: spec.batch_belief.unwrap_or_default(),
            unfinished: spec.unfinished.unwrap_or_default(),
        },
    };
    // The initial design is iteration 0 (its first call), each batch after it the next.
    let calls = AtomicU64::new(0);
    let evaluate = |points: &[Vec<f64>]| -> Result<Vec<super::bayesian::Outcome>> {
        let call = calls.fetch_add(1, Ordering::SeqCst);
        problem.iteration.store(call, Ordering::SeqCst);
        problem.evaluate(points)?;
        let history = lock(&problem.history);
        let new = &history[history.len() - points.len()..];
        Ok(new.iter().map(|e| problem.parts_of(&e.run_ids)).collect())
    };
    let result = super::bayesian::minimise(plan, &evaluate);
    if let Some(e) = lock(&problem.environment).take() {
        return Err(e);
    }
    let ended = result.map_err(|e| input_error!("{}: {e}", problem.study.path.display()))?;
    if let super::bayesian::Ended::Converged { evaluated } = ended {
        problem.reporter.warn(&format!(
            "note: solver \"bayesian\" ended after {evaluated} of max_evaluations = {}: three batches running it proposed only points too close to ones evaluated, which egobox takes for convergence; a new seed, a larger `batch` or `batch_belief = \"pessimistic\"` look further",
            spec.max_evaluations
        ));
    }
    Ok(())
}

/// `best.toml`: the best parameters as `"path" = value`, with the command line per case.
fn write_best(
    out: &Path,
    study: &Study,
    cases: &[Case],
    spec: &Optimise,
    best: &Evaluation,
) -> Result<()> {
    let mut text = format!(
        "# Best of the optimisation `{}` ({:?}): objective {:e}.\n",
        study.file.name.get_ref(),
        spec.solver,
        best.objective
    );
    let sets: Vec<String> = spec
        .parameters
        .iter()
        .zip(&best.values)
        .map(|(r, v)| format!("--set {}={v}", r.path))
        .collect();
    let base: Vec<String> = base_settings(study)
        .iter()
        .filter(|s| s.path != "case.name")
        .map(|s| format!("--set '{}={}'", s.path, s.value))
        .collect();
    for (case, run_id) in cases.iter().zip(&best.run_ids) {
        let case_name = base_settings(study)
            .iter()
            .chain(&case.settings)
            .rev()
            .find(|s| s.path == "case.name")
            .and_then(|s| s.value.as_str().map(String::from))
            .unwrap_or_else(|| "hydrostatic".into());
        let extra: Vec<String> = case
            .settings
            .iter()
            .filter(|s| s.path != "case.name")
            .map(|s| format!("--set '{}={}'", s.path, s.value))
            .collect();
        text.push_str(&format!(
            "# case {} (run {run_id}): pidsph simulate {case_name} {} {} {}\n",
            case.name,
            base.join(" "),
            extra.join(" "),
            sets.join(" ")
        ));
    }
    for (r, v) in spec.parameters.iter().zip(&best.values) {
        text.push_str(&format!("\"{}\" = {v:?}\n", r.path));
    }
    write_text_atomic(&out.join("best.toml"), &text)
}

#[cfg(test)]
mod tests {
    use super::distinct_best;

    /// The twins `spheric2-cheapest`'s batch proposed (0.1-0.2% of each range apart) are one
    /// setting at the default separation; the next best point far enough away is confirmed
    /// instead, and with no separation the twin is.
    #[test]
    fn near_twins_are_confirmed_once() {
        let separation = crate::study::definition::Screen::DEFAULT_SEPARATION;
        let objectives = [3.0, 1.0, 1.1, 2.0, 1.0];
        let units = vec![
            vec![0.9, 0.9],
            vec![0.500, 0.300],
            vec![0.501, 0.302],
            vec![0.52, 0.36],
            vec![0.500, 0.300],
        ];
        // Lowest first; the exact duplicate (index 4, tied) and the twin (2) are skipped; 3 is
        // 0.06 away in the second coordinate.
        assert_eq!(distinct_best(&objectives, &units, 2, separation), [1, 3]);
        assert_eq!(distinct_best(&objectives, &units, 3, separation), [1, 3, 0]);
        // Fewer than asked when the rest are twins.
        assert_eq!(distinct_best(&objectives, &units, 5, separation), [1, 3, 0]);
        // Without a separation any difference counts, an exact duplicate never does.
        assert_eq!(distinct_best(&objectives, &units, 3, 0.0), [1, 2, 3]);
        // The earlier of two equal objectives first.
        assert_eq!(
            distinct_best(&[1.0, 1.0], &[vec![0.0], vec![1.0]], 2, 0.05),
            [0, 1]
        );
    }
}
