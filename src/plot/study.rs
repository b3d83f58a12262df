//! Figures of a study folder: per-run curves overlaid (small studies), heatmaps of the scores
//! over two swept dimensions (with the predicted stability boundary), optimisation convergence.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::charts::{Mark, Marked};
use super::run::{
    config, experiment_window, field_figures, field_files, measured_series, profile_chart,
    profile_series, series_columns, time_series_chart, Profile,
};
use super::{label, save, Cell, Csv, Figure, Heatmap, LineChart, Series, OVERLAY_MAX_RUNS};
use crate::config::CaseConfig;
use crate::error::Result;
use crate::input_error;
use crate::plot::charts::format_tick;
use crate::scores::series::moving_mean;

/// Score columns drawn as heatmaps (log colour scale unless noted).
const HEATMAP_SCORES: &[(&str, bool)] = &[
    ("density_error_mean", true),
    ("mean_density_offset", true),
    ("density_oscillation", true),
    ("div_rms", true),
    ("pressure_error", true),
    ("front_error", false),
];

/// One run of the study's table.
struct Run {
    id: String,
    /// Varied parameters and their values, in column order.
    varied: Vec<(String, String)>,
    status: String,
    cells: BTreeMap<String, String>,
}

/// The rows of a study's `runs.csv`. A run id must be one of ours (16 hex digits: it names a
/// folder under `runs/`), so no row read from a folder can make the figures read outside it.
fn read_runs(folder: &Path) -> Result<Vec<Run>> {
    let path = folder.join("runs.csv");
    let table = Csv::read(&path)?;
    let status_at = table.index("status").unwrap_or(table.header.len());
    for (k, row) in table.rows.iter().enumerate() {
        let id = row.first().map(String::as_str).unwrap_or_default();
        if !crate::config::is_run_id(id) {
            return Err(input_error!(
                "{}: row {}: `{}` is not a run id (16 hex digits)",
                path.display(),
                k + 2,
                id.escape_debug()
            ));
        }
    }
    Ok(table
        .rows
        .iter()
        .map(|row| Run {
            id: row.first().cloned().unwrap_or_default(),
            varied: (1..status_at)
                .map(|k| {
                    (
                        table.header[k].clone(),
                        row.get(k).cloned().unwrap_or_default(),
                    )
                })
                .collect(),
            status: row.get(status_at).cloned().unwrap_or_default(),
            cells: table
                .header
                .iter()
                .cloned()
                .zip(row.iter().cloned())
                .collect(),
        })
        .collect())
}

/// A short legend label: the values of the parameters that differ within `runs`.
fn labels(runs: &[&Run]) -> Vec<String> {
    let differs = |k: usize| {
        runs.iter()
            .any(|r| r.varied.get(k) != runs[0].varied.get(k))
    };
    let columns: Vec<usize> = (0..runs.first().map_or(0, |r| r.varied.len()))
        .filter(|&k| differs(k))
        .collect();
    // Each varied path by its last segment (`model`), unless two share it
    // (`eos.model`, `density_diffusion.model`): then by the whole path.
    let name = |path: &str| path.rsplit('.').next().unwrap_or(path).to_string();
    let short: Vec<String> = runs.first().map_or_else(Vec::new, |r| {
        columns.iter().map(|&k| name(&r.varied[k].0)).collect()
    });
    let unique = (0..short.len()).all(|a| (0..a).all(|b| short[a] != short[b]));
    runs.iter()
        .map(|r| {
            let parts: Vec<String> = columns
                .iter()
                .map(|&k| {
                    let (path, value) = &r.varied[k];
                    if columns.len() == 1 {
                        value.clone()
                    } else if unique {
                        format!("{}={value}", name(path))
                    } else {
                        format!("{path}={value}")
                    }
                })
                .collect();
            if parts.is_empty() {
                r.id.clone()
            } else {
                parts.join(", ")
            }
        })
        .collect()
}

