//! Density diffusion in the continuity equation (`density_diffusion.model`), for fluid-fluid
//! pairs only (Fourtakas et al. 2019 leave the boundary out; walls get none):
//!
//! `drho_i/dt = -rho_i div_i + delta h c sum_j psi_ij . grad_i W_ij V_j`,
//!
//! - Molteni & Colagrossi (2009): `psi_ij = 2 (rho_j - rho_i) (r_j - r_i) / (|r_ij|^2 + eta^2)`,
//!   `eta^2 = 0.01 h^2`. In the continuum limit the sum is `delta h c lap rho`: it damps density
//!   noise, and an acoustic mode at `delta h c k^2 / 2` (as a `K_d` of `delta h c`), but it also
//!   diffuses the hydrostatic density gradient of a column at rest, which then drifts.
//! - Fourtakas et al. (2019), DualSPHysics' `DensityDT = 2`: `rho_j - rho_i` less its hydrostatic
//!   part `rho^H_j - rho^H_i`, here linearised, `rho0 g (y_i - y_j) / c^2` (to the order
//!   `g H / c^2` of the weakly compressible model), so a column in hydrostatic equilibrium stays
//!   in it. `g` is the gravity of the moment (ramped in where the case ramps it).
//!
//! Under PID the correction is Tait's, not PID's: PID's integral settles a column at a uniform
//! `rho0`, so Fourtakas' term there diffuses against a gradient that is not there, drives the
//! density towards Tait's profile, and the integral fights it (measured on the default column:
//! the bottom layer at 1000.39 kg/m^3 and 24% above `rho0 g H` in pressure, `div_rms` 40 times
//! Molteni's). For PID, Molteni's form is the hydrostatically consistent one
//! (results/README.md, Baselines).

use super::lanes::Lanes;

/// The density diffusion of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DensityDiffusion {
    None,
    /// `delta h c` (m^2/s).
    Molteni {
        delta_h_c: f64,
    },
    /// `delta h c` (m^2/s) and `rho0 / c^2` (kg s^2/m^5), times the gravity of the moment.
    Fourtakas {
        delta_h_c: f64,
        rho0_over_c2: f64,
    },
}

/// [`DensityDiffusion`] as the pair loop's constant: none, Molteni's or Fourtakas'.
pub const NONE: u8 = 0;
pub const MOLTENI: u8 = 1;
pub const FOURTAKAS: u8 = 2;

impl DensityDiffusion {
    /// The pair loop's constant for this model.
    pub fn kind(&self) -> u8 {
        match self {
            DensityDiffusion::None => NONE,
            DensityDiffusion::Molteni { .. } => MOLTENI,
            DensityDiffusion::Fourtakas { .. } => FOURTAKAS,
        }
    }

    /// `delta h c` (m^2/s); 0 without diffusion.
    pub fn delta_h_c(&self) -> f64 {
        match *self {
            DensityDiffusion::None => 0.0,
            DensityDiffusion::Molteni { delta_h_c }
            | DensityDiffusion::Fourtakas { delta_h_c, .. } => delta_h_c,
        }
    }

    /// The hydrostatic density gradient `rho0 g / c^2` (kg/m^4) for gravity `g_y` (m/s^2, its
    /// vertical component); 0 but for Fourtakas'.
    pub fn hydrostatic_gradient(&self, g_y: f64) -> f64 {
        match *self {
            DensityDiffusion::Fourtakas { rho0_over_c2, .. } => rho0_over_c2 * g_y.abs(),
            _ => 0.0,
        }
    }
}

/// One pair's `psi_ij . grad_i W_ij V_j / (delta h c)`, per lane, for a neighbour that is fluid
/// (`fluid_j` 1, else 0): `-2 (rho_j - rho_i - [rho^H_j - rho^H_i]) F r^2 / (r^2 + eta^2) / rho_j`
/// (the mass `m` of `V_j = m / rho_j` and the kernel constant `C` are applied to the sum), with
/// `grad_i W_ij = C F r_ij` and `rho^H_j - rho^H_i = gradient (y_i - y_j)` (`gradient` 0 for
/// Molteni's). `regularised` is
/// `r^2 / (r^2 + eta^2)`, which the pair loop computes from the denominator it shares with the
/// viscosity.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn pair_term(
    rho_i: Lanes,
    rho_j: Lanes,
    inv_rho_j: Lanes,
    dy: Lanes,
    regularised: Lanes,
    f: Lanes,
    gradient: Lanes,
    fluid_j: Lanes,
) -> Lanes {
    let difference = rho_j - rho_i - gradient * dy;
    Lanes::splat(-2.0) * difference * f * regularised * inv_rho_j * fluid_j
}
