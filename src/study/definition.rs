//! Study files (`studies/*.toml`): a name, a description, a base configuration, the parameters
//! varied (grid axes, zipped axes, random or Latin-hypercube samples) and the scoring.
//!
//! ```toml
//! name = "ki-kd-grid"
//! description = "What it shows"
//! case = "hydrostatic"
//!
//! [base]                     # any parameter path = value
//! "eos.model" = "pid"
//! "numerics.end_time" = 3.0
//!
//! [[axes]]                   # a grid axis: values, or a linear / log range
//! path = "eos.ki_factor"
//! log = { min = 0.1, max = 10.0, count = 5 }
//!
//! [[axes]]
//! path = "eos.kd_factor"
//! values = [0.5, 1.0, 2.0]
//! zip = "gains"              # axes with the same zip group vary together, not crossed
//!
//! [sample]                   # instead of (or with) axes: random or latin-hypercube points
//! method = "latin-hypercube"
//! count = 8
//! seed = 1
//! ranges = [{ path = "eos.ki_factor", min = 0.1, max = 10.0, scale = "log" }]
//!
//! [scoring]
//! weights = { density_error_mean = 1.0 }   # the ranking: a weighted sum of score columns
//! unstable = "last"                        # unstable or failed runs rank after all others
//!
//! [reference]                # a dam break's reference run: the case defaults with these
//! "eos.model" = "tait"       # settings (not the base), run first; every run's front and first
//!                            # probe are scored against it (front_deviation, probe_deviation)
//! ```
//!
//! Every error names the file, line and column, the key and what would be valid.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use toml::Spanned;

use super::bayesian::{BatchBelief, Unfinished};
use crate::error::Result;
use crate::input_error;
use crate::scores::margin;

/// A study file as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyFile {
    pub name: Spanned<String>,
    pub description: String,
    /// The case (`case.name`), unless an axis varies it.
    #[serde(default)]
    pub case: Option<Spanned<String>>,
    /// Parameter settings shared by every run, `"path" = value`.
    #[serde(default)]
    pub base: BTreeMap<String, Spanned<toml::Value>>,
    #[serde(default)]
    pub axes: Vec<Spanned<Axis>>,
    #[serde(default)]
    pub sample: Option<Spanned<Sample>>,
    #[serde(default)]
    pub scoring: Option<Spanned<ScoringSpec>>,
    /// An optimisation instead of axes and samples.
    #[serde(default)]
    pub optimise: Option<Spanned<Optimise>>,
    /// The reference run of a dam-break study: settings on the case's defaults (the base does
    /// not apply), `"path" = value` (crate::study::reference).
    #[serde(default)]
    pub reference: Option<Spanned<BTreeMap<String, toml::Value>>>,
    /// The most runs (or optimisation evaluations and swarm particles) the study may ask for;
    /// [`DEFAULT_MAX_RUNS`] unless given. Checked before anything is expanded or allocated.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_runs: Option<usize>,
}

pub use crate::config::MAX_NAME_LEN;

/// The most runs a study may ask for unless it sets `max_runs`.
pub const DEFAULT_MAX_RUNS: usize = 100_000;

/// An optimisation: argmin chooses the parameters, within bounds, to minimise the study's
/// scoring (summed over `cases` with their weights).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Optimise {
    pub solver: SolverName,
    /// The parameters tuned, each with bounds and a scale (the same form as sample ranges).
    pub parameters: Vec<SampleRange>,
    /// Most objective evaluations.
    pub max_evaluations: usize,
    /// Most solver iterations (default: no limit but the evaluations).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_iterations: Option<u64>,
    pub seed: u64,
    /// Particle-swarm size (default 8).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub particles: Option<usize>,
    /// Bayesian optimisation: points proposed a batch (default 2), whatever the threads.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub batch: Option<usize>,
    /// Bayesian optimisation: what a batch's later points assume of its earlier ones, `"mean"`
    /// (default) or `"pessimistic"` (study/bayesian.rs, [`BatchBelief`]). Left out of the
    /// serialised definition when not given, so that a search defined before the key resumes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub batch_belief: Option<BatchBelief>,
    /// Bayesian optimisation: how the probability of finishing `ok` enters a proposal,
    /// `"floor"` (default) or `"weighted"` ([`Unfinished`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unfinished: Option<Unfinished>,
    /// Several cases in one objective; each adds its settings to the base.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub cases: Vec<ObjectiveCase>,
    /// Coarse screening: the search's evaluations run at a cheaper fidelity, then its best are
    /// confirmed at the study's own (docs/pruning.md, "Coarse screening").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub screen: Option<Screen>,
}

