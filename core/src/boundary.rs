//! Dynamic boundary particles (DBC; Crespo et al. 2007, as DualSPHysics): wall particles that
//! never move, whose density follows the continuity equation (eq. 8) from the fluid around them
//! and whose pressure then repels the fluid. What their pressure law is under a controlled EOS is
//! our choice (`eos.walls`, [`WallPressure`]); docs/eos.md sets the options side by side.
//!
//! Common to every option: a wall particle with no fluid within its kernel support is *dry*:
//! its density is reset to `rho0` and its integral to zero, so it carries no pressure (a DBC
//! wall's density otherwise freezes at its last compression, as nothing but continuity moves it,
//! and repels fluid that returns later).

/// The pressure law of wall particles (`eos.walls`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WallPressure {
    /// Tait's equation (eq. 9) of the wall density, floored at `rho0`, as DualSPHysics' DBC:
    /// walls carry no integral and no derivative term, so nothing winds up in them.
    Tait,
    /// The run's EOS, integral and derivative term included, with the density floored at `rho0`
    /// (the integrand `rho - rho0` is then never negative, so a wet wall's integral only grows).
    Eos,
    /// The run's EOS without the floor: a wall in tension lowers its own integral.
    EosUnfloored,
}

impl WallPressure {
    /// A wall's density after an update to `rho` (kg/m^3): `rho0` when dry (`wet` false),
    /// else floored at `rho0` unless the model is unfloored.
    #[inline(always)]
    pub fn density(self, rho: f64, rho0: f64, wet: bool) -> f64 {
        match (wet, self) {
            (false, _) => rho0,
            (true, WallPressure::EosUnfloored) => rho,
            (true, _) => rho.max(rho0),
        }
    }

    /// Whether a wall keeps the integral the EOS gives it (always zero when dry).
    #[inline(always)]
    pub fn keeps_integral(self, wet: bool) -> bool {
        wet && self != WallPressure::Tait
    }
}

/// The fraction of a wall's kernel completeness above which it counts as wet: the pair pass
/// writes 1 for a wall with fluid in its support and 0 for a dry one.
pub const WET: f64 = 0.5;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dry_walls_reset_and_only_the_unfloored_model_goes_below_rho0() {
        for model in [
            WallPressure::Tait,
            WallPressure::Eos,
            WallPressure::EosUnfloored,
        ] {
            assert_eq!(model.density(1010.0, 1000.0, false), 1000.0);
            assert_eq!(model.density(1010.0, 1000.0, true), 1010.0);
            assert!(!model.keeps_integral(false));
        }
        assert_eq!(WallPressure::Tait.density(990.0, 1000.0, true), 1000.0);
        assert_eq!(WallPressure::Eos.density(990.0, 1000.0, true), 1000.0);
        assert_eq!(
            WallPressure::EosUnfloored.density(990.0, 1000.0, true),
            990.0
        );
        assert!(!WallPressure::Tait.keeps_integral(true));
        assert!(WallPressure::Eos.keeps_integral(true));
    }
}
