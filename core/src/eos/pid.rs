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

#[cfg(test)]
mod tests {
    use super::*;

    /// Eq. 18 as corrected (NOTES.md erratum 3): `K_i = 1e-3 c^3 / h`, `K_d = c h`; at c = 30
    /// m/s and h = 0.02 m, 1350 m^2/s^3 and 0.6 m^2/s.
    #[test]
    fn the_papers_gains_are_eq_18() {
        assert!((default_ki(30.0, 0.02) - 1350.0).abs() < 1e-9);
        assert!((default_kd(30.0, 0.02) - 0.6).abs() < 1e-15);
        assert!((default_ki(10.0, 0.5) - 2.0).abs() < 1e-12);
        assert!((default_kd(10.0, 0.5) - 5.0).abs() < 1e-12);
    }

    /// Eq. 19 term by term, and weighted: `Tait(rho) + w (K_i R + K_d drho/dt)`, `w = 1` giving
    /// the unweighted pressure bit for bit (the scheduled variant relies on it); the
    /// proportional part is Tait's.
    #[test]
    fn pressure_is_tait_plus_the_weighted_control_terms() {
        let tait = Tait::new(1000.0, 30.0, 7.0);
        let pid = Pid::new(tait, 1350.0, 0.6);
        let local = Local {
            rho: 1003.0,
            drho: -40.0,
            integral: 0.02,
            completeness: 1.0,
        };
        let tait_part = tait.pressure_of(1003.0);
        for w in [0.0, 0.25, 1.0] {
            let expected = tait_part + w * (1350.0 * 0.02 + 0.6 * -40.0);
            let got = pid.weighted_pressure(local, w);
            assert!(
                (got - expected).abs() < 1e-9 * expected.abs(),
                "w {w}: {got}"
            );
        }
        assert_eq!(pid.weighted_pressure(local, 1.0), pid.pressure(local));
        // What Tait-law walls carry under PID (`eos.walls = tait`): Tait's eq. 9 alone.
        assert_eq!(pid.proportional_pressure(1003.0), tait_part);
        assert_eq!(pid.integral_rate(local), 3.0);
    }
}
