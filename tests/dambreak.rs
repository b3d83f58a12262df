//! The dam break at a coarse (CI-sized) resolution against experiments, Ritter's bound and the
//! paper's Tait-versus-PID claims.

use pidsph::cases::instruments::front::surge_front;
use pidsph::cases::measured::martin_moyce_front;
use pidsph::config::{Config, Setting};
use pidsph::run::run;
use pidsph::scores::Status;

fn coarse(eos: &str, end_time: f64) -> Vec<Setting> {
    vec![
        Setting::new("eos.model", eos),
        Setting::new("case.dp", 0.02),
        Setting::new("numerics.end_time", end_time),
    ]
}

fn column(table: &str, name: &str) -> Vec<f64> {
    let mut lines = table.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = header.iter().position(|c| *c == name).unwrap();
    lines
        .map(|l| l.split(',').nth(k).unwrap().parse::<f64>().unwrap())
        .collect()
}

/// Front, Ritter bound, containment and the Tait-versus-PID claims on one pair of runs.
#[test]
fn dambreak_front_follows_experiments_and_pid_keeps_density_closer_to_rho0() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("dambreak-coarse");
    let mut results = Vec::new();
    let mut wall_pressure = Vec::new();
    for eos in ["tait", "pid"] {
        let config = Config::resolve("dambreak", &coarse(eos, 0.8)).unwrap();
        let out = dir.join(eos);
        let scores = run(&config, Some(&out), None).unwrap();
        assert_eq!(scores.status, Status::Ok, "{eos}: {}", scores.status_reason);
        let series = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
        let t = column(&series, "t");
        let front = column(&series, "front_x");
        let mean_density = column(&series, "mean_density");
        // Ritter's inviscid dry-bed solution bounds any front: x <= a + 2 sqrt(g H) t.
        let ritter = 2.0 * (9.81f64 * 2.0).sqrt();
        for (t, x) in t.iter().zip(&front) {
            assert!(*x <= 1.0 + ritter * t + 0.02, "{eos}: front {x} at t = {t}");
        }
        // The front reaches the far wall (4 m) before 0.8 s, as in the experiments.
        assert!(front.last().unwrap() > &3.9, "{eos}: {:?}", front.last());
        // Coarse resolution: within 0.35 column widths RMS of both experiments.
        assert!(
            scores.front_error.unwrap() < 0.35,
            "{eos}: {:?}",
            scores.front_error
        );
        assert!(
            scores.front_error_mm.unwrap() < 0.35,
            "{eos}: {:?}",
            scores.front_error_mm
        );
        // The field snapshot at 0.8 s exists: every particle once, every fluid particle inside
        // the tank (none crossed a wall).
        let fields = std::fs::read_to_string(out.join("fields_0.8000.csv")).unwrap();
        let fluid = column(&fields, "fluid");
        let xs = column(&fields, "x");
        let ys = column(&fields, "y");
        let pressure = column(&fields, "pressure");
        // Mass: every fluid particle is in the snapshot unless it left over a wall.
        let fluid_now = fluid.iter().filter(|&&f| f == 1.0).count();
        let fluid_start = pidsph::cases::build::<2>(&config)
            .unwrap()
            .sim
            .particles()
            .fluid_count();
        assert_eq!(
            fluid_now + scores.particles_left as usize,
            fluid_start,
            "{eos}"
        );
        // Walls: no wall without fluid inside its kernel support carries pressure (brute force).
        let h = 0.02 * std::f64::consts::SQRT_2;
        for w in (0..fluid.len()).filter(|&k| fluid[k] == 0.0) {
            let wet = (0..fluid.len()).any(|k| {
                fluid[k] == 1.0 && (xs[k] - xs[w]).powi(2) + (ys[k] - ys[w]).powi(2) < 4.0 * h * h
            });
            if !wet {
                assert_eq!(
                    pressure[w], 0.0,
                    "{eos}: dry wall at ({}, {})",
                    xs[w], ys[w]
                );
            }
        }
        // The first wall layer under the thin layer (1 < x < 3 m), for the comparison below.
        let under: Vec<f64> = (0..fluid.len())
            .filter(|&k| {
                fluid[k] == 0.0 && (ys[k] + 0.01).abs() < 1e-9 && xs[k] > 1.0 && xs[k] < 3.0
            })
            .map(|k| pressure[k])
            .collect();
        wall_pressure.push(under.iter().sum::<f64>() / under.len() as f64);
        for k in 0..fluid.len() {
            if fluid[k] == 1.0 {
                assert!(
                    xs[k] > 0.0 && xs[k] < 4.0 && ys[k] > 0.0,
                    "{eos}: fluid at ({}, {})",
                    xs[k],
                    ys[k]
                );
            }
        }
        let mean_offset: f64 =
            mean_density.iter().map(|m| (m - 1.0).abs()).sum::<f64>() / mean_density.len() as f64;
        results.push((scores, mean_offset));
    }
    let (tait, tait_offset) = &results[0];
    let (pid, pid_offset) = &results[1];
    assert!(
        pid_offset < tait_offset,
        "PID {pid_offset:e} vs Tait {tait_offset:e}"
    );
    // "Without a smaller time step": every step of both runs is set by eq. 12's acoustic
    // branch, neither by the force branch nor by the derivative term's diffusive one.
    for s in [tait, pid] {
        assert_eq!(s.dt_acoustic_share, 1.0, "{:?}", s);
    }
    // PID's (Tait-law) walls do not wind up: under the thin layer their mean pressure is within
    // 30% of Tait's (walls that carry PID's integral: +63%, measured).
    let (tait_walls, pid_walls) = (wall_pressure[0], wall_pressure[1]);
    assert!(
        (pid_walls / tait_walls - 1.0).abs() < 0.3,
        "walls under the thin layer: PID {pid_walls:.0} Pa, Tait {tait_walls:.0} Pa"
    );
}

