//! PID equation of state, paper eq. 16/19-20 (Havasi-Tóth), gains per eq. 18 corrected in
//! NOTES.md erratum 3:
//!
//! `p_i = Tait(rho_i) + K_i R_i + K_d (drho/dt)_i`, with `R_i^{n+1} = R_i^n + dt (rho_i^n - rho0)`,
//! `K_i = ki_factor * 1e-3 c^3 / h` (m^2/s^3) and `K_d = kd_factor * c h` (m^2/s).
//! The proportional part is Tait's equation (eq. 9) itself. The adaptive variants in the
//! sibling files are built on this one.

use super::{EquationOfState, Local, Tait};

/// The paper's default integral gain, eq. 18: `K_i = 1e-3 c^3 / h` (m^2/s^3).
pub fn default_ki(c: f64, h: f64) -> f64 {
    1e-3 * c * c * c / h
}

/// The paper's default derivative gain, eq. 18: `K_d = c h` (m^2/s).
pub fn default_kd(c: f64, h: f64) -> f64 {
    c * h
}

/// Tait plus an integral and a derivative term on the density error.
#[derive(Debug, Clone, Copy)]
pub struct Pid {
    pub tait: Tait,
    /// Integral gain K_i (m^2/s^3).
    pub ki: f64,
    /// Derivative gain K_d (m^2/s).
    pub kd: f64,
}

impl Pid {
    pub fn new(tait: Tait, ki: f64, kd: f64) -> Self {
        Self { tait, ki, kd }
    }

    /// Eq. 19 with the integral and derivative terms weighted by `w` (1 for the paper's).
    #[inline(always)]
    pub fn weighted_pressure(&self, local: Local, w: f64) -> f64 {
        // Summed in eq. 19's order, so that `w = 1` gives `pressure` bit for bit.
        self.tait.pressure_of(local.rho) + w * self.ki * local.integral + w * self.kd * local.drho
    }

    /// The density error `rho - rho0` (kg/m^3), the integrand of eq. 20.
    #[inline(always)]
    pub fn error(&self, rho: f64) -> f64 {
        rho - self.tait.rho0
    }
}

impl EquationOfState for Pid {
    fn uses_density_rate(&self) -> bool {
        self.kd != 0.0
    }

    fn derivative_gain(&self) -> f64 {
        self.kd
    }

    fn proportional_pressure(&self, rho: f64) -> f64 {
        self.tait.pressure_of(rho)
    }

    /// Eq. 19.
    #[inline(always)]
    fn pressure(&self, local: Local) -> f64 {
        self.tait.pressure_of(local.rho) + self.ki * local.integral + self.kd * local.drho
    }

    /// Eq. 20: `dR/dt = rho - rho0`.
    #[inline(always)]
    fn integral_rate(&self, local: Local) -> f64 {
        self.error(local.rho)
    }
}
