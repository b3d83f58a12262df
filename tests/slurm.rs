//! Studies on SLURM (issue 9), against a real one-node cluster on localhost started here by
//! `scripts/slurm-local-cluster` (Debian's slurm-wlm and munge, run as root): a study submitted as
//! an array of 4 tasks and merged gives the scores of the same study run locally; a task killed
//! part-way leaves a gap that resubmitting fills without rerunning the completed runs.
//!
//! Under CI (`PIDSPH_REQUIRE_SLURM=1`, set by `.ci/run`) the test fails when SLURM cannot
//! start; elsewhere it is skipped with a message.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant, SystemTime};

use common::{fresh, outcome};
use pidsph::output::Csv;

struct Cluster {
    dir: PathBuf,
    conf: PathBuf,
}

fn script() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/slurm-local-cluster")
}

impl Cluster {
    /// Starts the cluster, or explains why not: `None` (skip) unless SLURM is required.
    fn start() -> Option<Cluster> {
        let required = std::env::var("PIDSPH_REQUIRE_SLURM").is_ok_and(|v| v == "1");
        // Daemons left by an earlier, interrupted run of this test hold the ports: stop them.
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("slurm-cluster");
        let _ = Command::new(script()).arg("stop").arg(&dir).status();
        let dir = fresh("slurm-cluster");
        let output = Command::new(script()).arg("start").arg(&dir).output();
        let failure = match output {
            Ok(o) if o.status.success() => None,
            Ok(o) => Some(format!(
                "{}{}",
                String::from_utf8_lossy(&o.stdout),
                String::from_utf8_lossy(&o.stderr)
            )),
            Err(e) => Some(e.to_string()),
        };
        match failure {
            None => Some(Cluster {
                conf: dir.join("slurm.conf"),
                dir,
            }),
            Some(why) => {
                let logs: String = ["slurmctld.log", "slurmd.log", "munged.log"]
                    .iter()
                    .map(|f| {
                        format!(
                            "--- {f}\n{}\n",
                            std::fs::read_to_string(dir.join(f)).unwrap_or_default()
                        )
                    })
                    .collect();
                assert!(
                    !required,
                    "SLURM is required here (PIDSPH_REQUIRE_SLURM=1) but did not start: {why}\n{logs}"
                );
                eprintln!(
                    "skipping the SLURM test: no local cluster could start ({}); set PIDSPH_REQUIRE_SLURM=1 to make this a failure",
                    why.trim()
                );
                None
            }
        }
    }

    fn command(&self, program: &str) -> Command {
        let mut c = Command::new(program);
        c.env("SLURM_CONF", &self.conf);
        c
    }

    /// `pidsph` with the cluster's configuration; (exit code, stdout, stderr).
    fn pidsph(&self, args: &[&str]) -> (i32, String, String) {
        let mut command = self.command(env!("CARGO_BIN_EXE_pidsph"));
        command.args(args);
        outcome(command)
    }

    /// Waits until no job is queued or running.
    fn wait_idle(&self, limit: Duration) {
        let start = Instant::now();
        loop {
            let out = self
                .command("squeue")
                .args(["-h", "-o", "%i"])
                .output()
                .expect("squeue runs");
            if out.status.success() && out.stdout.iter().all(u8::is_ascii_whitespace) {
                return;
            }
            assert!(
                start.elapsed() < limit,
                "jobs still queued after {limit:?}: {}; logs in {}",
                String::from_utf8_lossy(&out.stdout),
                self.dir.display()
            );
            std::thread::sleep(Duration::from_millis(200));
        }
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = Command::new(script()).arg("stop").arg(&self.dir).status();
    }
}

/// The array job id `pidsph slurm --submit` printed.
fn array_job(stdout: &str) -> String {
    stdout
        .split("array job ")
        .nth(1)
        .and_then(|rest| rest.split_whitespace().next())
        .unwrap_or_else(|| panic!("no array job id in: {stdout}"))
        .to_string()
}

/// Rows by run id, without the wall-clock column.
fn scores(table: &Path) -> Vec<(String, Vec<String>)> {
    let t = Csv::read(table).unwrap_or_else(|e| panic!("{}: {e}", table.display()));
    let wall = t.index("wall_s");
    t.rows
        .iter()
        .map(|r| {
            let cells = r
                .iter()
                .enumerate()
                .filter(|(k, _)| Some(*k) != wall)
                .map(|(_, c)| c.clone())
                .collect();
            (r[0].clone(), cells)
        })
        .collect()
}