/// A cheaper fidelity the search screens its candidates at (`[optimise.screen]`).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Screen {
    /// Settings on top of every evaluation's during the search (`"case.dp" = 0.04`,
    /// `"numerics.end_time" = 1.0`); not the tuned parameters.
    pub settings: BTreeMap<String, toml::Value>,
    /// How many of the best screened settings (distinct, lowest objective first) are run again
    /// at the study's fidelity; the best reported is the best of those.
    pub confirm: usize,
    /// How far apart two confirmed settings must be to count as distinct: more than this in
    /// at least one parameter's unit coordinate (its range mapped onto [0, 1], logarithmically
    /// for `scale = "log"`). 0 confirms any two settings that differ at all, so a search that
    /// proposes near-twins confirms one point twice.
    /// Left out of the serialised definition at its default, so that a search defined before
    /// the key existed resumes (the resume key serialises the definition).
    #[serde(
        default = "Screen::default_separation",
        skip_serializing_if = "Screen::is_default_separation"
    )]
    pub separation: f64,
}

impl Screen {
    /// 5% of a parameter's range: twins a search's batch proposes side by side (0.1% apart in
    /// `spheric2-cheapest`) are one setting; the points of a six-point design are not.
    pub const DEFAULT_SEPARATION: f64 = 0.05;

    fn default_separation() -> f64 {
        Self::DEFAULT_SEPARATION
    }

    fn is_default_separation(separation: &f64) -> bool {
        *separation == Self::DEFAULT_SEPARATION
    }

    /// The screening settings as settings.
    pub fn settings(&self) -> Vec<crate::config::Setting> {
        self.settings
            .iter()
            .map(|(path, value)| crate::config::Setting::new(path.clone(), value.clone()))
            .collect()
    }
}

impl Optimise {
    /// Points a batch of the Bayesian search.
    pub fn batch_size(&self) -> usize {
        self.batch.unwrap_or(2)
    }
}

#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum SolverName {
    NelderMead,
    ParticleSwarm,
    /// Constrained Bayesian optimisation (egobox's `Egor`; `study/bayesian.rs`).
    Bayesian,
}

impl SolverName {
    /// The name a study file gives the solver.
    pub fn name(self) -> &'static str {
        match self {
            SolverName::NelderMead => "nelder-mead",
            SolverName::ParticleSwarm => "particle-swarm",
            SolverName::Bayesian => "bayesian",
        }
    }
}

/// One case of a multi-case objective.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ObjectiveCase {
    /// A label for tables.
    pub name: String,
    pub weight: f64,
    /// Settings added to the base, `"path" = value` (e.g. `"case.name" = "dambreak"`).
    #[serde(default)]
    pub settings: BTreeMap<String, toml::Value>,
}

/// One varied parameter.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Axis {
    pub path: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub values: Option<Vec<toml::Value>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub linear: Option<Range>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub log: Option<Range>,
    /// Axes sharing a zip group vary together (same length), the groups are crossed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub zip: Option<String>,
}

/// `count` points from `min` to `max`, both included: `min + k step` (linear) or
/// `min (max/min)^(k/(count-1))` (log), computed from `k`, never accumulated.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Range {
    pub min: f64,
    pub max: f64,
    pub count: usize,
}

/// Random or Latin-hypercube points over bounded ranges.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Sample {
    pub method: SampleMethod,
    pub count: usize,
    pub seed: u64,
    pub ranges: Vec<SampleRange>,
}

#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum SampleMethod {
    Random,
    LatinHypercube,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SampleRange {
    pub path: String,
    pub min: f64,
    pub max: f64,
    #[serde(default)]
    pub scale: Scale,
}

#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Scale {
    #[default]
    Linear,
    Log,
}