fn file_safe(text: &str) -> String {
    text.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '.' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

pub fn plot(folder: &Path) -> Result<Vec<PathBuf>> {
    let out = folder.join("figures");
    let mut written = Vec::new();
    let history = folder.join("history.csv");
    if history.is_file() {
        written.extend(convergence(&history, &folder.join("runs.csv"), &out)?);
    }
    if folder.join("surrogate.csv").is_file() {
        written.extend(surrogate_maps(folder, &out)?);
    }
    if !folder.join("runs.csv").is_file() {
        return Ok(written);
    }
    let runs = read_runs(folder)?;
    if !history.is_file() {
        written.extend(overlays(folder, &runs, &out)?);
    }
    written.extend(heatmaps(folder, &runs, &out)?);
    Ok(written)
}

/// An optimisation's history in two figures. `convergence`: each evaluation's objective and the
/// best so far against the evaluation number, on the scale of the evaluations within every
/// bound (an evaluation past a bound or not `ok`, whose objective is the penalty
/// `CONSTRAINT_PENALTY (1 + excess)`, is marked on a row of its own above them instead of
/// stretching the axis over twenty decades). `convergence-time`: the best so far against the
/// compute time spent, the sum of the evaluations' runs' `wall_s` from `runs.csv` in the
/// history's order (one core's seconds, whatever the parallelism).
fn convergence(history: &Path, runs: &Path, out: &Path) -> Result<Vec<PathBuf>> {
    let table = Csv::read(history)?;
    let Some(evaluations) = table.pairs("evaluation", "objective") else {
        return Ok(Vec::new());
    };
    let points = Convergence::of(&evaluations);
    let mut series = vec![Series {
        label: "objective of an evaluation within every bound".into(),
        points: points.within.clone(),
        dashed: false,
        marks: true,
        faint: false,
    }];
    if !points.past.is_empty() {
        series.push(Series {
            label: "past a bound or not ok (drawn at the top)".into(),
            points: points.past.clone(),
            dashed: false,
            marks: true,
            faint: false,
        });
    }
    series.push(Series::line(
        "best so far within every bound",
        points.best.clone(),
    ));
    let chart = LineChart {
        title: "optimisation convergence".into(),
        x_label: "evaluation (-)".into(),
        y_label: "objective (-, log scale)".into(),
        series,
        log_y: true,
    };
    let mut written = vec![save(&Figure::Lines(chart), out, "convergence")?];
    if let Some(spent) = compute_time(&table, runs) {
        let best_in_time: Vec<(f64, f64)> = points
            .best
            .iter()
            .map(|&(evaluation, best)| (spent[evaluation as usize - 1], best))
            .collect();
        let chart = LineChart {
            title: "best so far against compute time".into(),
            x_label: "compute time spent (s, the runs' wall seconds summed)".into(),
            y_label: "best objective within every bound (-, log scale)".into(),
            series: vec![Series::line("best so far", best_in_time)],
            log_y: true,
        };
        written.push(save(&Figure::Lines(chart), out, "convergence-time")?);
    }
    Ok(written)
}

/// What an optimisation's search learnt (`surrogate.csv` and `surrogate-points.csv`, written by
/// the study engine's `surrogate` models): for each pair of parameters, the predicted objective
/// (`surrogate-objective-<k>`) and the predicted feasibility (`surrogate-feasibility-<k>`) over
/// the pair's square, the other parameters at the best evaluation's values, with the searched
/// evaluations on top by what they were and the best. Axes run in the search's unit
/// coordinates (log-scaled parameters evenly in their logarithm), labelled in the parameters'
/// values.
fn surrogate_maps(folder: &Path, out: &Path) -> Result<Vec<PathBuf>> {
    let maps = Csv::read(&folder.join("surrogate.csv"))?;
    let points = Csv::read(&folder.join("surrogate-points.csv"))?;
    let column_of = |table: &Csv, file: &str, name: &str| {
        table
            .index(name)
            .ok_or_else(|| input_error!("{}: no column `{name}`", folder.join(file).display()))
    };
    let column = |name: &str| column_of(&maps, "surrogate.csv", name);
    let point_column = |name: &str| column_of(&points, "surrogate-points.csv", name);
    let [xp, yp, xu, yu, xv, yv, objective, feasibility] = [
        "x_parameter",
        "y_parameter",
        "x_unit",
        "y_unit",
        "x",
        "y",
        "objective",
        "feasibility",
    ]
    .map(column);
    let (xp, yp, xu, yu, xv, yv) = (xp?, yp?, xu?, yu?, xv?, yv?);
    let (objective, feasibility) = (objective?, feasibility?);
    let outcome = point_column("outcome")?;
    let number = |row: &[String], k: usize| row.get(k).and_then(|v| v.parse::<f64>().ok());
    let mut pairs: Vec<(String, String)> = Vec::new();
    for row in &maps.rows {
        let pair = (row[xp].clone(), row[yp].clone());
        if !pairs.contains(&pair) {
            pairs.push(pair);
        }
    }
    let mut written = Vec::new();
    for (k, (x_name, y_name)) in pairs.iter().enumerate() {
        let rows: Vec<&Vec<String>> = maps
            .rows
            .iter()
            .filter(|r| (&r[xp], &r[yp]) == (x_name, y_name))
            .collect();
        let side = (rows.len() as f64).sqrt().round() as usize;
        if side < 2 || side * side != rows.len() {
            continue;
        }
        let cell = |u: f64| ((u * side as f64).floor() as usize).min(side - 1);
        let ticks = |unit: usize, value: usize| {
            let mut ticks = vec![String::new(); side];
            for r in &rows {
                if let (Some(u), Some(v)) = (number(r, unit), number(r, value)) {
                    let c = cell(u);
                    if c % 5 == 0 || c == side - 1 {
                        ticks[c] = format_tick(v);
                    }
                }
            }
            ticks
        };
        let (x_ticks, y_ticks) = (ticks(xu, xv), ticks(yu, yv));
        let (px, py) = (point_column(x_name)?, point_column(y_name)?);
        let marked: Vec<Marked> = points
            .rows
            .iter()
            .filter_map(|r| {
                let (ux, uy) = (number(r, px)?, number(r, py)?);
                let mark = match r.get(outcome).map(String::as_str) {
                    Some("feasible") => Mark::Feasible,
                    Some("infeasible") => Mark::Infeasible,
                    Some("best") => Mark::Best,
                    _ => Mark::NotOk,
                };
                let at = |u: f64| u * side as f64 - 0.5;
                Some(Marked {
                    x: at(ux),
                    y: at(uy),
                    mark,
                })
            })
            .collect();
        for (what, value, log) in [
            ("objective", objective, true),
            ("feasibility", feasibility, false),
        ] {
            let cells = rows
                .iter()
                .filter_map(|r| {
                    Some(Cell {
                        x: cell(number(r, xu)?),
                        y: cell(number(r, yu)?),
                        value: number(r, value),
                        unstable: false,
                    })
                })
                .collect();
            let heat = Heatmap {
                title: format!("predicted {what}: the rest at the best, evaluations projected"),
                x_label: x_name.clone(),
                y_label: y_name.clone(),
                x_ticks: x_ticks.clone(),
                y_ticks: y_ticks.clone(),
                value_label: if log {
                    "predicted objective (log scale)".into()
                } else {
                    "probability ok within every bound".into()
                },
                cells,
                log,
                boundary: None,
                points: marked.clone(),
                range: (!log).then_some((0.0, 1.0)),
            };
            written.push(save(
                &Figure::Heat(heat),
                out,
                &format!("surrogate-{what}-{}", k + 1),
            )?);
        }
    }
    Ok(written)
}

/// The points of the convergence figure.
#[derive(Debug, Clone, PartialEq)]
struct Convergence {
    /// `(evaluation, objective)` of the evaluations within every bound.
    within: Vec<(f64, f64)>,
    /// `(evaluation, y)` of the others, at a height `y` above every evaluation within bounds.
    past: Vec<(f64, f64)>,
    /// `(evaluation, best so far)` within every bound, from the first such evaluation.
    best: Vec<(f64, f64)>,
}

impl Convergence {
    fn of(evaluations: &[(f64, f64)]) -> Self {
        let within_bounds =
            |y: f64| y.is_finite() && crate::study::definition::excess_past_bounds(y).is_none();
        let within: Vec<(f64, f64)> = evaluations
            .iter()
            .copied()
            .filter(|&(_, y)| within_bounds(y))
            .collect();
        let highest = within.iter().map(|p| p.1.abs()).fold(0.0, f64::max);
        let row = if highest > 0.0 { 3.0 * highest } else { 1.0 };
        let past = evaluations
            .iter()
            .filter(|&&(_, y)| !within_bounds(y))
            .map(|&(x, _)| (x, row))
            .collect();
        let mut best = Vec::new();
        let mut lowest = f64::INFINITY;
        for &(x, y) in evaluations {
            if within_bounds(y) {
                lowest = lowest.min(y);
            }
            if lowest.is_finite() {
                best.push((x, lowest));
            }
        }
        Self { within, past, best }
    }
}

/// The compute time spent by the end of each evaluation (s): the running sum of its runs'
/// `wall_s` in `runs.csv` (an evaluation's `run_ids`, space-separated; a run that is not in
/// the table counts 0). `None` without both columns.
fn compute_time(history: &Csv, runs: &Path) -> Option<Vec<f64>> {
    let runs = Csv::read(runs).ok()?;
    let (id, wall) = (runs.index("run_id")?, runs.index("wall_s")?);
    let seconds: BTreeMap<&str, f64> = runs
        .rows
        .iter()
        .map(|r| (r[id].as_str(), r[wall].parse().unwrap_or(0.0)))
        .collect();
    let ids = history.index("run_ids")?;
    let mut spent = 0.0;
    Some(
        history
            .rows
            .iter()
            .map(|r| {
                spent += r[ids]
                    .split_whitespace()
                    .map(|run| seconds.get(run).copied().unwrap_or(0.0))
                    .sum::<f64>();
                spent
            })
            .collect(),
    )
}

/// Per-run curves overlaid, per case with at most [`OVERLAY_MAX_RUNS`] runs: every time-series
/// column, the profiles, and each run's fields.
fn overlays(folder: &Path, runs: &[Run], out: &Path) -> Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    let mut by_case: BTreeMap<String, Vec<&Run>> = BTreeMap::new();
    for r in runs {
        let dir = folder.join("runs").join(&r.id);
        if let Some(c) = config(&dir) {
            by_case.entry(c.name().to_string()).or_default().push(r);
        }
    }
    let several_cases = by_case.len() > 1;
    for (case, group) in &by_case {
        if group.len() > OVERLAY_MAX_RUNS {
            continue;
        }
        let mut names = labels(group);
        let dirs: Vec<PathBuf> = group
            .iter()
            .map(|r| folder.join("runs").join(&r.id))
            .collect();
        let prefix = if several_cases {
            format!("{case}-")
        } else {
            String::new()
        };
        let mut tables: Vec<Option<Csv>> = dirs
            .iter()
            .map(|d| Csv::read(&d.join("timeseries.csv")).ok())
            .collect();
        // A study's reference run (`[reference]`) is drawn with its runs.
        if let Ok(reference) = Csv::read(&folder.join("reference").join("timeseries.csv")) {
            tables.push(Some(reference));
            names.push("reference".to_string());
        }
        let Some(first) = tables.iter().flatten().next() else {
            continue;
        };
        let mut columns = series_columns(first);
        for t in tables.iter().flatten() {
            for c in series_columns(t) {
                if !columns.contains(&c) {
                    columns.push(c);
                }
            }
        }
        let overlay = Overlay {
            case,
            prefix: &prefix,
            dirs: &dirs,
            names: &names,
            out,
        };
        for column in columns {
            written.extend(overlay.time_series(&tables, &column)?);
        }
        written.extend(overlay.profiles()?);
        written.extend(overlay.fields(group)?);
    }
    Ok(written)
}

