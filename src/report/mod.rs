//! `pidsph report <folder>`: one self-contained `report.html` for a study folder or a run folder,
//! to open offline in a browser: the definition and the command that reruns it, a summary (runs
//! by status, the best runs, the optimiser's progress, the stability prediction against the
//! verdicts), the runs table (sortable by any column), a section per run (settings, scores,
//! status reason, time-series figures) and every figure of `figures/`, as images.
//!
//! The report reads what is there and says what is missing: a torn `runs.csv` keeps its
//! readable rows and lists the others, a run without `summary.csv` or `timeseries.csv` is
//! named. It writes `report.html` in the folder and nothing else, anywhere.

mod folder;
mod page;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use crate::config::compare;
use crate::error::Result;
use crate::input_error;
use crate::scores::columns;
use folder::Folder;

/// Time-series columns a run's section draws in a study report (when the run has them), besides
/// the first probe (and its moving mean against the experiment's band): the density error and
/// mean density, the front. A run folder's own report draws every column.
const STUDY_RUN_SERIES: &[&str] = &["density_error_mean", "mean_density", "front_x"];

/// Points per curve in the report's figures: enough for a 1000-pixel-wide figure, and it keeps
/// a study's page a few megabytes.
const MAX_POINTS: usize = 500;

/// A table read leniently: the rows whose cells match the header, and what was wrong with the
/// others.
#[derive(Debug, Clone, Default)]
pub struct Table {
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

impl Table {
    pub fn index(&self, column: &str) -> Option<usize> {
        self.header.iter().position(|h| h == column)
    }

    pub fn cell<'a>(&self, row: &'a [String], column: &str) -> Option<&'a str> {
        row.get(self.index(column)?).map(String::as_str)
    }
}

/// Reads a CSV table keeping what can be read; `problems` gets a line for each row or part
/// that cannot (a torn last line, a ragged row, bytes that are not UTF-8).
fn read_table(folder: &mut Folder, path: &Path) -> Option<Table> {
    let bytes = folder.read(path)?;
    let problems = &mut folder.problems;
    let mut reader = csv::ReaderBuilder::new()
        .flexible(true)
        .from_reader(bytes.as_slice());
    let header: Vec<String> = match reader.headers() {
        Ok(h) => h.iter().map(str::to_string).collect(),
        Err(e) => {
            problems.push(format!("{}: no readable header: {e}", path.display()));
            return None;
        }
    };
    let mut table = Table {
        header,
        rows: Vec::new(),
    };
    for (k, record) in reader.records().enumerate() {
        let line = k + 2;
        match record {
            Ok(r) if r.len() == table.header.len() => {
                table.rows.push(r.iter().map(str::to_string).collect())
            }
            Ok(r) => problems.push(format!(
                "{} line {line}: {} cells where the header has {} (a torn or interrupted write?); the row is left out",
                path.display(),
                r.len(),
                table.header.len()
            )),
            Err(e) => problems.push(format!(
                "{} line {line}: unreadable ({e}); the row is left out",
                path.display()
            )),
        }
    }
    let controls = table
        .rows
        .iter()
        .flatten()
        .filter(|cell| cell.chars().any(page::is_hidden_control))
        .count();
    if controls > 0 {
        problems.push(format!(
            "{}: {controls} cell(s) hold control characters (NUL, ...), shown as U+FFFD",
            path.display()
        ));
    }
    Some(table)
}

/// One run's section.
#[derive(Debug, Clone)]
pub struct RunSection {
    pub run_id: String,
    /// `(path, value)` of the parameters the study varies (a study) or of the whole
    /// configuration's `[case]`, `[eos]`, `[numerics]`... (a run folder: empty, see `config`).
    pub settings: Vec<(String, String)>,
    /// The run's `config.toml`, when present.
    pub config: Option<String>,
    /// `(column, value)` of its non-empty scores, in table order.
    pub scores: Vec<(String, String)>,
    pub status: String,
    pub status_reason: String,
    /// Time-series figures, `(name, svg)`.
    pub figures: Vec<(String, String)>,
}