/// How runs are ranked (and what an optimiser minimises).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ScoringSpec {
    /// Score columns and their weights; the objective is the weighted sum (lower is better).
    pub weights: BTreeMap<String, f64>,
    /// Where unstable and failed runs rank.
    #[serde(default)]
    pub unstable: UnstableRank,
    /// The scoring window as a fraction of the simulated time (`scoring.window_fraction` of
    /// every run), when given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub window_fraction: Option<f64>,
    /// Upper bounds on score columns (e.g. `density_error_mean = 1e-3`). A run that exceeds
    /// one gets the objective `CONSTRAINT_PENALTY (1 + sum of relative excesses)` (a bound of 0
    /// counts its excess as it is): it ranks after every run that keeps the bounds, and an
    /// optimiser still sees the way back.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub constraints: BTreeMap<String, f64>,
    /// Stop a run as `pruned` as soon as its scores so far break one of the constraints for
    /// good (those `config::PRUNABLE` names; each run's `scoring.prune`, docs/pruning.md).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub prune: bool,
}

/// The objective of a run that breaks a constraint, before its excess is added: far above any
/// objective of a run that keeps them.
pub const CONSTRAINT_PENALTY: f64 = 1e20;

/// The objective of a run past its bounds by `excess` (the sum of its relative excesses):
/// `CONSTRAINT_PENALTY (1 + excess)`.
pub fn past_bounds(excess: f64) -> f64 {
    CONSTRAINT_PENALTY * (1.0 + excess)
}

/// The excess an objective carries past the bounds ([`past_bounds`] undone); `None` for the
/// objective of a run within them.
pub fn excess_past_bounds(objective: f64) -> Option<f64> {
    (objective >= CONSTRAINT_PENALTY).then(|| objective / CONSTRAINT_PENALTY - 1.0)
}

/// Where runs that did not finish `ok` rank.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize, PartialEq)]
#[serde(rename_all = "lowercase", tag = "rank", content = "value")]
pub enum UnstableRank {
    /// After every run that finished `ok`.
    #[default]
    Last,
    /// With this objective value.
    Penalty(f64),
}

/// A study, checked.
#[derive(Debug, Clone)]
pub struct Study {
    pub path: PathBuf,
    pub file: StudyFile,
    pub scoring: ScoringSpec,
}

/// `file:line:column` of a byte offset.
pub fn location(path: &Path, text: &str, offset: usize) -> String {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.len() - before.rfind('\n').map_or(0, |k| k + 1) + 1;
    format!("{}:{line}:{column}", path.display())
}

/// Reads and checks a study file. Syntax and type errors, unknown keys and impossible values
/// are all reported with file, line and column before any run starts.
pub fn load(path: &Path) -> Result<Study> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| input_error!("{}: cannot read the study: {e}", path.display()))?;
    parse(path, &text)
}

/// [`load`] from text.
pub fn parse(path: &Path, text: &str) -> Result<Study> {
    let file: StudyFile = toml::from_str(text).map_err(|e| {
        let at = e
            .span()
            .map(|s| location(path, text, s.start))
            .unwrap_or_else(|| path.display().to_string());
        input_error!("{at}: {}", e.message().trim())
    })?;
    let at = |offset: usize| location(path, text, offset);
    check_study_name(&file, &at)?;
    check_what_varies(path, &file, &at)?;
    let mut varied = check_axes(&file, &at)?;
    check_run_count(path, &file)?;
    check_sample(&file, &at, &mut varied)?;
    let scoring = match &file.scoring {
        Some(s) => checked_scoring(s, file.reference.is_some(), &at(s.span().start))?,
        None => ScoringSpec {
            weights: BTreeMap::from([("density_error_mean".to_string(), 1.0)]),
            unstable: UnstableRank::Last,
            window_fraction: None,
            constraints: BTreeMap::new(),
            prune: false,
        },
    };
    Ok(Study {
        path: path.to_path_buf(),
        file,
        scoring,
    })
}

/// The study's name names its output folder.
fn check_study_name(file: &StudyFile, at: &dyn Fn(usize) -> String) -> Result<()> {
    let name = file.name.get_ref();
    if crate::config::is_plain_name(name, true) {
        return Ok(());
    }
    Err(input_error!(
        "{}: `name` = {:?} ({} characters): must be 1 to {MAX_NAME_LEN} letters, digits, - or _ (it names the output folder)",
        at(file.name.span().start),
        crate::config::shown(name),
        name.chars().count()
    ))
}

