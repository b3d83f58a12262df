//! The command line: bad input exits with code 2 and a message naming the parameter, leaves no
//! output behind; a good run writes the contract's files.

mod common;

use common::{fresh as scratch, pidsph};

#[test]
fn bad_input_exits_with_code_2_and_names_the_parameter() {
    // (arguments after `simulate`, words the message must contain)
    let cases: &[(&[&str], &[&str])] = &[
        (&["nocase"], &["nocase", "hydrostatic"]),
        (
            &["hydrostatic", "--eos", "foo"],
            &["eos.model", "tait", "pid"],
        ),
        (
            &["hydrostatic", "--set", "eos.modle=pid"],
            &["eos.modle", "model"],
        ),
        (
            &["hydrostatic", "--set", "nosection.x=1"],
            &["nosection", "eos"],
        ),
        (&["hydrostatic", "--set", "case.dp=0"], &["case.dp", "> 0"]),
        (
            &["hydrostatic", "--set", "case.dp=1e-9"],
            &["numerics.max_particles", "2.000e17"],
        ),
        (
            &["hydrostatic", "--set", "case.width=1e9"],
            &["numerics.max_particles", "case.width = 1000000000"],
        ),
        (
            &["dambreak", "--set", "case.tank_height=1e5"],
            &["numerics.max_particles", "case.tank_height = 100000"],
        ),
        (
            &["hydrostatic", "--set", "case.dp=1e300"],
            &["case.dp", "1e300"],
        ),
        (
            &["hydrostatic", "--set", "numerics.coefh=100"],
            &["numerics.coefh", "(0, 4]"],
        ),
        (
            &["hydrostatic", "--set", "numerics.min_dt_fraction=0"],
            &["numerics.min_dt_fraction", "(0, 1)"],
        ),
        (
            &["hydrostatic", "--set", "numerics.max_wall_s=-1"],
            &["numerics.max_wall_s", ">= 0"],
        ),
        (
            &["hydrostatic", "--threads", "100000"],
            &["--threads", "1024"],
        ),
        (
            &[
                "dambreak",
                "--set",
                "case.probes=[{ name = \"p1\", x = 3.9 }]",
            ],
            &["case.probes[0]", "missing field `y`"],
        ),
        (&["hydrostatic", "--set", "case.dp=-0.01"], &["case.dp"]),
        (
            &["hydrostatic", "--set", "case.dp=abc"],
            &["case.dp", "number"],
        ),
        (
            &["hydrostatic", "--set", "numerics.cfl=0"],
            &["numerics.cfl", "(0, 1]"],
        ),
        (
            &["hydrostatic", "--set", "numerics.cfl=1.5"],
            &["numerics.cfl", "(0, 1]"],
        ),
        (
            &["hydrostatic", "--set", "numerics.integrator=rk4"],
            &["numerics.integrator", "symplectic"],
        ),
        (
            &["hydrostatic", "--set", "viscosity.model=sps"],
            &["viscosity.model", "laminar"],
        ),
        (
            &["hydrostatic", "--set", "case.wall_layers=1.5"],
            &["case.wall_layers", "integer"],
        ),
        (
            &["hydrostatic", "--set", "case.wall_layers=0"],
            &["case.wall_layers", "1 to"],
        ),
        (
            &["hydrostatic", "--set", "case.wall_layers=9"],
            &["case.wall_layers", "1 to"],
        ),
        (
            &["hydrostatic", "--set", "case.bottom=floor"],
            &["case.bottom", "mirror"],
        ),
        (
            &["dambreak", "--set", "case.bottom=mirror"],
            &["case.bottom"],
        ),
        (
            &["dambreak", "--set", "case.column_width=5"],
            &["case.column_width", "tank_length"],
        ),
        (
            &[
                "dambreak",
                "--set",
                "case.probes=[{ name = \"p 1\", x = 1.0, y = 0.2 }]",
            ],
            &["case.probes", "p 1"],
        ),
        (
            &[
                "dambreak",
                "--set",
                "case.probes=[{ name = \"p1\", x = 9.0, y = 0.2 }]",
            ],
            &["case.probes", "outside"],
        ),
        (
            &[
                "dambreak",
                "--set",
                "case.probes=[{ name = \"p1\", z = 1.0 }]",
            ],
            &["case.probes", "z"],
        ),
        (
            &["dambreak", "--set", "case.field_times=[-1.0]"],
            &["case.field_times"],
        ),
        (
            &["hydrostatic", "--set", "case.width=0.05"],
            &["case.width"],
        ),
        (
            &["hydrostatic", "--set", "eos.ki_factor=-1"],
            &["eos.ki_factor", ">= 0"],
        ),
        (
            &["hydrostatic", "--set", "numerics.end_time=0"],
            &["numerics.end_time"],
        ),
        (&["hydrostatic", "--set", "eos=1"], &["eos", "section"]),
        (
            &["hydrostatic", "--set", "noequals"],
            &["noequals", "path=value"],
        ),
        (&["hydrostatic", "--threads", "0"], &["--threads"]),
        // Three dimensions: the dimension itself, a 3D-only key on a 2D case, a 3D dam break
        // without its width, a 3D size over the particle limit, a probe outside a 3D tank.
        (
            &["hydrostatic", "--set", "case.dimensions=4"],
            &["case.dimensions", "2 (the paper's) or 3"],
        ),
        (
            &["hydrostatic", "--set", "case.depth=0.3"],
            &["case.depth", "3D key", "case.dimensions = 3"],
        ),
        (
            &["dambreak", "--set", "case.tank_width=0.3"],
            &["case.tank_width", "3D key"],
        ),
        (
            &["dambreak", "--set", "case.dimensions=3"],
            &["case.tank_width", "at least 2 dp"],
        ),
        (
            &[
                "dambreak",
                "--set",
                "case.dimensions=3",
                "--set",
                "case.tank_width=2",
            ],
            &[
                "numerics.max_particles",
                "case.tank_width = 2",
                "dimensions = 3",
            ],
        ),
        (
            &[
                "hydrostatic",
                "--set",
                "case.dimensions=3",
                "--set",
                "case.width=0.3",
                "--set",
                "case.depth=0.05",
            ],
            &["case.depth", "three neighbour cutoffs"],
        ),
        (
            &[
                "lobovsky",
                "--set",
                "case.dimensions=3",
                "--set",
                "case.tank_width=0.1",
                "--set",
                "case.tank_length=1.5",
            ],
            &["case.probes", "outside the tank"],
        ),
        // Boxes, probes and gauges of SPHERIC test 2's tank (issue 34): a box outside the
        // tank or over the water column, a 3D box without its extent across, a probe inside
        // the box, a probe or gauge outside the tank, a gauge over the box, a 3D key on a 2D
        // probe.
        (
            &[
                "spheric2",
                "--set",
                "case.boxes=[{ x = [3.0, 3.4], y = [0.0, 0.2], across = [0.3, 0.7] }]",
            ],
            &["case.boxes", "box 1", "outside the tank [0, 3.22]"],
        ),
        (
            &[
                "spheric2",
                "--set",
                "case.boxes=[{ x = [1.0, 1.2], y = [0.0, 0.2], across = [0.3, 0.7] }]",
            ],
            &["case.boxes", "overlaps the water column"],
        ),
        (
            &[
                "spheric2",
                "--set",
                "case.boxes=[{ x = [2.4, 2.6], y = [0.0, 0.2] }]",
            ],
            &["case.boxes", "needs `across"],
        ),
        (
            &[
                "spheric2",
                "--set",
                "case.probes=[{ name = \"p1\", x = 2.45, y = 0.05, across = 0.5 }]",
            ],
            &["case.probes", "probe `p1`", "inside box 1"],
        ),
        (
            &[
                "spheric2",
                "--set",
                "case.probes=[{ name = \"p1\", x = 2.3955, y = 0.05, across = 1.5 }]",
            ],
            &["case.probes", "across = 1.5", "outside the tank's width"],
        ),
        (
            &[
                "spheric2",
                "--set",
                "case.gauges=[{ name = \"h2\", x = 2.5, across = 0.5 }]",
            ],
            &["case.gauges", "gauge `h2`", "over box 1"],
        ),
        (
            &[
                "spheric2",
                "--set",
                "case.gauges=[{ name = \"h2\", x = 4.0 }]",
            ],
            &["case.gauges", "outside the tank"],
        ),
        (
            &[
                "dambreak",
                "--set",
                "case.probes=[{ name = \"p1\", x = 3.9, y = 0.2, across = 0.5 }]",
            ],
            &["case.probes", "3D key", "case.dimensions = 2"],
        ),
    ];
    for (i, (args, words)) in cases.iter().enumerate() {
        assert_simulate_refuses(&format!("bad-input-{i}"), args, words);
    }
    // The benchmark checks its options before running anything.
    for (args, words) in [
        (
            &["bench", "--case", "nocase"][..],
            &["--case", "nocase", "dambreak", "hydrostatic"][..],
        ),
        (&["bench", "--repeat", "0"][..], &["--repeat"][..]),
        (&["bench", "--steps", "0"][..], &["--steps"][..]),
        (
            &["bench", "--whole-run", "--case", "hydrostatic"][..],
            &["--whole-run", "--case"][..],
        ),
        (
            &["stability", "hydrostatic", "--points", "100000"][..],
            &["--points", "2000"][..],
        ),
        (
            &[
                "run",
                "studies/quick.toml",
                "--threads",
                "100000",
                "--dry-run",
            ][..],
            &["--threads", "1024"][..],
        ),
        (
            &["slurm", "studies/quick.toml", "--shards", "50"][..],
            &["--shards 50", "4 runs"][..],
        ),
    ] {
        let (code, _, stderr) = pidsph(args);
        assert_eq!(code, 2, "{args:?}: exit code {code}, stderr: {stderr}");
        for w in words {
            assert!(
                stderr.contains(w),
                "{args:?}: message lacks `{w}`: {stderr}"
            );
        }
    }
    // A long error line is cut with an ellipsis.
    let long = format!("eos.model={}", "x".repeat(2000));
    let (code, _, stderr) = pidsph(&["simulate", "hydrostatic", "--set", &long]);
    assert_eq!(code, 2);
    assert!(stderr.lines().all(|l| l.chars().count() <= 420), "{stderr}");
    assert!(stderr.contains("..."), "{stderr}");
    // Usage errors (clap) are bad input too.
    assert_eq!(pidsph(&["simulate"]).0, 2);
    assert_eq!(pidsph(&["frobnicate"]).0, 2);
}

