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
    let c = config.case.sound_speed();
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
    // PID settles the column's sloshing too: its mean density swings less than Tait's.
    let (pid_swing, tait_swing) = (
        pid.density_oscillation.unwrap(),
        tait.density_oscillation.unwrap(),
    );
    assert!(
        pid_swing < 0.5 * tait_swing,
        "density_oscillation PID {pid_swing:e}, Tait {tait_swing:e}"
    );
    // Both default runs are clean of grid-scale noise (status ok, not noisy), by a margin.
    for s in [&tait, &pid] {
        assert!(s.grid_noise.unwrap() < 0.1, "{:?}", s.grid_noise);
    }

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

/// Gains past the derivative term's time-step limit (ki_factor 2.05, kd_factor 8.06: the
/// optimum an objective blind to noise once found, under the symplectic scheme) saturate in
/// grid-scale noise under the paper's eq. 12 and are flagged `noisy`; with the diffusive branch
/// of the time step (the default) the same gains run clean, at a smaller step. Under the
/// kick-drift-kick, whose damping limit is lower (`z = 2 (sqrt 2 - 1)` against 2), they are
/// further past it: not `ok` without the branch, clean with it at its own smaller step.
#[test]
fn gains_past_the_time_step_limit_are_noisy_without_the_diffusive_branch_and_clean_with_it() {
    let mut acoustic_dt = None;
    for (integrator, z) in [
        ("symplectic", 2.0),
        ("kick-drift-kick", 2.0 * (std::f64::consts::SQRT_2 - 1.0)),
    ] {
        let gains = [
            Setting::new("eos.model", "pid"),
            Setting::new("eos.ki_factor", 2.05),
            Setting::new("eos.kd_factor", 8.06),
            Setting::new("numerics.integrator", integrator),
        ];
        let mut off = gains.to_vec();
        off.push(Setting::new("numerics.diffusive_cfl", 0.0));
        let without = hydrostatic(&off);
        if integrator == "symplectic" {
            assert_eq!(without.status, Status::Noisy, "{}", without.status_reason);
            assert!(without.status_reason.contains("grid-scale noise"));
            assert!(without.grid_noise.unwrap() > 1.0);
        } else {
            assert_eq!(without.status, Status::Unstable, "{integrator}");
            assert!(
                without.status_reason.contains("density error"),
                "{}",
                without.status_reason
            );
        }
        assert_eq!(without.dt_diffusive_share, 0.0);

        let with = hydrostatic(&gains);
        assert_eq!(
            with.status,
            Status::Ok,
            "{integrator}: {}",
            with.status_reason
        );
        assert!(
            with.grid_noise.unwrap() < 0.01,
            "{integrator}: {:?}",
            with.grid_noise
        );
        if integrator == "symplectic" {
            let div = without.div_rms.unwrap();
            assert!(div.is_finite() && with.div_rms.unwrap() < 1e-3 * div);
        }
        // Every step is bound by the diffusive branch, at 0.8 of the derived limit: dt = 0.8 z /
        // (8.06 * 1.25) h / c against the acoustic 0.2 h / c (the symplectic run without the
        // branch took acoustic steps throughout; the kick-drift-kick's blew up).
        assert_eq!(with.dt_diffusive_share, 1.0, "{integrator}");
        let acoustic_dt = *acoustic_dt.get_or_insert(without.mean_dt);
        let ratio = acoustic_dt / with.mean_dt;
        let expected = 0.2 / (0.8 * z / (8.06 * 1.25));
        assert!(
            (ratio / expected - 1.0).abs() < 0.01,
            "{integrator}: {ratio} against {expected}"
        );
    }
}