/// A study either optimises (`[optimise]` alone) or sweeps (`[[axes]]`, `[sample]`), and
/// varies something.
fn check_what_varies(path: &Path, file: &StudyFile, at: &dyn Fn(usize) -> String) -> Result<()> {
    if let Some(o) = &file.optimise {
        let here = at(o.span().start);
        if !file.axes.is_empty() || file.sample.is_some() {
            return Err(input_error!(
                "{here}: a study either optimises or sweeps: [optimise] goes without [[axes]] and [sample]"
            ));
        }
        check_optimise(&here, o.get_ref())?;
    } else if file.axes.is_empty() && file.sample.is_none() {
        return Err(input_error!(
            "{}: the study varies nothing: give [[axes]], [sample] or [optimise]",
            path.display()
        ));
    }
    Ok(())
}

/// Each axis has one kind of values, its range possible, its zip group's length, and a path
/// no other axis varies; returns the paths varied.
fn check_axes(
    file: &StudyFile,
    at: &dyn Fn(usize) -> String,
) -> Result<std::collections::BTreeSet<String>> {
    let mut zip_lengths: BTreeMap<String, (usize, usize)> = BTreeMap::new();
    for axis in &file.axes {
        let a = axis.get_ref();
        let here = at(axis.span().start);
        let given = [a.values.is_some(), a.linear.is_some(), a.log.is_some()]
            .iter()
            .filter(|&&g| g)
            .count();
        if given != 1 {
            return Err(input_error!(
                "{here}: axis `{}` needs exactly one of `values`, `linear` or `log`",
                a.path
            ));
        }
        if let Some(values) = &a.values {
            if values.is_empty() {
                return Err(input_error!("{here}: axis `{}` has no values", a.path));
            }
        }
        for (kind, range) in [("linear", &a.linear), ("log", &a.log)] {
            if let Some(r) = range {
                check_range(&here, &a.path, kind, r)?;
            }
        }
        if let Some(group) = &a.zip {
            let n = axis_len(a);
            let entry = zip_lengths
                .entry(group.clone())
                .or_insert((n, axis.span().start));
            if entry.0 != n {
                return Err(input_error!(
                    "{here}: axis `{}` has {n} values but the other axes of zip group `{group}` have {} (zipped axes vary together and need equal lengths)",
                    a.path,
                    entry.0
                ));
            }
        }
    }
    let mut seen = std::collections::BTreeSet::new();
    for axis in &file.axes {
        if !seen.insert(axis.get_ref().path.clone()) {
            return Err(input_error!(
                "{}: parameter `{}` is varied by two axes",
                at(axis.span().start),
                axis.get_ref().path
            ));
        }
    }
    Ok(seen)
}

/// A sample draws at least one run over possible ranges of paths no axis varies.
fn check_sample(
    file: &StudyFile,
    at: &dyn Fn(usize) -> String,
    seen: &mut std::collections::BTreeSet<String>,
) -> Result<()> {
    if let Some(sample) = &file.sample {
        let s = sample.get_ref();
        let here = at(sample.span().start);
        if s.count == 0 {
            return Err(input_error!("{here}: sample `count` must be at least 1"));
        }
        if s.ranges.is_empty() {
            return Err(input_error!(
                "{here}: sample needs at least one entry in `ranges`"
            ));
        }
        for r in &s.ranges {
            let bad = !(r.min.is_finite() && r.max.is_finite() && r.min < r.max)
                || (r.scale == Scale::Log && r.min <= 0.0);
            if bad {
                return Err(input_error!(
                    "{here}: sample range of `{}` from {} to {} is impossible: need min < max{}",
                    r.path,
                    r.min,
                    r.max,
                    if r.scale == Scale::Log {
                        ", both > 0 on a log scale"
                    } else {
                        ""
                    }
                ));
            }
            if !seen.insert(r.path.clone()) {
                return Err(input_error!(
                    "{here}: parameter `{}` is varied twice (axis and sample, or two ranges)",
                    r.path
                ));
            }
        }
    }
    Ok(())
}

