//! What a configuration means physically: its scales (speed of sound, velocity, pressure, the
//! lowest mode's wave number), its gains (eq. 18 and the other scalings) and the core's models it
//! names (EOS, viscosity, density diffusion, the integrator with `auto` resolved). Cases, theory
//! and scores all read these here, so none of them needs another.

use super::eos_models::Base;
use super::types::{CaseConfig, Config, DensityRateName, GainScaling, IntegratorName, StartName};
use crate::sph::eos::{pid, EquationOfState, Pid, Tait};
use crate::sph::integrator_choice::{Choice, RunNumerics};
use crate::sph::viscosity::ViscosityParameters;
use crate::sph::{DensityDiffusion, Integrator, Viscosity};

/// `H/h` at which the `body` gain scaling equals the paper's: its reference smoothing length is
/// the body's length `pi / (2k)` over this.
const BODY_REFERENCE_RATIO: f64 = 50.0;

impl CaseConfig {
    /// The height of the water column (m): the case's `H`.
    pub fn water_height(&self) -> f64 {
        match self {
            CaseConfig::Hydrostatic(c) => c.height,
            CaseConfig::Dambreak(c) => c.column_height,
        }
    }

    /// Gravity's magnitude (m/s^2).
    pub fn gravity(&self) -> f64 {
        match self {
            CaseConfig::Hydrostatic(c) => c.gravity,
            CaseConfig::Dambreak(c) => c.gravity,
        }
    }

    /// The speed of sound (m/s): `case.sound_speed` when positive, else `c_factor sqrt(g H)`.
    pub fn sound_speed(&self) -> f64 {
        let (absolute, factor) = match self {
            CaseConfig::Hydrostatic(c) => (c.sound_speed, c.c_factor),
            CaseConfig::Dambreak(c) => (c.sound_speed, c.c_factor),
        };
        if absolute > 0.0 {
            absolute
        } else {
            factor * self.velocity_scale()
        }
    }

    /// The velocity scale `sqrt(g H)` (m/s).
    pub fn velocity_scale(&self) -> f64 {
        (self.gravity() * self.water_height()).sqrt()
    }

    /// The wave number of the fluid body's lowest mode (1/m), where the linear stability of the
    /// integral term is hardest (src/stability.rs): `pi / (2H)` for the column under its free
    /// surface, `(pi/2) sqrt(W^-2 + H^-2)` for the dam break's initial column (free surface on
    /// top and on the right).
    pub fn lowest_wave_number(&self) -> f64 {
        use std::f64::consts::FRAC_PI_2;
        match self {
            CaseConfig::Hydrostatic(c) => FRAC_PI_2 / c.height,
            CaseConfig::Dambreak(c) => {
                FRAC_PI_2 * (c.column_width.powi(-2) + c.column_height.powi(-2)).sqrt()
            }
        }
    }
}

impl Config {
    /// The initial density (kg/m^3) and integral `R` (kg s/m^3) of a particle of the fluid at
    /// hydrostatic pressure `p` (Pa), as `eos.start` sets it: Tait's density of `p` and no
    /// integral, or PID's equilibrium, `rho0` and `R = p / K_i` (eq. 19 gives `p` back).
    /// `tait_law`: the particle's pressure is Tait's law whatever the EOS (walls under
    /// `eos.walls = tait`), so it starts at Tait's density.
    pub fn initial_state(&self, p: f64, tait_law: bool) -> (f64, f64) {
        let tait = Tait::new(self.eos.rho0, self.case.sound_speed(), self.eos.gamma);
        match self.eos.start {
            StartName::Equilibrium if !tait_law => (self.eos.rho0, p / self.gains().0),
            _ => (tait.density_of(p), 0.0),
        }
    }

    /// The pressure scale `rho0 g H` (Pa).
    pub fn pressure_scale(&self) -> f64 {
        self.eos.rho0 * self.case.gravity() * self.case.water_height()
    }

    /// The gains `(K_i, K_d)` (m^2/s^3, m^2/s) of the configuration's factors under its
    /// `eos.gain_scaling`:
    /// - `paper`: `K_i = f_i 1e-3 c^3 / h`, `K_d = f_d c h` (eq. 18);
    /// - `critical`: `K_d = f_d c h`, `K_i = f_i K_d c^2 k^2`, a fraction of the largest stable
    ///   integral gain of the lowest mode (stable for `f_i < 1` at every resolution, without
    ///   viscosity);
    /// - `body`: eq. 18 with `h` replaced by the body's `L / 50`, `L = pi / (2k)` (H for the
    ///   column): gains, stability margin and settling rate independent of the resolution,
    ///   equal to `paper` at `H/h = 50`, stable for `f_i < 0.987 f_d`.
    pub fn gains(&self) -> (f64, f64) {
        let (c, h, k) = (
            self.case.sound_speed(),
            self.h(),
            self.case.lowest_wave_number(),
        );
        let e = &self.eos;
        match e.gain_scaling {
            GainScaling::Paper => (
                e.ki_factor * pid::default_ki(c, h),
                e.kd_factor * pid::default_kd(c, h),
            ),
            GainScaling::Critical => {
                let kd = e.kd_factor * pid::default_kd(c, h);
                (e.ki_factor * kd * c * c * k * k, kd)
            }
            GainScaling::Body => {
                let reference = std::f64::consts::FRAC_PI_2 / k / BODY_REFERENCE_RATIO;
                (
                    e.ki_factor * pid::default_ki(c, reference),
                    e.kd_factor * pid::default_kd(c, reference),
                )
            }
        }
    }