/// One case's runs drawn together: their folders, their labels (the reference's last, where
/// the study has one) and where the figures go.
struct Overlay<'a> {
    case: &'a str,
    prefix: &'a str,
    dirs: &'a [PathBuf],
    names: &'a [String],
    out: &'a Path,
}

impl Overlay<'_> {
    /// One column of the runs' time series, and, for a probe (and a gauge scored against an
    /// experiment), its moving mean.
    fn time_series(&self, tables: &[Option<Csv>], column: &str) -> Result<Vec<PathBuf>> {
        let (case, prefix, dirs, names, out) =
            (self.case, self.prefix, self.dirs, self.names, self.out);
        let mut written = Vec::new();
        let column = column.to_string();
        let series: Vec<Series> = tables
            .iter()
            .zip(names)
            .filter_map(|(t, name)| {
                Some(Series::line(name.clone(), t.as_ref()?.pairs("t", &column)?))
            })
            .collect();
        let case_config = config(&dirs[0]);
        let figure = time_series_chart(
            format!("{case}: {column}"),
            &column,
            series,
            case_config.as_ref(),
            None,
        );
        written.push(save(&figure, out, &format!("{prefix}timeseries-{column}"))?);
        // A probe's pressure rings at the acoustic period: also its moving mean, the
        // quantity `probe_deviation` and the experiment scores compare
        // (crate::study::reference, cases::spheric2), and so a gauge's where SPHERIC's H2
        // is scored.
        let measured = |case: &CaseConfig| !measured_series(case, &column, None).is_empty();
        let averaged = column.starts_with("probe_")
            || ((column.starts_with("height_") || column.starts_with("wetted_"))
                && case_config.as_ref().is_some_and(measured));
        if let (true, Some(CaseConfig::Dambreak(c))) = (averaged, case_config.as_ref()) {
            let window = experiment_window(c);
            let series: Vec<Series> = tables
                .iter()
                .zip(names)
                .filter_map(|(t, name)| {
                    let raw = t.as_ref()?.pairs("t", &column)?;
                    Some(Series::line(name.clone(), moving_mean(&raw, window)))
                })
                .collect();
            let figure = time_series_chart(
                format!("{case}: {column}, {:.0} ms moving mean", window * 1e3),
                &column,
                series,
                case_config.as_ref(),
                Some(window),
            );
            written.push(save(
                &figure,
                out,
                &format!("{prefix}timeseries-{column}-mean"),
            )?);
        }
        Ok(written)
    }

    /// Each run's measured profile, the analytic ones of the first run.
    fn profiles(&self) -> Result<Vec<PathBuf>> {
        let (case, prefix, dirs, names, out) =
            (self.case, self.prefix, self.dirs, self.names, self.out);
        let mut written = Vec::new();
        let mut profiles: BTreeMap<&str, Vec<Series>> = BTreeMap::new();
        for (dir, name) in dirs.iter().zip(names) {
            if let Some(p) = profile_series(dir)? {
                for Profile {
                    quantity,
                    mut measured,
                    analytic,
                } in p
                {
                    let list = profiles.entry(quantity).or_default();
                    if list.is_empty() {
                        list.push(analytic);
                    }
                    measured.label = name.clone();
                    list.push(measured);
                }
            }
        }
        for (quantity, mut series) in profiles {
            series.rotate_left(1);
            let figure = profile_chart(format!("{case}: {quantity} profile"), quantity, series);
            written.push(save(&figure, out, &format!("{prefix}profile-{quantity}"))?);
        }
        Ok(written)
    }

    /// Every run's field snapshots, one colour scale per field and time for all runs, so that
    /// Tait and PID (say) are compared on the same colours.
    fn fields(&self, group: &[&Run]) -> Result<Vec<PathBuf>> {
        let (prefix, dirs, names, out) = (self.prefix, self.dirs, self.names, self.out);
        let mut written = Vec::new();
        let mut used = Vec::new();
        let mut fields: Vec<(String, f64, String, Figure)> = Vec::new();
        for ((dir, name), run) in dirs.iter().zip(names).zip(group) {
            let mut tag = file_safe(name);
            if used.contains(&tag) {
                tag = run.id.clone();
            }
            used.push(tag.clone());
            let dp = config(dir).map(|c| c.dp()).unwrap_or(0.01);
            for (t, path) in field_files(dir) {
                for (column, figure) in field_figures(&path, dp, &format!("{name}, t = {t} s"))? {
                    fields.push((tag.clone(), t, column, figure));
                }
            }
        }
        let mut ranges: BTreeMap<(String, String), (f64, f64)> = BTreeMap::new();
        for (_, t, column, figure) in &fields {
            if let Figure::Field(f) = figure {
                let r = ranges
                    .entry((t.to_string(), column.clone()))
                    .or_insert(f.range);
                *r = (r.0.min(f.range.0), r.1.max(f.range.1));
            }
        }
        for (tag, t, column, mut figure) in fields {
            if let Figure::Field(f) = &mut figure {
                f.range = ranges[&(t.to_string(), column.clone())];
            }
            written.push(save(
                &figure,
                out,
                &format!("{prefix}field-{tag}-{t}-{column}"),
            )?);
        }
        Ok(written)
    }
}