#[test]
fn simulate_writes_summary_timeseries_and_profile() {
    let out = scratch("simulate-short");
    let (code, stdout, stderr) = pidsph(&[
        "simulate",
        "hydrostatic",
        "--eos",
        "tait",
        "--set",
        "numerics.end_time=0.2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("mean_density_offset"), "{stdout}");
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    let mut lines = summary.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for column in [
        "run_id",
        "status",
        "status_reason",
        "status_time",
        "density_error_mean",
        "density_error_max",
        "mean_density_offset",
        "div_rms",
        "density_oscillation",
        "pressure_error",
        "front_error",
        "particles",
        "steps",
        "mean_dt",
        "sim_time",
        "wall_s",
    ] {
        assert!(header.contains(&column), "summary.csv lacks {column}");
    }
    let row: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(row.len(), header.len());
    assert_eq!(
        row[header.iter().position(|c| *c == "status").unwrap()],
        "ok"
    );
    let series = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    assert!(series
        .starts_with("t,mean_density,density_error_mean,density_error_max,div_rms,kinetic_energy"));
    // One row at t = 0 and one per 0.01 s.
    assert!(series.lines().count() >= 21, "{}", series.lines().count());
    let profile = std::fs::read_to_string(out.join("profile.csv")).unwrap();
    assert!(profile.starts_with("y,particles,density,pressure,pressure_analytic"));
    assert_eq!(profile.lines().count(), 1 + 50);
    assert!(out.join("config.toml").exists());
}

#[test]
fn list_shows_every_parameter_with_default_and_unit() {
    let (code, stdout, _) = pidsph(&["list"]);
    assert_eq!(code, 0);
    for needle in [
        "hydrostatic",
        "tait, pid",
        "none, artificial, laminar",
        "eos.ki_factor",
        "case.dp",
        "numerics.cfl",
        "[m^2/s]",
    ] {
        assert!(stdout.contains(needle), "list lacks {needle}");
    }
    assert_eq!(pidsph(&["list", "nocase"]).0, 2);
}

/// `pidsph list | head`: a reader that closes the pipe early is not an error (no panic, exit 0).
#[test]
fn list_into_a_closed_pipe_ends_quietly() {
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_pidsph"))
        .arg("list")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("the binary starts");
    drop(child.stdout.take());
    let out = child.wait_with_output().expect("it ends");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}

/// A job script never carries what a shell or sbatch would read as another line: an `--out` with
/// a newline is refused (exit 2) and no script is written.
#[test]
fn slurm_scripts_refuse_paths_that_would_inject_a_command() {
    let root = scratch("slurm-inject");
    std::fs::create_dir_all(&root).unwrap();
    let out = root.join("a\ntouch injected\n");
    let (code, _, stderr) = pidsph(&[
        "slurm",
        "studies/quick.toml",
        "--shards",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("control character"), "{stderr}");
    assert!(!out.exists());
    assert_eq!(std::fs::read_dir(&root).unwrap().count(), 0);
}

/// pidsph never overwrites files it did not write: `--out` at a folder of other files is refused
/// (exit 2, the files untouched) unless `--force`, `pidsph run s.toml --out .` beside its own study
/// file is refused, and a file given as `--out` is bad input, reported once.
#[test]
fn output_folders_of_other_files_are_refused_unless_forced() {
    let dir = scratch("foreign-out");
    std::fs::create_dir_all(&dir).unwrap();
    let mine = dir.join("timeseries.csv");
    std::fs::write(&mine, "my own data\n").unwrap();
    let args = |force: bool| {
        let mut a = vec![
            "simulate",
            "hydrostatic",
            "--set",
            "numerics.end_time=0.01",
            "-q",
            "--out",
            dir.to_str().unwrap(),
        ];
        if force {
            a.push("--force");
        }
        a
    };
    let (code, _, stderr) = pidsph(&args(false));
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("--force") && stderr.contains(".pidsph"),
        "{stderr}"
    );
    assert_eq!(std::fs::read_to_string(&mine).unwrap(), "my own data\n");
    let (code, _, stderr) = pidsph(&args(true));
    assert_eq!(code, 0, "{stderr}");
    assert!(dir.join("summary.csv").exists());
    // Now ours: a second run needs no --force.
    assert_eq!(pidsph(&args(false)).0, 0);

    let study_dir = scratch("foreign-study");
    std::fs::create_dir_all(&study_dir).unwrap();
    let study = study_dir.join("s.toml");
    let text = std::fs::read_to_string("studies/quick.toml").unwrap();
    std::fs::write(&study, &text).unwrap();
    // The study's own folder as --out, as `--out .` run beside it.
    let out = &study_dir;
    let (code, _, stderr) = pidsph(&[
        "run",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--max-steps",
        "2",
    ]);
    assert_eq!(code, 2, "{stderr}");
    assert_eq!(
        std::fs::read_to_string(&study).unwrap(),
        text,
        "the study file was rewritten"
    );

    let file = study_dir.join("s.toml");
    let (code, _, stderr) = pidsph(&["simulate", "hydrostatic", "--out", file.to_str().unwrap()]);
    assert_eq!(code, 2, "{stderr}");
    assert_eq!(stderr.matches("is a file").count(), 1, "{stderr}");
}

/// Issue 48: every entry of a list-valued parameter (`case.probes`, `case.boxes`,
/// `case.gauges`) is checked as a whole instrument: a probe whose face points out of the fluid,
/// or a gauge on a wall's face, would read nothing for the whole run; a wrong field inside an
/// entry is named by the entry's index, its name and the field; names are bounded, since they
/// name files and columns.
#[test]
fn list_entries_are_named_and_instruments_that_cannot_read_are_refused() {
    let long = format!(
        "case.probes=[{{ name = \"{}\", x = 1.0, y = 0.1 }}]",
        "a".repeat(10_000)
    );
    let cases: &[(&[&str], &[&str])] = &[
        // SPHERIC's P1 on the box's front face, its face turned into the box.
        (
            &[
                "spheric2",
                "--set",
                "case.probes=[{ name = \"p1\", x = 2.3955, y = 0.021, across = 0.5, face = \"+x\" }]",
            ],
            &["case.probes", "probe `p1` on face `+x`", "inside box 1", "-x, +x"],
        ),
        // Lobovsky's sensor on the downstream wall, sampled beyond it; a floor probe below it.
        (
            &[
                "lobovsky",
                "--set",
                "case.probes=[{ name = \"s1\", x = 1.61, y = 0.003, face = \"+x\" }]",
            ],
            &["probe `s1` on face `+x`", "outside the tank, in a wall"],
        ),
        (
            &[
                "lobovsky",
                "--set",
                "case.probes=[{ name = \"floor\", x = 1.0, y = 0.0, face = \"-y\" }]",
            ],
            &["probe `floor` on face `-y`", "outside the tank"],
        ),
        (
            &[
                "spheric2",
                "--set",
                "case.gauges=[{ name = \"h2\", x = 0.0 }]",
            ],
            &["case.gauges", "gauge `h2`", "on a wall's face", "0 < x < 3.22"],
        ),
        (
            &[
                "spheric2",
                "--set",
                "case.gauges=[{ name = \"h2\", x = 1.0, across = 1.0 }]",
            ],
            &["gauge `h2`", "side wall's face", "0 < across < 1"],
        ),
        // A wrong field inside an entry: index, name and field.
        (
            &[
                "dambreak",
                "--set",
                "case.probes=[{ name = \"p1\", x = 2.0, y = 0.1, face = \"up\" }]",
            ],
            &[
                "parameter `case.probes[0].face` (probe `p1`)",
                "unknown variant `up`",
            ],
        ),
        (
            &[
                "spheric2",
                "--set",
                "case.boxes=[{ x = \"2.4\", y = [0.0, 0.2], across = [0.3, 0.7] }]",
            ],
            &["parameter `case.boxes[0].x` (box 1)"],
        ),
        (
            &[
                "spheric2",
                "--set",
                "case.gauges=[{ name = \"h2\", x = 1.0 }, { name = \"h3\", x = \"far\" }]",
            ],
            &["parameter `case.gauges[1].x` (gauge `h3`)"],
        ),
        (
            &[
                "dambreak",
                "--set",
                "case.probes=[{ name = \"a\", x = 1.0, y = 0.1 }, { name = \"b\", x = 1.0 }]",
            ],
            &["parameter `case.probes[1]` (probe `b`)", "missing field `y`"],
        ),
        (
            &["dambreak", "--set", "case.probes=[1]"],
            &["parameter `case.probes[0]`", "expected a table"],
        ),
        (
            &["dambreak", "--set", "case.field_times=[0.1, \"x\"]"],
            &["parameter `case.field_times[1]`", "expected f64"],
        ),
        (
            &["dambreak", "--set", &long],
            &["case.probes", "(10000 characters)", "1 to 100 letters"],
        ),
    ];
    for (i, (args, words)) in cases.iter().enumerate() {
        assert_simulate_refuses(&format!("bad-entry-{i}"), args, words);
    }
}

/// Issue 45: a run's resolved `config.toml` is a complete input. `pidsph simulate` given the
/// file (or its run folder) reruns the run: the same run id and the same time series; `--set`
/// on top makes a new run; a file without a case or with an unknown key is refused by name.
/// `simulate --help` names every case and every equation of state.
#[test]
fn a_runs_config_toml_reproduces_the_run() {
    let first = scratch("config-input-first");
    let (code, _, stderr) = pidsph(&[
        "simulate",
        "dambreak",
        "--eos",
        "pid-levelled",
        "--set",
        "case.dp=0.04",
        "--set",
        "numerics.end_time=0.03",
        "--set",
        "density_diffusion.model=fourtakas",
        "--set",
        "case.probes=[{ name = \"p1\", x = 3.2, y = 0.1, face = \"-x\" }]",
        "-q",
        "--out",
        first.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    let run_id = |dir: &std::path::Path| {
        let s = pidsph::output::Csv::read(&dir.join("summary.csv")).unwrap();
        s.rows[0][s.index("run_id").unwrap()].clone()
    };
    let series = |dir: &std::path::Path| std::fs::read(dir.join("timeseries.csv")).unwrap();
    let config = first.join("config.toml");
    for (name, input) in [
        ("config-input-file", config.to_str().unwrap()),
        ("config-input-folder", first.to_str().unwrap()),
    ] {
        let again = scratch(name);
        let (code, _, stderr) =
            pidsph(&["simulate", input, "-q", "--out", again.to_str().unwrap()]);
        assert_eq!(code, 0, "{stderr}");
        assert_eq!(run_id(&again), run_id(&first), "{name}");
        assert_eq!(series(&again), series(&first), "{name}");
        assert_eq!(
            std::fs::read_to_string(again.join("config.toml")).unwrap(),
            std::fs::read_to_string(&config).unwrap()
        );
    }
    let changed = scratch("config-input-changed");
    let (code, _, stderr) = pidsph(&[
        "simulate",
        config.to_str().unwrap(),
        "--set",
        "numerics.end_time=0.02",
        "-q",
        "--out",
        changed.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert_ne!(run_id(&changed), run_id(&first));
    // Refusals: no case, an unknown key, not TOML.
    let bad = scratch("config-input-bad");
    std::fs::create_dir_all(&bad).unwrap();
    let text = std::fs::read_to_string(&config).unwrap();
    for (file, contents, words) in [
        (
            "no-case.toml",
            text.replace("name = \"dambreak\"", ""),
            &["no-case.toml", "case.name"][..],
        ),
        (
            "unknown.toml",
            text.replace("[numerics]", "[numerics]\nfrobnicate = 1"),
            &["numerics.frobnicate"][..],
        ),
        (
            "broken.toml",
            "[case\n".to_string(),
            &["broken.toml", "not TOML"][..],
        ),
    ] {
        let path = bad.join(file);
        std::fs::write(&path, contents).unwrap();
        let (code, _, stderr) = pidsph(&["simulate", path.to_str().unwrap()]);
        assert_eq!(code, 2, "{file}: {stderr}");
        for w in words {
            assert!(stderr.contains(w), "{file}: lacks {w}: {stderr}");
        }
    }
    let (code, help, _) = pidsph(&["simulate", "--help"]);
    assert_eq!(code, 0);
    for name in pidsph::config::CASE_NAMES
        .iter()
        .chain(pidsph::config::EOS_NAMES)
    {
        assert!(help.contains(name), "simulate --help lacks {name}");
    }
}

/// `pidsph simulate ARGS` exits 2 with a message of lines no longer than the error printer's
/// limit that holds every one of `words`, without a panic, and leaves no output folder.
fn assert_simulate_refuses(tag: &str, args: &[&str], words: &[&str]) {
    let out = scratch(tag);
    let mut full = vec!["simulate"];
    full.extend_from_slice(args);
    full.extend(["--out", out.to_str().unwrap()]);
    let (code, _, stderr) = pidsph(&full);
    assert_eq!(code, 2, "{args:?}: exit code {code}, stderr: {stderr}");
    for w in words {
        assert!(
            stderr.contains(w),
            "{args:?}: message lacks `{w}`: {stderr}"
        );
    }
    assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    assert!(stderr.lines().all(|l| l.chars().count() <= 420), "{stderr}");
    assert!(!out.exists(), "{args:?}: bad input left an output folder");
}
