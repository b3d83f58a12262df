//! Helpers shared by the integration tests that run the binary.
#![allow(dead_code)] // each test crate uses some of the helpers

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// Runs `pidsph` with `args`: (exit code, stdout, stderr).
pub fn pidsph(args: &[&str]) -> (i32, String, String) {
    let mut command = Command::new(env!("CARGO_BIN_EXE_pidsph"));
    command.args(args);
    outcome(command)
}

/// Runs `command` to its end: (exit code, stdout, stderr).
pub fn outcome(mut command: Command) -> (i32, String, String) {
    let out = command.output().expect("the command runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// A fresh, empty path under the test target folder (not created).
pub fn fresh(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// Starts `pidsph` with `args`, waits until `table` has at least `lines` lines (header
/// included), kills it with SIGKILL and returns the data rows left in the table.
pub fn kill_when_table_has(args: &[&str], table: &Path, lines: usize) -> usize {
    let mut child = Command::new(env!("CARGO_BIN_EXE_pidsph"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("the binary starts");
    let count = || {
        std::fs::read_to_string(table)
            .map(|t| t.lines().count())
            .unwrap_or(0)
    };
    let start = std::time::Instant::now();
    while count() < lines && start.elapsed().as_secs() < 120 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().expect("SIGKILL");
    child.wait().expect("the killed child is reaped");
    count().saturating_sub(1)
}

/// Writes each study body to `dir/bad.toml` and checks `pidsph run` refuses it: exit code 2, no
/// panic, every one of its words in the message, no output folder written.
pub fn assert_studies_refused(dir: &Path, cases: &[(String, Vec<&str>)]) {
    std::fs::create_dir_all(dir).unwrap();
    for (k, (body, words)) in cases.iter().enumerate() {
        let path = dir.join("bad.toml");
        std::fs::write(&path, body).unwrap();
        let out = dir.join(format!("out{k}"));
        let (code, _, stderr) = pidsph(&[
            "run",
            path.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 2, "case {k}: exit {code}: {stderr}\n{body}");
        assert!(!stderr.contains("panicked"), "case {k}: {stderr}");
        for w in words {
            assert!(
                stderr.contains(w),
                "case {k}: message lacks `{w}`: {stderr}\n{body}"
            );
        }
        assert!(!out.exists(), "case {k}: a refused study wrote its folder");
    }
}