/// The study's dimensions: zip groups and single axes, each as its parameter paths and its number
/// of values (tuples of a zip group). Without a readable study file, each varied column.
fn dimensions(folder: &Path, runs: &[Run]) -> Vec<(Vec<String>, usize)> {
    let path = folder.join("study.toml");
    let parsed = std::fs::read_to_string(&path)
        .ok()
        .and_then(|text| crate::study::definition::parse(&path, &text).ok());
    if let Some(study) = parsed {
        if study.file.sample.is_none() && study.file.optimise.is_none() {
            let mut dims: Vec<(Option<String>, Vec<String>, usize)> = Vec::new();
            for a in &study.file.axes {
                let a = a.get_ref();
                match dims.iter_mut().find(|(z, _, _)| z.is_some() && *z == a.zip) {
                    Some((_, paths, _)) => paths.push(a.path.clone()),
                    None => dims.push((
                        a.zip.clone(),
                        vec![a.path.clone()],
                        crate::study::definition::axis_len(a),
                    )),
                }
            }
            return dims.into_iter().map(|(_, p, n)| (p, n)).collect();
        }
        return Vec::new();
    }
    let all: Vec<&Run> = runs.iter().collect();
    runs.first()
        .map(|r| {
            r.varied
                .iter()
                .map(|(p, _)| {
                    let n = numeric_values(&all, p).map_or(0, |v| v.len());
                    (vec![p.clone()], n)
                })
                .collect()
        })
        .unwrap_or_default()
}

