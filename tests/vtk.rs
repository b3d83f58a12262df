//! VTK snapshots for ParaView (src/output/vtk.rs): both formats read back to the particle fields
//! written, a run writes a `.pvd` series of them, the binary files are smaller than the ASCII
//! ones, and an independent reader (meshio, `scripts/read-vtu.py`) reads them as written.
//! The meshio check runs with the Python of `PIDSPH_PYTHON` (default `python3`); without
//! meshio it is skipped with a message, unless `PIDSPH_REQUIRE_MESHIO` is set (CI sets it).

mod common;

use std::process::Command;

use common::{fresh, outcome};
use pidsph::config::{Config, Setting, VtkFormat};
use pidsph::output::vtk::{read_vtu_arrays, vtu};
use pidsph::run::run;
use pidsph::sph::Simulation;

/// A coarse PID dam break (6,518 particles) some steps in, so every field has moved.
fn moved_dambreak() -> Simulation {
    let settings = [
        Setting::new("eos.model", "pid"),
        Setting::new("case.dp", 0.02),
        Setting::new("numerics.end_time", 0.01),
    ];
    let config = Config::resolve("dambreak", &settings).unwrap();
    let mut setup = pidsph::cases::build::<2>(&config).unwrap();
    for _ in 0..20 {
        setup.sim.step();
    }
    setup.sim
}

/// A 3D snapshot carries the three real components of every position and velocity (the
/// height in z), in both formats: a coarse 3D dam break some steps in.
#[test]
fn three_dimensional_snapshots_carry_all_three_components() {
    let settings = [
        Setting::new("case.dimensions", 3),
        Setting::new("case.dp", 0.1),
        Setting::new("case.tank_width", 0.5),
    ];
    let config = Config::resolve("dambreak", &settings).unwrap();
    let mut sim = pidsph::cases::build::<3>(&config).unwrap().sim;
    for _ in 0..20 {
        sim.step();
    }
    let p = sim.particles();
    assert!(p.vel[2].iter().any(|&v| v != 0.0), "the column must fall");
    for format in [VtkFormat::Binary, VtkFormat::Ascii] {
        let arrays = read_vtu_arrays(&vtu(&sim, format)).unwrap();
        let (points, velocity) = (array(&arrays, "Points"), array(&arrays, "velocity"));
        assert_eq!(points.len(), 3 * p.len());
        for i in 0..p.len() {
            assert_eq!(points[3 * i..3 * i + 3], p.position(i), "{format:?}");
            assert_eq!(velocity[3 * i..3 * i + 3], p.velocity(i), "{format:?}");
        }
    }
}

fn array<'a>(arrays: &'a [(String, Vec<f64>)], name: &str) -> &'a [f64] {
    &arrays
        .iter()
        .find(|(n, _)| n == name)
        .unwrap_or_else(|| panic!("no array {name}"))
        .1
}

/// Both formats read back to exactly the fields written (positions, velocities, density,
/// pressure, divergence, integral, ids, the fluid flag, one vertex cell a particle); the binary
/// file is smaller than the ASCII one; a torn binary file is an error, not wrong numbers.
#[test]
fn snapshots_round_trip_in_both_formats() {
    let sim = moved_dambreak();
    let p = sim.particles();
    let n = p.len();
    let mut sizes = Vec::new();
    for format in [VtkFormat::Binary, VtkFormat::Ascii] {
        let file = vtu(&sim, format);
        sizes.push(file.len());
        let arrays = read_vtu_arrays(&file).unwrap();
        assert_eq!(array(&arrays, "density"), p.rho, "{format:?}");
        assert_eq!(array(&arrays, "pressure"), p.p, "{format:?}");
        assert_eq!(array(&arrays, "div"), p.div, "{format:?}");
        assert_eq!(array(&arrays, "integral"), p.integral, "{format:?}");
        let (points, velocity) = (array(&arrays, "Points"), array(&arrays, "velocity"));
        assert_eq!(points.len(), 3 * n);
        for i in 0..n {
            assert_eq!(points[3 * i..3 * i + 3], [p.pos[0][i], p.pos[1][i], 0.0]);
            assert_eq!(velocity[3 * i..3 * i + 3], [p.vel[0][i], p.vel[1][i], 0.0]);
        }
        let ids = array(&arrays, "id");
        assert!(ids.iter().zip(&p.id).all(|(a, b)| *a == *b as f64));
        let fluid = array(&arrays, "fluid");
        assert!(fluid
            .iter()
            .zip(&p.fluid)
            .all(|(a, b)| *a == *b as u8 as f64));
        assert_eq!(array(&arrays, "connectivity").len(), n);
        assert_eq!(array(&arrays, "offsets").last(), Some(&(n as f64)));
        assert!(array(&arrays, "types").iter().all(|&t| t == 1.0));
    }
    eprintln!(
        "{n} particles: binary {} bytes, ascii {} bytes ({:.2})",
        sizes[0],
        sizes[1],
        sizes[0] as f64 / sizes[1] as f64
    );
    assert!(sizes[0] < sizes[1], "{sizes:?}");
    let binary = vtu(&sim, VtkFormat::Binary);
    let torn = &binary[..binary.len() / 2];
    assert!(read_vtu_arrays(torn).is_err(), "a torn file is refused");
}

