//! Test cases as parameterised data: each builds its initial particles and simulation parameters
//! from a [`Config`], and observes what is particular to it (profiles, probes, fronts) through a
//! [`CaseObserver`].

pub mod dambreak;
pub mod hydrostatic;
pub mod lobovsky;
pub mod measured;
pub mod spheric2;

use std::path::Path;

use crate::config::{CaseConfig, Config, DensityRateName};
use crate::error::Result;
use crate::scores::Scores;
use crate::sph::{Bounds, Particles, Periodicity, SimParams, Simulation};

/// What a case observes beyond the common time series and scores, in `D` dimensions.
pub trait CaseObserver<const D: usize>: Send {
    /// Extra columns of `timeseries.csv`.
    fn columns(&self) -> Vec<String> {
        Vec::new()
    }

    /// Values of the extra columns for the current state, in the order of `columns`.
    fn sample(&mut self, _sim: &Simulation<D>, _row: &mut Vec<f64>) {}

    /// After every step, for measurements at chosen instants (field snapshots).
    fn after_step(&mut self, _sim: &Simulation<D>, _out: Option<&Path>) -> Result<()> {
        Ok(())
    }

    /// At the end of a run: case scores, and case files into `out` when given.
    fn finish(
        &mut self,
        sim: &mut Simulation<D>,
        scores: &mut Scores,
        out: Option<&Path>,
    ) -> Result<()>;
}

/// A case ready to run.
pub struct Setup<const D: usize> {
    pub sim: Simulation<D>,
    pub observer: Box<dyn CaseObserver<D>>,
}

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

/// Appends a particle at rest at `r` with its initial `(density, integral)`
/// ([`Config::initial_state`]).
pub fn push_with_state<const D: usize>(
    particles: &mut Particles<D>,
    r: [f64; D],
    state: (f64, f64),
    fluid: bool,
) {
    particles.push(r, state.0, fluid);
    if let Some(integral) = particles.integral.last_mut() {
        *integral = state.1;
    }
}

/// What a case's geometry sets of its run's parameters; the rest comes from the configuration
/// ([`run_params`]).
pub struct Domain<const D: usize> {
    /// Gravity's magnitude (m/s^2), down the last axis, and the time it ramps in over (s).
    pub gravity: f64,
    pub gravity_ramp: f64,
    /// A symmetric floor's height, where the case has one (m).
    pub mirror_floor: Option<f64>,
    pub periodicity: Periodicity<D>,
    pub bounds: Bounds<D>,
}

/// The run's resolved parameters for particles of spacing `dp` in `domain`: the smoothing
/// length, mass and speed of sound of the configuration, its numerics, walls' law, diffusion
/// and integrator.
pub fn run_params<const D: usize>(config: &Config, dp: f64, domain: Domain<D>) -> SimParams<D> {
    let h = config.h();
    let c = config.case.sound_speed();
    let rho0 = config.eos.rho0;
    let mut gravity = [0.0; D];
    gravity[D - 1] = -domain.gravity;
    SimParams {
        h,
        mass: rho0 * dp.powi(D as i32),
        rho0,
        sound_speed: c,
        gravity,
        gravity_ramp: domain.gravity_ramp,
        cfl: config.numerics.cfl,
        diffusive_cfl: config.numerics.diffusive_cfl,
        skin: config.numerics.neighbour_skin * h,
        max_skin: config.numerics.max_neighbour_skin * h,
        integrator: config.integrator(),
        walls: config.eos.walls.model(),
        diffusion: config.density_diffusion(c, h),
        lagged_density_rate: config.numerics.density_rate == DensityRateName::Previous,
        mirror_floor: domain.mirror_floor,
        periodicity: domain.periodicity,
        bounds: domain.bounds,
    }
}

/// The simulation of a case's particles and parameters (their integrator from
/// [`Config::integrator`]) with the configured EOS and viscosity.
pub fn simulation<const D: usize>(
    config: &Config,
    params: SimParams<D>,
    particles: Particles<D>,
    c: f64,
    h: f64,
) -> Simulation<D> {
    let eos = config.equation_of_state(c, h);
    let viscosity = config.viscosity(c, h);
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
