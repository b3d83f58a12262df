//! `pid-leaky`: PID with leaky integration (issue 7, variant 3).
//!
//! The integral forgets with time constant `tau = T h / c`, `T = eos.leak.time`:
//!
//! `dR_i/dt = (rho_i - rho0) - R_i / tau`.
//!
//! Linearised (docs/stability.md) the characteristic equation becomes
//! `(s^2 + K_d k^2 s + c^2 k^2)(s + 1/tau) + K_i k^2 = 0`, stable while
//! `K_d c^2 k^2 + K_d^2 k^2 / tau + K_d / tau^2 > K_i`: the leak widens the stable region, at the
//! price of a steady offset `c^2 / (c^2 + K_i tau)` of Tait's instead of none. The time constant
//! must be at least `h / c` (a step is `CFL h / c`); an infinite one is `pid` exactly.

use super::{EquationOfState, Local, Pid};

#[derive(Debug, Clone, Copy)]
pub struct Leaky {
    pub pid: Pid,
    /// `1 / tau` (1/s).
    pub leak: f64,
}

impl Leaky {
    /// `time` is T, the time constant in units of `h / c`.
    pub fn new(pid: Pid, time: f64, c: f64, h: f64) -> Self {
        Self {
            pid,
            leak: c / (time * h),
        }
    }
}

impl EquationOfState for Leaky {
    pid_pressure!();

    #[inline(always)]
    fn integral_rate(&self, local: Local) -> f64 {
        self.pid.error(local.rho) - self.leak * local.integral
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eos::Tait;

    /// The leaky law `dR/dt = (rho - rho0) - R / tau` with `tau = T h / c`, and its steady
    /// state `R = tau (rho - rho0)` (the rate vanishes there).
    #[test]
    fn the_integral_forgets_at_its_time_constant() {
        let (c, h, time) = (30.0, 0.02, 50.0);
        let pid = Pid::new(Tait::new(1000.0, c, 7.0), 10.0, 0.5);
        let leaky = Leaky::new(pid, time, c, h);
        let tau = time * h / c;
        let at = |rho, integral| Local {
            rho,
            drho: 0.0,
            integral,
            completeness: 1.0,
        };
        let rate = leaky.integral_rate(at(1002.0, 0.01));
        assert!((rate - (2.0 - 0.01 / tau)).abs() < 1e-12, "{rate}");
        let steady = leaky.integral_rate(at(1002.0, 2.0 * tau));
        assert!(steady.abs() < 1e-12, "{steady}");
    }
}
