//! The adaptive-gain PID variants (issue 7) and the linear stability prediction against
//! simulation: each variant is the paper's PID when its adaptation is switched off, does
//! something when it is on, and the predicted stability boundary separates columns that settle
//! from columns that do not.

use pidsph::config::{Config, Setting, EOS_NAMES};
use pidsph::run::run;
use pidsph::scores::{Scores, Status};
use pidsph::sph::eos::Local;
use pidsph::sph::StepStats;
use pidsph::stability::predict;

fn simulate(case: &str, settings: &[Setting]) -> Scores {
    let config = Config::resolve(case, settings).expect("valid configuration");
    let scores = run(&config, None, None).expect("run completes");
    assert_eq!(scores.status, Status::Ok, "{}", scores.status_reason);
    scores
}

/// A short, coarse dam break: free surfaces, a splash and an impact within 0.5 s.
fn dambreak(extra: &[Setting]) -> Vec<Setting> {
    let mut s = vec![
        Setting::new("case.dp", 0.04),
        Setting::new("numerics.end_time", 0.5),
        Setting::new("case.field_times", toml::Value::Array(Vec::new())),
    ];
    s.extend_from_slice(extra);
    s
}

/// The scores that must agree to round-off.
fn fingerprint(s: &Scores) -> [f64; 5] {
    [
        s.mean_density_offset.unwrap_or(f64::NAN),
        s.density_error_mean.unwrap_or(f64::NAN),
        s.density_error_max.unwrap_or(f64::NAN),
        s.div_rms.unwrap_or(f64::NAN),
        s.density_oscillation.unwrap_or(f64::NAN),
    ]
}

fn assert_same(a: &Scores, b: &Scores, what: &str) {
    for (x, y) in fingerprint(a).iter().zip(fingerprint(b)) {
        assert!(
            (x - y).abs() <= 1e-12 * x.abs().max(y.abs()),
            "{what}: {:?} vs {:?}",
            fingerprint(a),
            fingerprint(b)
        );
    }
    assert_eq!(a.steps, b.steps, "{what}: steps");
}

/// Each variant with its adaptation switched off, and with it on.
fn variants() -> Vec<(&'static str, Vec<Setting>, Vec<Setting>)> {
    vec![
        (
            "pid-clamped",
            vec![Setting::new("eos.clamp.limit", 1e12)],
            vec![Setting::new("eos.clamp.limit", 1e-4)],
        ),
        (
            "pid-conditional",
            vec![Setting::new("eos.conditional.threshold", 0.0)],
            vec![Setting::new("eos.conditional.threshold", 0.9)],
        ),
        (
            "pid-leaky",
            vec![Setting::new("eos.leak.time", 1e300)],
            vec![Setting::new("eos.leak.time", 100.0)],
        ),
        (
            "pid-scheduled",
            vec![Setting::new("eos.schedule.exponent", 0.0)],
            vec![Setting::new("eos.schedule.exponent", 2.0)],
        ),
        (
            "pid-self-tuning",
            vec![Setting::new("eos.tuning.rate", 0.0)],
            vec![Setting::new("eos.tuning.rate", 5.0)],
        ),
        // Without diffusion there is nothing to level. With it the change here mixes the
        // diffusion's own; the levelling alone against `pid` with the same diffusion is
        // tests/hydrostatic.rs' levelled_diffusion_keeps_a_pid_column_hydrostatic_...
        (
            "pid-levelled",
            vec![Setting::new("density_diffusion.model", "none")],
            vec![Setting::new("density_diffusion.model", "fourtakas")],
        ),
    ]
}

