//! Tait equation of state, paper eq. 9 (Monaghan 1994; Batchelor 1967):
//! `p = c^2 rho0 / gamma ((rho / rho0)^gamma - 1)`, `gamma = 7` for water.

use super::{EquationOfState, Local};

/// Tait's equation of state.
#[derive(Debug, Clone, Copy)]
pub struct Tait {
    /// Reference density rho0 (kg/m^3).
    pub rho0: f64,
    /// Exponent gamma (-).
    pub gamma: f64,
    /// `c^2 rho0 / gamma` (Pa).
    b: f64,
    inv_rho0: f64,
    /// `gamma` when it is a whole number, for a fast `powi`.
    gamma_int: Option<i32>,
}

impl Tait {
    /// Tait's EOS for reference density `rho0` (kg/m^3), speed of sound `c` (m/s), exponent `gamma`.
    pub fn new(rho0: f64, c: f64, gamma: f64) -> Self {
        let gamma_int = (gamma.fract() == 0.0 && gamma.abs() < 64.0).then_some(gamma as i32);
        Self {
            rho0,
            gamma,
            b: c * c * rho0 / gamma,
            inv_rho0: 1.0 / rho0,
            gamma_int,
        }
    }

    /// Eq. 9.
    #[inline(always)]
    pub fn pressure_of(&self, rho: f64) -> f64 {
        let ratio = rho * self.inv_rho0;
        let powered = match self.gamma_int {
            Some(7) => {
                let r2 = ratio * ratio;
                r2 * r2 * r2 * ratio
            }
            Some(g) => ratio.powi(g),
            None => ratio.powf(self.gamma),
        };
        self.b * (powered - 1.0)
    }

    /// The inverse of eq. 9: the density at which Tait's pressure is `p`.
    pub fn density_of(&self, p: f64) -> f64 {
        self.rho0 * (1.0 + p / self.b).powf(1.0 / self.gamma)
    }
}

impl EquationOfState for Tait {
    fn uses_density_rate(&self) -> bool {
        false
    }

    #[inline(always)]
    fn pressure(&self, local: Local) -> f64 {
        self.pressure_of(local.rho)
    }

    fn proportional_pressure(&self, rho: f64) -> f64 {
        self.pressure_of(rho)
    }

    fn integral_rate(&self, _local: Local) -> f64 {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pressure_and_inverse() {
        let t = Tait::new(1000.0, 30.0, 7.0);
        assert_eq!(t.pressure_of(1000.0), 0.0);
        // Slope at rho0 is c^2.
        let eps = 1e-4;
        let slope = (t.pressure_of(1000.0 + eps) - t.pressure_of(1000.0 - eps)) / (2.0 * eps);
        assert!((slope / 900.0 - 1.0).abs() < 1e-8);
        for p in [-2000.0, 0.0, 5.0e4, 3.0e5] {
            assert!((t.pressure_of(t.density_of(p)) - p).abs() < 1e-6 * (1.0 + p.abs()));
        }
        // The powi(7) fast path equals powf.
        let general = Tait::new(1000.0, 30.0, 7.000000001);
        assert!((general.pressure_of(1010.0) / t.pressure_of(1010.0) - 1.0).abs() < 1e-6);
    }
}
