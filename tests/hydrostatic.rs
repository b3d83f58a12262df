//! The paper's hydrostatic column (Fig. 2-3) against the analytical references: Tait's remnant
//! density offset `g H / (2 c^2)` (linearised, NOTES.md), the hydrostatic pressure
//! `rho0 g (H - y)`, and the PID claim that the offset vanishes.

use pidsph::config::{Config, Setting};
use pidsph::run::run;
use pidsph::scores::{Scores, Status};

fn hydrostatic(settings: &[Setting]) -> Scores {
    let config = Config::resolve("hydrostatic", settings).expect("valid configuration");
    run(&config, None, None).expect("run completes")
}

fn analytic_tait_offset() -> f64 {
    let config = Config::resolve("hydrostatic", &[]).unwrap();
    let pidsph::config::CaseConfig::Hydrostatic(case) = &config.case else {
        unreachable!("the hydrostatic case")
    };
    let c = pidsph::cases::hydrostatic::sound_speed(case);
    case.gravity * case.height / (2.0 * c * c)
}

#[test]
fn tait_offset_matches_the_linearised_analytic_value_and_pid_removes_it() {
    let tait = hydrostatic(&[Setting::new("eos.model", "tait")]);
    let pid = hydrostatic(&[Setting::new("eos.model", "pid")]);
    assert_eq!(tait.status, Status::Ok, "{}", tait.status_reason);
    assert_eq!(pid.status, Status::Ok, "{}", pid.status_reason);

    let analytic = analytic_tait_offset();
    let tait_offset = tait.mean_density_offset.unwrap();
    assert!(
        (tait_offset / analytic - 1.0).abs() < 0.2,
        "Tait offset {tait_offset:e}, analytic {analytic:e}"
    );
    assert!(
        tait.pressure_error.unwrap() < 0.05,
        "{:?}",
        tait.pressure_error
    );

    let pid_offset = pid.mean_density_offset.unwrap();
    assert!(
        pid_offset.abs() <= 0.1 * tait_offset.abs(),
        "PID offset {pid_offset:e} vs Tait {tait_offset:e}"
    );
    assert!(
        pid.pressure_error.unwrap() < 0.05,
        "{:?}",
        pid.pressure_error
    );
    // A settled column: the mean density no longer swings.
    assert!(pid.density_oscillation.unwrap() < 1e-4);

    // The same with the derivative term on the current evaluation's drho/dt.
    let current = hydrostatic(&[
        Setting::new("eos.model", "pid"),
        Setting::new("numerics.density_rate", "current"),
    ]);
    assert_eq!(current.status, Status::Ok, "{}", current.status_reason);
    let offset = current.mean_density_offset.unwrap();
    assert!(
        offset.abs() <= 0.1 * tait_offset.abs(),
        "current: {offset:e}"
    );
    assert!(current.pressure_error.unwrap() < 0.05);
}

/// A run is a pure function of its configuration: identical scores with 1 and 2 threads.
#[test]
fn scores_do_not_depend_on_the_thread_count() {
    let settings = [
        Setting::new("eos.model", "pid"),
        Setting::new("numerics.end_time", 1.0),
    ];
    let config = Config::resolve("hydrostatic", &settings).unwrap();
    let run_with = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let mut s = pool.install(|| run(&config, None, None).unwrap());
        s.wall_s = 0.0;
        s
    };
    let one = run_with(1);
    let two = run_with(2);
    assert_eq!(one, two);
    assert!(one.steps > 1000);
}
