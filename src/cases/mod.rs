//! Test cases as parameterised data: each builds its initial particles and simulation parameters
//! from a [`Config`], and observes what is particular to it (profiles, probes, fronts) through a
//! [`CaseObserver`]. This file names the cases and builds the one a configuration asks for; what
//! they share is in `setup.rs`, below them.

pub mod dambreak;
pub mod hydrostatic;
pub mod instruments;
pub mod lobovsky;
pub mod measured;
mod setup;
pub mod spheric2;

use crate::config::{CaseConfig, Config};
use crate::error::Result;

pub use setup::{push_with_state, run_params, simulation, CaseObserver, Domain, Setup};

/// Builds the case a configuration names, in `D` dimensions, which must be the
/// configuration's `case.dimensions` (callers dispatch on [`CaseConfig::dimensions`]).
pub fn build<const D: usize>(config: &Config) -> Result<Setup<D>> {
    let asked = config.case.dimensions();
    if asked != D {
        return Err(crate::input_error!(
            "case.dimensions = {asked}, but a {D}D build was asked for (a caller that does not dispatch on the dimension)"
        ));
    }
    match &config.case {
        CaseConfig::Hydrostatic(case) => hydrostatic::build(config, case),
        CaseConfig::Dambreak(case) => dambreak::build(config, case),
    }
}

/// The particles a configuration's case builds and its time step's bounds: eq. 12's `CFL h / c`
/// and the diffusive branch (s), in whichever dimension it asks for (the case is built).
pub fn time_step_bounds(config: &Config) -> Result<(usize, f64, f64)> {
    fn of<const D: usize>(config: &Config) -> Result<(usize, f64, f64)> {
        let sim = build::<D>(config)?.sim;
        Ok((sim.particles().len(), sim.dt_cap(), sim.dt_diffusive()))
    }
    match config.case.dimensions() {
        3 => of::<3>(config),
        _ => of::<2>(config),
    }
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
            super::build::<2>(&config).unwrap().sim.params.integrator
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
        // The case: at CFL 0.5 the kick-drift-kick is past its acoustic limit.
        assert_eq!(
            resolved(&[
                Setting::new("case.dp", 0.04),
                Setting::new("numerics.cfl", 0.5)
            ]),
            Integrator::Symplectic
        );
    }

    /// The resolved configuration names the scheme `auto` took: in `config.toml`'s text and so
    /// in the run id, which equals that of naming the scheme; the reason is kept for messages.
    #[test]
    fn the_resolved_configuration_names_the_scheme_taken() {
        let auto = Config::resolve("dambreak", &[]).unwrap();
        assert!(
            auto.to_toml().contains("integrator = \"kick-drift-kick\""),
            "{}",
            auto.to_toml()
        );
        let named = Config::resolve(
            "dambreak",
            &[Setting::new("numerics.integrator", "kick-drift-kick")],
        )
        .unwrap();
        assert_eq!(auto.run_id(), named.run_id());
        let note = auto.integrator_note().unwrap();
        assert!(note.starts_with("auto: kick-drift-kick"), "{note}");
        assert_eq!(
            named.integrator_note(),
            None,
            "a named scheme inside its limits"
        );
        let fast = Config::resolve(
            "dambreak",
            &[
                Setting::new("numerics.integrator", "kick-drift-kick"),
                Setting::new("numerics.cfl", 0.5),
            ],
        )
        .unwrap();
        let warning = fast.integrator_note().unwrap();
        assert!(warning.starts_with("warning:"), "{warning}");
    }
}
