//! `pid-conditional`: PID with conditional integration (issue 7, variant 2).
//!
//! The integral accumulates only where the particle's kernel support is nearly complete:
//!
//! `dR_i/dt = rho_i - rho0`          when `s_i >= s_c`,
//! `dR_i/dt = -lambda (c / h) R_i`   otherwise (the integral is released),
//!
//! with the kernel completeness `s_i = sum_j V_j W_ij` (1 in the bulk, about 0.5 on a free
//! surface, less in a splash), `s_c = eos.conditional.threshold` and
//! `lambda = eos.conditional.release_rate` (in units of c/h; 0 holds the integral). Free-surface
//! and splash particles, whose density error is not a compression the pressure should correct,
//! then do not wind up. Walls always integrate. With `s_c = 0` this is `pid` exactly.

use super::{EquationOfState, Local, Pid};

#[derive(Debug, Clone, Copy)]
pub struct Conditional {
    pub pid: Pid,
    /// Completeness below which the integral is held or released (-).
    pub threshold: f64,
    /// Release rate `lambda c / h` (1/s).
    pub release: f64,
}

impl Conditional {
    /// `release_rate` in units of `c / h`.
    pub fn new(pid: Pid, threshold: f64, release_rate: f64, c: f64, h: f64) -> Self {
        Self {
            pid,
            threshold,
            release: release_rate * c / h,
        }
    }
}

impl EquationOfState for Conditional {
    pid_pressure!();

    fn uses_completeness(&self) -> bool {
        true
    }

    #[inline(always)]
    fn integral_rate(&self, local: Local) -> f64 {
        if local.completeness >= self.threshold {
            self.pid.error(local.rho)
        } else {
            -self.release * local.integral
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eos::Tait;

    #[test]
    fn integrates_only_with_a_complete_support() {
        let pid = Pid::new(Tait::new(1000.0, 30.0, 7.0), 10.0, 0.5);
        let eos = Conditional::new(pid, 0.9, 0.1, 30.0, 0.02);
        let at = |completeness| Local {
            rho: 1001.0,
            drho: 0.0,
            integral: 2.0,
            completeness,
        };
        assert!(
            eos.uses_completeness(),
            "it reads s_i, so the pair pass must sum it"
        );
        assert_eq!(eos.integral_rate(at(0.95)), 1.0);
        assert_eq!(eos.integral_rate(at(0.5)), -0.1 * 30.0 / 0.02 * 2.0);
    }
}