/// Everything the page shows.
#[derive(Debug, Clone, Default)]
pub struct Report {
    pub title: String,
    pub folder: PathBuf,
    /// `study.toml` of a study folder, or the run's `config.toml`.
    pub definition: Option<String>,
    pub rerun: String,
    /// The runs table (a study) or the one summary row (a run).
    pub table: Option<Table>,
    /// Columns of `table` that are the study's varied parameters (between `run_id` and
    /// `status`).
    pub parameters: Vec<String>,
    /// `(run_id, objective)` of the best runs, best first, when the study ranks them.
    pub best: Vec<(String, f64)>,
    /// The columns that rank the runs (weighted or bounded), and each best run's values of
    /// them, in the order of `best`.
    pub ranking_columns: Vec<String>,
    pub ranking_values: Vec<Vec<String>>,
    /// What ranks the runs, in words.
    pub ranking: Option<String>,
    /// `history.csv`: evaluations, best objective and the evaluation that reached it.
    pub history: Option<(usize, f64, usize)>,
    /// The stability prediction against the verdicts: `(predicted stable?, status, runs)`.
    pub stability: Vec<(String, String, usize)>,
    pub runs: Vec<RunSection>,
    /// Figures of `figures/`, `(name, svg)`.
    pub figures: Vec<(String, String)>,
    /// What the runs set against each other differ in, one line each: the parameters that
    /// change together across the runs, and the best run against the reference.
    pub comparisons: Vec<String>,
    /// What is missing or damaged.
    pub problems: Vec<String>,
}

/// Writes `<folder>/report.html` for a study folder (`runs.csv` or `study.toml`) or a run folder
/// (`summary.csv` or `timeseries.csv`); returns its path. Exit 2 (input error) when the folder is
/// neither.
pub fn write(folder: &Path) -> Result<PathBuf> {
    let Some(mut reader) = folder.is_dir().then(|| Folder::open(folder)).flatten() else {
        return Err(input_error!("{}: no such folder", folder.display()));
    };
    let is_study = ["runs.csv", "study.toml", "history.csv"]
        .iter()
        .any(|f| folder.join(f).is_file());
    let is_run = ["summary.csv", "timeseries.csv"]
        .iter()
        .any(|f| folder.join(f).is_file());
    let report = if is_study {
        study_report(&mut reader)
    } else if is_run {
        run_report(&mut reader)
    } else {
        return Err(input_error!(
            "{}: neither a study folder (runs.csv, study.toml) nor a run folder (summary.csv, timeseries.csv)",
            folder.display()
        ));
    };
    // Written beside and renamed into place: a `report.html` that is a link is replaced, not
    // followed to overwrite what it points at.
    let path = folder.join("report.html");
    crate::output::write_text_atomic(&path, &page::render(&report))?;
    Ok(path)
}

fn study_report(reader: &mut Folder) -> Report {
    let root = reader.root.clone();
    let folder = root.as_path();
    let definition_path = folder.join("study.toml");
    let (definition, study) = study_definition(reader, &definition_path);
    let title = study
        .as_ref()
        .map(|s| s.file.name.get_ref().clone())
        .or_else(|| folder.file_name().map(|n| n.to_string_lossy().into_owned()))
        .unwrap_or_else(|| "study".into());
    let table = runs_table(reader);
    let parameters = table
        .as_ref()
        .map(|t| {
            let end = t.index("status").unwrap_or(1);
            t.header[1.min(end)..end].to_vec()
        })
        .unwrap_or_default();
    let mut report = Report {
        title,
        folder: folder.to_path_buf(),
        rerun: format!(
            "pidsph run {} --out <new folder>",
            definition_path.display()
        ),
        definition,
        parameters,
        ..Report::default()
    };
    if let (Some(study), Some(table)) = (&study, &table) {
        rank(&mut report, study, table);
    }
    report.history = history(reader);
    report.stability = stability(reader, table.as_ref());
    if let Some(table) = &table {
        for row in &table.rows {
            let run_id = row[0].clone();
            let dir = folder.join("runs").join(&run_id);
            report.runs.push(run_section(
                &dir,
                &run_id,
                table,
                row,
                &report.parameters,
                Some(STUDY_RUN_SERIES),
                reader,
            ));
        }
        unlisted_runs(reader, table);
    }
    if let Some(section) = reference_section(reader) {
        report.runs.push(section);
    }
    report.figures = folder_figures(reader);
    report.comparisons = comparisons(reader, &report);
    report.table = table;
    report.problems = std::mem::take(&mut reader.problems);
    report
}

