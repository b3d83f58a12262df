//! Where the equations of state are listed. Each model of `core/src/eos/` is one entry here:
//! its name (the value of `eos.model`), its meaning, its own parameters (declared once, with
//! unit, default, range and meaning, and read by runs of it alone), whether it is a controller
//! on the density error (it reads the gains), how a run builds it, and what it changes in the
//! lowest mode's linear law (`pidsph stability`). The list [`EQUATIONS_OF_STATE`] is the one
//! registration: `eos.model`'s valid values, `pidsph list`, `simulate --help`,
//! docs/parameters.md, the parameter table and the stability prediction all read it
//! (docs/extending.md walks through adding one).

use super::declaration::{above, at_least, closed, open_closed, param, same, Param, Reader};
use super::model_name::{ModelList, ModelName};
use super::types::{Config, EosModel, EosModels};
use crate::sph::eos::self_tuning::TuningLaw;
use crate::sph::eos::{
    Clamped, Conditional, EquationOfState, Leaky, Levelled, Pid, Scheduled, SelfTuning, Tait,
};

/// One equation of state.
pub struct EosEntry {
    /// The value of `eos.model` that selects it.
    pub name: &'static str,
    /// What it is, in a line, with its equation or file.
    pub meaning: &'static str,
    /// A controller on the density error: it reads the gains (`eos.ki_factor`,
    /// `eos.kd_factor`, `eos.gain_scaling`) and has an integral.
    pub controlled: bool,
    /// `eos.start = equilibrium` (`R = p / K_i`) is its equilibrium: its integral law is
    /// eq. 20's alone.
    pub starts_at_equilibrium: bool,
    /// Its own parameters, read by its runs alone ([`Reader::EosModel`]).
    pub parameters: &'static [Param],
    /// The run's EOS from the configuration and the run's Tait, PID and scales.
    pub build: fn(&Config, &Base) -> Box<dyn EquationOfState>,
    /// What it changes in the linearised eq. 19-20 (docs/stability.md).
    pub linear: fn(&Config, &Base) -> LinearLaw,
}

/// What every model is built from: the run's Tait (eq. 9), its PID (eq. 19-20 at the run's
/// gains), the speed of sound `c` (m/s) and the smoothing length `h` (m).
pub struct Base {
    pub tait: Tait,
    pub pid: Pid,
    pub c: f64,
    pub h: f64,
}

/// A model's changes to PID's linear law of the lowest mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearLaw {
    /// The largest multiple of `K_i` the model may apply.
    pub ki_multiplier: f64,
    /// The rate at which the integral forgets (1/s).
    pub leak_rate: f64,
    /// Whether the density diffusion levels `rho + K_i R / c^2` (1) or `rho` (0).
    pub levelled: bool,
}

impl LinearLaw {
    /// Eq. 19-20 as they are.
    pub const PID: LinearLaw = LinearLaw {
        ki_multiplier: 1.0,
        leak_rate: 0.0,
        levelled: false,
    };
}

fn as_pid(_: &Config, _: &Base) -> LinearLaw {
    LinearLaw::PID
}

/// Every equation of state, in the order `pidsph list` and the docs show them.
pub const EQUATIONS_OF_STATE: &[EosEntry] = &[
    TAIT,
    PID,
    CLAMPED,
    CONDITIONAL,
    LEAKY,
    SCHEDULED,
    SELF_TUNING,
    LEVELLED,
];

/// The names of [`EQUATIONS_OF_STATE`], in order.
pub const EOS_NAMES: &[&str] = &names::<{ EQUATIONS_OF_STATE.len() }>();

const fn names<const N: usize>() -> [&'static str; N] {
    let mut out = [""; N];
    let mut i = 0;
    while i < N {
        out[i] = EQUATIONS_OF_STATE[i].name;
        i += 1;
    }
    out
}

const TAIT: EosEntry = EosEntry {
    name: "tait",
    meaning: "Tait's equation, eq. 9 (core/src/eos/tait.rs)",
    controlled: false,
    starts_at_equilibrium: false,
    parameters: &[],
    build: |_, b| Box::new(b.tait),
    linear: as_pid,
};