/// The probe's kernel interpolation against the hydrostatic pressure `rho0 g (H - y)` at known
/// depths of the settled PID column (within 3% of `rho0 g H`), and the paper's own scheme
/// (`paper-verlet`, eq. 10-11) with PID: stable, and its offset a tenth of Tait's or less.
#[test]
fn probe_reads_the_hydrostatic_pressure_and_pid_settles_under_the_papers_scheme() {
    let config = Config::resolve("hydrostatic", &[Setting::new("eos.model", "pid")]).unwrap();
    let mut sim = pidsph::cases::build::<2>(&config).unwrap().sim;
    while sim.time < config.numerics.end_time {
        sim.step();
    }
    let kernel = pidsph::sph::WendlandC2::new(config.h());
    let (rho0, g, height) = (1000.0, 9.81, 1.0);
    for y in [0.2, 0.5, 0.8] {
        let p = pidsph::cases::instruments::probe::probe_pressure(&sim, &kernel, [0.1, y]);
        let exact = rho0 * g * (height - y);
        assert!(
            (p - exact).abs() < 0.03 * rho0 * g * height,
            "probe at y = {y}: {p:.1} Pa, hydrostatic {exact:.1} Pa"
        );
    }

    let paper = hydrostatic(&[
        Setting::new("eos.model", "pid"),
        Setting::new("numerics.integrator", "paper-verlet"),
    ]);
    assert_eq!(paper.status, Status::Ok, "{}", paper.status_reason);
    let offset = paper.mean_density_offset.unwrap();
    assert!(
        offset.abs() < 0.1 * analytic_tait_offset(),
        "paper-verlet PID offset {offset:e}"
    );
}

/// Every run ends: a wall-clock limit (`numerics.max_wall_s`) stops a run as `timeout` with a
/// reason, its scores up to there; and the particle-count estimate the size check uses is the
/// count the cases build (brute force on several geometries).
#[test]
fn a_run_past_its_wall_clock_limit_ends_as_timeout_and_sizes_are_estimated_exactly() {
    let timed = hydrostatic(&[
        Setting::new("eos.model", "pid"),
        Setting::new("numerics.end_time", 1000.0),
        Setting::new("numerics.max_wall_s", 0.5),
    ]);
    assert_eq!(timed.status, Status::Timeout, "{}", timed.status_reason);
    assert!(timed.status_reason.contains("numerics.max_wall_s"));
    assert!(timed.sim_time > 0.0 && timed.sim_time < 1000.0);
    assert!(timed.wall_s < 5.0, "{}", timed.wall_s);
    for (case, settings) in [
        ("hydrostatic", vec![]),
        (
            "hydrostatic",
            vec![
                Setting::new("case.dp", 0.013),
                Setting::new("case.width", 0.37),
            ],
        ),
        ("dambreak", vec![Setting::new("case.dp", 0.02)]),
        (
            "dambreak",
            vec![
                Setting::new("case.dp", 0.033),
                Setting::new("case.wall_layers", 2),
            ],
        ),
    ] {
        built_as_estimated::<2>(case, &settings);
    }
    let three = |case: &str, settings: &[Setting]| {
        let mut all = vec![Setting::new("case.dimensions", 3)];
        all.extend_from_slice(settings);
        built_as_estimated::<3>(case, &all)
    };
    let column = three(
        "hydrostatic",
        &[
            Setting::new("case.dp", 0.04),
            Setting::new("case.width", 0.48),
            Setting::new("case.depth", 0.52),
        ],
    );
    // 12 x 13 x (25 + 3 wall layers).
    assert_eq!(column, 12 * 13 * 28);
    three(
        "dambreak",
        &[
            Setting::new("case.dp", 0.05),
            Setting::new("case.tank_width", 0.3),
            Setting::new("case.wall_layers", 2),
        ],
    );
    // SPHERIC test 2's tank with its box, and a 2D tank with two boxes.
    three("spheric2", &[Setting::new("case.dp", 0.04)]);
    built_as_estimated::<2>(
        "dambreak",
        &[
            Setting::new("case.dp", 0.05),
            pidsph::config::parse_setting(
                "case.boxes=[{ x = [2.0, 2.33], y = [0.0, 0.5] }, { x = [3.1, 3.2], y = [1.0, 1.26] }]",
            )
            .unwrap(),
        ],
    );
}

