//! Pruning (issue 46, docs/pruning.md): a run whose scores so far break a bound of
//! `scoring.prune` for good stops as `pruned`, with its reason and the time; a bound the run
//! keeps changes nothing; a study's `prune = true` takes the bounds from its constraints.

mod common;

use common::{fresh, pidsph};
use pidsph::config::{Config, Setting};
use pidsph::run::run;
use pidsph::scores::columns::{self, Group};
use pidsph::scores::{Scores, Status};

/// Tait's column (its density sits above rho0 by the hydrostatic compression) to 1 s, with
/// `prune` as its `scoring.prune`.
fn column(prune: &[(&str, f64)]) -> Scores {
    let bounds = prune
        .iter()
        .map(|(score, bound)| {
            let mut t = toml::Table::new();
            t.insert("score".into(), (*score).into());
            t.insert("bound".into(), (*bound).into());
            toml::Value::Table(t)
        })
        .collect();
    let settings = [
        Setting::new("eos.model", "tait"),
        Setting::new("numerics.end_time", 1.0),
        Setting::new("scoring.prune", toml::Value::Array(bounds)),
    ];
    let config = Config::resolve("hydrostatic", &settings).expect("valid configuration");
    run(&config, None, None).expect("the run completes")
}

/// Every score cell but the wall-clock time.
fn cells(s: &Scores) -> Vec<(&'static str, String)> {
    columns::COLUMNS
        .iter()
        .filter(|c| c.group == Group::Run && c.name != "wall_s")
        .map(|c| (c.name, c.cell(s)))
        .collect()
}

#[test]
fn a_bound_the_run_cannot_keep_stops_it_and_one_it_keeps_changes_nothing() {
    let free = column(&[]);
    assert_eq!(free.status, Status::Ok, "{}", free.status_reason);
    let error = free.density_error_run.expect("a finished run has it");
    assert!(error > 1e-4, "Tait's column is compressed: {error}");

    let kept = column(&[("density_error_run", 1.01 * error), ("particles_left", 0.0)]);
    assert_eq!(cells(&kept), cells(&free), "a kept bound changed the run");

    let broken = column(&[("particles_left", 0.0), ("density_error_run", 0.5 * error)]);
    assert_eq!(broken.status, Status::Pruned, "{}", broken.status_reason);
    assert!(
        broken.status_reason.contains("density_error_run"),
        "{}",
        broken.status_reason
    );
    let at = broken.status_time.expect("the time it was stopped");
    // The floor passes half the final value once half the run's error has been summed: about
    // half-way (the compression is there from the start).
    assert!(at > 0.2 && at < 0.8, "pruned at {at} s of 1 s");
    assert!(broken.steps < free.steps);
    // Its excess is the floor's as it crossed the bound: past it, by less than a step's share
    // of the error, and below the excess the whole run ends at (1, twice the bound).
    let excess = broken
        .pruned_excess
        .expect("a pruned run records its excess");
    assert!(excess > 0.0 && excess < 1e-2, "excess {excess}");
    assert_eq!(free.pruned_excess, None);
}

#[test]
fn a_study_prunes_on_its_constraints_and_refuses_prune_without_one_that_can() {
    let dir = fresh("pruning-study");
    std::fs::create_dir_all(&dir).unwrap();
    let study = dir.join("prune.toml");
    std::fs::write(
        &study,
        r#"name = "prune"
description = "Tait's column and PID's on a density bound Tait cannot keep"
case = "hydrostatic"

[base]
"numerics.end_time" = 2.0

[[axes]]
path = "eos.model"
values = ["tait", "pid"]

[scoring]
weights = { density_error_run = 1.0 }
constraints = { density_error_run = 3e-3, pressure_noise = 10.0 }
prune = true
"#,
    )
    .unwrap();
    let out = dir.join("out");
    let (code, _, stderr) = pidsph(&[
        "run",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--no-plots",
    ]);
    assert_eq!(code, 0, "{stderr}");
    let table = pidsph::output::Csv::read(&out.join("runs.csv")).unwrap();
    let at = |name: &str| table.index(name).expect("a column of runs.csv");
    let status = |model: &str| {
        let row = table
            .rows
            .iter()
            .find(|r| r[at("eos.model")] == model)
            .expect("a row of each model");
        (row[at("status")].clone(), row[at("status_reason")].clone())
    };
    let (tait, reason) = status("tait");
    assert_eq!(
        tait, "pruned",
        "Tait's compression (4.3e-3 over 2 s) is past 3e-3: {reason}"
    );
    assert!(reason.contains("density_error_run"), "{reason}");
    let (pid, reason) = status("pid");
    assert_eq!(
        pid, "ok",
        "PID removes the compression (1.9e-3 over 2 s): {reason}"
    );
    // The report's summary says when and why the pruned run was stopped, and only it.
    let (code, _, stderr) = pidsph(&["report", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{stderr}");
    let page = std::fs::read_to_string(out.join("report.html")).unwrap();
    let tait_row = table
        .rows
        .iter()
        .find(|r| r[at("eos.model")] == "tait")
        .unwrap();
    let line = format!(
        "{}</a> at t = {} s: ",
        tait_row[at("run_id")],
        tait_row[at("status_time")]
    );
    assert!(
        page.contains("1 pruned"),
        "the summary counts the pruned run"
    );
    assert!(page.contains(&line), "{line} in the report");

    // Only constraints that cannot prune: refused, naming the key and the prunable scores.
    let text = std::fs::read_to_string(&study)
        .unwrap()
        .replace("density_error_run = 3e-3, ", "");
    std::fs::write(&study, text).unwrap();
    let (code, _, stderr) = pidsph(&["run", study.to_str().unwrap(), "--dry-run"]);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("prune") && stderr.contains("density_error_run"),
        "{stderr}"
    );
}

#[test]
fn a_score_that_cannot_prune_is_refused_by_name() {
    let (code, _, stderr) = pidsph(&[
        "simulate",
        "hydrostatic",
        "--set",
        "scoring.prune=[{ score = \"pressure_noise\", bound = 0.1 }]",
    ]);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("scoring.prune[0]")
            && stderr.contains("pressure_noise")
            && stderr.contains("density_error_run"),
        "{stderr}"
    );
}