const PID: EosEntry = EosEntry {
    name: "pid",
    meaning: "Tait plus integral and derivative terms on the density error, eq. 19-20 (core/src/eos/pid.rs)",
    controlled: true,
    starts_at_equilibrium: true,
    parameters: &[],
    build: |_, b| Box::new(b.pid),
    linear: as_pid,
};

const CLAMPED: EosEntry = EosEntry {
    name: "pid-clamped",
    meaning:
        "PID with the integral clamped after every update (anti-windup; core/src/eos/clamped.rs)",
    controlled: true,
    starts_at_equilibrium: false,
    parameters: &[param(
        "eos.clamp.limit",
        "rho0 c^2",
        same("0.02"),
        above(0.0),
        Reader::EosModel,
        "pid-clamped: bound on |K_i R|; the integral is clamped to it after every update",
    )],
    build: |config, b| Box::new(Clamped::new(b.pid, config.eos.clamp.limit, b.c)),
    linear: as_pid,
};

const CONDITIONAL: EosEntry = EosEntry {
    name: "pid-conditional",
    meaning: "PID integrating only where the kernel support is complete (core/src/eos/conditional.rs)",
    controlled: true,
    starts_at_equilibrium: false,
    parameters: &[
        param(
            "eos.conditional.threshold",
            "-",
            same("0.9"),
            closed(0.0, 1.0),
            Reader::EosModel,
            "pid-conditional: kernel completeness below which the integral stops accumulating (0: always, as pid)",
        ),
        param(
            "eos.conditional.release_rate",
            "c/h",
            same("0.01"),
            closed(0.0, 1.0).noted(" (units of c/h; a step is CFL h/c)"),
            Reader::EosModel,
            "pid-conditional: decay rate of the integral below the threshold (0: held)",
        ),
    ],
    build: |config, b| {
        let e = &config.eos.conditional;
        Box::new(Conditional::new(
            b.pid,
            e.threshold,
            e.release_rate,
            b.c,
            b.h,
        ))
    },
    linear: as_pid,
};

const LEAKY: EosEntry = EosEntry {
    name: "pid-leaky",
    meaning: "PID with a forgetting integral (core/src/eos/leaky.rs)",
    controlled: true,
    starts_at_equilibrium: false,
    parameters: &[param(
        "eos.leak.time",
        "h/c",
        same("1000.0"),
        at_least(1.0).noted(" (units of h/c; a step is CFL h/c)"),
        Reader::EosModel,
        "pid-leaky: time constant of the integral's forgetting, >= 1",
    )],
    build: |config, b| Box::new(Leaky::new(b.pid, config.eos.leak.time, b.c, b.h)),
    linear: |config, b| LinearLaw {
        leak_rate: b.c / (config.eos.leak.time * b.h),
        ..LinearLaw::PID
    },
};

const SCHEDULED: EosEntry = EosEntry {
    name: "pid-scheduled",
    meaning: "PID with gains weighted by kernel completeness (core/src/eos/scheduled.rs)",
    controlled: true,
    starts_at_equilibrium: false,
    parameters: &[param(
        "eos.schedule.exponent",
        "-",
        same("2.0"),
        at_least(0.0),
        Reader::EosModel,
        "pid-scheduled: the control terms are weighted by min(completeness, 1)^exponent (0: as pid)",
    )],
    build: |config, b| Box::new(Scheduled::new(b.pid, config.eos.schedule.exponent)),
    linear: as_pid,
};