/// The `[scoring]` section, checked: weights of rankable columns, finite weights, bounds and
/// penalty, a reference where a column compares with one, the window in (0, 1].
fn checked_scoring(
    s: &toml::Spanned<ScoringSpec>,
    has_reference: bool,
    here: &str,
) -> Result<ScoringSpec> {
    let spec = s.get_ref().clone();
    if spec.weights.is_empty() {
        return Err(input_error!(
            "{here}: scoring `weights` is empty; weight one or more of: {}",
            crate::scores::columns::rankable_names().join(", ")
        ));
    }
    if let UnstableRank::Penalty(p) = spec.unstable {
        if !p.is_finite() {
            return Err(input_error!(
                "{here}: scoring `unstable` penalty = {p} must be a finite number"
            ));
        }
    }
    for (column, value) in spec.weights.iter().chain(&spec.constraints) {
        if !value.is_finite() {
            return Err(input_error!(
                "{here}: scoring weight or constraint of `{column}` = {value} must be a finite number"
            ));
        }
    }
    for column in spec.constraints.keys() {
        if !crate::scores::columns::rankable(column) {
            return Err(input_error!(
                "{here}: cannot constrain `{column}`; valid: {}",
                crate::scores::columns::rankable_names().join(", ")
            ));
        }
    }
    for column in spec.weights.keys() {
        if !crate::scores::columns::rankable(column) {
            return Err(input_error!(
                "{here}: cannot rank by `{column}`; valid: {}",
                crate::scores::columns::rankable_names().join(", ")
            ));
        }
    }
    if !has_reference {
        let needs: Vec<&str> = spec
            .weights
            .keys()
            .chain(spec.constraints.keys())
            .map(String::as_str)
            .filter(|c| {
                crate::scores::columns::column(c)
                    .is_some_and(|c| c.group == crate::scores::columns::Group::Reference)
            })
            .collect();
        if let Some(column) = needs.first() {
            return Err(input_error!(
                "{here}: `{column}` compares each run with a reference run, and the study has no [reference] section (e.g. `[reference]` with `\"eos.model\" = \"tait\"`)"
            ));
        }
    }
    if let Some(w) = spec.window_fraction {
        if !(w > 0.0 && w <= 1.0) {
            return Err(input_error!(
                "{here}: `window_fraction` = {w} must be in (0, 1]"
            ));
        }
    }
    if spec.prune && spec.prune_bounds().is_empty() {
        let names: Vec<&str> = crate::config::PRUNABLE.iter().map(|(n, _)| *n).collect();
        return Err(input_error!(
            "{here}: `prune = true`, but no constraint can prune a run; constrain one of: {} (docs/pruning.md)",
            names.join(", ")
        ));
    }
    Ok(spec)
}

/// Refuses a study that asks for more runs than its `max_runs`: the grid's product (each zip group
/// one dimension) times the sample count, or an optimisation's evaluations and swarm size,
/// estimated in floating point before anything is expanded.
fn check_run_count(path: &Path, file: &StudyFile) -> Result<()> {
    let limit = file.max_runs.unwrap_or(DEFAULT_MAX_RUNS);
    let mut groups = std::collections::BTreeSet::new();
    let mut runs = 1.0f64;
    for axis in &file.axes {
        let a = axis.get_ref();
        if a.zip.as_ref().is_none_or(|g| groups.insert(g.clone())) {
            runs *= axis_len(a) as f64;
        }
    }
    if let Some(s) = &file.sample {
        runs *= s.get_ref().count.max(1) as f64;
    }
    let mut what = "runs";
    if let Some(o) = &file.optimise {
        let o = o.get_ref();
        runs = o.max_evaluations.max(o.particles.unwrap_or(0)) as f64;
        what = "optimisation evaluations (or swarm particles)";
    }
    if runs > limit as f64 {
        return Err(input_error!(
            "{}: the study asks for {runs:.3e} {what}, above its limit `max_runs` = {limit}; set `max_runs = N` at the top of the study file to allow more",
            path.display()
        ));
    }
    Ok(())
}