/// Density diffusion on Tait's column against the analytic density profile: Molteni &
/// Colagrossi's term diffuses the hydrostatic density gradient, so the bottom layers drift below
/// `rho0 (1 + rho0 g (H - y) / B)^(1/gamma)` (by 0.96 kg/m^3, measured); Fourtakas et al.'s, which
/// discounts the hydrostatic part, keeps the column in equilibrium: every layer within 0.3 kg/m^3
/// of it (0.16 measured), closer than without diffusion, where the layers next to the wall
/// particles alternate (0.85).
#[test]
fn fourtakas_diffusion_keeps_the_column_in_equilibrium_where_molteni_drifts() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("diffusion-column");
    let worst = |model: &str| -> (f64, f64) {
        let config = Config::resolve(
            "hydrostatic",
            &[
                Setting::new("eos.model", "tait"),
                Setting::new("density_diffusion.model", model),
            ],
        )
        .unwrap();
        let out = dir.join(model);
        let _ = std::fs::remove_dir_all(&out);
        let scores = run(&config, Some(&out), None).unwrap();
        assert_eq!(
            scores.status,
            Status::Ok,
            "{model}: {}",
            scores.status_reason
        );
        let profile = std::fs::read_to_string(out.join("profile.csv")).unwrap();
        let rows: Vec<Vec<f64>> = profile
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
            .collect();
        let deviation = |r: &Vec<f64>| r[2] - r[5];
        let largest = rows.iter().map(|r| deviation(r).abs()).fold(0.0, f64::max);
        (largest, deviation(&rows[0]))
    };
    let (none, _) = worst("none");
    let (fourtakas, _) = worst("fourtakas");
    let (_, molteni_bottom) = worst("molteni");
    assert!(fourtakas < 0.3, "Fourtakas: {fourtakas} kg/m^3");
    assert!(
        fourtakas < none,
        "Fourtakas {fourtakas} against none {none}"
    );
    assert!(
        molteni_bottom < -0.6,
        "Molteni's bottom layer: {molteni_bottom} kg/m^3"
    );
}

/// Fourtakas' diffusion levels the density towards Tait's hydrostatic profile, which PID's
/// integral removes: under `pid` the two fight and the column's pressure leaves `rho0 g (H -
/// y)` (5.7% of `rho0 g H` measured), while `pid-levelled`, whose diffusion levels `rho + K_i R /
/// c^2`, keeps it as close as Tait's own with that diffusion (0.38% against 0.49%), and the
/// integral still removes Tait's offset (to 6.7% of it: at this resolution its rate `K_i / c^2`
/// = 0.55/s leaves e^(-0.55 x 5.5 s) = 5% by the window; issue 44; core/src/eos/levelled.rs).
/// The coarse column (dp = 0.04 m), all under the kick-drift-kick.
#[test]
fn levelled_diffusion_keeps_a_pid_column_hydrostatic_where_fourtakas_fights_the_integral() {
    let column = |eos: &str| {
        let scores = hydrostatic(&[
            Setting::new("eos.model", eos),
            Setting::new("case.dp", 0.04),
            Setting::new("case.width", 0.4),
            Setting::new("numerics.integrator", "kick-drift-kick"),
            Setting::new("density_diffusion.model", "fourtakas"),
        ]);
        assert_eq!(scores.status, Status::Ok, "{eos}: {}", scores.status_reason);
        scores
    };
    let (pid, levelled, tait) = (column("pid"), column("pid-levelled"), column("tait"));
    let error = |s: &Scores| s.pressure_error.expect("a pressure error");
    assert!(error(&pid) > 0.03, "pid + Fourtakas: {}", error(&pid));
    assert!(
        error(&levelled) < 0.01 && error(&levelled) < 1.2 * error(&tait),
        "pid-levelled {} against Tait {}",
        error(&levelled),
        error(&tait)
    );
    let offset = |s: &Scores| s.mean_density_offset.expect("an offset").abs();
    assert!(
        offset(&levelled) < 0.1 * offset(&tait),
        "offsets: pid-levelled {:e}, Tait {:e}",
        offset(&levelled),
        offset(&tait)
    );
}

