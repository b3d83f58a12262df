//! Which time integrator `numerics.integrator = auto` takes for a run, and whether a named one
//! is inside its limits (docs/stability.md, "Which scheme a run takes").
//!
//! A scheme is *stable* for a run when every longitudinal lattice mode of its linearised step
//! ([`super::linear_step`]) keeps its amplitude at the largest step the run can take under it:
//! eq. 12's acoustic step `CFL h / c` or the diffusive branch of the derivative term, viscosity
//! and density diffusion, whichever is shorter (the force branch only shortens the step). This
//! is the derived limit of both kinds, acoustic (the CFL number's: 0.5 symplectic, 0.35
//! kick-drift-kick with the cases' viscosity) and diffusive (`K_d` past the scheme's damping
//! limit when the branch is off).
//!
//! `auto` takes, among the stable schemes, the one with the fewest force evaluations per
//! simulated second. The kick-drift-kick is a candidate only with a derivative term: without
//! one, Tait's dam break grows its divergence in the wall jet under it at CFL 0.2 (measured,
//! docs/stability.md), which the linearised lattice does not show. When no scheme is stable it
//! takes the least growing and says so.

use super::params::Integrator;
use super::simulation::AutoUse;
use super::time_step::{diffusive_dt, grid_damping_rate, LatticeSpectrum};
use super::{linear_step, Viscosity, WendlandC2};
use linear_step::{LatticeRates, MODES, STABLE_AMPLIFICATION};

/// What the choice reads of a run.
#[derive(Debug, Clone, Copy)]
pub struct RunNumerics {
    /// Dimensions of the run (2 or 3): the lattice is square or cubic.
    pub dimensions: usize,
    /// Smoothing length (m).
    pub h: f64,
    /// Particle spacing (m).
    pub dp: f64,
    /// Speed of sound (m/s).
    pub c: f64,
    /// CFL number of eq. 12.
    pub cfl: f64,
    /// `numerics.diffusive_cfl` (0: the branch is off).
    pub diffusive_cfl: f64,
    /// Whether the derivative term reads the previous evaluation's density rate.
    pub lagged_density_rate: bool,
    /// `K_d` (m^2/s), 0 without a derivative term.
    pub derivative_gain: f64,
    pub viscosity: Viscosity,
    /// Density diffusion's `delta h c` (m^2/s), 0 without it.
    pub diffusion_delta_h_c: f64,
}

/// A scheme at a run's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Assessment {
    pub integrator: Integrator,
    /// The largest step the run takes under it (s): eq. 12's acoustic step or the diffusive
    /// branch.
    pub dt: f64,
    /// The largest amplification per step of a lattice mode at that step.
    pub amplification: f64,
}

impl Assessment {
    pub fn stable(&self) -> bool {
        self.amplification <= STABLE_AMPLIFICATION
    }

    /// Force evaluations per simulated second at the largest step.
    pub fn cost(&self) -> f64 {
        self.integrator.evaluations_per_step() as f64 / self.dt
    }

    fn describe(&self) -> String {
        format!(
            "{} {} (largest amplification {:.6} a step at dt = {:.3e} s, {} evaluation{} a step)",
            self.integrator.name(),
            if self.stable() { "stable" } else { "unstable" },
            self.amplification,
            self.dt,
            self.integrator.evaluations_per_step(),
            if self.integrator.evaluations_per_step() == 1 {
                ""
            } else {
                "s"
            },
        )
    }
}

/// The scheme `auto` took and why.
#[derive(Debug, Clone, PartialEq)]
pub struct Choice {
    pub integrator: Integrator,
    /// False when no candidate is stable at the run's settings.
    pub stable: bool,
    pub reason: String,
}

impl RunNumerics {
    fn lattice(&self) -> LatticeRates {
        let spectrum = if self.dimensions == 3 {
            LatticeSpectrum::of(&WendlandC2::<3>::in_dimensions(self.h), self.dp)
        } else {
            LatticeSpectrum::of(&WendlandC2::new(self.h), self.dp)
        };
        let h2 = self.h * self.h;
        LatticeRates {
            spectrum,
            h: self.h,
            c: self.c,
            kd: self.derivative_gain,
            viscosity: self.viscosity.grid_damping(&spectrum) / h2,
            diffusion: self.diffusion_delta_h_c * spectrum.laminar / h2,
        }
    }

    /// `integrator` at these settings.
    pub fn assess(&self, integrator: Integrator) -> Assessment {
        let lattice = self.lattice();
        let scheme = integrator.linearised(self.lagged_density_rate);
        let mu_max = grid_damping_rate(
            &lattice.spectrum,
            self.h,
            self.derivative_gain,
            &self.viscosity,
            self.diffusion_delta_h_c,
        );
        let limit = integrator.damping_limit(self.lagged_density_rate);
        let dt = (self.cfl * self.h / self.c).min(diffusive_dt(self.diffusive_cfl, limit, mu_max));
        Assessment {
            integrator,
            dt,
            amplification: linear_step::worst_amplification(&lattice, scheme, dt, MODES),
        }
    }

