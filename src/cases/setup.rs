//! What every case is made of: the observer of what is particular to it ([`CaseObserver`]), a
//! case ready to run ([`Setup`]), and the steps each case's builder shares (its particles'
//! initial state, the run's parameters from its geometry, the simulation).

use std::path::Path;

use crate::config::{Config, DensityRateName};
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

/// The case's axis (0: x along, 1: y up, 2: across, as the keys of probes, gauges and boxes
/// name them) of the particles' axis `d`: the particles' are (x, y) in 2D and (x, y across,
/// z up) in 3D.
pub fn case_axis<const D: usize>(d: usize) -> usize {
    match d {
        0 => 0,
        _ if d == D - 1 => 1,
        _ => 2,
    }
}