/// `study.toml`'s text and the study it defines, each `None` (and said) when missing or wrong.
fn study_definition(
    reader: &mut Folder,
    definition_path: &Path,
) -> (Option<String>, Option<crate::study::definition::Study>) {
    let definition = definition_path
        .is_file()
        .then(|| reader.read_text(definition_path))
        .flatten();
    if definition.is_none() && !definition_path.is_file() {
        reader.problems.push(format!(
            "{}: missing: the study's definition is not known",
            definition_path.display()
        ));
    }
    let study = definition.as_ref().and_then(|text| {
        crate::study::definition::parse(definition_path, text)
            .map_err(|e| reader.problems.push(format!("{e}")))
            .ok()
    });
    (definition, study)
}

/// `runs.csv`, read leniently, without the rows whose run id is not one.
fn runs_table(reader: &mut Folder) -> Option<Table> {
    let folder = reader.root.clone();
    let table_path = folder.join("runs.csv");
    let mut table = if table_path.is_file() {
        read_table(reader, &table_path)
    } else {
        reader.problems.push(format!(
            "{}: missing: no run has finished yet, or the study ran as shards not yet merged (`pidsph merge`)",
            table_path.display()
        ));
        None
    };
    if let Some(t) = &mut table {
        keep_run_ids(t, &table_path, &mut reader.problems);
    }
    table
}

/// The study's ranking in words, its five best runs and their values of the ranking's columns.
fn rank(report: &mut Report, study: &crate::study::definition::Study, table: &Table) {
    let mut ranking = ranking_words(&study.scoring);
    let mut unranked = BTreeSet::new();
    let mut ranked: Vec<(String, f64)> = Vec::new();
    for row in &table.rows {
        let scores = columns::from_row(&table.header, row);
        match study.scoring.objective(&scores) {
            Some(objective) => ranked.push((row[0].clone(), objective)),
            None if scores.status == crate::scores::Status::Ok => {
                let needed = study
                    .scoring
                    .weights
                    .keys()
                    .chain(study.scoring.constraints.keys());
                unranked.extend(
                    needed
                        .filter(|c| columns::value(&scores, c).is_none())
                        .cloned(),
                );
            }
            None => {}
        }
    }
    if !unranked.is_empty() {
        let missing: Vec<String> = unranked.into_iter().collect();
        ranking.push_str(&format!(
            " (runs that finished `ok` without a value of {} are not ranked: a table written by an older version lacks the column)",
            missing.join(", ")
        ));
    }
    report.ranking = Some(ranking);
    ranked.sort_by(|a, b| a.1.total_cmp(&b.1));
    ranked.truncate(5);
    let ranking_columns: Vec<String> = study
        .scoring
        .weights
        .keys()
        .chain(study.scoring.constraints.keys())
        .cloned()
        .collect();
    report.ranking_values = ranked
        .iter()
        .map(|(id, _)| {
            let row = table.rows.iter().find(|r| &r[0] == id);
            let scores = row.map(|r| columns::from_row(&table.header, r));
            ranking_columns
                .iter()
                .map(|c| {
                    scores
                        .as_ref()
                        .and_then(|s| columns::value(s, c))
                        .map_or(String::new(), |v| format!("{v:.4e}"))
                })
                .collect()
        })
        .collect();
    report.ranking_columns = ranking_columns;
    report.best = ranked;
}

/// The reference run's section, when the study has one (`reference/summary.csv`).
fn reference_section(reader: &mut Folder) -> Option<RunSection> {
    let reference = reader.path(&["reference"]);
    if !reference.join("summary.csv").is_file() {
        return None;
    }
    let t = read_table(reader, &reference.join("summary.csv"))?;
    let row = t.rows.first()?.clone();
    let mut section = run_section(
        &reference,
        "reference",
        &t,
        &row,
        &[],
        Some(STUDY_RUN_SERIES),
        reader,
    );
    section.run_id = "reference".into();
    Some(section)
}

