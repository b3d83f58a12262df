//! Test cases as parameterised data: each builds its initial particles and simulation parameters
//! from a [`Config`], and observes what is particular to it (profiles, probes, fronts) through a
//! [`CaseObserver`].

pub mod dambreak;
pub mod hydrostatic;

use std::path::Path;

use crate::config::{
    CaseConfig, Config, DensityDiffusionModel, EosModel, IntegratorName, ViscosityModel,
};
use crate::error::Result;
use crate::scores::Scores;
use crate::sph::eos::self_tuning::TuningLaw;
use crate::sph::eos::{
    Clamped, Conditional, EquationOfState, Leaky, Pid, Scheduled, SelfTuning, Tait,
};
use crate::sph::viscosity::{Artificial, Laminar};
use crate::sph::{
    cheapest_integrator, DensityDiffusion, Integrator, Particles, SimParams, Simulation, Viscosity,
};

/// What a case observes beyond the common time series and scores.
pub trait CaseObserver: Send {
    /// Extra columns of `timeseries.csv`.
    fn columns(&self) -> Vec<String> {
        Vec::new()
    }

    /// Values of the extra columns for the current state, in the order of `columns`.
    fn sample(&mut self, _sim: &Simulation, _row: &mut Vec<f64>) {}

    /// After every step, for measurements at chosen instants (field snapshots).
    fn after_step(&mut self, _sim: &Simulation, _out: Option<&Path>) -> Result<()> {
        Ok(())
    }

    /// At the end of a run: case scores, and case files into `out` when given.
    fn finish(
        &mut self,
        sim: &mut Simulation,
        scores: &mut Scores,
        out: Option<&Path>,
    ) -> Result<()>;
}

/// A case ready to run.
pub struct Setup {
    pub sim: Simulation,
    pub observer: Box<dyn CaseObserver>,
}

/// Builds the case a configuration names.
pub fn build(config: &Config) -> Result<Setup> {
    match &config.case {
        CaseConfig::Hydrostatic(case) => hydrostatic::build(config, case),
        CaseConfig::Dambreak(case) => dambreak::build(config, case),
    }
}

/// The speed of sound (m/s): `absolute` when positive, else `c_factor sqrt(g height)`.
pub fn sound_speed(absolute: f64, c_factor: f64, gravity: f64, height: f64) -> f64 {
    if absolute > 0.0 {
        absolute
    } else {
        c_factor * (gravity * height).sqrt()
    }
}

/// The speed of sound of a configuration's case (m/s).
pub fn case_sound_speed(config: &Config) -> f64 {
    match &config.case {
        CaseConfig::Hydrostatic(c) => hydrostatic::sound_speed(c),
        CaseConfig::Dambreak(c) => dambreak::sound_speed(c),
    }
}

/// The velocity scale of a configuration's case, `sqrt(g H)` with H the column's height (m/s).
pub fn velocity_scale(config: &Config) -> f64 {
    match &config.case {
        CaseConfig::Hydrostatic(c) => (c.gravity * c.height).sqrt(),
        CaseConfig::Dambreak(c) => (c.gravity * c.column_height).sqrt(),
    }
}

/// The pressure scale of a configuration's case, `rho0 g H` with H the column's height (Pa).
pub fn pressure_scale(config: &Config) -> f64 {
    let v = velocity_scale(config);
    config.eos.rho0 * v * v
}

/// The equation of state of a run, with speed of sound `c` (m/s) and smoothing length `h` (m);
/// the gains follow `eos.gain_scaling` ([`crate::stability::gains`]).
pub fn equation_of_state(config: &Config, c: f64, h: f64) -> Box<dyn EquationOfState> {
    let e = &config.eos;
    let tait = Tait::new(e.rho0, c, e.gamma);
    let (ki, kd) = crate::stability::gains(config);
    let pid = Pid::new(tait, ki, kd);
    match e.model {
        EosModel::Tait => Box::new(tait),
        EosModel::Pid => Box::new(pid),
        EosModel::PidClamped => Box::new(Clamped::new(pid, e.clamp.limit, c)),
        EosModel::PidConditional => Box::new(Conditional::new(
            pid,
            e.conditional.threshold,
            e.conditional.release_rate,
            c,
            h,
        )),
        EosModel::PidLeaky => Box::new(Leaky::new(pid, e.leak.time, c, h)),
        EosModel::PidScheduled => Box::new(Scheduled::new(pid, e.schedule.exponent)),
        EosModel::PidSelfTuning => {
            let t = &e.tuning;
            Box::new(SelfTuning::new(
                pid,
                TuningLaw {
                    rate: t.rate,
                    filter_time: t.filter_time,
                    error_scale: t.error_scale,
                    min: t.min,
                    max: t.max,
                },
            ))
        }
    }
}

