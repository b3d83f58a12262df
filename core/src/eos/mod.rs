//! Equations of state, one file per model, chosen by name (`eos.model`).
//!
//! Every model maps a particle's density, density rate, density-error integral and kernel
//! completeness to a pressure. A model whose pressure depends on the density rate
//! (`uses_density_rate`) makes the core compute `drho/dt` before the forces (or take the previous
//! evaluation's, `numerics.density_rate`); one that reads the kernel completeness
//! (`uses_completeness`) makes the pair pass sum it.
//!
//! Beyond the paper's fixed-gain PID (`pid`), the adaptive-gain variants (issue 7, docs/eos.md):
//! `pid-clamped` (anti-windup by clamping), `pid-conditional` (conditional integration),
//! `pid-leaky` (leaky integration), `pid-scheduled` (gains scheduled on kernel completeness) and
//! `pid-self-tuning` (a run-wide integral gain adapted from the measured error). Each reduces to
//! `pid` exactly when its adaptation is switched off. `pid-levelled` (issue 44) is `pid` whose
//! density diffusion levels the density that carries its pressure, integral included.

/// The methods a variant takes unchanged from its `pid: Pid` field: whether it reads the
/// density rate, and eq. 19's pressure.
macro_rules! pid_pressure {
    () => {
        fn uses_density_rate(&self) -> bool {
            self.pid.uses_density_rate()
        }

        fn derivative_gain(&self) -> f64 {
            self.pid.derivative_gain()
        }

        fn proportional_pressure(&self, rho: f64) -> f64 {
            self.pid.proportional_pressure(rho)
        }

        #[inline(always)]
        fn pressure(&self, local: Local) -> f64 {
            self.pid.pressure(local)
        }
    };
}

pub mod clamped;
pub mod conditional;
pub mod leaky;
pub mod levelled;
pub mod pid;
pub mod scheduled;
pub mod self_tuning;
pub mod tait;

use super::step_stats::StepStats;

pub use clamped::Clamped;
pub use conditional::Conditional;
pub use leaky::Leaky;
pub use levelled::Levelled;
pub use pid::Pid;
pub use scheduled::Scheduled;
pub use self_tuning::SelfTuning;
pub use tait::Tait;

/// What an EOS reads of one particle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Local {
    /// Density rho_i (kg/m^3).
    pub rho: f64,
    /// Density rate (drho/dt)_i (kg/(m^3 s)).
    pub drho: f64,
    /// Density-error integral R_i (kg s/m^3).
    pub integral: f64,
    /// Kernel completeness `sum_j V_j W_ij` (-), 1 in the bulk and for walls.
    pub completeness: f64,
}

/// A barotropic (or controlled) equation of state `p_i = p(rho_i, drho_i/dt, R_i, s_i)`.
pub trait EquationOfState: Send + Sync + std::fmt::Debug {
    /// Whether the pressure depends on `drho/dt` (the derivative term of eq. 16).
    fn uses_density_rate(&self) -> bool;

    /// The largest derivative gain `K_d` (m^2/s) the model applies anywhere: the time step's
    /// diffusive branch bounds `dt` by it. Zero for models without a derivative term.
    fn derivative_gain(&self) -> f64 {
        0.0
    }

    /// Whether the model reads the kernel completeness (the pair pass then sums it).
    fn uses_completeness(&self) -> bool {
        false
    }

    /// Pressure (Pa) of one particle.
    fn pressure(&self, local: Local) -> f64;

    /// The proportional (barotropic) part of the pressure, Tait's eq. 9 of `rho` (Pa): what
    /// Tait-law walls (`eos.walls = tait`) carry under any model.
    fn proportional_pressure(&self, rho: f64) -> f64;

    /// Rate of change of the density-error integral, `dR/dt` (kg/m^3); eq. 20 for PID.
    fn integral_rate(&self, local: Local) -> f64;

    /// The integral after an update, where a model bounds it (anti-windup); unchanged otherwise.
    fn bound_integral(&self, integral: f64) -> f64 {
        integral
    }

    /// The weight `w` of the integral in the density that density diffusion levels, `rho_i +
    /// w R_i` (kg/m^3 per kg s/m^3, i.e. 1/s): 0, the density itself, but for `pid-levelled`
    /// (levelled.rs), whose `w = K_i / c^2` makes the diffused density the one Tait's law
    /// would need for the pressure the density and the integral carry together.
    fn diffused_integral_weight(&self) -> f64 {
        0.0
    }

    /// Adapts run-wide state after each step from the step's statistics (self-tuning gains).
    /// It may change the integral's law (`integral_rate`, `bound_integral`) but never
    /// `pressure`: the step's last stage packs the next evaluation's pressures before the
    /// statistics exist.
    fn adapt(&mut self, _stats: &StepStats, _dt: f64) {}

    /// Run-wide multiplier of the integral gain (1 unless the model adapts it), for output.
    fn gain_scale(&self) -> f64 {
        1.0
    }

    /// Pressures of a run of particles (slices of equal length) into `p`, sequentially: the
    /// caller splits the store into chunks and runs them in parallel, one dynamic call per chunk,
    /// the loop itself static (and vectorised where the model allows).
    fn pressures(
        &self,
        p: &mut [f64],
        rho: &[f64],
        drho: &[f64],
        integral: &[f64],
        completeness: &[f64],
    ) {
        for ((((p, &rho), &drho), &integral), &completeness) in p
            .iter_mut()
            .zip(rho)
            .zip(drho)
            .zip(integral)
            .zip(completeness)
        {
            *p = self.pressure(Local {
                rho,
                drho,
                integral,
                completeness,
            });
        }
    }

    /// Advances a run of particles' integrals, `R_i = base_i + dt dR/dt(rho_i, R_i, s_i)`
    /// (eq. 20), with the rate at the current state; `base` is the current `R` when `None`.
    /// Sequential, like [`EquationOfState::pressures`].
    fn advance_integrals(
        &self,
        integral: &mut [f64],
        base: Option<&[f64]>,
        rho: &[f64],
        drho: &[f64],
        completeness: &[f64],
        dt: f64,
    ) {
        for (k, r) in integral.iter_mut().enumerate() {
            let rate = self.integral_rate(Local {
                rho: rho[k],
                drho: drho[k],
                integral: *r,
                completeness: completeness[k],
            });
            let r0 = base.map_or(*r, |b| b[k]);
            *r = self.bound_integral(r0 + dt * rate);
        }
    }
}