/// What the study's comparisons differ in, from the runs' resolved `config.toml` files: the
/// parameters that change together across the runs (a zipped axis, or a setting resolved
/// differently with another), and the best run against the reference run.
fn comparisons(reader: &mut Folder, report: &Report) -> Vec<String> {
    let folder = reader.root.clone();
    let runs = folder.join("runs");
    let read: Vec<(String, toml::Table)> = report
        .runs
        .iter()
        .filter(|r| r.run_id != "reference")
        .filter_map(|r| {
            Some((
                r.run_id.clone(),
                folder_config(reader, &runs.join(&r.run_id))?,
            ))
        })
        .collect();
    let tables: Vec<toml::Table> = read.iter().map(|(_, t)| t.clone()).collect();
    let mut lines: Vec<String> = compare::confounded_lines(&tables)
        .into_iter()
        .map(|l| format!("Confounded: {l} across these runs, so no comparison among them can tell their effects apart."))
        .collect();
    let configs: Vec<(String, crate::config::Config)> = read
        .into_iter()
        .filter_map(|(id, table)| Some((id, table.try_into().ok()?)))
        .collect();
    let runs_of: Vec<(&str, &crate::config::Config)> =
        configs.iter().map(|(id, c)| (id.as_str(), c)).collect();
    lines.extend(
        compare::same_physics(&runs_of)
            .into_iter()
            .map(|l| format!("Same physics: {l}.")),
    );
    if let Some((id, _)) = report.best.first() {
        let best = folder_config(reader, &runs.join(id));
        let reference = folder_config(reader, &folder.join("reference"));
        if let (Some(best), Some(reference)) = (best, reference) {
            let differences = compare::differences(&best, &reference);
            lines.push(format!(
                "The best run {id} against the reference (run / reference): {}.",
                compare::describe(&differences)
            ));
        }
    }
    lines
}

fn run_report(reader: &mut Folder) -> Report {
    let root = reader.root.clone();
    let folder = root.as_path();
    let summary_path = folder.join("summary.csv");
    let table = if summary_path.is_file() {
        read_table(reader, &summary_path)
    } else {
        reader.problems.push(format!(
            "{}: missing: the run did not finish (its scores are not known)",
            summary_path.display()
        ));
        None
    };
    let run_id = table
        .as_ref()
        .and_then(|t| Some(t.rows.first()?.first()?.clone()))
        .or_else(|| folder.file_name().map(|n| n.to_string_lossy().into_owned()))
        .unwrap_or_else(|| "run".into());
    let empty = Table::default();
    let (t, row) = match &table {
        Some(t) if !t.rows.is_empty() => (t, t.rows[0].clone()),
        _ => (&empty, Vec::new()),
    };
    let section = run_section(folder, &run_id, t, &row, &[], None, reader);
    let definition = section.config.clone();
    let rerun = section
        .config
        .as_deref()
        .and_then(rerun_command)
        .unwrap_or_else(|| {
            reader.problems.push(format!(
                "{}: missing or unreadable, so the command that reruns the run is not known",
                folder.join("config.toml").display()
            ));
            "pidsph simulate <case> --set ...".into()
        });
    Report {
        title: format!("run {run_id}"),
        folder: folder.to_path_buf(),
        rerun,
        definition,
        table,
        runs: vec![section],
        figures: folder_figures(reader),
        problems: std::mem::take(&mut reader.problems),
        ..Report::default()
    }
}

/// `pidsph simulate <case> --set ...` with every parameter of a run's `config.toml` that
/// differs from the case's defaults.
fn rerun_command(config: &str) -> Option<String> {
    let table: toml::Table = config.parse().ok()?;
    let case = table.get("case")?.get("name")?.as_str()?.to_string();
    let defaults = crate::config::Config::defaults(&case).ok()?.to_table();
    let defaults = crate::config::leaf_paths(&defaults);
    let mut command = format!("pidsph simulate {case}");
    for (path, value) in crate::config::leaf_paths(&table) {
        if path == "case.name" || defaults.iter().any(|(p, v)| *p == path && *v == value) {
            continue;
        }
        let value = match value {
            toml::Value::String(s) => s,
            v => v.to_string(),
        };
        let setting = format!("{path}={value}");
        let plain = setting
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "._-+=".contains(c));
        if plain {
            command.push_str(&format!(" --set {setting}"));
        } else {
            command.push_str(&format!(" --set '{}'", setting.replace('\'', "'\\''")));
        }
    }
    Some(command)
}

