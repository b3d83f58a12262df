//! PID equation of state, paper eq. 16/19-20 (Havasi-Tóth), gains per eq. 18 corrected in
//! NOTES.md erratum 3:
//!
//! `p_i = Tait(rho_i) + K_i R_i + K_d (drho/dt)_i`, with `R_i^{n+1} = R_i^n + dt (rho_i^n - rho0)`,
//! `K_i = ki_factor * 1e-3 c^3 / h` (m^2/s^3) and `K_d = kd_factor * c h` (m^2/s).
//! The proportional part is Tait's equation (eq. 9) itself.

use super::{EquationOfState, Tait};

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
}

impl EquationOfState for Pid {
    fn name(&self) -> &'static str {
        "pid"
    }

    fn uses_density_rate(&self) -> bool {
        self.kd != 0.0
    }

    /// Eq. 19.
    #[inline(always)]
    fn pressure(&self, rho: f64, drho: f64, integral: f64) -> f64 {
        self.tait.pressure_of(rho) + self.ki * integral + self.kd * drho
    }

    /// Eq. 20: `dR/dt = rho - rho0`.
    #[inline(always)]
    fn integral_rate(&self, rho: f64, _integral: f64) -> f64 {
        rho - self.tait.rho0
    }
}
