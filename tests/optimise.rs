//! Optimisation studies: bounds respected, evaluations cached, kill-and-resume reproduces the
//! uninterrupted history, bad definitions refused.

use std::path::{Path, PathBuf};

mod common;

use common::pidsph;

fn study(dir: &Path, solver: &str, budget: usize) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let path = dir.join(format!("{solver}.toml"));
    std::fs::write(
        &path,
        format!(
            r#"name = "opt-{solver}"
description = "test"
case = "hydrostatic"
[base]
"eos.model" = "pid"
"case.dp" = 0.04
"case.width" = 0.4
"numerics.end_time" = 1.5
[optimise]
solver = "{solver}"
max_evaluations = {budget}
particles = 4
seed = 3
parameters = [
    {{ path = "eos.ki_factor", min = 0.1, max = 10.0, scale = "log" }},
    {{ path = "eos.kd_factor", min = 0.5, max = 2.0, scale = "linear" }},
]
[scoring]
weights = {{ abs_mean_density_offset = 1.0, density_oscillation = 1.0 }}
"#
        ),
    )
    .unwrap();
    path
}

fn history(out: &Path) -> Vec<Vec<String>> {
    std::fs::read_to_string(out.join("history.csv"))
        .unwrap()
        .lines()
        .map(|l| l.split(',').map(String::from).collect())
        .collect()
}

#[test]
fn every_evaluation_stays_in_bounds_and_reruns_come_from_the_cache() {
    for solver in ["nelder-mead", "particle-swarm", "bayesian"] {
        let dir = common::fresh(&format!("opt-bounds-{solver}"));
        let path = study(&dir, solver, 10);
        let out = dir.join("out");
        let (code, stdout, stderr) = pidsph(&[
            "run",
            path.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ]);
        assert_eq!(code, 0, "{solver}: {stderr}");
        // A point the solver asks for again comes from the table, never runs twice.
        let runs = std::fs::read_to_string(out.join("runs.csv"))
            .unwrap()
            .lines()
            .count()
            - 1;
        assert!(stdout.contains("10 evaluations ("), "{solver}: {stdout}");
        assert!(
            runs <= 11,
            "{solver}: {runs} runs for 10 evaluations and the baseline"
        );
        assert!(stdout.contains("base configuration"), "{stdout}");
        let h = history(&out);
        assert_eq!(
            h[0][..4],
            ["evaluation", "iteration", "eos.ki_factor", "eos.kd_factor"]
        );
        let col = |name: &str| h[0].iter().position(|c| c == name).unwrap();
        let (objective_col, best_col) = (col("objective"), col("best_so_far"));
        assert!(
            col("density_error_mean") > 3 && col("status") > 3,
            "scores in the history"
        );
        assert_eq!(h.len(), 11);
        // What the search learnt, mapped over its one pair of parameters and drawn.
        let maps = std::fs::read_to_string(out.join("surrogate.csv")).unwrap();
        assert_eq!(maps.lines().count(), 1 + 21 * 21, "{solver}");
        let points = std::fs::read_to_string(out.join("surrogate-points.csv")).unwrap();
        assert_eq!(points.lines().count(), 1 + 10 + 1, "{solver}: {points}");
        for what in ["objective", "feasibility"] {
            let figure = out.join(format!("figures/surrogate-{what}-1.png"));
            assert!(figure.is_file(), "{solver}: no {}", figure.display());
        }
        let report = std::fs::read_to_string(out.join("report.html")).unwrap();
        assert!(report.contains("What the search learnt"), "{solver}");
        let mut best = f64::INFINITY;
        for row in &h[1..] {
            let ki: f64 = row[2].parse().unwrap();
            let kd: f64 = row[3].parse().unwrap();
            assert!(
                (0.1..=10.0).contains(&ki) && (0.5..=2.0).contains(&kd),
                "{solver}: {row:?}"
            );
            let objective: f64 = row[objective_col].parse().unwrap();
            best = best.min(objective);
            assert_eq!(row[best_col].parse::<f64>().unwrap(), best, "best_so_far");
            assert_eq!(row[col("status")], "ok");
        }
        let best_toml = std::fs::read_to_string(out.join("best.toml")).unwrap();
        assert!(
            best_toml.contains("pidsph simulate hydrostatic")
                && best_toml.contains("\"eos.ki_factor\" = ")
        );
        // The same study again: every evaluation from the table, the same history.
        let (code, stdout, _) = pidsph(&[
            "run",
            path.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ]);
        assert_eq!(code, 0);
        assert!(stdout.contains("(10 runs from the table)"), "{stdout}");
        assert_eq!(history(&out), h);
    }
}