    /// `auto`'s scheme: the cheapest stable candidate, or the least growing when none is.
    pub fn choose(&self) -> Choice {
        let mut candidates = Vec::new();
        let mut notes = Vec::new();
        for &integrator in Integrator::ALL {
            match integrator.auto_use() {
                AutoUse::Always => candidates.push(self.assess(integrator)),
                AutoUse::WithDerivativeTerm { .. } if self.derivative_gain > 0.0 => {
                    candidates.push(self.assess(integrator))
                }
                AutoUse::WithDerivativeTerm { why } => notes.push(format!(
                    "the {} is taken only with a derivative term ({why})",
                    integrator.name()
                )),
                AutoUse::Never => {}
            }
        }
        let described = candidates
            .iter()
            .map(Assessment::describe)
            .collect::<Vec<_>>()
            .join("; ");
        let cheapest_stable = candidates
            .iter()
            .filter(|a| a.stable())
            .min_by(|a, b| a.cost().total_cmp(&b.cost()));
        let (taken, stable) = match cheapest_stable {
            Some(a) => (*a, true),
            None => {
                notes.push(
                    "no scheme is stable at these settings: took the least growing; lower \
                     numerics.cfl or add damping"
                        .to_string(),
                );
                let least = candidates
                    .iter()
                    .min_by(|a, b| a.amplification.total_cmp(&b.amplification))
                    .copied()
                    .expect("a scheme `auto` always takes");
                (least, false)
            }
        };
        let why = if stable && candidates.len() > 1 {
            "the cheapest stable scheme"
        } else if stable {
            "stable"
        } else {
            "the least growing"
        };
        let mut reason = format!("auto: {} ({why}): {described}", taken.integrator.name());
        for note in notes {
            reason.push_str("; ");
            reason.push_str(&note);
        }
        Choice {
            integrator: taken.integrator,
            stable,
            reason,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::viscosity::Artificial;

    /// The run: a PID dam break at CFL 0.5 with the paper's `K_d = c h`.
    fn pid_at(cfl: f64, kd_factor: f64, diffusive_cfl: f64) -> RunNumerics {
        let (dp, c) = (0.04, 30.0);
        let h = std::f64::consts::SQRT_2 * dp;
        RunNumerics {
            dimensions: 2,
            h,
            dp,
            c,
            cfl,
            diffusive_cfl,
            lagged_density_rate: true,
            derivative_gain: kd_factor * c * h,
            viscosity: Viscosity::Artificial(Artificial::new(0.02, c, h)),
            diffusion_delta_h_c: 0.0,
        }
    }

    /// At the default CFL 0.2 the kick-drift-kick is stable and cheaper; at CFL 0.5, past its
    /// acoustic limit (0.4 with `K_d = c h`), the symplectic scheme is taken; with the branch
    /// off, `K_d` past the kick-drift-kick's damping limit (3.3 c h at CFL 0.2) but below the
    /// symplectic's (7.9) takes the symplectic; past both, neither is stable and the choice says
    /// so.
    #[test]
    fn auto_takes_the_cheapest_scheme_inside_its_limits() {
        let at_default = pid_at(0.2, 1.0, 0.8).choose();
        assert_eq!(at_default.integrator, Integrator::KickDriftKick);
        assert!(at_default.stable, "{}", at_default.reason);
        let fast = pid_at(0.5, 1.0, 0.8);
        assert!(!fast.assess(Integrator::KickDriftKick).stable());
        let choice = fast.choose();
        assert_eq!(
            choice.integrator,
            Integrator::Symplectic,
            "{}",
            choice.reason
        );
        assert!(choice.stable);
        let branch_off = pid_at(0.2, 5.0, 0.0).choose();
        assert_eq!(branch_off.integrator, Integrator::Symplectic);
        assert!(branch_off.stable, "{}", branch_off.reason);
        let past_both = pid_at(0.2, 10.0, 0.0).choose();
        assert!(!past_both.stable, "{}", past_both.reason);
        assert!(past_both.reason.contains("no scheme is stable"));
    }

    /// With the branch on, a large gain shortens the kick-drift-kick's steps more than the
    /// symplectic's (damping limit 0.83 against 2): past kd_factor 5.3 the symplectic scheme
    /// is the cheaper per simulated second, and both stay stable.
    #[test]
    fn a_large_gain_with_the_branch_on_makes_the_symplectic_cheaper() {
        for (kd_factor, cheaper) in [
            (2.0, Integrator::KickDriftKick),
            (5.0, Integrator::KickDriftKick),
            (6.0, Integrator::Symplectic),
            (50.0, Integrator::Symplectic),
        ] {
            let choice = pid_at(0.2, kd_factor, 0.8).choose();
            assert_eq!(choice.integrator, cheaper, "{kd_factor}: {}", choice.reason);
            assert!(choice.stable, "{kd_factor}: {}", choice.reason);
        }
    }

    /// Without a derivative term only the symplectic scheme is a candidate: stable at CFL 0.2
    /// with the viscosity, past its acoustic limit at CFL 0.6.
    #[test]
    fn without_a_derivative_term_auto_takes_the_symplectic_scheme() {
        let tait = pid_at(0.2, 0.0, 0.8).choose();
        assert_eq!(tait.integrator, Integrator::Symplectic);
        assert!(tait.stable && tait.reason.contains("only with a derivative term"));
        let fast = pid_at(0.6, 0.0, 0.8).choose();
        assert_eq!(fast.integrator, Integrator::Symplectic);
        assert!(!fast.stable, "{}", fast.reason);
    }
}