/// The paper's symmetric bottom (`case.bottom = "mirror"`): Tait's offset is still
/// `g H / (2 c^2)` and PID removes it; the bottom layer's pressure stays within 5% of
/// `rho0 g (H - y)` (a mirror reflects the pressure, so the SPH gradient across the floor is
/// zero: the layer next to it is where the error shows); and Fourtakas' diffusion keeps the
/// column's density profile as it does on DBC walls.
#[test]
fn mirror_bottom_keeps_the_analytic_offsets_and_profile() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("mirror-column");
    let column = |eos: &str, diffusion: &str| -> (Scores, Vec<Vec<f64>>) {
        let config = Config::resolve(
            "hydrostatic",
            &[
                Setting::new("eos.model", eos),
                Setting::new("case.bottom", "mirror"),
                Setting::new("density_diffusion.model", diffusion),
            ],
        )
        .unwrap();
        let out = dir.join(format!("{eos}-{diffusion}"));
        let _ = std::fs::remove_dir_all(&out);
        let scores = run(&config, Some(&out), None).unwrap();
        assert_eq!(scores.status, Status::Ok, "{eos}: {}", scores.status_reason);
        let profile = std::fs::read_to_string(out.join("profile.csv")).unwrap();
        let rows = profile
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
            .collect();
        (scores, rows)
    };
    let (tait, tait_rows) = column("tait", "none");
    let (pid, pid_rows) = column("pid", "none");
    let analytic = analytic_tait_offset();
    let tait_offset = tait.mean_density_offset.unwrap();
    assert!(
        (tait_offset / analytic - 1.0).abs() < 0.2,
        "Tait offset {tait_offset:e}, analytic {analytic:e}"
    );
    let pid_offset = pid.mean_density_offset.unwrap();
    assert!(
        pid_offset.abs() <= 0.1 * tait_offset.abs(),
        "PID offset {pid_offset:e} vs Tait {tait_offset:e}"
    );
    // profile.csv: y, particles, density, pressure, pressure_analytic, density_tait_analytic.
    for (name, rows, scores) in [("tait", &tait_rows, &tait), ("pid", &pid_rows, &pid)] {
        let bottom = &rows[0];
        assert!(
            (bottom[3] / bottom[4] - 1.0).abs() < 0.05,
            "{name}: bottom layer pressure {} Pa, analytic {} Pa",
            bottom[3],
            bottom[4]
        );
        assert!(scores.pressure_error.unwrap() < 0.05, "{name}");
    }
    let (_, fourtakas_rows) = column("tait", "fourtakas");
    let largest = fourtakas_rows
        .iter()
        .map(|r| (r[2] - r[5]).abs())
        .fold(0.0, f64::max);
    assert!(largest < 0.3, "Fourtakas on a mirror: {largest} kg/m^3");
}

/// PID started in its own equilibrium (`eos.start = equilibrium`): every fluid particle at
/// rho0 with the integral holding `rho0 g (H - y)` (eq. 19 gives the hydrostatic pressure
/// back), under full gravity from t = 0. The column then has nothing to remove: at the end of
/// the paper's 6 s its mean density offset and largest density error are under a third of
/// those of the paper's start (gravity ramped in over 0.5 s, the integral building the
/// pressure), and its pressure profile is closer to `rho0 g (H - y)`.
#[test]
fn pid_started_in_its_equilibrium_keeps_the_column_at_rho0() {
    let settings = [
        Setting::new("eos.model", "pid"),
        Setting::new("eos.start", "equilibrium"),
        Setting::new("case.gravity_ramp", 0.0),
    ];
    let config = Config::resolve("hydrostatic", &settings).expect("valid");
    let setup = pidsph::cases::build::<2>(&config).expect("builds");
    let p = setup.sim.particles();
    let (ki, _) = config.gains();
    let pidsph::config::CaseConfig::Hydrostatic(case) = &config.case else {
        unreachable!("the hydrostatic case")
    };
    let top = (case.height / case.dp).round() * case.dp;
    for i in (0..p.len()).filter(|&i| p.fluid[i]) {
        assert_eq!(p.rho[i], config.eos.rho0);
        let hydrostatic = config.eos.rho0 * case.gravity * (top - p.pos[1][i]);
        assert!((ki * p.integral[i] - hydrostatic).abs() <= 1e-9 * hydrostatic.max(1.0));
    }
    let equilibrium = hydrostatic(&settings);
    let paper = hydrostatic(&[Setting::new("eos.model", "pid")]);
    assert_eq!(
        equilibrium.status,
        Status::Ok,
        "{}",
        equilibrium.status_reason
    );
    let offset = |s: &Scores| s.mean_density_offset.expect("scored").abs();
    assert!(
        offset(&equilibrium) < offset(&paper) / 3.0,
        "{equilibrium:?}"
    );
    let max = |s: &Scores| s.density_error_max.expect("scored");
    assert!(max(&equilibrium) < max(&paper) / 3.0);
    assert!(equilibrium.pressure_error.unwrap() < paper.pressure_error.unwrap());
}