/// `[optimise.screen]`: something to screen with, not a tuned parameter, a confirmation count
/// within the budget, and parameters that exist (their values are checked with each run's).
fn check_screen(here: &str, o: &Optimise, screen: &Screen) -> Result<()> {
    if screen.settings.is_empty() {
        return Err(input_error!(
            "{here}: optimise.screen needs `settings`, the cheaper fidelity (e.g. {{ \"case.dp\" = 0.04 }})"
        ));
    }
    if let Some(r) = o
        .parameters
        .iter()
        .find(|r| screen.settings.contains_key(&r.path))
    {
        return Err(input_error!(
            "{here}: optimise.screen sets `{}`, which the search tunes; screen with other parameters",
            r.path
        ));
    }
    if screen.confirm == 0 || screen.confirm > o.max_evaluations {
        return Err(input_error!(
            "{here}: optimise.screen `confirm` = {} must be from 1 to max_evaluations ({})",
            screen.confirm,
            o.max_evaluations
        ));
    }
    if !(0.0..1.0).contains(&screen.separation) {
        return Err(input_error!(
            "{here}: optimise.screen `separation` = {} must be at least 0 and below 1 (a fraction of each parameter's range)",
            screen.separation
        ));
    }
    for path in screen.settings.keys() {
        let known = crate::config::param_of("dambreak", path)
            .or_else(|| crate::config::param_of("hydrostatic", path));
        if known.is_none() {
            return Err(input_error!(
                "{here}: optimise.screen sets `{path}`, which is no parameter (`pidsph list` shows them)"
            ));
        }
    }
    Ok(())
}

fn check_optimise(here: &str, o: &Optimise) -> Result<()> {
    if o.max_evaluations == 0 {
        return Err(input_error!(
            "{here}: optimise `max_evaluations` must be at least 1 (the evaluation budget)"
        ));
    }
    if o.max_iterations == Some(0) {
        return Err(input_error!(
            "{here}: optimise `max_iterations` must be at least 1"
        ));
    }
    if o.parameters.is_empty() {
        return Err(input_error!(
            "{here}: optimise needs at least one entry in `parameters`"
        ));
    }
    if o.particles.is_some_and(|n| n < 2) {
        return Err(input_error!(
            "{here}: optimise `particles` must be at least 2"
        ));
    }
    if o.batch.is_some_and(|n| n < 1) {
        return Err(input_error!("{here}: optimise `batch` must be at least 1"));
    }
    if o.solver != SolverName::Bayesian {
        let only_bayesian = [
            ("batch", o.batch.is_some()),
            ("batch_belief", o.batch_belief.is_some()),
            ("unfinished", o.unfinished.is_some()),
        ];
        if let Some((key, _)) = only_bayesian.iter().find(|(_, given)| *given) {
            return Err(input_error!(
                "{here}: optimise `{key}` belongs to solver \"bayesian\", not \"{}\"; remove it or set solver = \"bayesian\"",
                o.solver.name()
            ));
        }
    }
    if o.solver == SolverName::Bayesian {
        let least = super::bayesian::Plan::least_evaluations(o.parameters.len(), o.batch_size());
        if o.max_evaluations < least {
            return Err(input_error!(
                "{here}: solver \"bayesian\" needs max_evaluations >= {least} (an initial design of {} points for {} parameters, then one batch of {})",
                least - o.batch_size(),
                o.parameters.len(),
                o.batch_size()
            ));
        }
    }
    let mut seen = std::collections::BTreeSet::new();
    for r in &o.parameters {
        let log = r.scale == Scale::Log;
        if !(r.min.is_finite() && r.max.is_finite() && r.min < r.max) || (log && r.min <= 0.0) {
            return Err(input_error!(
                "{here}: optimise bounds of `{}` from {} to {} are impossible: need min < max{}",
                r.path,
                r.min,
                r.max,
                if log { ", both > 0 on a log scale" } else { "" }
            ));
        }
        if !seen.insert(r.path.as_str()) {
            return Err(input_error!(
                "{here}: parameter `{}` is tuned twice",
                r.path
            ));
        }
    }
    if let Some(screen) = &o.screen {
        check_screen(here, o, screen)?;
    }
    for c in &o.cases {
        if !(c.weight.is_finite() && c.weight > 0.0) {
            return Err(input_error!(
                "{here}: case `{}` has weight {}: must be > 0",
                c.name,
                c.weight
            ));
        }
    }
    Ok(())
}