/// What ranks a study's runs, in words: the weights and the bounds.
fn ranking_words(spec: &crate::study::definition::ScoringSpec) -> String {
    let weights: Vec<String> = spec
        .weights
        .iter()
        .map(|(c, w)| format!("{w} x {c}"))
        .collect();
    let mut words = format!("lowest {}", weights.join(" + "));
    if !spec.constraints.is_empty() {
        let bounds: Vec<String> = spec
            .constraints
            .iter()
            .map(|(c, b)| format!("{c} <= {b}"))
            .collect();
        words.push_str(&format!(", among runs with {}", bounds.join(", ")));
    }
    words + "; runs that did not finish `ok` rank last"
}

/// One run's section from its row of the table and its folder.
fn run_section(
    dir: &Path,
    run_id: &str,
    table: &Table,
    row: &[String],
    parameters: &[String],
    series: Option<&[&str]>,
    reader: &mut Folder,
) -> RunSection {
    let cell = |c: &str| table.cell(row, c).unwrap_or("").to_string();
    let settings = parameters.iter().map(|p| (p.clone(), cell(p))).collect();
    let scores = table
        .header
        .iter()
        .zip(row)
        .filter(|(h, v)| {
            !v.is_empty()
                && columns::column(h).is_some()
                && !matches!(h.as_str(), "status" | "status_reason")
        })
        .map(|(h, v)| (h.clone(), v.clone()))
        .collect();
    let readable = |reader: &mut Folder, file: &str| {
        let path = dir.join(file);
        path.is_file() && reader.may_read(&path)
    };
    let config = if readable(reader, "config.toml") {
        reader.read_text(&dir.join("config.toml"))
    } else {
        None
    };
    if !dir.is_dir() {
        reader.problems.push(format!(
            "run {run_id}: its folder {} is missing",
            dir.display()
        ));
    } else if !dir.join("summary.csv").is_file() {
        reader.problems.push(format!(
            "run {run_id}: {} is missing (the run was interrupted?)",
            dir.join("summary.csv").display()
        ));
    }
    // The figures read the run's config.toml too: only when it is absent or could be read.
    let config_readable = config.is_some() || !dir.join("config.toml").exists();
    let figures = if readable(reader, "timeseries.csv") && config_readable {
        run_figures(dir, series).unwrap_or_else(|e| {
            reader.problems.push(format!("run {run_id}: {e}"));
            Vec::new()
        })
    } else {
        if dir.is_dir() && !dir.join("timeseries.csv").is_file() {
            reader.problems.push(format!(
                "run {run_id}: no timeseries.csv, so no time-series figures"
            ));
        }
        Vec::new()
    };
    RunSection {
        run_id: run_id.to_string(),
        settings,
        config,
        scores,
        status: cell("status"),
        status_reason: cell("status_reason"),
        figures,
    }
}

/// A run's time-series figures as SVG: the columns `only` names and its probes (`None`: every
/// column), each curve thinned to [`MAX_POINTS`].
fn run_figures(dir: &Path, only: Option<&[&str]>) -> Result<Vec<(String, String)>> {
    let mut out = Vec::new();
    let mut first_probe: Option<String> = None;
    for (name, mut figure) in crate::plot::run_figures(dir, false)? {
        let column = name.trim_start_matches("timeseries-");
        let probe = column.strip_suffix("-mean").unwrap_or(column);
        if probe.starts_with("probe_") && first_probe.is_none() {
            first_probe = Some(probe.to_string());
        }
        let wanted =
            only.is_none_or(|list| list.contains(&column) || first_probe.as_deref() == Some(probe));
        if !wanted {
            continue;
        }
        if let crate::plot::Figure::Lines(chart) = &mut figure {
            for series in &mut chart.series {
                thin(&mut series.points, MAX_POINTS);
            }
        }
        out.push((name, crate::plot::svg(&figure)?));
    }
    Ok(out)
}

/// Keeps at most `max` evenly spaced points (the first and last always).
fn thin(points: &mut Vec<(f64, f64)>, max: usize) {
    if points.len() <= max || max < 2 {
        return;
    }
    let n = points.len();
    let kept: Vec<(f64, f64)> = (0..max).map(|k| points[k * (n - 1) / (max - 1)]).collect();
    *points = kept;
}

