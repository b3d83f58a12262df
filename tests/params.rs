//! The parameter table (`src/config/params.rs`) against the physics: a parameter declared as
//! ignored by a run changes nothing in it, bit for bit, and the same parameter changes the run
//! where it is read (so the check can fail); a study whose runs differ only in ignored
//! parameters says so.

mod common;

use common::pidsph;
use pidsph::config::{Config, Setting};
use pidsph::run::run;
use pidsph::scores::Scores;

/// A short, coarse dam break: free surfaces and a splash within 0.15 s.
fn dambreak(extra: &[Setting]) -> Config {
    let mut s = vec![
        Setting::new("case.dp", 0.05),
        Setting::new("numerics.end_time", 0.15),
        Setting::new("case.field_times", toml::Value::Array(Vec::new())),
    ];
    s.extend_from_slice(extra);
    Config::resolve("dambreak", &s).expect("valid configuration")
}

/// Everything a run measured, as text, so that equality is bit for bit.
fn fingerprint(s: &Scores) -> String {
    format!(
        "{:?} {:?} {:?} {:?} {:?} {} {:?}",
        s.density_error_mean,
        s.density_error_max,
        s.div_rms,
        s.pressure_noise,
        s.front_error,
        s.steps,
        s.mean_density_offset
    )
}

fn measured(config: &Config) -> String {
    fingerprint(&run(config, None, None).expect("run completes"))
}

#[test]
fn a_parameter_its_run_ignores_changes_nothing_and_one_it_reads_does() {
    // (the run's model settings, the parameter, another valid value, a setting under which the
    // run reads it)
    let cases: Vec<(Vec<Setting>, &str, toml::Value, Setting)> = vec![
        (
            vec![Setting::new("eos.model", "tait")],
            "eos.ki_factor",
            3.0.into(),
            Setting::new("eos.model", "pid"),
        ),
        (
            vec![Setting::new("eos.model", "tait")],
            "eos.kd_factor",
            3.0.into(),
            Setting::new("eos.model", "pid"),
        ),
        (
            vec![Setting::new("eos.model", "pid")],
            "eos.leak.time",
            2.0.into(),
            Setting::new("eos.model", "pid-leaky"),
        ),
        (
            vec![Setting::new("eos.model", "pid")],
            "eos.schedule.exponent",
            8.0.into(),
            Setting::new("eos.model", "pid-scheduled"),
        ),
        (
            vec![Setting::new("eos.model", "pid")],
            "eos.clamp.limit",
            1e-4.into(),
            Setting::new("eos.model", "pid-clamped"),
        ),
        (
            vec![Setting::new("viscosity.model", "laminar")],
            "viscosity.alpha",
            0.5.into(),
            Setting::new("viscosity.model", "artificial"),
        ),
        (
            vec![Setting::new("viscosity.model", "artificial")],
            "viscosity.nu",
            0.05.into(),
            Setting::new("viscosity.model", "laminar"),
        ),
        (
            vec![Setting::new("density_diffusion.model", "none")],
            "density_diffusion.delta",
            0.5.into(),
            Setting::new("density_diffusion.model", "fourtakas"),
        ),
        (
            vec![Setting::new("case.sound_speed", 80.0)],
            "case.c_factor",
            15.0.into(),
            Setting::new("case.sound_speed", 0.0),
        ),
    ];
    for (models, path, value, reading) in cases {
        let base = dambreak(&models);
        let param = pidsph::config::param_of("dambreak", path).expect("declared");
        assert!(
            !param.is_read_by(&base),
            "{path}: the table says this run reads it"
        );
        let mut changed = models.clone();
        changed.push(Setting::new(path, value.clone()));
        assert_eq!(
            measured(&base),
            measured(&dambreak(&changed)),
            "{path} changed a run that the table says ignores it"
        );
        // Where it is read, the same change shows.
        let mut read = models.clone();
        read.push(reading.clone());
        let read_base = dambreak(&read);
        assert!(param.is_read_by(&read_base), "{path}: not read");
        read.push(Setting::new(path, value));
        assert_ne!(
            measured(&read_base),
            measured(&dambreak(&read)),
            "{path} changed nothing where it is read"
        );
    }
}

/// The README's first study runs Tait at two integral gains: the dry run says they are the
/// same physics under two run ids, and names the parameter.
#[test]
fn a_study_of_runs_that_differ_only_where_none_reads_says_so() {
    let (code, stdout, stderr) = pidsph(&["run", "studies/quick.toml", "--dry-run"]);
    assert_eq!(code, 0, "{stderr}");
    let line = stdout
        .lines()
        .find(|l| l.contains("same physics"))
        .unwrap_or_else(|| panic!("no same-physics line: {stdout}"));
    assert!(line.contains("eos.ki_factor"), "{line}");
    // The two Tait runs, not the PID ones.
    let tait: Vec<&str> = stdout
        .lines()
        .filter(|l| l.contains("eos.model=\"tait\""))
        .filter_map(|l| l.split_whitespace().nth(1))
        .collect();
    assert_eq!(tait.len(), 2, "{stdout}");
    for id in tait {
        assert!(line.contains(id), "{id}: {line}");
    }
}