    /// The derivative gain the run's EOS applies (m^2/s): 0 for Tait.
    pub fn derivative_gain(&self) -> f64 {
        if self.eos.model.entry().controlled {
            self.gains().1
        } else {
            0.0
        }
    }

    /// The equation of state of a run, with speed of sound `c` (m/s) and smoothing length `h`
    /// (m); the gains follow `eos.gain_scaling` ([`Config::gains`]); the model is built by its
    /// entry in `config/eos_models.rs`.
    pub fn equation_of_state(&self, c: f64, h: f64) -> Box<dyn EquationOfState> {
        (self.eos.model.entry().build)(self, &self.eos_base(c, h))
    }

    /// What every equation of state is built from: the run's Tait and PID, `c` and `h`.
    pub fn eos_base(&self, c: f64, h: f64) -> Base {
        let e = &self.eos;
        let tait = Tait::new(e.rho0, c, e.gamma);
        let (ki, kd) = self.gains();
        Base {
            tait,
            pid: Pid::new(tait, ki, kd),
            c,
            h,
        }
    }

    /// The density diffusion of a run, with speed of sound `c` (m/s) and smoothing length `h`.
    pub fn density_diffusion(&self, c: f64, h: f64) -> DensityDiffusion {
        let d = &self.density_diffusion;
        let delta_h_c = d.delta * h * c;
        d.model.build(delta_h_c, self.eos.rho0 / (c * c))
    }

    /// The viscosity model of a run, with speed of sound `c` (m/s) and smoothing length `h`.
    pub fn viscosity(&self, c: f64, h: f64) -> Viscosity {
        let v = &self.viscosity;
        v.model.build(&ViscosityParameters {
            alpha: v.alpha,
            nu: v.nu,
            c,
            h,
        })
    }

    /// What the integrator's choice and limits read of the run.
    pub fn run_numerics(&self) -> RunNumerics {
        let (c, h) = (self.case.sound_speed(), self.h());
        RunNumerics {
            dimensions: self.case.dimensions(),
            h,
            dp: self.case.dp(),
            c,
            cfl: self.numerics.cfl,
            diffusive_cfl: self.numerics.diffusive_cfl,
            lagged_density_rate: self.numerics.density_rate == DensityRateName::Previous,
            derivative_gain: self.derivative_gain(),
            viscosity: self.viscosity(c, h),
            diffusion_delta_h_c: self.density_diffusion(c, h).delta_h_c(),
        }
    }

    /// The integrator of the run: the named one, or `auto`'s choice
    /// ([`RunNumerics::choose`]).
    pub fn integrator(&self) -> Integrator {
        match self.numerics.integrator.scheme() {
            None => self.run_numerics().choose().integrator,
            Some(integrator) => integrator,
        }
    }

    /// Replaces `numerics.integrator = auto` with the scheme it takes, so that `config.toml`,
    /// the run id and the summary name what ran; keeps the reason for the run's messages.
    pub(super) fn resolve_integrator(&mut self) {
        if self.numerics.integrator.scheme().is_none() {
            let Choice {
                integrator,
                stable,
                reason,
            } = self.run_numerics().choose();
            self.numerics.integrator = IntegratorName::of(integrator);
            let warning = if stable { "" } else { "warning: " };
            self.numerics.integrator_note = Some(format!("{warning}{reason}"));
        }
    }

    /// What to tell the user about the run's integrator: `auto`'s choice and its reason, or a
    /// warning when a named scheme is outside its limits at these settings; `None` for a named
    /// scheme inside them.
    pub fn integrator_note(&self) -> Option<String> {
        if let Some(note) = &self.numerics.integrator_note {
            return Some(note.clone());
        }
        let assessment = self.run_numerics().assess(self.integrator());
        (!assessment.stable()).then(|| {
            format!(
                "warning: numerics.integrator = {} is outside its stability limits at these \
                 settings (largest amplification {:.6} a step at dt = {:.3e} s); `auto` takes a \
                 stable scheme where one exists",
                self.integrator().name(),
                assessment.amplification,
                assessment.dt,
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    /// The name a core scheme reports (in the summary's `integrator` column and the messages)
    /// is the spelling `numerics.integrator` takes for it, and lists it in `pidsph list`.
    #[test]
    fn a_schemes_name_is_its_configuration_spelling() {
        for &integrator in Integrator::ALL {
            let spelled = toml::Value::try_from(IntegratorName::of(integrator)).unwrap();
            assert_eq!(spelled.as_str(), Some(integrator.name()));
            assert!(super::super::types::INTEGRATOR_NAMES.contains(&integrator.name()));
            let read: IntegratorName = spelled.try_into().unwrap();
            assert_eq!(read.scheme(), Some(integrator));
        }
        let auto: IntegratorName = toml::Value::from("auto").try_into().unwrap();
        assert_eq!(auto, IntegratorName::auto());
        assert_eq!(auto.scheme(), None);
        let e = IntegratorName::deserialize(toml::Value::from("rk4")).unwrap_err();
        assert!(e.to_string().contains("`kick-drift-kick`"), "{e}");
    }
}