fn data_rows(table: &Path) -> usize {
    std::fs::read_to_string(table)
        .map(|t| t.lines().count().saturating_sub(1))
        .unwrap_or(0)
}

fn finished_at(out: &Path, id: &str) -> SystemTime {
    std::fs::metadata(out.join("runs").join(id).join("summary.csv"))
        .and_then(|m| m.modified())
        .expect("a finished run's summary.csv")
}

#[test]
fn study_on_a_slurm_array_equals_the_local_run_and_resubmission_fills_gaps() {
    let Some(cluster) = Cluster::start() else {
        return;
    };
    let dir = fresh("slurm-study");
    std::fs::create_dir_all(&dir).unwrap();
    let study = dir.join("array.toml");
    std::fs::write(
        &study,
        r#"name = "array"
description = "Eight short columns for the SLURM test"
case = "hydrostatic"
[base]
"numerics.end_time" = 1.5
[[axes]]
path = "eos.ki_factor"
values = [0.25, 0.5, 1.0, 2.0]
[[axes]]
path = "eos.kd_factor"
values = [0.5, 2.0]
"#,
    )
    .unwrap();
    let study = study.to_str().unwrap();

    let local = dir.join("local");
    let (code, _, err) = cluster.pidsph(&[
        "run",
        study,
        "--out",
        local.to_str().unwrap(),
        "-q",
        "--no-plots",
    ]);
    assert_eq!(code, 0, "{err}");
    let expected = scores(&local.join("runs.csv"));
    assert_eq!(expected.len(), 8);

    // The whole study as an array of 4 tasks, merged by the dependent job.
    let out = dir.join("array");
    let o = out.to_str().unwrap();
    let (code, stdout, err) =
        cluster.pidsph(&["slurm", study, "--out", o, "--shards", "4", "--submit"]);
    assert_eq!(code, 0, "{stdout}{err}");
    cluster.wait_idle(Duration::from_secs(300));
    assert_eq!(
        std::fs::read_dir(out.join("shards")).unwrap().count(),
        4,
        "one table per task"
    );
    assert_eq!(
        scores(&out.join("runs.csv")),
        expected,
        "array against local"
    );
    assert!(
        out.join("figures").is_dir(),
        "the merge step draws the figures"
    );

    // Kill task 0 part-way (after its first run), let the merge report the gap, resubmit.
    let out = dir.join("killed");
    let o = out.to_str().unwrap();
    let (code, stdout, err) =
        cluster.pidsph(&["slurm", study, "--out", o, "--shards", "4", "--submit"]);
    assert_eq!(code, 0, "{stdout}{err}");
    let job = array_job(&stdout);
    let first_table = out.join("shards/runs-1-of-4.csv");
    let start = Instant::now();
    while data_rows(&first_table) < 1 {
        assert!(
            start.elapsed() < Duration::from_secs(300),
            "task 0 never finished a run"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let status = cluster
        .command("scancel")
        .args(["--signal=KILL", &format!("{job}_0")])
        .status()
        .expect("scancel runs");
    assert!(status.success());
    cluster.wait_idle(Duration::from_secs(300));
    let (code, stdout, err) = cluster.pidsph(&["merge", o, "--no-plots"]);
    assert_ne!(
        code, 0,
        "the merge must report the killed task's gap: {stdout}"
    );
    assert!(err.contains("missing"), "{err}");
    let done = scores(&out.join("runs.csv"));
    assert!(
        (4..8).contains(&done.len()),
        "{} runs merged before resubmitting",
        done.len()
    );
    let before: Vec<(String, SystemTime)> = done
        .iter()
        .map(|(id, _)| (id.clone(), finished_at(&out, id)))
        .collect();
    let (code, stdout, err) =
        cluster.pidsph(&["slurm", study, "--out", o, "--shards", "4", "--submit"]);
    assert_eq!(code, 0, "{stdout}{err}");
    cluster.wait_idle(Duration::from_secs(300));
    assert_eq!(
        scores(&out.join("runs.csv")),
        expected,
        "resubmitted against local"
    );
    for (id, at) in before {
        assert_eq!(finished_at(&out, &id), at, "run {id} was run again");
    }
}