const SELF_TUNING: EosEntry = EosEntry {
    name: "pid-self-tuning",
    meaning: "PID with a run-wide integral gain adapted from the measured error (core/src/eos/self_tuning.rs)",
    controlled: true,
    starts_at_equilibrium: false,
    parameters: &[
        param(
            "eos.tuning.rate",
            "1/s",
            same("2.0"),
            at_least(0.0),
            Reader::EosModel,
            "pid-self-tuning: adaptation rate of ln g, the integral gain's multiplier (0: as pid)",
        ),
        param(
            "eos.tuning.filter_time",
            "s",
            same("0.1"),
            above(0.0),
            Reader::EosModel,
            "pid-self-tuning: time constant of the filters splitting the mean density error into offset and oscillation",
        ),
        param(
            "eos.tuning.error_scale",
            "-",
            same("0.0001"),
            above(0.0),
            Reader::EosModel,
            "pid-self-tuning: density error at which the adaptation saturates",
        ),
        param(
            "eos.tuning.min",
            "-",
            same("0.1"),
            open_closed(0.0, 1.0),
            Reader::EosModel,
            "pid-self-tuning: smallest multiplier g",
        ),
        param(
            "eos.tuning.max",
            "-",
            same("10.0"),
            at_least(1.0),
            Reader::EosModel,
            "pid-self-tuning: largest multiplier g",
        ),
    ],
    build: |config, b| {
        let t = &config.eos.tuning;
        Box::new(SelfTuning::new(
            b.pid,
            TuningLaw {
                rate: t.rate,
                filter_time: t.filter_time,
                error_scale: t.error_scale,
                min: t.min,
                max: t.max,
            },
        ))
    },
    // The prediction takes the largest gain the adaptation may reach.
    linear: |config, _| LinearLaw {
        ki_multiplier: if config.eos.tuning.rate > 0.0 {
            config.eos.tuning.max
        } else {
            1.0
        },
        ..LinearLaw::PID
    },
};

const LEVELLED: EosEntry = EosEntry {
    name: "pid-levelled",
    meaning: "PID whose density diffusion levels rho + K_i R / c^2, the density that carries its pressure (issue 44; core/src/eos/levelled.rs)",
    controlled: true,
    starts_at_equilibrium: true,
    parameters: &[],
    build: |config, b| {
        let diffused = config.density_diffusion.model.diffuses();
        Box::new(Levelled::new(b.pid, b.c, diffused))
    },
    linear: |_, _| LinearLaw {
        levelled: true,
        ..LinearLaw::PID
    },
};

impl ModelList for EosModels {
    const NAMES: &'static [&'static str] = EOS_NAMES;
}

/// `eos.model` ([`EosModel`]): one of [`EQUATIONS_OF_STATE`], written as its name.
impl ModelName<EosModels> {
    /// Eq. 19-20 as they are (`pid`).
    pub fn pid() -> Self {
        EosModel::named(EQUATIONS_OF_STATE[1].name).expect("listed")
    }

    /// Its entry in the list.
    pub fn entry(self) -> &'static EosEntry {
        EQUATIONS_OF_STATE
            .iter()
            .find(|e| e.name == self.name())
            .expect("a name is checked against the list when it is read")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::{Deserialize, Serialize};

    /// Names are unique, `pid` is where [`EosModel::pid`] takes it, and every model's own
    /// parameter lies under `eos.` and belongs to it alone.
    #[test]
    fn the_list_is_consistent() {
        for (i, e) in EQUATIONS_OF_STATE.iter().enumerate() {
            assert_eq!(EOS_NAMES[i], e.name);
            assert_eq!(EOS_NAMES.iter().filter(|&&n| n == e.name).count(), 1);
            for p in e.parameters {
                assert!(p.path.starts_with("eos."), "{}", p.path);
                assert!(matches!(p.reader, Reader::EosModel), "{}", p.path);
                let owners = EQUATIONS_OF_STATE
                    .iter()
                    .filter(|o| o.parameters.iter().any(|q| q.path == p.path))
                    .count();
                assert_eq!(owners, 1, "{}", p.path);
            }
        }
        assert_eq!(EosModel::pid().name(), "pid");
        assert!(!EQUATIONS_OF_STATE[0].controlled);
    }

    /// The name round-trips through TOML, as the run id's canonical text needs, and an
    /// unknown one is refused with the valid names.
    #[test]
    fn a_model_is_written_as_its_name() {
        #[derive(Serialize, Deserialize)]
        struct T {
            model: EosModel,
        }
        for &name in EOS_NAMES {
            let text = format!("model = \"{name}\"\n");
            let t: T = toml::from_str(&text).expect("listed");
            assert_eq!(t.model.name(), name);
            assert_eq!(toml::to_string(&t).expect("writes"), text);
        }
        let e = toml::from_str::<T>("model = \"pdi\"")
            .err()
            .expect("refused");
        let message = e.to_string();
        assert!(message.contains("unknown variant `pdi`"), "{message}");
        assert!(message.contains("pid-levelled"), "{message}");
    }
}
