//! `pidsph trace` (src/trace.rs): the particles it follows and what it reads of them, checked
//! against the same run's CSV field snapshots (`case.field_times`, written by another writer at
//! the same steps) by brute force, the integral's pressure against eq. 18's gain computed here,
//! and its refusals of runs and points it cannot trace.

mod common;

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use common::{fresh, pidsph};

/// A table as rows of named numbers.
fn rows(path: &Path) -> Vec<BTreeMap<String, f64>> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    lines
        .map(|l| {
            header
                .iter()
                .zip(l.split(','))
                .map(|(h, v)| (h.to_string(), v.parse().unwrap_or(f64::NAN)))
                .collect()
        })
        .collect()
}

/// A coarse PID dam break to 0.3 s with VTK snapshots every 0.05 s and CSV fields at two of
/// their times.
fn traced_run(name: &str) -> std::path::PathBuf {
    let dir = fresh(name);
    let (code, _, stderr) = pidsph(&[
        "simulate",
        "dambreak",
        "--eos",
        "pid",
        "--threads",
        "1",
        "--set",
        "case.dp=0.02",
        "--set",
        "numerics.end_time=0.3",
        "--set",
        "output.vtk_interval=0.05",
        "--set",
        "case.field_times=[0.2, 0.25]",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    dir
}

#[test]
fn the_traced_particles_are_those_near_the_point_and_read_as_the_fields() {
    let dir = traced_run("trace-dambreak");
    let (at, radius) = ([0.4, 0.1], 0.08);
    let (code, stdout, stderr) = pidsph(&[
        "trace",
        dir.to_str().unwrap(),
        "--at",
        "0.4,0.1",
        "--radius",
        "0.08",
        "--from",
        "0.2",
        "--to",
        "0.25",
        "--name",
        "corner",
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(
        stdout.contains("particles traced over 7 snapshots"),
        "{stdout}"
    );
    assert!(dir.join("trace-corner.png").is_file());
    assert!(dir.join("trace-corner.svg").is_file());
    let trace = rows(&dir.join("trace-corner.csv"));
    // Brute force over the CSV fields: every fluid particle within the radius at either time.
    let mut expected = BTreeSet::new();
    let fields: Vec<(f64, Vec<BTreeMap<String, f64>>)> = [0.2, 0.25]
        .iter()
        .map(|&t| (t, rows(&dir.join(format!("fields_{t:.4}.csv")))))
        .collect();
    for (_, field) in &fields {
        for r in field {
            let d2 = (r["x"] - at[0]).powi(2) + (r["y"] - at[1]).powi(2);
            if r["fluid"] == 1.0 && d2 <= radius * radius {
                expected.insert(r["id"] as u64);
            }
        }
    }
    let traced: BTreeSet<u64> = trace.iter().map(|r| r["id"] as u64).collect();
    assert!(
        expected.len() > 5,
        "{} particles near the point",
        expected.len()
    );
    assert_eq!(traced, expected);
    // At those times each traced particle is where the fields put it, with their pressure.
    let snapshot_times: BTreeSet<u64> = trace.iter().map(|r| (r["t"] * 1e9) as u64).collect();
    assert_eq!(snapshot_times.len(), 7, "snapshots 0, 0.05, ..., 0.3 s");
    for (t, field) in &fields {
        let by_id: BTreeMap<u64, &BTreeMap<String, f64>> =
            field.iter().map(|r| (r["id"] as u64, r)).collect();
        let at_t: Vec<&BTreeMap<String, f64>> =
            trace.iter().filter(|r| (r["t"] - t).abs() < 0.01).collect();
        assert_eq!(at_t.len(), traced.len(), "every traced particle at {t} s");
        for r in at_t {
            let f = by_id[&(r["id"] as u64)];
            for (a, b) in [
                ("x", "x"),
                ("y", "y"),
                ("pressure", "pressure"),
                ("density", "density"),
            ] {
                let (u, v) = (r[a], f[b]);
                assert!(
                    (u - v).abs() <= 1e-12 * v.abs().max(1.0),
                    "particle {} at {t} s: {a} {u} against the fields' {v}",
                    r["id"]
                );
            }
            assert_eq!(r["z"], 0.0);
        }
    }
    // The integral's pressure is K_i R with eq. 18's K_i = 1e-3 c^3 / h: the default dam
    // break's c = 20 sqrt(g H) with H = 2 m (the paper's column), h = sqrt(2) dp.
    let c = 20.0 * (9.81f64 * 2.0).sqrt();
    let ki = 1e-3 * c.powi(3) / (2f64.sqrt() * 0.02);
    let wound: Vec<_> = trace.iter().filter(|r| r["integral"] != 0.0).collect();
    assert!(!wound.is_empty(), "the integral moved");
    for r in wound {
        let ratio = r["integral_pressure"] / r["integral"];
        assert!((ratio / ki - 1.0).abs() < 1e-9, "{ratio} against {ki}");
    }
}

#[test]
fn trace_refuses_what_it_cannot_trace() {
    let dir = traced_run("trace-refusals");
    let d = dir.to_str().unwrap();
    let no_vtk = fresh("trace-no-vtk");
    let (code, _, stderr) = pidsph(&[
        "simulate",
        "hydrostatic",
        "--set",
        "numerics.max_steps=2",
        "--out",
        no_vtk.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    let span = ["--from", "0.1", "--to", "0.2"];
    let long_name = "n".repeat(300);
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec![no_vtk.to_str().unwrap(), "--at", "0.1,0.1"],
            "output.vtk_interval",
        ),
        (vec![d, "--at", "0.1,0.1,0.1"], "3 coordinates for a 2D run"),
        (
            vec![d, "--probe", "nowhere"],
            "--probe nowhere: no such probe; the run's are: p1",
        ),
        (vec![d, "--at", "0.1,0.1", "--radius", "0"], "--radius 0"),
        (vec![d], "give either --at or --probe"),
        // The name makes the file names: nothing that climbs out of the run folder or is too
        // long for a file system (issue 48).
        (
            vec![d, "--at", "0.1,0.1", "--name", "../../escaped"],
            "--name \"../../escaped\"",
        ),
        (
            vec![d, "--at", "0.1,0.1", "--name", &long_name],
            "(300 characters)",
        ),
    ];
    for (args, message) in cases {
        let args: Vec<&str> = ["trace"].into_iter().chain(args).chain(span).collect();
        let (code, _, stderr) = pidsph(&args);
        assert_eq!(code, 2, "{args:?}: {stderr}");
        assert!(stderr.contains(message), "{args:?}: {stderr}");
    }
    let (code, _, stderr) = pidsph(&["trace", d, "--at", "0.1,0.1", "--from", "1", "--to", "2"]);
    assert_eq!(code, 2);
    assert!(stderr.contains("no snapshot between 1 and 2 s"), "{stderr}");
    // The probe's point is the one the run sampled: the trace of p1 follows particles.
    let (code, stdout, stderr) =
        pidsph(&["trace", d, "--probe", "p1", "--from", "0.1", "--to", "0.3"]);
    assert_eq!(code, 0, "{stderr}");
    assert!(dir.join("trace-p1.csv").is_file(), "{stdout}");
}
