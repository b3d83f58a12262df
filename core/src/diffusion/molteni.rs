//! Molteni & Colagrossi's (2009) density diffusion (`density_diffusion.model = molteni`):
//! `psi_ij = 2 (rho_j - rho_i) (r_j - r_i) / (|r_ij|^2 + eta^2)`, `eta^2 = 0.01 h^2`. In the
//! continuum limit the sum is `delta h c lap rho`: it damps density noise, and an acoustic mode
//! at `delta h c k^2 / 2` (as a `K_d` of `delta h c`), but it also diffuses the hydrostatic
//! density gradient of a column at rest, which then drifts. For PID, whose integral settles a
//! column at a uniform `rho0`, it is the hydrostatically consistent form (results/README.md,
//! Baselines).

use super::{pair_term, DiffusionModel, Pair};
use crate::lanes::Lanes;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Molteni {
    /// `delta h c` (m^2/s).
    pub delta_h_c: f64,
}

impl DiffusionModel for Molteni {
    const NAME: &'static str = "molteni";
    const MEANING: &'static str =
        "Molteni & Colagrossi 2009: diffuses rho itself (core/src/diffusion/molteni.rs)";
    const ACTIVE: bool = true;

    fn new(delta_h_c: f64, _rho0_over_c2: f64) -> Self {
        Molteni { delta_h_c }
    }

    fn delta_h_c(&self) -> f64 {
        self.delta_h_c
    }

    #[inline(always)]
    fn pair(_hydrostatic_gradient: f64, pair: &Pair) -> Lanes {
        pair_term(pair, Lanes::ZERO)
    }
}
