//! Studies: malformed files are refused before any run, results do not depend on the thread
//! count, a killed study resumes to the table an uninterrupted one writes, folders are guarded.

use std::path::{Path, PathBuf};

mod common;

use common::pidsph;

fn scratch(name: &str) -> PathBuf {
    let dir = common::fresh(name);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A small study: `n_ki` x 2 coarse hydrostatic runs of a fraction of a second each.
fn small_study(dir: &Path, n_ki: usize, end_time: f64) -> PathBuf {
    let path = dir.join("small.toml");
    std::fs::write(
        &path,
        format!(
            r#"name = "small"
description = "test"
case = "hydrostatic"

[base]
"case.dp" = 0.04
"case.width" = 0.4
"numerics.end_time" = {end_time}

[[axes]]
path = "eos.ki_factor"
linear = {{ min = 0.5, max = 3.0, count = {n_ki} }}

[[axes]]
path = "eos.kd_factor"
values = [0.5, 1.0]
"#
        ),
    )
    .unwrap();
    path
}

/// The table without the `wall_s` column, which alone may differ between identical runs.
fn table_without_wall(dir: &Path) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(dir.join("runs.csv")).unwrap();
    let mut rows: Vec<Vec<String>> = text
        .lines()
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    let wall = rows[0].iter().position(|c| c == "wall_s").unwrap();
    for r in &mut rows {
        r.remove(wall);
    }
    rows
}

#[test]
fn the_runs_table_has_the_contract_layout() {
    let dir = scratch("study-layout");
    let study = small_study(&dir, 2, 0.05);
    let out = dir.join("out");
    let (code, stdout, stderr) = pidsph(&[
        "run",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("best runs"), "{stdout}");
    let text = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    let mut lines = text.lines();
    // Snapshot of the layout: run_id, the varied parameters in file order, then the scores.
    assert_eq!(
        lines.next().unwrap(),
        "run_id,eos.ki_factor,eos.kd_factor,status,status_reason,status_time,pruned_excess,integrator,\
density_error_mean,density_error_max,density_error_compression,density_error_expansion,\
density_error_run,mean_density_offset,div_rms,density_oscillation,grid_noise,pressure_noise,\
pressure_error,front_error,front_error_mm,exp_arrival_error,exp_probe_rms,exp_peak_error,exp_load_error,exp_band_share,\
exp_front_rms,exp_height_arrival_error,exp_height_peak_error,exp_height_rms,exp_wetted_rms,particles,particles_left,first_left_time,steps,evaluations,mean_dt,\
dt_acoustic_share,dt_force_share,dt_diffusive_share,sim_time,wall_s"
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 4);
    // Study order: the first axis outermost.
    let values: Vec<(&str, &str)> = rows.iter().map(|r| (r[1], r[2])).collect();
    assert_eq!(
        values,
        [
            ("0.5", "0.5"),
            ("0.5", "1.0"),
            ("3.0", "0.5"),
            ("3.0", "1.0")
        ]
    );
    for r in &rows {
        assert_eq!(r[0].len(), 16, "run_id is 16 hex digits");
        assert_eq!(r[3], "ok");
        assert!(out.join("runs").join(r[0]).join("summary.csv").exists());
        assert!(out.join("runs").join(r[0]).join("timeseries.csv").exists());
    }
    assert!(out.join("study.toml").exists());
    assert!(!out.join(".lock").exists(), "the lock is released");
}

#[test]
fn the_table_does_not_depend_on_the_thread_count() {
    let dir = scratch("study-threads");
    let study = small_study(&dir, 3, 0.3);
    let mut tables = Vec::new();
    for threads in ["1", "2"] {
        let out = dir.join(format!("out{threads}"));
        let (code, _, stderr) = pidsph(&[
            "run",
            study.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--threads",
            threads,
            "--quiet",
        ]);
        assert_eq!(code, 0, "{stderr}");
        tables.push(table_without_wall(&out));
    }
    assert_eq!(tables[0], tables[1]);
    assert_eq!(tables[0].len(), 7);
}

#[test]
fn a_killed_study_resumes_to_the_uninterrupted_table() {
    let dir = scratch("study-kill");
    let study = small_study(&dir, 6, 1.5);
    let reference = dir.join("reference");
    let (code, _, stderr) = pidsph(&[
        "run",
        study.to_str().unwrap(),
        "--out",
        reference.to_str().unwrap(),
        "--threads",
        "1",
        "--quiet",
    ]);
    assert_eq!(code, 0, "{stderr}");
    let expected = table_without_wall(&reference);
    assert_eq!(expected.len(), 13);

    let out = dir.join("killed");
    // Kill it once some but not all runs are in the table.
    let table = out.join("runs.csv");
    let args = [
        "run",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--threads",
        "1",
        "--quiet",
    ];
    let partial = common::kill_when_table_has(&args, &table, 4);
    assert!((3..12).contains(&partial), "killed after {partial} rows");
    // A torn last line, as a kill in the middle of a write leaves it.
    let mut f = std::fs::OpenOptions::new()
        .append(true)
        .open(&table)
        .unwrap();
    std::io::Write::write_all(&mut f, b"0123456789abcdef,0.5,1.0,ok,,1.0").unwrap();
    drop(f);

    let (code, stdout, stderr) = pidsph(&[
        "run",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--threads",
        "2",
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains(&format!("({partial} resumed)")), "{stdout}");
    assert_eq!(table_without_wall(&out), expected);
}

/// A study whose table an earlier version wrote, before score columns were added (the SPHERIC
/// scores of issue 34), resumes every completed run instead of refusing the folder: the table
/// is rewritten with this version's header, the old runs' new cells empty and their other cells
/// kept, and nothing is rerun. A table whose parameter columns differ is still refused.
#[test]
fn a_table_of_an_earlier_version_resumes_with_the_added_columns_empty() {
    let dir = scratch("study-upgrade");
    let study = small_study(&dir, 2, 0.05);
    let out = dir.join("out");
    let run_study = || {
        pidsph(&[
            "run",
            study.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
            "--no-plots",
        ])
    };
    let (code, _, stderr) = run_study();
    assert_eq!(code, 0, "{stderr}");
    let table = out.join("runs.csv");
    let current = std::fs::read_to_string(&table).unwrap();
    let header: Vec<&str> = current.lines().next().unwrap().split(',').collect();
    let added = ["exp_peak_error", "exp_height_rms"];
    let keep: Vec<usize> = (0..header.len())
        .filter(|&k| !added.contains(&header[k]))
        .collect();
    let older: String = current
        .lines()
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            keep.iter().map(|&k| cells[k]).collect::<Vec<_>>().join(",") + "\n"
        })
        .collect();
    std::fs::write(&table, &older).unwrap();
    let (code, stdout, stderr) = pidsph(&[
        "run",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-plots",
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("(4 resumed)"), "{stdout}");
    let upgraded = std::fs::read_to_string(&table).unwrap();
    assert_eq!(upgraded.lines().next(), current.lines().next());
    for (new, old) in upgraded.lines().zip(current.lines()).skip(1) {
        let (new, old): (Vec<&str>, Vec<&str>) =
            (new.split(',').collect(), old.split(',').collect());
        for (k, name) in header.iter().enumerate() {
            let expected = if added.contains(name) { "" } else { old[k] };
            assert_eq!(new[k], expected, "{name}");
        }
    }
    // Another parameter column is another study.
    std::fs::write(&table, older.replacen("eos.kd_factor", "eos.gamma", 1)).unwrap();
    let (code, _, stderr) = run_study();
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("other columns"), "{stderr}");
}

