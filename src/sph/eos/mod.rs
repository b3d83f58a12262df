//! Equations of state, one file per model, chosen by name (`eos.model`).
//!
//! Every model maps a particle's density, density rate and density-error integral to a pressure.
//! A model whose pressure depends on the density rate (`uses_density_rate`) makes the core
//! compute `drho/dt` in a pass of its own before the forces.

pub mod pid;
pub mod tait;

use rayon::prelude::*;

use super::MIN_LEN;

pub use pid::Pid;
pub use tait::Tait;

/// A barotropic (or controlled) equation of state `p_i = p(rho_i, drho_i/dt, R_i)`.
pub trait EquationOfState: Send + Sync + std::fmt::Debug {
    /// The name by which `eos.model` selects this model.
    fn name(&self) -> &'static str;

    /// Whether the pressure depends on `drho/dt` (the derivative term of eq. 16).
    fn uses_density_rate(&self) -> bool;

    /// Pressure (Pa) from density `rho` (kg/m^3), density rate `drho` (kg/(m^3 s)) and
    /// density-error integral `integral` (kg s/m^3).
    fn pressure(&self, rho: f64, drho: f64, integral: f64) -> f64;

    /// Rate of change of the density-error integral, `dR/dt` (kg/m^3); eq. 20 for PID.
    fn integral_rate(&self, rho: f64, integral: f64) -> f64;

    /// Pressures of all particles, in parallel. One dynamic call per pass; the loop is static.
    fn pressures(&self, rho: &[f64], drho: &[f64], integral: &[f64], p: &mut [f64]) {
        (p, rho, drho, integral)
            .into_par_iter()
            .with_min_len(MIN_LEN)
            .for_each(|(p, &rho, &drho, &r)| *p = self.pressure(rho, drho, r));
    }

    /// Advances every particle's integral, `R_i = base_i + dt dR/dt(rho_i, R_i)` (eq. 20), with
    /// the rate at the current `rho_i` and `R_i`; `base` is the current `R` when `None`.
    fn advance_integrals(&self, integral: &mut [f64], base: Option<&[f64]>, rho: &[f64], dt: f64) {
        match base {
            None => (integral, rho)
                .into_par_iter()
                .with_min_len(MIN_LEN)
                .for_each(|(r, &rho)| *r += dt * self.integral_rate(rho, *r)),
            Some(base) => (integral, base, rho)
                .into_par_iter()
                .with_min_len(MIN_LEN)
                .for_each(|(r, &r0, &rho)| *r = r0 + dt * self.integral_rate(rho, *r)),
        }
    }
}