/// The particles the case builds in `D` dimensions, asserted equal to the count
/// `estimated_particles` gives from the geometry alone.
fn built_as_estimated<const D: usize>(case: &str, settings: &[Setting]) -> usize {
    let config = Config::resolve(case, settings).unwrap();
    let built = pidsph::cases::build::<D>(&config)
        .unwrap()
        .sim
        .particles()
        .len();
    assert_eq!(
        config.case.estimated_particles(),
        built as f64,
        "{case} {settings:?}"
    );
    built
}

/// The column in three dimensions (`case.dimensions = 3`: periodic in x and y, z up), on the
/// analytical references as in 2D: Tait's remnant offset is `g H / (2 c^2)` whatever the
/// dimension (the linearised Tait law integrated over the depth), the pressure follows
/// `rho0 g (H - z)`, and PID removes the offset. A coarse column (dp = 0.04 m, H = 0.6 m:
/// 11 x 11 x 15 fluid particles, h = sqrt(3) dp). The integral removes the offset at the rate
/// `K_i / c^2 = ki_factor 1e-3 c / h` in 3D as in 2D (measured 0.349/s at ki_factor 1 against
/// 0.351/s predicted, 1.07/s at 3): this column's `c / h` is a third of the 2D default's, so
/// it takes ki_factor 3 to settle within the 4 s run. The bottom layers next to the wall
/// particles carry most of the pressure error (3.9% Tait, 6.7% PID, measured; 2D: 2.3%, 1.3%).
#[test]
fn three_dimensional_column_keeps_the_analytic_offset_and_pid_removes_it() {
    let column = |eos: &str| {
        hydrostatic(&[
            Setting::new("eos.model", eos),
            Setting::new("eos.ki_factor", 3.0),
            Setting::new("case.dimensions", 3),
            Setting::new("case.dp", 0.04),
            Setting::new("case.height", 0.6),
            Setting::new("case.width", 0.44),
            Setting::new("numerics.end_time", 4.0),
        ])
    };
    let (tait, pid) = (column("tait"), column("pid"));
    assert_eq!(tait.status, Status::Ok, "{}", tait.status_reason);
    assert_eq!(pid.status, Status::Ok, "{}", pid.status_reason);
    assert_eq!(tait.particles, 11 * 11 * (15 + 3));
    // c = 10 sqrt(g H): g H / (2 c^2) = 1/200.
    let analytic = 1.0 / 200.0;
    let tait_offset = tait.mean_density_offset.unwrap();
    assert!(
        (tait_offset / analytic - 1.0).abs() < 0.05,
        "3D Tait offset {tait_offset:e}, analytic {analytic:e}"
    );
    let pid_offset = pid.mean_density_offset.unwrap();
    assert!(
        pid_offset.abs() <= 0.1 * tait_offset.abs(),
        "3D PID offset {pid_offset:e} vs Tait {tait_offset:e}"
    );
    for (name, scores, bound) in [("tait", &tait, 0.05), ("pid", &pid, 0.08)] {
        let error = scores.pressure_error.unwrap();
        assert!(error < bound, "3D {name}: pressure error {error}");
    }
}