/// Before release, the front stands at the column's edge; the Martin & Moyce reference is
/// behind Ritter's bound (a check of the reference scaling used by `front_error_mm`).
#[test]
fn initial_front_is_the_column_edge() {
    let config = Config::resolve("dambreak", &coarse("tait", 0.01)).unwrap();
    let setup = pidsph::cases::build::<2>(&config).unwrap();
    let mut band = Vec::new();
    let front = surge_front(&setup.sim, 0.02, &mut band);
    assert!((front - 1.0).abs() < 1e-12, "{front}");
    assert!(martin_moyce_front(1.0, 9.81)
        .iter()
        .all(|(t, x)| *x <= 1.0 + 2.0 * (9.81f64 * 2.0).sqrt() * t));
}

/// `eos.walls = eos` (docs/eos.md): a wet wall's density is floored at `rho0`, so the integrand
/// of its integral, `rho - rho0`, is never negative and its integral only grows (a wall that
/// dries is reset to none). Checked after every step of a PID dam break whose walls the surge
/// wets and leaves, under each scheme, the kick-drift-kick's half-kicked integrand included.
#[test]
fn a_wet_walls_integral_never_decreases_under_every_scheme() {
    for integrator in ["kick-drift-kick", "symplectic", "paper-verlet"] {
        let config = Config::resolve(
            "dambreak",
            &[
                Setting::new("eos.model", "pid"),
                Setting::new("eos.walls", "eos"),
                Setting::new("case.dp", 0.04),
                Setting::new("numerics.integrator", integrator),
            ],
        )
        .unwrap();
        let mut sim = pidsph::cases::build::<2>(&config).unwrap().sim;
        let walls_by_id = |sim: &pidsph::sph::Simulation| {
            let p = sim.particles();
            let mut integral = vec![f64::NAN; p.len()];
            for i in (0..p.len()).filter(|&i| !p.fluid[i]) {
                integral[p.id[i] as usize] = p.integral[i];
            }
            integral
        };
        let mut before = walls_by_id(&sim);
        let mut grown = 0;
        for _ in 0..1500 {
            sim.step();
            let now = walls_by_id(&sim);
            for (id, (&a, &b)) in before.iter().zip(&now).enumerate() {
                if a.is_nan() {
                    continue;
                }
                assert!(
                    b >= 0.0,
                    "{integrator}: wall {id} integral {b} at t = {}",
                    sim.time
                );
                assert!(
                    b >= a || b == 0.0,
                    "{integrator}: wall {id} integral fell from {a} to {b} at t = {}",
                    sim.time
                );
                grown += (b > a) as usize;
            }
            before = now;
        }
        assert!(
            grown > 1000,
            "{integrator}: the walls' integrals must grow ({grown})"
        );
    }
}

/// SPHERIC test 2 (issue 34) at a CI-sized resolution (dp = 0.04 m, 35,901 particles, 0.7 s,
/// the impact on the box): the flow reaches the gauge H2 and the probe P1 when the experiment
/// did (Kleefsman et al. 2005: H2 rises at 0.1 H at about 0.40 s, P1 at 270 Pa at 0.38 s),
/// within 0.03 s at H2 (measured +0.008 s) and 0.08 s at P1 (+0.056 s: a coarse front is slow),
/// and the impact's 20 ms peak at P1 above the measured 9.9 kPa but within 2.5 times it (+124%
/// at this dp; +70% at dp = 0.03 m, +25% at 0.02 m: the error falls with dp); nothing leaves the
/// tank and the run is `ok`.
#[test]
fn spheric2_reaches_its_gauge_and_its_box_when_the_experiment_did() {
    let config = Config::resolve(
        "spheric2",
        &[
            Setting::new("case.dp", 0.04),
            Setting::new("numerics.end_time", 0.7),
            pidsph::config::parse_setting("case.field_times=[]").unwrap(),
        ],
    )
    .unwrap();
    // No output folder: the case's scores do not depend on files being written.
    let scores = run(&config, None, None).unwrap();
    assert_eq!(scores.status, Status::Ok, "{}", scores.status_reason);
    assert_eq!(scores.particles, 35_901);
    assert_eq!(scores.particles_left, 0);
    let at_gauge = scores.exp_height_arrival_error.expect("H2 wets");
    assert!(at_gauge.abs() < 0.03, "H2 arrival error {at_gauge} s");
    let at_box = scores.exp_arrival_error.expect("P1 wets");
    assert!(at_box.abs() < 0.08, "P1 arrival error {at_box} s");
    let peak = scores.exp_peak_error.expect("P1 peaks");
    assert!(peak > 0.0 && peak < 1.5, "P1 peak error {peak}");
}