/// The density diffusion of a run, with speed of sound `c` (m/s) and smoothing length `h` (m).
pub fn density_diffusion(config: &Config, c: f64, h: f64) -> DensityDiffusion {
    let d = &config.density_diffusion;
    let delta_h_c = d.delta * h * c;
    match d.model {
        DensityDiffusionModel::None => DensityDiffusion::None,
        DensityDiffusionModel::Molteni => DensityDiffusion::Molteni { delta_h_c },
        DensityDiffusionModel::Fourtakas => DensityDiffusion::Fourtakas {
            delta_h_c,
            rho0_over_c2: config.eos.rho0 / (c * c),
        },
    }
}

/// The viscosity model of a run.
pub fn viscosity(config: &Config, c: f64, h: f64) -> Viscosity {
    let v = &config.viscosity;
    match v.model {
        ViscosityModel::None => Viscosity::None,
        ViscosityModel::Artificial => Viscosity::Artificial(Artificial::new(v.alpha, c, h)),
        ViscosityModel::Laminar => Viscosity::Laminar(Laminar::new(v.nu)),
    }
}

/// The integrator a configuration names; `auto` is the symplectic scheme until [`simulation`]
/// resolves it with the run's EOS.
pub fn named_integrator(config: &Config) -> Integrator {
    match config.numerics.integrator {
        IntegratorName::Auto | IntegratorName::Symplectic => Integrator::Symplectic,
        IntegratorName::KickDriftKick => Integrator::KickDriftKick,
        IntegratorName::PaperVerlet => Integrator::PaperVerlet,
    }
}

/// The simulation of a case's particles and parameters with the configured EOS and viscosity;
/// `numerics.integrator = auto` takes [`cheapest_integrator`]'s choice for them.
pub fn simulation(
    config: &Config,
    mut params: SimParams,
    particles: Particles,
    c: f64,
    h: f64,
) -> Simulation {
    let eos = equation_of_state(config, c, h);
    let viscosity = viscosity(config, c, h);
    if config.numerics.integrator == IntegratorName::Auto {
        params.integrator = cheapest_integrator(&params, &*eos, &viscosity);
    }
    Simulation::new(params, particles, eos, viscosity)
}

#[cfg(test)]
mod tests {
    use crate::config::{Config, Setting};
    use crate::sph::Integrator;

    /// `auto` takes one evaluation a step only where a derivative term damps (PID and its
    /// variants with `K_d > 0`) and only while the derivative term's own step limit leaves it
    /// the cheaper per simulated second (up to kd_factor 5.3 at the paper's scaling: its
    /// damping limit is 0.83 against the symplectic's 2); Tait, and PID without its derivative
    /// term, take the symplectic scheme; a named scheme is taken as named.
    #[test]
    fn auto_takes_the_kick_drift_kick_only_with_a_derivative_term_and_while_cheaper() {
        let resolved = |settings: &[Setting]| {
            let config = Config::resolve("dambreak", settings).unwrap();
            super::build(&config).unwrap().sim.params.integrator
        };
        let set = Setting::new;
        assert_eq!(
            resolved(&[]),
            Integrator::KickDriftKick,
            "the default (pid)"
        );
        assert_eq!(
            resolved(&[set("eos.model", "tait")]),
            Integrator::Symplectic
        );
        assert_eq!(
            resolved(&[set("eos.model", "pid-self-tuning")]),
            Integrator::KickDriftKick
        );
        assert_eq!(
            resolved(&[Setting::new("eos.kd_factor", 0.0)]),
            Integrator::Symplectic
        );
        assert_eq!(
            resolved(&[Setting::new("eos.kd_factor", 5.0)]),
            Integrator::KickDriftKick
        );
        assert_eq!(
            resolved(&[Setting::new("eos.kd_factor", 6.0)]),
            Integrator::Symplectic
        );
        assert_eq!(
            resolved(&[
                set("eos.model", "tait"),
                set("numerics.integrator", "kick-drift-kick")
            ]),
            Integrator::KickDriftKick
        );
        assert_eq!(
            resolved(&[set("numerics.integrator", "symplectic")]),
            Integrator::Symplectic
        );
    }
}