/// Run folders under `runs/` that the table does not list (a run that finished after the table
/// was torn, or a shard's).
fn unlisted_runs(reader: &mut Folder, table: &Table) {
    let Ok(entries) = std::fs::read_dir(reader.path(&["runs"])) else {
        return;
    };
    let listed: std::collections::HashSet<&str> =
        table.rows.iter().map(|r| r[0].as_str()).collect();
    let mut unlisted: Vec<String> = entries
        .flatten()
        .filter(|e| e.path().is_dir())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|name| !listed.contains(name.as_str()))
        .collect();
    unlisted.sort();
    for name in unlisted {
        reader.problems.push(format!(
            "runs/{name}: a run folder that runs.csv does not list (rerun the study to record it)"
        ));
    }
}

/// Leaves out of the runs table the rows whose run id is not one (16 hexadecimal digits): a
/// run id names a folder under `runs/`, and one such as `../..` would make the report read
/// outside the folder.
fn keep_run_ids(table: &mut Table, path: &Path, problems: &mut Vec<String>) {
    table.rows.retain(|row| {
        let id = row.first().map_or("", String::as_str);
        let valid = crate::config::is_run_id(id);
        if !valid {
            problems.push(format!(
                "{}: `{}` is not a run id (16 hexadecimal digits); its row is left out",
                path.display(),
                crate::config::shown(id)
            ));
        }
        valid
    });
}

/// A run folder's resolved `config.toml` as a table, when it may be read and parses.
fn folder_config(reader: &mut Folder, dir: &Path) -> Option<toml::Table> {
    let path = dir.join("config.toml");
    if !path.is_file() {
        return None;
    }
    Some(compare::with_defaults(
        reader.read_text(&path)?.parse().ok()?,
    ))
}

/// `history.csv`: evaluations, the best objective and the evaluation that reached it.
fn history(reader: &mut Folder) -> Option<(usize, f64, usize)> {
    let path = reader.path(&["history.csv"]);
    if !path.is_file() {
        return None;
    }
    let table = read_table(reader, &path)?;
    let k = table.index("objective")?;
    let objectives: Vec<f64> = table
        .rows
        .iter()
        .filter_map(|r| r.get(k)?.parse().ok())
        .collect();
    let (best_at, best) = objectives
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))?;
    Some((objectives.len(), *best, best_at + 1))
}

/// The stability prediction (`stability.csv`) against the verdicts: how many runs of each
/// (predicted, status) pair.
fn stability(reader: &mut Folder, table: Option<&Table>) -> Vec<(String, String, usize)> {
    let path = reader.path(&["stability.csv"]);
    let Some(table) = table.filter(|_| path.is_file()) else {
        return Vec::new();
    };
    let Some(prediction) = read_table(reader, &path) else {
        return Vec::new();
    };
    let (Some(id), Some(stable)) = (
        prediction.index("run_id"),
        prediction.index("predicted_stable"),
    ) else {
        return Vec::new();
    };
    let mut counts: std::collections::BTreeMap<(String, String), usize> = Default::default();
    for row in &table.rows {
        let Some(p) = prediction.rows.iter().find(|p| p.get(id) == row.first()) else {
            continue;
        };
        let predicted = p.get(stable).cloned().unwrap_or_default();
        let status = table.cell(row, "status").unwrap_or("").to_string();
        *counts.entry((predicted, status)).or_default() += 1;
    }
    counts.into_iter().map(|((p, s), n)| (p, s, n)).collect()
}

/// Every `figures/*.svg`, by name (the page shows them as images, which run no script).
fn folder_figures(reader: &mut Folder) -> Vec<(String, String)> {
    let dir = reader.path(&["figures"]);
    let Ok(entries) = std::fs::read_dir(&dir) else {
        reader.problems.push(format!(
            "{}: missing: no study figures (draw them with `pidsph plot {}`)",
            dir.display(),
            reader.root.display()
        ));
        return Vec::new();
    };
    let mut paths: Vec<PathBuf> = entries
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "svg"))
        .collect();
    paths.sort();
    paths
        .into_iter()
        .filter_map(|p| {
            let name = p.file_stem()?.to_string_lossy().into_owned();
            Some((name, reader.read_text(&p)?))
        })
        .collect()
}