#[test]
fn a_folder_is_guarded_against_other_studies_and_other_processes() {
    let dir = scratch("study-guard");
    let study = small_study(&dir, 2, 0.05);
    let out = dir.join("out");
    let out_s = out.to_str().unwrap();
    assert_eq!(
        pidsph(&["run", study.to_str().unwrap(), "--out", out_s, "--quiet"]).0,
        0
    );
    // The same folder for a changed definition is refused.
    let other = small_study(&scratch("study-guard-other"), 3, 0.05);
    let (code, _, stderr) = pidsph(&["run", other.to_str().unwrap(), "--out", out_s, "--quiet"]);
    assert_eq!(code, 2);
    assert!(stderr.contains("different definition"), "{stderr}");
    // A live process holding the lock (this test's own pid) keeps others out.
    std::fs::write(out.join(".lock"), format!("{}\n", std::process::id())).unwrap();
    let (code, _, stderr) = pidsph(&["run", study.to_str().unwrap(), "--out", out_s, "--quiet"]);
    assert_eq!(code, 2);
    assert!(stderr.contains("another pidsph"), "{stderr}");
    // A stale lock (no such process) is taken over.
    std::fs::write(out.join(".lock"), "999999999\n").unwrap();
    assert_eq!(
        pidsph(&["run", study.to_str().unwrap(), "--out", out_s, "--quiet"]).0,
        0
    );
}