/// Distinct numeric values of a column over the runs, sorted; `None` if any is not a number.
fn numeric_values(runs: &[&Run], column: &str) -> Option<Vec<f64>> {
    let mut values: Vec<f64> = Vec::new();
    for r in runs {
        let v: f64 = r.cells.get(column)?.parse().ok()?;
        if !values.contains(&v) {
            values.push(v);
        }
    }
    values.sort_by(f64::total_cmp);
    Some(values)
}

/// Position of `v` on an axis of sorted `values` in cell coordinates (log-interpolated between
/// cells for positive values), clamped to the axis.
fn cell_position(values: &[f64], v: f64) -> f64 {
    let n = values.len();
    if n == 0 || v <= values[0] {
        return -0.5;
    }
    if v >= values[n - 1] {
        return n as f64 - 0.5;
    }
    let i = values.iter().rposition(|&x| x <= v).unwrap_or(0);
    let (a, b) = (values[i], values[i + 1]);
    let f = if a > 0.0 {
        (v / a).ln() / (b / a).ln()
    } else {
        (v - a) / (b - a)
    };
    i as f64 + f
}

/// Each score against the one numeric dimension `x`, a line per combination of the other
/// (categorical) dimensions, log scale; for at most [`OVERLAY_MAX_RUNS`] lines.
fn score_lines(runs: &[Run], x: &str, x_group: &[String], out: &Path) -> Result<Vec<PathBuf>> {
    let value = |r: &Run, c: &str| r.cells.get(c).and_then(|v| v.parse::<f64>().ok());
    // Lines: runs that agree on every varied parameter outside x's dimension.
    let key = |r: &Run| -> Vec<String> {
        r.varied
            .iter()
            .filter(|(p, _)| !x_group.contains(p))
            .map(|(_, v)| v.clone())
            .collect()
    };
    let mut groups: Vec<(Vec<String>, Vec<&Run>)> = Vec::new();
    for r in runs {
        let k = key(r);
        match groups.iter_mut().find(|(g, _)| *g == k) {
            Some((_, list)) => list.push(r),
            None => groups.push((k, vec![r])),
        }
    }
    if groups.len() > OVERLAY_MAX_RUNS || groups.len() < 2 {
        return Ok(Vec::new());
    }
    let firsts: Vec<&Run> = groups.iter().map(|(_, g)| g[0]).collect();
    let names = labels(&firsts);
    let mut written = Vec::new();
    for &(score, log) in HEATMAP_SCORES {
        let series: Vec<Series> = groups
            .iter()
            .zip(&names)
            .map(|((_, g), name)| {
                let mut points: Vec<(f64, f64)> = g
                    .iter()
                    .filter_map(|r| Some((value(r, x)?, value(r, score)?)))
                    .collect();
                points.sort_by(|a, b| a.0.total_cmp(&b.0));
                Series::line(name.clone(), points)
            })
            .filter(|s| !s.points.is_empty())
            .collect();
        if series.is_empty() {
            continue;
        }
        let chart = LineChart {
            title: format!("{score} against {x}"),
            x_label: label(x),
            y_label: if log {
                format!("|{score}| (-, log scale)")
            } else {
                label(score)
            },
            series,
            log_y: log,
        };
        written.push(save(
            &Figure::Lines(chart),
            out,
            &format!("scores-{score}"),
        )?);
    }
    Ok(written)
}

