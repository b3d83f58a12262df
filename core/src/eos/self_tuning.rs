//! `pid-self-tuning`: PID whose integral gain adapts during the run (issue 7, variant 5).
//!
//! A run-wide multiplier `g` of the integral gain follows a bounded adaptation law driven by the
//! fluid's mean density error `e = mean(rho) / rho0 - 1`, measured after every step. Two
//! first-order filters of time constant `T_f` split it into a persistent offset and an
//! oscillation about it,
//!
//! `dE/dt = (e - E) / T_f`,   `dO/dt = (|e - E| - O) / T_f`,
//!
//! and the gain grows while the offset dominates and backs off when the oscillation does:
//!
//! `d ln g / dt = a (tanh(E / e_ref) - tanh(O / e_ref))`,   `g_min <= g <= g_max`,
//!
//! with `a = eos.tuning.rate` (1/s), `T_f = eos.tuning.filter_time` (s),
//! `e_ref = eos.tuning.error_scale` and the bounds `eos.tuning.min`, `eos.tuning.max`. The gain
//! scales the integrand, `dR_i/dt = g (rho_i - rho0)`, not the stored integral, so a change of
//! `g` moves no pressure at once (bumpless adaptation). The rest is `pid`; with `a = 0` it is `pid`
//! exactly. The stability condition `K_d c^2 k^2 > g K_i` (docs/stability.md) is what the
//! oscillation term finds by measurement.

use super::{EquationOfState, Local, Pid};
use crate::step_stats::StepStats;

/// Parameters of the adaptation law.
#[derive(Debug, Clone, Copy)]
pub struct TuningLaw {
    /// `a` (1/s).
    pub rate: f64,
    /// `T_f` (s).
    pub filter_time: f64,
    /// `e_ref` (-).
    pub error_scale: f64,
    pub min: f64,
    pub max: f64,
}

#[derive(Debug, Clone, Copy)]
pub struct SelfTuning {
    pub pid: Pid,
    pub law: TuningLaw,
    /// The multiplier g of the integral gain.
    pub scale: f64,
    /// Filtered offset E.
    offset: f64,
    /// Filtered oscillation O.
    oscillation: f64,
}

impl SelfTuning {
    pub fn new(pid: Pid, law: TuningLaw) -> Self {
        Self {
            pid,
            law,
            scale: 1.0_f64.clamp(law.min, law.max),
            offset: 0.0,
            oscillation: 0.0,
        }
    }
}

impl EquationOfState for SelfTuning {
    pid_pressure!();

    #[inline(always)]
    fn integral_rate(&self, local: Local) -> f64 {
        self.scale * self.pid.error(local.rho)
    }

    fn adapt(&mut self, stats: &StepStats, dt: f64) {
        let law = self.law;
        if law.rate == 0.0 {
            return;
        }
        let e = stats.mean_density - 1.0;
        let blend = (dt / law.filter_time).min(1.0);
        self.offset += blend * (e - self.offset);
        self.oscillation += blend * ((e - self.offset).abs() - self.oscillation);
        let drive =
            (self.offset / law.error_scale).tanh() - (self.oscillation / law.error_scale).tanh();
        self.scale = (self.scale * (law.rate * drive * dt).exp()).clamp(law.min, law.max);
    }

    fn gain_scale(&self) -> f64 {
        self.scale
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eos::Tait;

    fn tuning(rate: f64) -> SelfTuning {
        let pid = Pid::new(Tait::new(1000.0, 30.0, 7.0), 10.0, 0.5);
        SelfTuning::new(
            pid,
            TuningLaw {
                rate,
                filter_time: 0.05,
                error_scale: 1e-4,
                min: 0.1,
                max: 10.0,
            },
        )
    }

    fn stats(mean_density: f64) -> StepStats {
        StepStats {
            mean_density,
            ..Default::default()
        }
    }

    /// A persistent positive offset raises the gain up to its bound; an oscillation of zero mean
    /// lowers it down to its bound.
    #[test]
    fn gain_grows_with_an_offset_and_backs_off_with_an_oscillation() {
        let dt = 1e-3;
        let mut steady = tuning(2.0);
        for _ in 0..10_000 {
            steady.adapt(&stats(1.0 + 1e-3), dt);
        }
        assert_eq!(steady.gain_scale(), 10.0);
        let mut swinging = tuning(2.0);
        for n in 0..10_000 {
            let phase = 2.0 * std::f64::consts::PI * n as f64 * dt / 0.02;
            swinging.adapt(&stats(1.0 + 1e-3 * phase.sin()), dt);
        }
        assert_eq!(swinging.gain_scale(), 0.1);
        let mut off = tuning(0.0);
        off.adapt(&stats(1.1), dt);
        assert_eq!(off.gain_scale(), 1.0);
    }

    /// Under a steady offset the filters settle (`E -> e`, `O -> 0`) and the gain grows at the
    /// law's rate `d ln g / dt = a tanh(e / e_ref)`, at any step: measured between 0.5 and 1 s
    /// (ten and twenty filter times), inside the gain's bounds.
    #[test]
    fn a_steady_offset_grows_the_gain_at_the_laws_rate() {
        let (rate, error) = (2.0, 5e-5);
        let expected = rate * (error / 1e-4_f64).tanh();
        for dt in [1e-4_f64, 1e-3] {
            let mut eos = tuning(rate);
            let steps = (0.5 / dt).round() as usize;
            let mut ln_gain_after_half_a_second = || {
                for _ in 0..steps {
                    eos.adapt(&stats(1.0 + error), dt);
                }
                eos.gain_scale().ln()
            };
            let (early, late) = (ln_gain_after_half_a_second(), ln_gain_after_half_a_second());
            let measured = (late - early) / 0.5;
            assert!(late < 10f64.ln(), "clamped: {late}");
            assert!(
                (measured / expected - 1.0).abs() < 1e-3,
                "dt {dt}: {measured} against {expected}"
            );
        }
    }

    /// The integral's law scaled by the run-wide multiplier: `dR/dt = scale (rho - rho0)`, the
    /// multiplier being what adaptation has made it.
    #[test]
    fn the_integral_grows_at_the_scaled_rate() {
        let mut eos = tuning(2.0);
        let local = Local {
            rho: 1002.0,
            drho: 0.0,
            integral: 0.0,
            completeness: 1.0,
        };
        assert_eq!(eos.integral_rate(local), 2.0);
        for _ in 0..100 {
            eos.adapt(&stats(1.0 + 1e-3), 1e-3);
        }
        let scale = eos.gain_scale();
        assert!(scale > 1.0, "{scale}");
        assert!((eos.integral_rate(local) - 2.0 * scale).abs() < 1e-12);
    }

    /// The measured offset is a first-order filter of the mean density error with time constant
    /// `filter_time`: after a step of the error it has covered `1 - (1 - dt / T)^n` of it, about
    /// `1 - 1/e` at `n dt = T`.
    #[test]
    fn the_offset_follows_the_error_at_the_filter_time() {
        let (dt, error) = (1e-3, 2e-4);
        let mut eos = tuning(2.0);
        let steps = (0.05 / dt) as i32;
        for _ in 0..steps {
            eos.adapt(&stats(1.0 + error), dt);
        }
        let expected = error * (1.0 - (1.0 - dt / 0.05).powi(steps));
        assert!(
            (eos.offset - expected).abs() < 1e-9 * error,
            "{}",
            eos.offset
        );
        assert!((eos.offset / error - (1.0 - (-1.0f64).exp())).abs() < 0.01);
    }
}
