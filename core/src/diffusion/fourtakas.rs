//! Fourtakas et al.'s (2019) density diffusion (`density_diffusion.model = fourtakas`,
//! DualSPHysics' `DensityDT = 2`): Molteni's `rho_j - rho_i` less its hydrostatic part
//! `rho^H_j - rho^H_i`, here linearised, `rho0 g (y_i - y_j) / c^2` (to the order `g H / c^2` of
//! the weakly compressible model), so a column in hydrostatic equilibrium stays in it. `g` is
//! the gravity of the moment (ramped in where the case ramps it).
//!
//! Under PID the correction is Tait's, not PID's: PID's integral settles a column at a uniform
//! `rho0`, so the term there diffuses against a gradient that is not there, drives the density
//! towards Tait's profile, and the integral fights it (measured on the default column: the
//! bottom layer at 1000.39 kg/m^3 and 24% above `rho0 g H` in pressure, `div_rms` 40 times
//! Molteni's).

use super::{pair_term, DiffusionModel, Pair};
use crate::lanes::Lanes;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fourtakas {
    /// `delta h c` (m^2/s).
    pub delta_h_c: f64,
    /// `rho0 / c^2` (kg s^2/m^5), times the gravity of the moment the hydrostatic gradient.
    pub rho0_over_c2: f64,
}

impl DiffusionModel for Fourtakas {
    const NAME: &'static str = "fourtakas";
    const MEANING: &'static str = "Fourtakas et al. 2019: diffuses rho less its hydrostatic \
         part, a column at rest stays at rest (core/src/diffusion/fourtakas.rs)";
    const ACTIVE: bool = true;

    fn new(delta_h_c: f64, rho0_over_c2: f64) -> Self {
        Fourtakas {
            delta_h_c,
            rho0_over_c2,
        }
    }

    fn delta_h_c(&self) -> f64 {
        self.delta_h_c
    }

    fn hydrostatic_gradient(&self, g_y: f64) -> f64 {
        self.rho0_over_c2 * g_y.abs()
    }

    #[inline(always)]
    fn pair(hydrostatic_gradient: f64, pair: &Pair) -> Lanes {
        pair_term(pair, Lanes::splat(hydrostatic_gradient))
    }
}
