//! `pid-clamped`: PID with anti-windup by clamping (issue 7, variant 1).
//!
//! The integral contribution is bounded, `|K_i R_i| <= L rho0 c^2`, by clamping the integral
//! itself after every update: `R_i <- clamp(R_i, -R_max, R_max)`, `R_max = L rho0 c^2 / K_i`.
//! Clamping the state (not only its contribution) is the control-practice remedy for windup:
//! a particle whose error stays one-signed (a splash in tension, a jet) cannot store more than
//! the bound, so it recovers at once when the error changes sign. `L = eos.clamp.limit`; with a
//! limit that is never reached this is `pid` exactly. The hydrostatic column needs
//! `K_i R ~ rho0 g H` at its bottom, `1 / c_factor^2` of `rho0 c^2` (0.01 at the defaults).

use super::{EquationOfState, Local, Pid};

#[derive(Debug, Clone, Copy)]
pub struct Clamped {
    pub pid: Pid,
    /// `R_max = L rho0 c^2 / K_i` (kg s/m^3); infinite when `K_i = 0`.
    pub max_integral: f64,
}

impl Clamped {
    /// `limit` is L, the bound on `|K_i R|` as a fraction of `rho0 c^2`.
    pub fn new(pid: Pid, limit: f64, c: f64) -> Self {
        let max_integral = if pid.ki > 0.0 {
            limit * pid.tait.rho0 * c * c / pid.ki
        } else {
            f64::INFINITY
        };
        Self { pid, max_integral }
    }
}

impl EquationOfState for Clamped {
    pid_pressure!();

    #[inline(always)]
    fn integral_rate(&self, local: Local) -> f64 {
        self.pid.integral_rate(local)
    }

    #[inline(always)]
    fn bound_integral(&self, integral: f64) -> f64 {
        integral.clamp(-self.max_integral, self.max_integral)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eos::Tait;

    #[test]
    fn contribution_is_bounded_by_the_limit() {
        let (c, h) = (30.0, 0.02);
        let pid = Pid::new(Tait::new(1000.0, c, 7.0), 1e-3 * c * c * c / h, c * h);
        let clamped = Clamped::new(pid, 0.02, c);
        let bound = 0.02 * 1000.0 * c * c;
        for r in [-1e9, -1.0, 0.0, 3.0, 1e9] {
            let k = pid.ki * clamped.bound_integral(r);
            assert!(k.abs() <= bound * (1.0 + 1e-12), "{r}: {k}");
            if (pid.ki * r).abs() <= bound {
                assert_eq!(clamped.bound_integral(r), r);
            }
        }
    }

    /// Inside the bound the integral's law is the paper's, eq. 20: `dR/dt = rho - rho0`.
    #[test]
    fn integrates_the_density_error() {
        let pid = Pid::new(Tait::new(1000.0, 30.0, 7.0), 10.0, 0.5);
        let clamped = Clamped::new(pid, 0.02, 30.0);
        for (rho, integral) in [(1001.5, 0.0), (998.0, 3.0)] {
            let local = Local {
                rho,
                drho: 4.0,
                integral,
                completeness: 0.4,
            };
            assert_eq!(clamped.integral_rate(local), rho - 1000.0);
        }
    }
}