/// Coarse screening: the search's evaluations run at the screening fidelity (here a coarser
/// spacing and a longer run, whose settled columns score better than the study's own, so that
/// the best reported must be chosen among the confirmed), the best distinct ones again at the
/// study's, marked so in `history.csv`; a rerun takes everything from the table.
#[test]
fn a_screened_search_confirms_its_best_at_the_studys_fidelity() {
    let dir = common::fresh("opt-screen");
    let path = study(&dir, "particle-swarm", 8);
    let text = std::fs::read_to_string(&path).unwrap().replace(
        "[scoring]",
        "[optimise.screen]\nsettings = { \"case.dp\" = 0.08, \"case.width\" = 0.8, \"numerics.end_time\" = 3.0 }\nconfirm = 2\n[scoring]",
    );
    std::fs::write(&path, text).unwrap();
    let out = dir.join("out");
    let args = [
        "run",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    let (code, stdout, stderr) = pidsph(&args);
    assert_eq!(code, 0, "{stderr}");
    assert!(
        stdout.contains("8 evaluations at the cheaper fidelity, 2 confirmed"),
        "{stdout}"
    );
    // The progress names each evaluation's fidelity.
    let progress = |f: &str| stderr.lines().filter(|l| l.contains(f)).count();
    assert_eq!(progress(": [screen] objective"), 8, "{stderr}");
    assert_eq!(progress(": [target] objective"), 2, "{stderr}");
    let h = history(&out);
    let col = |name: &str| h[0].iter().position(|c| c == name).unwrap();
    assert_eq!(h[0][..3], ["evaluation", "iteration", "fidelity"]);
    let fidelities: Vec<&str> = h[1..].iter().map(|r| r[col("fidelity")].as_str()).collect();
    assert_eq!(
        fidelities,
        [["screen"; 8].as_slice(), &["target"; 2]].concat()
    );
    // The confirmed are the two best distinct screened settings, in that order: more than 5%
    // of a range apart in a parameter's unit coordinate (ki_factor's logarithmic).
    let objective = |r: &Vec<String>| r[col("objective")].parse::<f64>().unwrap();
    let unit = |r: &Vec<String>| {
        let v = |name: &str| r[col(name)].parse::<f64>().unwrap();
        [
            (v("eos.ki_factor") / 0.1).ln() / 100f64.ln(),
            (v("eos.kd_factor") - 0.5) / 1.5,
        ]
    };
    let mut ranked: Vec<&Vec<String>> = h[1..9].iter().collect();
    ranked.sort_by(|a, b| objective(a).total_cmp(&objective(b)));
    let mut screened: Vec<&Vec<String>> = Vec::new();
    for r in ranked {
        let apart = |c: &&Vec<String>| {
            let (a, b) = (unit(c), unit(r));
            (a[0] - b[0]).abs() > 0.05 || (a[1] - b[1]).abs() > 0.05
        };
        if screened.iter().all(apart) {
            screened.push(r);
        }
    }
    assert_eq!(h[0][3..5], ["eos.ki_factor", "eos.kd_factor"]);
    for (confirmed, screened) in h[9..].iter().zip(&screened) {
        assert_eq!(
            confirmed[3..5],
            screened[3..5],
            "the parameters of a confirmed run"
        );
    }
    // Each run's configuration has the fidelity its row says.
    let ids = col("run_ids");
    let dp_of = |row: &Vec<String>| {
        let config =
            std::fs::read_to_string(out.join("runs").join(&row[ids]).join("config.toml")).unwrap();
        let table: toml::Table = config.parse().unwrap();
        table["case"]["dp"].as_float().unwrap()
    };
    assert!(h[1..9].iter().all(|r| dp_of(r) == 0.08));
    assert!(h[9..].iter().all(|r| dp_of(r) == 0.04));
    // The best reported is a confirmed run.
    let best_toml = std::fs::read_to_string(out.join("best.toml")).unwrap();
    let best_row = h[9..]
        .iter()
        .min_by(|a, b| objective(a).total_cmp(&objective(b)))
        .unwrap();
    let best_screened = h[1..9].iter().map(objective).fold(f64::INFINITY, f64::min);
    assert!(
        best_screened < objective(best_row),
        "the screening fidelity scores better here"
    );
    assert!(best_toml.contains(&best_row[ids]), "{best_toml}");
    // The best so far is of the row's own fidelity: the confirmations' is the best confirmed,
    // not the screening's better objective.
    let best_so_far = |r: &Vec<String>| r[col("best_so_far")].parse::<f64>().unwrap();
    assert_eq!(best_so_far(&h[8]), best_screened);
    assert_eq!(best_so_far(&h[9]), objective(&h[9]));
    assert_eq!(best_so_far(&h[10]), objective(&h[9]).min(objective(&h[10])));
    let (code, stdout, _) = pidsph(&args);
    assert_eq!(code, 0);
    assert!(stdout.contains("(10 runs from the table)"), "{stdout}");
    assert_eq!(history(&out), h);
}

/// A screened search with a reference sets each screened run against the reference at the
/// screening fidelity (`reference-screen/`, the screen's settings on top of `[reference]`'s),
/// the confirmations against the study's (`reference/`). Every run here is the reference's
/// physics at its fidelity (Tait, which does not read the tuned K_d factor), so each run's
/// `front_deviation` is 0 against its own fidelity's reference, and not 0 against the other's.
#[test]
fn a_screened_run_is_set_against_the_reference_at_its_fidelity() {
    let dir = common::fresh("opt-screen-reference");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("study.toml");
    std::fs::write(
        &path,
        r#"name = "opt-screen-reference"
description = "test"
case = "dambreak"
[base]
"eos.model" = "tait"
"case.dp" = 0.04
"numerics.end_time" = 0.3
[reference]
"eos.model" = "tait"
"case.dp" = 0.04
"numerics.end_time" = 0.3
[optimise]
solver = "nelder-mead"
max_evaluations = 2
seed = 1
parameters = [{ path = "eos.kd_factor", min = 0.5, max = 2.0 }]
[optimise.screen]
settings = { "case.dp" = 0.06 }
confirm = 1
[scoring]
weights = { steps = 1.0 }
"#,
    )
    .unwrap();
    let out = dir.join("out");
    let (code, _, stderr) = pidsph(&[
        "run",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    let dp = |folder: &str| -> f64 {
        let text = std::fs::read_to_string(out.join(folder).join("config.toml")).unwrap();
        let config: toml::Table = text.parse().unwrap();
        config["case"]["dp"].as_float().unwrap()
    };
    assert_eq!(dp("reference"), 0.04);
    assert_eq!(dp("reference-screen"), 0.06);
    let h = history(&out);
    let column = |name: &str| h[0].iter().position(|c| c == name).unwrap();
    let (fidelity, deviation) = (column("fidelity"), column("front_deviation"));
    assert_eq!(h.len(), 4, "two screened evaluations and one confirmed");
    for row in &h[1..] {
        let value: f64 = row[deviation].parse().unwrap();
        assert_eq!(
            value, 0.0,
            "{} run against its own fidelity's reference",
            row[fidelity]
        );
    }
}

#[test]
fn a_killed_optimisation_resumes_to_the_same_history_and_best() {
    for solver in ["particle-swarm", "bayesian"] {
        killed_and_resumed(solver);
    }
}

/// A search of `solver` killed after six runs on one thread and resumed on two ends with the
/// history and best of the search run whole on one.
fn killed_and_resumed(solver: &str) {
    let dir = common::fresh(&format!("opt-kill-{solver}"));
    let path = study(&dir, solver, 16);
    let reference = dir.join("reference");
    let (code, _, stderr) = pidsph(&[
        "run",
        path.to_str().unwrap(),
        "--out",
        reference.to_str().unwrap(),
        "--quiet",
        "--threads",
        "1",
    ]);
    assert_eq!(code, 0, "{stderr}");
    let out = dir.join("killed");
    let args = [
        "run",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--threads",
        "1",
    ];
    let partial = common::kill_when_table_has(&args, &out.join("runs.csv"), 6);
    assert!(
        partial < 16,
        "the kill came too late to test anything ({partial} runs)"
    );
    assert!(!out.join("best.toml").exists(), "killed before the end");
    let (code, _, stderr) = pidsph(&[
        "run",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--threads",
        "2",
    ]);
    assert_eq!(code, 0, "{stderr}");
    // The history has no timing column: equal to the letter.
    assert_eq!(history(&out), history(&reference));
    assert_eq!(
        std::fs::read_to_string(out.join("best.toml")).unwrap(),
        std::fs::read_to_string(reference.join("best.toml")).unwrap()
    );
}

#[test]
fn bad_optimisations_exit_2_naming_the_problem() {
    let dir = common::fresh("opt-bad");
    std::fs::create_dir_all(&dir).unwrap();
    let head =
        "name = \"bad\"\ndescription = \"d\"\ncase = \"hydrostatic\"\n[optimise]\nseed = 1\n";
    let range =
        "parameters = [{ path = \"eos.ki_factor\", min = 0.1, max = 10.0, scale = \"log\" }]\n";
    let cases: Vec<(String, Vec<&str>)> = vec![
        (format!("{head}solver = \"nelder-mead\"\nmax_evaluations = 5\nparameters = [{{ path = \"eos.ki_factor\", min = 10.0, max = 0.1 }}]\n"), vec!["eos.ki_factor", "min < max"]),
        (format!("{head}solver = \"nelder-mead\"\nmax_evaluations = 5\nparameters = [{{ path = \"eos.ki_factor\", min = 0.0, max = 1.0, scale = \"log\" }}]\n"), vec!["log scale"]),
        (format!("{head}solver = \"gradient-descent\"\nmax_evaluations = 5\n{range}"), vec!["gradient-descent", "nelder-mead", "particle-swarm"]),
        (format!("{head}solver = \"nelder-mead\"\nmax_evaluations = 0\n{range}"), vec!["max_evaluations", "budget"]),
        (format!("{head}solver = \"nelder-mead\"\nmax_evaluations = 5\nparameters = [{{ path = \"eos.kx\", min = 0.1, max = 1.0 }}]\n"), vec!["eos.kx", "ki_factor"]),
        (format!("{head}solver = \"nelder-mead\"\nmax_evaluations = 5\n{range}[[axes]]\npath = \"eos.kd_factor\"\nvalues = [1.0]\n"), vec!["either optimises or sweeps"]),
        (format!("{head}solver = \"nelder-mead\"\nmax_evaluations = 5\n{range}[optimise.screen]\nsettings = {{ \"eos.ki_factor\" = 1.0 }}\nconfirm = 1\n"), vec!["optimise.screen", "eos.ki_factor", "tunes"]),
        (format!("{head}solver = \"nelder-mead\"\nmax_evaluations = 5\n{range}[optimise.screen]\nsettings = {{ \"case.dp\" = 0.04 }}\nconfirm = 6\n"), vec!["confirm", "max_evaluations"]),
        (format!("{head}solver = \"nelder-mead\"\nmax_evaluations = 5\n{range}[optimise.screen]\nsettings = {{ \"case.dq\" = 0.04 }}\nconfirm = 1\n"), vec!["case.dq", "no parameter"]),
        (format!("{head}solver = \"nelder-mead\"\nmax_evaluations = 5\n{range}[optimise.screen]\nsettings = {{ \"case.dp\" = 0.04 }}\nconfirm = 1\nseparation = 1.5\n"), vec!["separation", "below 1"]),
        (format!("{head}solver = \"particle-swarm\"\nmax_evaluations = 5\nbatch_belief = \"pessimistic\"\n{range}"), vec!["batch_belief", "bayesian", "particle-swarm"]),
        (format!("{head}solver = \"nelder-mead\"\nmax_evaluations = 5\nbatch = 2\n{range}"), vec!["batch", "bayesian", "nelder-mead"]),
        (format!("{head}solver = \"bayesian\"\nmax_evaluations = 5\nunfinished = \"ignored\"\n{range}"), vec!["ignored", "floor", "weighted"]),
    ];
    common::assert_studies_refused(&dir, &cases);
}
