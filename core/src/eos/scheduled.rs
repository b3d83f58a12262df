//! `pid-scheduled`: PID with gains scheduled on the local configuration (issue 7, variant 4).
//!
//! Both control terms are weighted per particle by its kernel completeness `s_i`:
//!
//! `p_i = Tait(rho_i) + w_i (K_i R_i + K_d (drho/dt)_i)`, `w_i = min(s_i, 1)^n`,
//!
//! `n = eos.schedule.exponent`. In the bulk (`s_i = 1`) this is the paper's PID; towards a free
//! surface, where the pressure must fall to zero and a density error is not a compression, the
//! controller fades out, so surface and splash particles are not pushed by their wound-up
//! integral or by the noise of their density rate. Walls have `s_i = 1`. With `n = 0` this is
//! `pid` exactly.

use super::{EquationOfState, Local, Pid};

#[derive(Debug, Clone, Copy)]
pub struct Scheduled {
    pub pid: Pid,
    /// Exponent n of the completeness weight (-).
    pub exponent: f64,
}

impl Scheduled {
    pub fn new(pid: Pid, exponent: f64) -> Self {
        Self { pid, exponent }
    }

    /// `w = min(s, 1)^n`, and exactly 1 for `n = 0`.
    #[inline(always)]
    fn weight(&self, completeness: f64) -> f64 {
        let s = completeness.clamp(0.0, 1.0);
        if self.exponent == 2.0 {
            s * s
        } else {
            s.powf(self.exponent)
        }
    }
}

impl EquationOfState for Scheduled {
    fn uses_density_rate(&self) -> bool {
        self.pid.uses_density_rate()
    }

    /// The weight is at most 1: the bulk's gain.
    fn derivative_gain(&self) -> f64 {
        self.pid.derivative_gain()
    }

    fn proportional_pressure(&self, rho: f64) -> f64 {
        self.pid.proportional_pressure(rho)
    }

    fn uses_completeness(&self) -> bool {
        self.exponent != 0.0
    }

    #[inline(always)]
    fn pressure(&self, local: Local) -> f64 {
        self.pid
            .weighted_pressure(local, self.weight(local.completeness))
    }

    #[inline(always)]
    fn integral_rate(&self, local: Local) -> f64 {
        self.pid.integral_rate(local)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eos::Tait;

    #[test]
    fn weight_fades_towards_the_surface() {
        let pid = Pid::new(Tait::new(1000.0, 30.0, 7.0), 10.0, 0.5);
        let eos = Scheduled::new(pid, 2.0);
        assert_eq!(eos.weight(1.2), 1.0);
        assert!((eos.weight(0.5) - 0.25).abs() < 1e-15);
        assert_eq!(Scheduled::new(pid, 0.0).weight(0.3), 1.0);
    }

    /// Eq. 19 with both control terms weighted by `w = min(s, 1)^n`, the rest PID's: the
    /// proportional part and the integral's law are the paper's, the density rate is read when
    /// `K_d > 0`, the largest derivative gain is `K_d` (the bulk's), and the completeness is read
    /// unless `n = 0`.
    #[test]
    fn pressure_weights_the_control_terms_and_the_rest_is_pid() {
        let tait = Tait::new(1000.0, 30.0, 7.0);
        let pid = Pid::new(tait, 10.0, 0.5);
        let eos = Scheduled::new(pid, 2.0);
        let local = Local {
            rho: 1004.0,
            drho: 30.0,
            integral: 0.7,
            completeness: 0.5,
        };
        let expected = tait.pressure_of(1004.0) + 0.25 * (10.0 * 0.7 + 0.5 * 30.0);
        assert!((eos.pressure(local) - expected).abs() < 1e-9 * expected);
        assert_eq!(eos.proportional_pressure(1004.0), tait.pressure_of(1004.0));
        assert_eq!(eos.integral_rate(local), 4.0);
        assert_eq!(eos.derivative_gain(), 0.5);
        assert!(eos.uses_density_rate() && eos.uses_completeness());
        let without_kd = Scheduled::new(Pid::new(tait, 10.0, 0.0), 0.0);
        assert!(!without_kd.uses_density_rate() && !without_kd.uses_completeness());
    }
}