#[test]
fn every_variant_is_pid_when_its_adaptation_is_off_and_differs_when_on() {
    let pid = simulate("dambreak", &dambreak(&[Setting::new("eos.model", "pid")]));
    let column_pid = simulate("hydrostatic", &[Setting::new("eos.model", "pid")]);
    for (model, off, on) in variants() {
        let with = |extra: &[Setting]| {
            let mut s = vec![Setting::new("eos.model", model)];
            s.extend_from_slice(extra);
            s
        };
        let switched_off = simulate("dambreak", &dambreak(&with(&off)));
        assert_same(
            &pid,
            &switched_off,
            &format!("{model} switched off, dam break"),
        );
        let column_off = simulate("hydrostatic", &with(&off));
        assert_same(
            &column_pid,
            &column_off,
            &format!("{model} switched off, column"),
        );
        // Switched on, the variant changes the flow beyond round-off (which is 1e-12 here).
        let switched_on = simulate("dambreak", &dambreak(&with(&on)));
        let change = fingerprint(&switched_on)
            .iter()
            .zip(fingerprint(&pid))
            .map(|(a, b)| (a - b).abs() / a.abs().max(b.abs()))
            .fold(0.0, f64::max);
        assert!(
            change > 1e-4,
            "{model} switched on changed the scores by {change:e} only"
        );
    }
}

/// The default column (H/h = 35) with K_i below and above the lowest mode's predicted limit:
/// below it the column settles, above it the mean density keeps swinging.
#[test]
fn linear_prediction_separates_settling_from_sloshing_columns() {
    let at = |scaling: &str, ki: f64| {
        vec![
            Setting::new("eos.model", "pid"),
            Setting::new("eos.gain_scaling", scaling),
            Setting::new("eos.ki_factor", ki),
        ]
    };
    for (ki, stable) in [(0.4, true), (3.0, false)] {
        let settings = at("critical", ki);
        let config = Config::resolve("hydrostatic", &settings).expect("valid");
        assert_eq!(predict(&config).stable(), stable, "prediction at {ki}");
        let scores = simulate("hydrostatic", &settings);
        let oscillation = scores.density_oscillation.expect("scored");
        assert_eq!(
            oscillation < 1e-4,
            stable,
            "K_i = {ki} x critical: density_oscillation {oscillation:e}"
        );
    }
}

/// The core packs the next evaluation's pressures before a step's statistics exist, so `adapt`
/// must leave every model's pressure law alone (it may change the integral's law: the
/// self-tuning gain must move here, or the test would not adapt anything).
#[test]
fn adapting_never_changes_a_pressure() {
    let locals: Vec<Local> = (0..40)
        .map(|k| {
            let s = k as f64 / 40.0;
            Local {
                rho: 1000.0 * (0.98 + 0.04 * s),
                drho: 300.0 * (s - 0.5),
                integral: 0.05 * (0.5 - s),
                completeness: 0.6 + 0.5 * s,
            }
        })
        .collect();
    for &name in EOS_NAMES {
        let config = Config::resolve(
            "hydrostatic",
            &[
                Setting::new("eos.model", name),
                Setting::new("eos.tuning.rate", 5.0),
            ],
        )
        .expect("valid configuration");
        let mut eos = config.equation_of_state(30.0, 0.014);
        let before: Vec<(f64, f64)> = locals
            .iter()
            .map(|&l| (eos.pressure(l), eos.integral_rate(l)))
            .collect();
        for step in 0..2000 {
            let t = step as f64 * 1e-3;
            let stats = StepStats {
                mean_density: 1.0 + 2e-3 + 1e-3 * (40.0 * t).sin(),
                density_error_mean: 3e-3,
                density_error_max: 2e-2,
                div_rms: 0.5,
                ..Default::default()
            };
            eos.adapt(&stats, 1e-3);
        }
        let mut rate_changed = false;
        for (&l, &(p, rate)) in locals.iter().zip(&before) {
            assert_eq!(
                eos.pressure(l).to_bits(),
                p.to_bits(),
                "{name}: pressure of {l:?}"
            );
            rate_changed |= eos.integral_rate(l) != rate;
        }
        assert_eq!(
            rate_changed,
            name == "pid-self-tuning",
            "{name}: whether adapting changed the integral's rate"
        );
    }
}