/// Heatmaps of the scores over the study's two swept dimensions (one set per value of a third).
/// One facet of a study's runs laid on a grid of two swept dimensions.
struct Grid<'a> {
    xd: &'a str,
    yd: &'a str,
    x_ticks: Vec<String>,
    y_ticks: Vec<String>,
    /// `path=value` of the third dimension, or empty.
    facet: &'a str,
    boundary: Option<(String, Vec<(f64, f64)>)>,
}

impl Grid<'_> {
    /// A heatmap a score (`heatmap-<score>[-<facet>]`), each run in the cell `place` gives it;
    /// a score no run has is left out.
    fn heatmaps(
        &self,
        group: &[&Run],
        place: impl Fn(&Run) -> Option<(usize, usize)>,
        scores: &[(&str, bool)],
        out: &Path,
    ) -> Result<Vec<PathBuf>> {
        let mut written = Vec::new();
        for &(score, log) in scores {
            let cells: Vec<Cell> = group
                .iter()
                .filter_map(|r| {
                    let (x, y) = place(r)?;
                    Some(Cell {
                        x,
                        y,
                        value: r.cells.get(score).and_then(|v| v.parse::<f64>().ok()),
                        unstable: r.status != "ok",
                    })
                })
                .collect();
            if cells.iter().all(|c| c.value.is_none_or(|v| !v.is_finite())) {
                continue;
            }
            let name = if log && score == "mean_density_offset" {
                "|mean_density_offset|".to_string()
            } else {
                score.to_string()
            };
            let (title, file) = if self.facet.is_empty() {
                (name, format!("heatmap-{score}"))
            } else {
                (
                    format!("{name}, {}", self.facet),
                    format!("heatmap-{score}-{}", file_safe(self.facet)),
                )
            };
            let heat = Heatmap {
                title,
                x_label: label(self.xd),
                y_label: label(self.yd),
                x_ticks: self.x_ticks.clone(),
                y_ticks: self.y_ticks.clone(),
                value_label: if log {
                    format!("{} (log scale)", label(score))
                } else {
                    label(score)
                },
                cells,
                log,
                boundary: self.boundary.clone(),
                points: Vec::new(),
                range: None,
            };
            written.push(save(&Figure::Heat(heat), out, &file)?);
        }
        Ok(written)
    }
}