fn check_range(here: &str, path: &str, kind: &str, r: &Range) -> Result<()> {
    let log = kind == "log";
    let ok = r.min.is_finite()
        && r.max.is_finite()
        && r.count >= 1
        && (r.count == 1 || r.min < r.max)
        && (!log || r.min > 0.0);
    if ok {
        Ok(())
    } else {
        Err(input_error!(
            "{here}: axis `{path}`: {kind} range min = {}, max = {}, count = {} is impossible: need count >= 1, min < max{}",
            r.min,
            r.max,
            r.count,
            if log { ", min > 0 on a log scale" } else { "" }
        ))
    }
}

/// Number of values of an axis.
pub fn axis_len(a: &Axis) -> usize {
    a.values
        .as_ref()
        .map(Vec::len)
        .or(a.linear.map(|r| r.count))
        .or(a.log.map(|r| r.count))
        .unwrap_or(0)
}

impl ScoringSpec {
    /// The constraints a run can be stopped on (`scoring.prune` of each run when `prune`).
    pub fn prune_bounds(&self) -> Vec<(String, f64)> {
        if !self.prune {
            return Vec::new();
        }
        self.constraints
            .iter()
            .filter(|(c, _)| crate::config::PRUNABLE.iter().any(|(name, _)| name == c))
            .map(|(c, b)| (c.clone(), *b))
            .collect()
    }

    /// What a constrained solver learns of a run: the weighted sum of its score columns and
    /// each constraint's [`margin`] in the order of `constraints` (feasible at or below 0);
    /// `None` for a run that did not finish `ok` or misses a score.
    pub fn parts(&self, scores: &crate::scores::Scores) -> Option<(f64, Vec<f64>)> {
        if scores.status != crate::scores::Status::Ok {
            return None;
        }
        let mut margins = Vec::with_capacity(self.constraints.len());
        for (column, limit) in &self.constraints {
            margins.push(margin(
                crate::scores::columns::value(scores, column)?,
                *limit,
            ));
        }
        let mut total = 0.0;
        for (column, w) in &self.weights {
            total += w * crate::scores::columns::value(scores, column)?;
        }
        (total.is_finite() && margins.iter().all(|m| m.is_finite())).then_some((total, margins))
    }

    /// The constraints whose score a run that finished `ok` lacks (a score its case or fidelity
    /// cannot read: a sensor's arrival on a grid too coarse to wet the sensor, say). Such a run
    /// has no objective and ranks with the runs that did not finish, so a search learns nothing
    /// from it but that; empty for a run that did not finish `ok`.
    pub fn unscored_constraints(&self, scores: &crate::scores::Scores) -> Vec<&str> {
        if scores.status != crate::scores::Status::Ok {
            return Vec::new();
        }
        self.constraints
            .keys()
            .filter(|c| crate::scores::columns::value(scores, c).is_none())
            .map(String::as_str)
            .collect()
    }