#[test]
fn dry_run_lists_runs_and_cost_without_running() {
    let dir = scratch("study-dry");
    let study = small_study(&dir, 2, 1.0);
    let out = dir.join("out");
    let (code, stdout, stderr) = pidsph(&[
        "run",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--dry-run",
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("4 runs"), "{stdout}");
    assert!(stdout.contains("particle-steps"), "{stdout}");
    assert!(!out.exists(), "a dry run writes nothing");
}

#[test]
fn malformed_studies_exit_2_naming_the_problem() {
    let dir = scratch("study-malformed");
    let head = "name = \"bad\"\ndescription = \"d\"\ncase = \"hydrostatic\"\n";
    let axis = "[[axes]]\npath = \"eos.ki_factor\"\nvalues = [1.0]\n";
    // (file body, words the message must contain)
    let cases: Vec<(String, Vec<&str>)> = vec![
        ("name = \"bad\"\ndescription = \n".into(), vec!["bad.toml:2"]),
        (format!("{head}{axis}bogus = 1\n"), vec!["bogus", "bad.toml:"]),
        (format!("{head}[[axes]]\npath = \"eos.ki_factor\"\nvalues = []\n"), vec!["no values", "eos.ki_factor"]),
        (format!("{head}[[axes]]\npath = \"eos.ki_factor\"\nlog = {{ min = -1.0, max = 2.0, count = 3 }}\n"), vec!["log", "min > 0"]),
        (format!("{head}[[axes]]\npath = \"eos.ki_factor\"\nlinear = {{ min = 2.0, max = 1.0, count = 3 }}\n"), vec!["min < max"]),
        (format!("{head}[[axes]]\npath = \"eos.ki_factor\"\nlinear = {{ min = 1.0, max = 2.0, count = 0 }}\n"), vec!["count >= 1"]),
        (format!("{head}[[axes]]\npath = \"eos.ki_factr\"\nvalues = [1.0]\n"), vec!["eos.ki_factr", "ki_factor", "bad.toml:4"]),
        (format!("{head}[[axes]]\npath = \"eos.model\"\nvalues = [\"tait\", \"sph\"]\n"), vec!["eos.model", "sph", "tait"]),
        (format!("{head}[[axes]]\npath = \"eos.ki_factor\"\nvalues = [\"high\"]\n"), vec!["eos.ki_factor", "number"]),
        ("name = \"bad\"\ndescription = \"d\"\ncase = \"tank\"\n[[axes]]\npath = \"eos.ki_factor\"\nvalues = [1.0]\n".into(), vec!["tank", "hydrostatic"]),
        (format!("{head}[base]\n\"case.dp\" = -0.01\n{axis}"), vec!["case.dp", "> 0", "bad.toml:5"]),
        (head.to_string(), vec!["varies nothing"]),
        (format!("{head}[[axes]]\npath = \"eos.ki_factor\"\nvalues = [1.0]\nlinear = {{ min = 1.0, max = 2.0, count = 2 }}\n"), vec!["exactly one"]),
        (format!("{head}[[axes]]\npath = \"eos.ki_factor\"\nvalues = [1.0, 2.0]\nzip = \"g\"\n[[axes]]\npath = \"eos.kd_factor\"\nvalues = [1.0]\nzip = \"g\"\n"), vec!["zip group", "equal lengths"]),
        (format!("{head}{axis}[scoring]\nweights = {{ speed = 1.0 }}\n"), vec!["speed", "density_error_mean"]),
        (format!("{head}[sample]\nmethod = \"sobol\"\ncount = 4\nseed = 1\nranges = []\n"), vec!["sobol", "latin-hypercube"]),
        (format!("{head}[sample]\nmethod = \"random\"\ncount = 0\nseed = 1\nranges = [{{ path = \"eos.ki_factor\", min = 1.0, max = 2.0 }}]\n"), vec!["count"]),
        (format!("{head}{axis}{axis}"), vec!["two axes", "eos.ki_factor"]),
        ("name = \"has space\"\ndescription = \"d\"\n[[axes]]\npath = \"eos.ki_factor\"\nvalues = [1.0]\n".into(), vec!["name", "letters"]),
        (format!("{head}[[axes]]\npath = \"eos.ki_factor\"\nvalues = [1.0, 1]\n"), vec!["same configuration"]),
        (format!("{head}[base]\n\"eos.model\" = \"pid\"\n[[axes]]\npath = \"numerics.integrator\"\nvalues = [\"auto\", \"kick-drift-kick\"]\n"), vec!["same configuration", "#1", "#2", "auto"]),
        (format!("{head}{axis}[scoring]\nweights = {{ density_error_mean = 1.0 }}\nconstraints = {{ front_deviation = 0.1 }}\n"), vec!["front_deviation", "[reference]"]),
        (format!("{head}{axis}[reference]\n\"eos.model\" = \"tait\"\n"), vec!["[reference]", "dam break", "bad.toml:"]),
        (format!("name = \"bad\"\ndescription = \"d\"\ncase = \"dambreak\"\n{axis}[reference]\n\"eos.modl\" = \"tait\"\n"), vec!["[reference]", "eos.modl", "bad.toml:"]),
    ];
    assert!(cases.len() >= 15);
    common::assert_studies_refused(&dir, &cases);
    // A missing file.
    let (code, _, stderr) = pidsph(&["run", dir.join("nothing.toml").to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(stderr.contains("nothing.toml"));
}

/// A study with a reference run (`[reference]`): the reference runs first into `reference/`,
/// the table gains the reference's columns, a run whose configuration is the reference's
/// deviates from it by exactly zero and another run by more, and a resumed study reuses the
/// reference instead of running it again.
#[test]
fn a_reference_run_scores_every_runs_front_and_probe() {
    let dir = scratch("study-reference");
    let path = dir.join("reference.toml");
    // The default tank (probe p1 on the far wall, 0.2 m up), coarse and slow enough to be
    // quick: the front reaches the far wall at about 0.55 s.
    let settings = "\"case.dp\" = 0.04\n\"case.c_factor\" = 10.0\n\"numerics.end_time\" = 0.8\n";
    std::fs::write(
        &path,
        format!(
            "name = \"reference\"\ndescription = \"test\"\ncase = \"dambreak\"\n[base]\n{settings}\
             [[axes]]\npath = \"eos.model\"\nvalues = [\"tait\", \"pid\"]\n\
             [reference]\n{settings}\"eos.model\" = \"tait\"\n"
        ),
    )
    .unwrap();
    let out = dir.join("out");
    let args = [
        "run",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    let (code, _, stderr) = pidsph(&args);
    assert_eq!(code, 0, "{stderr}");
    assert!(stderr.contains("reference run"), "{stderr}");
    let summary = out.join("reference").join("summary.csv");
    let written = std::fs::metadata(&summary).unwrap().modified().unwrap();
    let table = pidsph::output::Csv::read(&out.join("runs.csv")).unwrap();
    let n = table.header.len();
    // The band-share deficit is for the Lobovsky tank only: empty here.
    assert_eq!(
        table.header[n - 3..],
        [
            "front_deviation",
            "probe_deviation",
            "exp_band_share_deficit"
        ]
    );
    assert!(table.rows.iter().all(|r| r[n - 1].is_empty()));
    let n = n - 1;
    let value = |row: &[String], k: usize| -> f64 {
        row[k]
            .parse()
            .unwrap_or_else(|_| panic!("{} = {:?}", table.header[k], row[k]))
    };
    let row = |model: &str| table.rows.iter().find(|r| r[1] == model).unwrap();
    for k in [n - 2, n - 1] {
        assert_eq!(value(row("tait"), k), 0.0, "{}", table.header[k]);
        let pid = value(row("pid"), k);
        assert!(pid > 0.0 && pid.is_finite(), "{}: {pid}", table.header[k]);
    }
    // The PID run's front stays within a few particle spacings of Tait's (0.04 m, a = 1 m).
    assert!(value(row("pid"), n - 2) < 0.1);
    // And its front_deviation is the RMS difference of the two time series' fronts, over the
    // column width (1 m), at their common output times until the run's front reaches the far
    // wall (4 m, less a spacing, where a front parks), computed here from the files.
    let fronts = |dir: &std::path::Path| {
        let series = pidsph::output::Csv::read(&dir.join("timeseries.csv")).unwrap();
        let (t, x) = (series.index("t").unwrap(), series.index("front_x").unwrap());
        series
            .rows
            .iter()
            .map(|r| (r[t].parse::<f64>().unwrap(), r[x].parse::<f64>().unwrap()))
            .collect::<Vec<_>>()
    };
    let run = fronts(&out.join("runs").join(&row("pid")[0]));
    let reference = fronts(&out.join("reference"));
    let (mut sum_sq, mut samples) = (0.0, 0);
    for (&(t, x), &(t_ref, x_ref)) in run.iter().zip(&reference) {
        assert!((t - t_ref).abs() < 1e-9, "the same output times");
        let wall = 4.0 - 0.04;
        if x_ref < wall {
            sum_sq += (x - x_ref).powi(2);
            samples += 1;
        }
        if x >= wall {
            break;
        }
    }
    let by_hand = (sum_sq / samples as f64).sqrt();
    let scored = value(row("pid"), n - 2);
    assert!(samples > 20, "{samples}");
    assert!(
        (scored / by_hand - 1.0).abs() < 1e-6,
        "front_deviation {scored} against {by_hand} from the time series"
    );
    let (code, _, stderr) = pidsph(&args);
    assert_eq!(code, 0, "{stderr}");
    assert!(!stderr.contains("reference run"), "{stderr}");
    assert_eq!(
        std::fs::metadata(&summary).unwrap().modified().unwrap(),
        written
    );
}

/// Smoke mode: every shipped study expands, validates and runs a few steps of each run.
#[test]
fn every_shipped_study_runs_in_smoke_mode() {
    let dir = scratch("study-smoke");
    let studies = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies");
    let mut count = 0;
    for entry in std::fs::read_dir(&studies).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        let out = dir.join(path.file_stem().unwrap());
        let (code, stdout, stderr) = pidsph(&[
            "run",
            path.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--max-steps",
            "3",
            "--quiet",
        ]);
        assert_eq!(code, 0, "{}: {stderr}", path.display());
        // A sweep reports its ok runs, an optimisation its evaluations.
        let reported = stdout.contains(" ok,") || stdout.contains(" evaluations (");
        assert!(reported, "{}: {stdout}", path.display());
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(
            text.contains("description"),
            "{}: a shipped study says what it shows",
            path.display()
        );
        count += 1;
    }
    assert!(count >= 3, "only {count} shipped studies");
}

/// Unstable and failed runs are results: recorded with their reason, the study goes on.
#[test]
fn unstable_and_failed_runs_are_recorded_and_do_not_stop_the_study() {
    let dir = scratch("study-failures");
    let path = dir.join("unstable.toml");
    std::fs::write(
        &path,
        r#"name = "unstable"
description = "Without K_d the integral term destabilises the column (K_i > K_d c^2 k^2)."
case = "hydrostatic"
[base]
"case.dp" = 0.04
"case.width" = 0.4
"numerics.end_time" = 2.0
"eos.model" = "pid"
"eos.kd_factor" = 0.0
"viscosity.model" = "none"
[[axes]]
path = "eos.ki_factor"
values = [1.0, 3000.0]
"#,
    )
    .unwrap();
    let out = dir.join("out");
    let (code, stdout, stderr) = pidsph(&[
        "run",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(code, 0, "{stderr}");
    let table = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    assert!(table.contains(",unstable,"), "{table}");
    assert!(stdout.contains("unstable"), "{stdout}");

    // A run whose folder cannot be written is the environment's failure, not the run's: the
    // study stops at once (exit 1, the path named), records no verdict for it, and leaves no
    // temporary file; once the folder can be written, resuming runs every run.
    let out = dir.join("blocked");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("runs"), "a file where the run folders go").unwrap();
    // A folder of a file pidsph did not write: taken only with --force.
    let (code, _, stderr) = pidsph(&[
        "run",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{stderr}");
    let (code, _, stderr) = pidsph(&[
        "run",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--force",
    ]);
    assert_eq!(code, 1, "{stderr}");
    assert!(stderr.contains("runs"), "{stderr}");
    let table = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    assert_eq!(table.lines().count(), 1, "no verdict recorded: {table}");
    assert!(no_temporary_files(&out));
    std::fs::remove_file(out.join("runs")).unwrap();
    let (code, stdout, stderr) = pidsph(&[
        "run",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("0 failed"), "{stdout}");
    let table = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    assert_eq!(table.lines().count(), 3, "{table}");
}

/// No `.partial` or `.tmp` file of an atomic write or a lock is left anywhere in `dir`.
fn no_temporary_files(dir: &Path) -> bool {
    std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .all(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            let leftover = name.ends_with(".partial") || name.ends_with(".tmp");
            let below = e.path().is_dir() && !no_temporary_files(&e.path());
            !leftover && !below
        })
}

/// `studies/quick.toml` in smoke mode (3 steps a run, no figures) into `out`, with `extra`.
fn quick_smoke(out: &Path, extra: &[&str]) -> (i32, String, String) {
    let mut args = vec![
        "run",
        "studies/quick.toml",
        "--out",
        out.to_str().unwrap(),
        "-q",
        "--no-plots",
        "--max-steps",
        "3",
    ];
    args.extend_from_slice(extra);
    pidsph(&args)
}

/// `--retry-failed` runs again what a previous invocation recorded as `failed` (and only with
/// it); a damaged row in the middle of `runs.csv` is refused with its line number instead of
/// silently discarding every row after it.
#[test]
fn failed_runs_are_retried_on_request_and_a_damaged_table_is_refused() {
    let dir = scratch("study-retry");
    let out = dir.join("out");
    let run = |extra: &[&str]| quick_smoke(&out, extra);
    assert_eq!(run(&[]).0, 0);
    let path = out.join("runs.csv");
    let table = std::fs::read_to_string(&path).unwrap();
    // Mark the second run failed, as a crashed run would be recorded.
    let mut lines: Vec<String> = table.lines().map(str::to_string).collect();
    lines[2] = lines[2].replacen(",ok,", ",failed,", 1);
    std::fs::write(&path, lines.join("\n") + "\n").unwrap();
    let (code, stdout, _) = run(&[]);
    assert_eq!(code, 0);
    assert!(
        stdout.contains("1 failed"),
        "kept without the flag: {stdout}"
    );
    let (code, stdout, stderr) = run(&["--retry-failed"]);
    assert_eq!(code, 0, "{stderr}");
    assert!(
        stdout.contains("4 ok") && stdout.contains("0 failed"),
        "{stdout}"
    );

    // Damage in the middle: line 3 of 5.
    let table = std::fs::read_to_string(&path).unwrap();
    let mut lines: Vec<String> = table.lines().map(str::to_string).collect();
    lines[2] = "not,a,row".to_string();
    std::fs::write(&path, lines.join("\n") + "\n").unwrap();
    let (code, _, stderr) = run(&[]);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("runs.csv:3") && stderr.contains("damaged"),
        "{stderr}"
    );
    assert_eq!(
        std::fs::read_to_string(&path).unwrap().lines().count(),
        5,
        "nothing discarded"
    );
}

/// Sizes that would exhaust the machine are refused before anything is allocated (exit 2, the
/// parameter, the estimate and the limit named), in a bounded time; a study that raises its
/// `max_runs` may ask for more; scoring values must be finite.
#[test]
fn studies_too_large_or_with_non_finite_scoring_are_refused_before_anything_runs() {
    let dir = scratch("study-limits");
    let head = "name = \"bad\"\ndescription = \"d\"\ncase = \"hydrostatic\"\n";
    let axis = "[[axes]]\npath = \"eos.ki_factor\"\nvalues = [1.0]\n";
    let big_axis = |path: &str, count: &str| {
        format!("[[axes]]\npath = \"{path}\"\nlog = {{ min = 0.1, max = 10.0, count = {count} }}\n")
    };
    let swarm = "[optimise]\nsolver = \"particle-swarm\"\nmax_evaluations = 10\nseed = 1\nparticles = 1000000000000\nparameters = [{ path = \"eos.ki_factor\", min = 0.1, max = 10.0 }]\n";
    let cases: Vec<(String, Vec<&str>)> = vec![
        (format!("{head}{}", big_axis("eos.ki_factor", "100000000")), vec!["1.000e8", "max_runs", "100000"]),
        (format!("{head}{}", big_axis("eos.ki_factor", "1000000000000")), vec!["1.000e12", "max_runs"]),
        (
            format!("{head}{}{}{}", big_axis("eos.ki_factor", "10000"), big_axis("eos.kd_factor", "10000"), big_axis("eos.gamma", "10000")),
            vec!["1.000e12", "max_runs"],
        ),
        (format!("{head}[sample]\nmethod = \"random\"\ncount = 100000000\nseed = 1\nranges = [{{ path = \"eos.ki_factor\", min = 1.0, max = 2.0 }}]\n"), vec!["1.000e8", "max_runs"]),
        (format!("{head}{swarm}"), vec!["1.000e12", "swarm", "max_runs"]),
        (format!("{head}[base]\n\"case.dp\" = 1e-9\n{axis}"), vec!["2.000e17", "numerics.max_particles", "case.dp"]),
        (format!("{head}[base]\n\"case.dp\" = 1e-5\n{axis}"), vec!["numerics.max_particles"]),
        (format!("{head}{axis}[scoring]\nweights = {{ density_error_mean = 1.0 }}\nunstable = {{ rank = \"penalty\", value = nan }}\n"), vec!["penalty", "finite"]),
        (format!("{head}{axis}[scoring]\nweights = {{ density_error_mean = 1.0 }}\nunstable = {{ rank = \"penalty\", value = -inf }}\n"), vec!["penalty", "finite"]),
        (format!("{head}{axis}[scoring]\nweights = {{ density_error_mean = inf }}\n"), vec!["density_error_mean", "finite"]),
        (format!("name = \"{}\"\ndescription = \"d\"\ncase = \"hydrostatic\"\n{axis}", "n".repeat(300)), vec!["300 characters", "1 to 100"]),
    ];
    let start = std::time::Instant::now();
    common::assert_studies_refused(&dir, &cases);
    assert!(
        start.elapsed().as_secs() < 30,
        "refusing took {:?}",
        start.elapsed()
    );
    // The same under --dry-run.
    let path = dir.join("tiny-dp.toml");
    std::fs::write(&path, format!("{head}[base]\n\"case.dp\" = 1e-9\n{axis}")).unwrap();
    let (code, _, stderr) = pidsph(&["run", path.to_str().unwrap(), "--dry-run"]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("numerics.max_particles"), "{stderr}");
    // A study's own `max_runs` is the limit: 3 runs are refused under 2 and listed under 3.
    let path = dir.join("limit.toml");
    for (limit, expected) in [(2, 2), (3, 0)] {
        std::fs::write(
            &path,
            format!(
                "max_runs = {limit}\n{head}{}",
                big_axis("eos.ki_factor", "3")
            ),
        )
        .unwrap();
        let (code, _, stderr) = pidsph(&["run", path.to_str().unwrap(), "--dry-run", "-q"]);
        assert_eq!(code, expected, "max_runs = {limit}: {stderr}");
    }
}

/// `pidsph merge` takes the study's lock: while another live process holds it, the merge is
/// refused and runs.csv is untouched; once it is free the merge goes through. The lock a run
/// takes always holds its owner's pid (written before the lock appears).
#[test]
fn merge_waits_for_a_study_running_in_the_folder() {
    let dir = scratch("merge-lock");
    let out = dir.join("out");
    let (code, _, stderr) = quick_smoke(&out, &[]);
    assert_eq!(code, 0, "{stderr}");
    let table = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    std::fs::write(out.join(".lock"), format!("{}\n", std::process::id())).unwrap();
    let (code, _, stderr) = pidsph(&["merge", out.to_str().unwrap(), "--no-plots"]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("another pidsph"), "{stderr}");
    assert_eq!(
        std::fs::read_to_string(out.join("runs.csv")).unwrap(),
        table
    );
    std::fs::remove_file(out.join(".lock")).unwrap();
    let (code, _, stderr) = pidsph(&["merge", out.to_str().unwrap(), "--no-plots"]);
    assert_eq!(code, 0, "{stderr}");
    assert!(!out.join(".lock").exists(), "the merge left its lock");
    let leftovers: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

/// A tmpfs mounted for a test, unmounted when dropped.
struct Tmpfs(PathBuf);

impl Tmpfs {
    /// Mounts a tmpfs of `size` (`mount -o size=...`) at `dir`; `None` where that is not allowed
    /// (not root), which CI (as root) does not accept.
    fn mount(dir: &Path, size: &str) -> Option<Tmpfs> {
        std::fs::create_dir_all(dir).unwrap();
        let mounted = std::process::Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(dir)
            .status()
            .is_ok_and(|s| s.success());
        if !mounted {
            assert!(
                std::env::var_os("CI").is_none(),
                "CI runs as root: the disk-full test must mount its tmpfs"
            );
            eprintln!("skipped: cannot mount a tmpfs here (needs root)");
            return None;
        }
        Some(Tmpfs(dir.to_path_buf()))
    }

    fn resize(&self, size: &str) {
        let status = std::process::Command::new("mount")
            .args(["-o", &format!("remount,size={size}")])
            .arg(&self.0)
            .status()
            .unwrap();
        assert!(status.success());
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = std::process::Command::new("umount").arg(&self.0).status();
    }
}

/// A full disk: the study stops at the first failed write (exit 1, "No space left on device"
/// and the file named), the table keeps only complete rows of runs that really finished, no
/// temporary file stays, and no run is recorded as failed; after the disk is freed, resuming
/// finishes the study without running the finished runs again.
#[test]
fn a_full_disk_stops_the_study_and_a_resume_after_freeing_it_finishes() {
    let dir = scratch("disk-full");
    let Some(disk) = Tmpfs::mount(&dir.join("mnt"), "200k") else {
        return;
    };
    let out = disk.0.join("study");
    let run = || {
        pidsph(&[
            "run",
            "studies/quick.toml",
            "--out",
            out.to_str().unwrap(),
            "--threads",
            "1",
            "-q",
            "--no-plots",
        ])
    };
    let (code, _, stderr) = run();
    assert_eq!(code, 1, "{stderr}");
    assert!(stderr.contains("No space left on device"), "{stderr}");
    assert!(stderr.contains(out.to_str().unwrap()), "{stderr}");
    let table = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    let rows: Vec<&str> = table.lines().skip(1).collect();
    assert!(rows.len() < 4, "the disk never filled: {table}");
    assert!(rows.iter().all(|r| r.contains(",ok,")), "{table}");
    assert!(no_temporary_files(&out));
    let finished: Vec<(String, std::time::SystemTime)> = rows
        .iter()
        .map(|r| {
            let id = r.split(',').next().unwrap().to_string();
            let at = std::fs::metadata(out.join("runs").join(&id).join("summary.csv"))
                .and_then(|m| m.modified())
                .unwrap();
            (id, at)
        })
        .collect();

    disk.resize("4m");
    let (code, stdout, stderr) = run();
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("4 ok"), "{stdout}");
    for (id, at) in finished {
        let again = std::fs::metadata(out.join("runs").join(&id).join("summary.csv"))
            .and_then(|m| m.modified())
            .unwrap();
        assert_eq!(again, at, "run {id} was run again");
    }
}

/// A comparison shows what it compares (issue 44): a study whose zipped axis changes the EOS
/// and the diffusion together says so in its dry run, with the integrator that `auto` resolves
/// differently for each; a crossed study says nothing; a study with a reference names every
/// parameter in which its best run differs from the reference, on the terminal and in the
/// report.
#[test]
fn comparisons_name_every_parameter_they_change() {
    let dir = scratch("study-comparisons");
    let zipped = dir.join("zipped.toml");
    std::fs::write(
        &zipped,
        r#"name = "zipped"
description = "test"
case = "hydrostatic"

[base]
"case.dp" = 0.04
"case.width" = 0.4
"numerics.end_time" = 0.05

[[axes]]
path = "eos.model"
values = ["tait", "pid"]
zip = "scheme"

[[axes]]
path = "density_diffusion.model"
values = ["fourtakas", "none"]
zip = "scheme"
"#,
    )
    .unwrap();
    let (code, stdout, stderr) = pidsph(&["run", zipped.to_str().unwrap(), "--dry-run"]);
    assert_eq!(code, 0, "{stderr}");
    assert!(
        stdout.contains(
            "confounded: density_diffusion.model, eos.model, numerics.integrator change together"
        ),
        "{stdout}"
    );
    let crossed = small_study(&dir, 2, 0.05);
    let (code, stdout, stderr) = pidsph(&["run", crossed.to_str().unwrap(), "--dry-run"]);
    assert_eq!(code, 0, "{stderr}");
    assert!(!stdout.contains("confounded:"), "{stdout}");

    let referenced = dir.join("referenced.toml");
    std::fs::write(
        &referenced,
        r#"name = "referenced"
description = "test"
case = "dambreak"

[base]
"case.dp" = 0.05
"numerics.end_time" = 0.05

[[axes]]
path = "eos.model"
values = ["pid", "pid-leaky"]

[reference]
"case.dp" = 0.05
"numerics.end_time" = 0.05
"eos.model" = "tait"
"#,
    )
    .unwrap();
    let out = dir.join("referenced");
    let (code, stdout, stderr) = pidsph(&[
        "run",
        referenced.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-plots",
    ]);
    assert_eq!(code, 0, "{stderr}");
    let line = stdout
        .lines()
        .find(|l| l.starts_with("best run "))
        .unwrap_or_else(|| panic!("no comparison with the reference: {stdout}"));
    assert!(
        line.ends_with(
            "against the reference (run / reference): eos.model = \"pid\" / \"tait\"; numerics.integrator = \"kick-drift-kick\" / \"symplectic\""
        ) || line.contains("eos.model = \"pid-leaky\" / \"tait\""),
        "{line}"
    );
    assert!(!stdout.contains("confounded:"), "{stdout}");
    let (code, _, stderr) = pidsph(&["report", out.to_str().unwrap(), "--quiet"]);
    assert_eq!(code, 0, "{stderr}");
    let page = std::fs::read_to_string(out.join("report.html")).unwrap();
    let list = page
        .split("<ul id=comparisons>")
        .nth(1)
        .and_then(|rest| rest.split("</ul>").next())
        .unwrap_or_else(|| panic!("no comparisons in the report"));
    assert!(list.contains("against the reference"), "{list}");
    assert!(
        list.contains("numerics.integrator = &quot;kick-drift-kick&quot; / &quot;symplectic&quot;"),
        "{list}"
    );
}