/// The scores a grid of named levels shows: the numeric heatmaps' and, where the runs have
/// them, the noise, the whole run's density error and the experiment's.
const LEVEL_SCORES: &[(&str, bool)] = &[
    ("density_error_mean", true),
    ("density_error_run", true),
    ("pressure_noise", true),
    ("pressure_error", true),
    ("exp_probe_rms", false),
    ("exp_load_error", false),
    ("exp_height_rms", false),
    ("exp_wetted_rms", false),
    ("exp_band_share", false),
];

/// The distinct values of a column over the runs, in the order they first appear.
fn levels_of(runs: &[&Run], column: &str) -> Vec<String> {
    let mut levels: Vec<String> = Vec::new();
    for r in runs {
        if let Some(v) = r.cells.get(column) {
            if !levels.contains(v) {
                levels.push(v.clone());
            }
        }
    }
    levels
}

/// Heatmaps over two swept dimensions whose levels are names (or numbers), one cell a pair of
/// levels, faceted by a third when there is one: a factorial study's table at a glance.
fn level_heatmaps(runs: &[Run], dims: &[String], out: &Path) -> Result<Vec<PathBuf>> {
    let all: Vec<&Run> = runs.iter().collect();
    let facets: Vec<(String, Vec<&Run>)> = match dims.get(2) {
        Some(third) => levels_of(&all, third)
            .into_iter()
            .map(|v| {
                let group = all
                    .iter()
                    .copied()
                    .filter(|r| r.cells.get(third) == Some(&v))
                    .collect();
                (format!("{third}={v}"), group)
            })
            .collect(),
        None => vec![(String::new(), all.clone())],
    };
    let (xd, yd) = (&dims[0], &dims[1]);
    let mut written = Vec::new();
    for (facet, group) in &facets {
        let (xs, ys) = (levels_of(group, xd), levels_of(group, yd));
        if xs.len() * ys.len() != group.len() {
            continue; // a cell would hold several runs
        }
        let at = |r: &Run, d: &str, levels: &[String]| {
            let v = r.cells.get(d)?;
            levels.iter().position(|l| l == v)
        };
        let grid = Grid {
            xd,
            yd,
            x_ticks: xs.iter().map(|v| v.trim_matches('"').to_string()).collect(),
            y_ticks: ys.iter().map(|v| v.trim_matches('"').to_string()).collect(),
            facet,
            boundary: None,
        };
        let place = |r: &Run| Some((at(r, xd, &xs)?, at(r, yd, &ys)?));
        written.extend(grid.heatmaps(group, place, LEVEL_SCORES, out)?);
    }
    Ok(written)
}

