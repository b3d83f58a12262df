//! The malformed-input suite: every parameter path of both cases given a value of the wrong type,
//! on the command line and in a study file, and invalid values of every subcommand's options.
//! Each must exit with code 2, a one-line message naming what is wrong (the parameter, and for
//! files `file:line:column`), no panic and no output written, in bounded time and memory (each
//! runs under a 1 GiB address-space limit, `ulimit -v`, so an input that made pidsph allocate
//! gigabytes would abort instead of exiting 2). The closing count is printed
//! (`cargo test --release --test malformed -- --nocapture`).

mod common;

use std::time::{Duration, Instant};

use common::{fresh, outcome};

/// `pidsph args` under a 1 GiB address-space limit: (exit code, stdout, stderr).
fn pidsph(args: &[&str]) -> (i32, String, String) {
    let mut command = std::process::Command::new("sh");
    command
        .arg("-c")
        .arg("ulimit -v 1048576 && exec \"$0\" \"$@\"")
        .arg(env!("CARGO_BIN_EXE_pidsph"))
        .args(args);
    outcome(command)
}
use pidsph::config::params;

/// One refused input: the arguments, the words its message must contain.
struct Case {
    args: Vec<String>,
    words: Vec<String>,
}

fn assert_refused(cases: &[Case]) -> usize {
    for case in cases {
        let args: Vec<&str> = case.args.iter().map(String::as_str).collect();
        let start = Instant::now();
        let (code, stdout, stderr) = pidsph(&args);
        let took = start.elapsed();
        assert_eq!(code, 2, "{args:?}: exit {code}\n{stdout}{stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        assert_eq!(
            stderr.trim_end().lines().count(),
            1,
            "{args:?}: not one line: {stderr}"
        );
        for w in &case.words {
            assert!(
                stderr.contains(w.as_str()),
                "{args:?}: lacks `{w}`: {stderr}"
            );
        }
        assert!(took < Duration::from_secs(10), "{args:?}: took {took:?}");
    }
    cases.len()
}

/// Paths that take a value of another kind than a table ([`params`] lists the leaves).
fn leaf_paths(case: &str) -> Vec<&'static str> {
    params(case)
        .into_iter()
        .map(|d| d.path)
        .filter(|p| *p != "case.name")
        .collect()
}

#[test]
fn every_malformed_input_exits_2_with_one_line_naming_it() {
    let dir = fresh("malformed");
    std::fs::create_dir_all(&dir).unwrap();
    let mut cases = Vec::new();
    // Every parameter of both cases, a table where a number, string, list or flag belongs.
    for case in ["hydrostatic", "dambreak"] {
        for path in leaf_paths(case) {
            let out = dir.join("never");
            cases.push(Case {
                args: vec![
                    "simulate".into(),
                    case.into(),
                    "--set".into(),
                    format!("{path}={{ bogus = 1 }}"),
                    "--out".into(),
                    out.display().to_string(),
                ],
                words: vec![path.to_string()],
            });
        }
    }
    // The same in a study file's [base]: the message gives the file, line and column.
    for path in leaf_paths("hydrostatic") {
        let file = dir.join(format!("base-{}.toml", path.replace('.', "-")));
        std::fs::write(
            &file,
            format!(
                "name = \"bad\"\ndescription = \"d\"\ncase = \"hydrostatic\"\n[base]\n\"{path}\" = {{ bogus = 1 }}\n[[axes]]\npath = \"eos.ki_factor\"\nvalues = [1.0]\n"
            ),
        )
        .unwrap();
        let name = file.file_name().unwrap().to_string_lossy().into_owned();
        cases.push(Case {
            args: vec![
                "run".into(),
                file.display().to_string(),
                "--out".into(),
                dir.join("never").display().to_string(),
            ],
            words: vec![path.to_string(), format!("{name}:5:")],
        });
    }
    // Subcommands' own options.
    let study = "studies/quick.toml".to_string();
    let options: Vec<(Vec<&str>, Vec<&str>)> = vec![
        (
            vec!["simulate", "hydrostatic", "--threads", "0"],
            vec!["--threads"],
        ),
        (vec!["simulate", "nocase"], vec!["nocase"]),
        (vec!["run", &study, "--threads", "0"], vec!["--threads"]),
        (vec!["run", &study, "--shard", "0/2"], vec!["--shard"]),
        (vec!["run", &study, "--shard", "3/2"], vec!["--shard"]),
        (vec!["run", &study, "--shard", "x"], vec!["--shard"]),
        (
            vec!["run", "no/such/study.toml"],
            vec!["no/such/study.toml"],
        ),
        (
            vec!["stability", "hydrostatic", "--points", "0"],
            vec!["--points"],
        ),
        (vec!["stability", "nocase"], vec!["nocase"]),
        (vec!["slurm", &study, "--shards", "0"], vec!["--shards"]),
        (
            vec!["slurm", &study, "--cpus-per-task", "0"],
            vec!["--cpus-per-task"],
        ),
        (vec!["slurm", &study, "--time", "soon"], vec!["--time"]),
        (
            vec!["slurm", &study, "--partition", "a b"],
            vec!["--partition"],
        ),
        (
            vec!["bench", "--warmup", "0", "--steps", "0"],
            vec!["--steps"],
        ),
        (vec!["merge", "no/such/folder"], vec!["no/such/folder"]),
        (vec!["plot", "no/such/folder"], vec!["no/such/folder"]),
        (vec!["list", "nocase"], vec!["nocase"]),
    ];
    for (args, words) in options {
        cases.push(Case {
            args: args.iter().map(|s| s.to_string()).collect(),
            words: words.iter().map(|s| s.to_string()).collect(),
        });
    }
    let start = Instant::now();
    let n = assert_refused(&cases);
    assert!(
        !dir.join("never").exists(),
        "a refused input wrote its output"
    );
    eprintln!(
        "malformed-input suite: {n} inputs refused with exit 2 and one line naming them, in {:.1} s",
        start.elapsed().as_secs_f64()
    );
    assert!(n >= 150, "only {n} cases");
}
