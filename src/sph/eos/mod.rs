//! Equations of state, one file per model, chosen by name (`eos.model`).
//!
//! Every model maps a particle's density, density rate and density-error integral to a pressure.
//! A model whose pressure depends on the density rate (`uses_density_rate`) makes the core
//! compute `drho/dt` in a pass of its own before the forces.

pub mod pid;
pub mod tait;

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

    /// Pressures of all particles. One dynamic call per pass; the loop itself is static.
    fn pressures(&self, rho: &[f64], drho: &[f64], integral: &[f64], p: &mut [f64]) {
        for (((p, &rho), &drho), &r) in p.iter_mut().zip(rho).zip(drho).zip(integral) {
            *p = self.pressure(rho, drho, r);
        }
    }
}