    /// The objective of a run (lower is better): the weighted sum of its score columns, `None`
    /// when a weighted score is missing. A run past a bound ranks after every run within all
    /// of them, by its excess; a pruned run so too, by the least excess its floor shows (what
    /// it would have ranked at, at best, had it run on). Other runs that did not finish `ok`
    /// get the penalty or `None`.
    pub fn objective(&self, scores: &crate::scores::Scores) -> Option<f64> {
        if let (crate::scores::Status::Pruned, Some(excess)) = (scores.status, scores.pruned_excess)
        {
            return Some(past_bounds(excess));
        }
        if scores.status != crate::scores::Status::Ok {
            return match self.unstable {
                UnstableRank::Penalty(p) => Some(p),
                UnstableRank::Last => None,
            };
        }
        let mut excess = 0.0;
        for (column, limit) in &self.constraints {
            let v = crate::scores::columns::value(scores, column)?;
            if v > *limit {
                excess += margin(v, *limit);
            }
        }
        if excess > 0.0 {
            return Some(past_bounds(excess));
        }
        let mut total = 0.0;
        for (column, w) in &self.weights {
            total += w * crate::scores::columns::value(scores, column)?;
        }
        total.is_finite().then_some(total)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scores::{Scores, Status};

    /// A scoring of `weight` times `steps` within two bounds (`particles_left` 0,
    /// `density_error_run` 1e-3), and an `ok` run of 100 steps inside both.
    fn bounded(weight: f64) -> (ScoringSpec, Scores) {
        let spec = ScoringSpec {
            weights: BTreeMap::from([("steps".to_string(), weight)]),
            unstable: UnstableRank::Last,
            window_fraction: None,
            constraints: BTreeMap::from([
                ("particles_left".to_string(), 0.0),
                ("density_error_run".to_string(), 1e-3),
            ]),
            prune: false,
        };
        let mut s = Scores::empty();
        s.status = Status::Ok;
        s.steps = 100;
        s.density_error_run = Some(5e-4);
        (spec, s)
    }

    /// A run within every bound is ranked by its weights; one past a bound ranks after all of
    /// them, the further past the later, a bound of zero included (its excess counted as it
    /// is, so the objective stays finite and ordered).
    #[test]
    fn runs_past_a_bound_rank_last_in_order_of_their_excess() {
        let (spec, mut s) = bounded(1.0);
        assert_eq!(spec.objective(&s), Some(100.0));
        let mut past = |left: u64, error: f64| {
            s.particles_left = left;
            s.density_error_run = Some(error);
            spec.objective(&s).expect("ranked")
        };
        assert_eq!(past(0, 2e-3), CONSTRAINT_PENALTY * 2.0);
        let (few, many) = (past(3, 5e-4), past(30, 5e-4));
        assert_eq!(few, CONSTRAINT_PENALTY * 4.0);
        assert!(many > few && many.is_finite());
    }

    /// A run that finished `ok` without a constraint's score is named with that constraint
    /// and has no objective (it ranks with the unfinished); with the score it is named with
    /// none, and a run that did not finish is not named whatever it lacks.
    #[test]
    fn an_ok_run_without_a_constraints_score_is_named_unscored() {
        let (spec, mut s) = bounded(1.0);
        assert!(spec.unscored_constraints(&s).is_empty());
        s.density_error_run = None;
        assert_eq!(spec.unscored_constraints(&s), vec!["density_error_run"]);
        assert_eq!(spec.objective(&s), None);
        s.status = Status::Unstable;
        assert!(spec.unscored_constraints(&s).is_empty());
    }

    /// A pruned run ranks where a finished run of its floor's excess would: after every run
    /// within the bounds, level with a finished run past its bound by as much, before one
    /// further past; a pruned run of a table written before its excess was recorded, and an
    /// unstable run, rank as the study's rule for runs that did not finish says.
    #[test]
    fn a_pruned_run_ranks_by_the_excess_its_floor_shows() {
        let (spec, ok) = bounded(1.0);
        let finished_past = |error: f64| {
            let mut s = ok.clone();
            s.density_error_run = Some(error);
            spec.objective(&s).expect("ranked")
        };
        let mut pruned = ok.clone();
        pruned.status = Status::Pruned;
        pruned.density_error_run = Some(4e-4);
        pruned.pruned_excess = Some(1.0);
        let rank = spec.objective(&pruned).expect("a pruned run ranks");
        assert!(rank > spec.objective(&ok).expect("ok"));
        assert_eq!(rank, finished_past(2e-3));
        assert!(rank < finished_past(3e-3));
        pruned.pruned_excess = None;
        assert_eq!(spec.objective(&pruned), None);
        let mut unstable = ok.clone();
        unstable.status = Status::Unstable;
        unstable.pruned_excess = Some(1.0);
        assert_eq!(spec.objective(&unstable), None);
    }

    /// A constrained solver sees what the ranking sees: the weighted sum and each bound's
    /// margin in the order of the constraints (`density_error_run` before `particles_left`),
    /// the ranking's penalty the sum of the positive margins; nothing for a run that is not
    /// `ok`.
    #[test]
    fn a_solver_sees_the_objective_and_each_bounds_margin() {
        let (spec, mut s) = bounded(2.0);
        assert_eq!(spec.parts(&s), Some((200.0, vec![-0.5, 0.0])));
        s.particles_left = 3;
        s.density_error_run = Some(3e-3);
        let (objective, margins) = spec.parts(&s).expect("ok");
        assert_eq!(objective, 200.0);
        assert!(
            (margins[0] - 2.0).abs() < 1e-12 && margins[1] == 3.0,
            "{margins:?}"
        );
        let ranked = spec.objective(&s).expect("ranked");
        assert!(
            (ranked / CONSTRAINT_PENALTY - 6.0).abs() < 1e-12,
            "{ranked}"
        );
        s.status = Status::Unstable;
        assert_eq!(spec.parts(&s), None);
    }
}