/// A run with `output.vtk_interval` writes a `.pvd` series listing every snapshot, binary by
/// default and ASCII on request, each readable with every particle.
#[test]
fn a_run_writes_a_series_in_the_format_asked() {
    for format in ["binary", "ascii"] {
        let dir = fresh(&format!("dambreak-vtk-{format}"));
        let settings = [
            Setting::new("eos.model", "tait"),
            Setting::new("case.dp", 0.02),
            Setting::new("numerics.end_time", 0.02),
            Setting::new("output.vtk_interval", 0.01),
            Setting::new("output.vtk_format", format),
        ];
        let config = Config::resolve("dambreak", &settings).unwrap();
        run(&config, Some(&dir), None).unwrap();
        let pvd = std::fs::read_to_string(dir.join("particles.pvd")).unwrap();
        let files: Vec<&str> = pvd
            .lines()
            .filter_map(|l| l.split("file=\"").nth(1))
            .map(|s| s.trim_end_matches("\"/>"))
            .collect();
        assert_eq!(files.len(), 3, "{pvd}");
        for f in files {
            let bytes = std::fs::read(dir.join(f)).unwrap();
            let appended = String::from_utf8_lossy(&bytes).contains("format=\"appended\"");
            assert_eq!(appended, format == "binary", "{f}");
            let arrays = read_vtu_arrays(&bytes).unwrap();
            assert_eq!(array(&arrays, "density").len(), 6518);
        }
    }
    let bad = Config::resolve("dambreak", &[Setting::new("output.vtk_format", "hdf5")]);
    let message = bad.unwrap_err().to_string();
    assert!(
        message.contains("output.vtk_format") && message.contains("binary"),
        "{message}"
    );
}

/// meshio reads both formats as written: the same arrays, shapes, sums, first and last values,
/// and one cell a particle.
#[test]
fn an_independent_reader_reads_the_snapshots() {
    let python = std::env::var("PIDSPH_PYTHON").unwrap_or_else(|_| "python3".into());
    let has_meshio = Command::new(&python)
        .args(["-c", "import meshio"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !has_meshio {
        assert!(
            std::env::var_os("PIDSPH_REQUIRE_MESHIO").is_none(),
            "PIDSPH_REQUIRE_MESHIO is set and {python} has no meshio"
        );
        eprintln!("skipped: {python} has no meshio (pip install meshio; PIDSPH_PYTHON)");
        return;
    }
    let sim = moved_dambreak();
    let n = sim.particles().len();
    let dir = fresh("vtk-meshio");
    std::fs::create_dir_all(&dir).unwrap();
    for format in [VtkFormat::Binary, VtkFormat::Ascii] {
        let file = dir.join(format!("{format:?}.vtu"));
        let bytes = vtu(&sim, format);
        std::fs::write(&file, &bytes).unwrap();
        let ours = read_vtu_arrays(&bytes).unwrap();
        let script = concat!(env!("CARGO_MANIFEST_DIR"), "/scripts/read-vtu.py");
        let mut command = Command::new(&python);
        command.arg(script).arg(&file);
        let (code, stdout, stderr) = outcome(command);
        assert_eq!(code, 0, "{stderr}");
        let mut seen = 0;
        for line in stdout.lines() {
            let words: Vec<&str> = line.split_whitespace().collect();
            if words[0] == "cells" {
                assert_eq!(words[1].parse::<usize>().unwrap(), n, "{format:?}");
                continue;
            }
            let name = words[0];
            let values = array(&ours, name);
            let (rows, columns): (usize, usize) =
                (words[1].parse().unwrap(), words[2].parse().unwrap());
            assert_eq!(
                (rows, rows * columns),
                (n, values.len()),
                "{format:?} {name}"
            );
            let [sum, first, last] = [3, 4, 5].map(|k| words[k].parse::<f64>().unwrap());
            let our_sum: f64 = values.iter().sum();
            assert!(
                (sum - our_sum).abs() <= 1e-9 * our_sum.abs().max(1.0),
                "{format:?} {name}: {sum} against {our_sum}"
            );
            assert_eq!(first, values[0], "{format:?} {name}");
            assert_eq!(last, values[values.len() - 1], "{format:?} {name}");
            seen += 1;
        }
        assert_eq!(seen, 8, "the points and seven point arrays: {stdout}");
    }
}