fn heatmaps(folder: &Path, runs: &[Run], out: &Path) -> Result<Vec<PathBuf>> {
    let all: Vec<&Run> = runs.iter().collect();
    // Each dimension shown by its last numeric path that tells its values apart (a zip group
    // whose every path repeats values cannot be an axis).
    let varied: Vec<(Vec<String>, usize)> = dimensions(folder, runs)
        .into_iter()
        .filter(|(_, n)| *n > 1)
        .collect();
    let swept = varied.len();
    let dims: Vec<String> = varied
        .iter()
        .cloned()
        .filter_map(|(paths, n)| {
            paths
                .into_iter()
                .rev()
                .find(|p| numeric_values(&all, p).is_some_and(|v| v.len() == n))
        })
        .collect();
    if dims.len() == 1 && swept > 1 {
        let group = varied
            .iter()
            .find(|(paths, _)| paths.contains(&dims[0]))
            .map(|(paths, _)| paths.clone())
            .unwrap_or_default();
        return score_lines(runs, &dims[0], &group, out);
    }
    // Every swept dimension must be a numeric axis, or cells would hold several runs; a
    // factorial of named levels (EOS against diffusion) gets a grid of its levels instead.
    if dims.len() != swept || !(2..=3).contains(&dims.len()) {
        if (2..=3).contains(&swept) {
            let levels: Vec<String> = varied.iter().map(|(paths, _)| paths[0].clone()).collect();
            return level_heatmaps(runs, &levels, out);
        }
        return Ok(Vec::new());
    }
    // K_i on the horizontal axis when swept, so the predicted boundary is a vertical staircase.
    let mut dims = dims;
    if let Some(k) = dims.iter().position(|d| d == "eos.ki_factor") {
        dims.swap(0, k);
    }
    let critical = critical_ki(folder);
    let facets = numeric_facets(&all, dims.get(2));
    let (xd, yd) = (&dims[0], &dims[1]);
    let mut written = Vec::new();
    for (facet, group) in &facets {
        let (Some(xs), Some(ys)) = (numeric_values(group, xd), numeric_values(group, yd)) else {
            continue;
        };
        let at = |r: &Run, d: &str, values: &[f64]| {
            let v: f64 = r.cells.get(d)?.parse().ok()?;
            values.iter().position(|&x| x == v)
        };
        let boundary = (xd == "eos.ki_factor" && !critical.is_empty())
            .then(|| predicted_boundary(group, (&xs, &ys), yd, &critical));
        let grid = Grid {
            xd,
            yd,
            x_ticks: xs.iter().map(|&v| format_tick(v)).collect(),
            y_ticks: ys.iter().map(|&v| format_tick(v)).collect(),
            facet,
            boundary: boundary.clone().filter(|(_, l)| !l.is_empty()),
        };
        let place = |r: &Run| Some((at(r, xd, &xs)?, at(r, yd, &ys)?));
        written.extend(grid.heatmaps(group, place, HEATMAP_SCORES, out)?);
    }
    Ok(written)
}

/// Each run's predicted critical `ki_factor` (`stability.csv`), by run id; empty without it.
fn critical_ki(folder: &Path) -> BTreeMap<String, f64> {
    Csv::read(&folder.join("stability.csv"))
        .ok()
        .and_then(|t| {
            let ids = t.index("run_id")?;
            let k = t.index("ki_factor_critical")?;
            Some(
                t.rows
                    .iter()
                    .filter_map(|r| Some((r.get(ids)?.clone(), r.get(k)?.parse().ok()?)))
                    .collect(),
            )
        })
        .unwrap_or_default()
}

/// The runs by the numeric value of a third dimension, one facet a value (one facet of all
/// without one).
fn numeric_facets<'r>(all: &[&'r Run], third: Option<&String>) -> Vec<(String, Vec<&'r Run>)> {
    let Some(third) = third else {
        return vec![(String::new(), all.to_vec())];
    };
    numeric_values(all, third)
        .unwrap_or_default()
        .into_iter()
        .map(|v| {
            let group: Vec<&Run> = all
                .iter()
                .copied()
                .filter(|r| r.cells.get(third).and_then(|c| c.parse::<f64>().ok()) == Some(v))
                .collect();
            (format!("{third}={}", format_tick(v)), group)
        })
        .collect()
}

/// The predicted stability limit in a grid of `ki_factor` (x) against `yd`: a vertical step
/// at each row's critical `ki_factor`, in cell coordinates.
fn predicted_boundary(
    group: &[&Run],
    (xs, ys): (&[f64], &[f64]),
    yd: &str,
    critical: &BTreeMap<String, f64>,
) -> (String, Vec<(f64, f64)>) {
    let mut line = Vec::new();
    for (j, &y) in ys.iter().enumerate() {
        let crit = group
            .iter()
            .find(|r| r.cells.get(yd).and_then(|c| c.parse::<f64>().ok()) == Some(y))
            .and_then(|r| critical.get(&r.id));
        if let Some(&c) = crit {
            let p = cell_position(xs, c);
            line.push((p, j as f64 - 0.5));
            line.push((p, j as f64 + 0.5));
        }
    }
    ("predicted stability limit".to_string(), line)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The convergence figure's points: the penalised evaluations (past a bound, not `ok`) sit
    /// on a row above the others and take no part in the scale or the best so far, which
    /// starts at the first evaluation within every bound.
    #[test]
    fn penalised_evaluations_leave_the_scale_and_the_best_alone() {
        let penalty = crate::study::definition::CONSTRAINT_PENALTY;
        let history = [
            (1.0, 2.0 * penalty),
            (2.0, 5.0),
            (3.0, 1.5 * penalty),
            (4.0, 2.0),
            (5.0, 3.0),
        ];
        let c = Convergence::of(&history);
        assert_eq!(c.within, [(2.0, 5.0), (4.0, 2.0), (5.0, 3.0)]);
        assert_eq!(c.past, [(1.0, 15.0), (3.0, 15.0)]);
        assert_eq!(c.best, [(2.0, 5.0), (3.0, 5.0), (4.0, 2.0), (5.0, 2.0)]);
    }
}
