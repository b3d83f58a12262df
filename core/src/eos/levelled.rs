//! `pid-levelled`: PID (eq. 19-20) whose density diffusion levels the density that carries its
//! pressure (issue 44).
//!
//! Density diffusion (`density_diffusion.model`, core/src/diffusion.rs) adds to the continuity
//! equation `delta h c sum_j psi_ij . grad_i W_ij V_j` with `psi_ij` proportional to
//! `rho_j - rho_i`, less, in Fourtakas et al.'s form, the hydrostatic difference of Tait's law,
//! `rho0 g (y_i - y_j) / c^2`. Both level the density towards Tait's equilibrium. PID's
//! equilibrium is another: the integral settles every particle at `rho0` and carries the load
//! itself, `p = Tait(rho) + K_i R`. Diffusing `rho` then works against the integral (Fourtakas'
//! form drives the density towards a gradient PID removes; Molteni's form never sees the
//! particle-scale pattern of `K_i R` a rearranged layer leaves, since every particle is at
//! `rho0`). Measured on the 3D column of results/column-3d-factorial: `pressure_error` 0.124
//! with Fourtakas', 0.034 with Molteni's, 0.101 without, against Tait + Fourtakas' 0.004.
//!
//! The remedy diffuses, in place of `rho_i`, the density Tait's law (linearised about `rho0`,
//! the order of the weakly compressible model) would need for the pressure of the density and
//! the integral together:
//!
//! `rho*_i = rho_i + K_i R_i / c^2`, so `psi_ij ~ (rho*_j - rho*_i) - (rho^H_j - rho^H_i)`.
//!
//! At PID's equilibrium `rho*` follows Tait's hydrostatic profile, so Fourtakas' correction is
//! again consistent; a particle whose `K_i R` stands above its neighbours' loses density to
//! them, and its integral (eq. 20) then unwinds the excess: the pattern decays instead of
//! staying. Under Tait (`R = 0`) it is the ordinary diffusion. The viscosity's mean density,
//! read from the same packed value, moves by `K_i R / c^2` (of order `g H / c^2`).
//!
//! Linearised about rest with a Laplacian diffusion `D = delta h c` and viscosity `nu`, the
//! lowest mode's characteristic equation (docs/stability.md) is
//! `s^3 + (nu + K_d + D) k^2 s^2 + (c^2 + D nu k^2 + D K_i / c^2) k^2 s + K_i k^2 (1 + D nu k^2 /
//! c^2) = 0`; the levelling adds `D K_i k^2 / c^2` to `a1` and `D nu K_i k^4 / c^2` to `a0`, so
//! `a2 a1 - a0` grows by `(K_d + D) D K_i k^4 / c^2`: the stable region only widens
//! (src/stability.rs).

use super::{EquationOfState, Local, Pid};

/// PID with the pressure-levelling diffusion weight `K_i / c^2`.
#[derive(Debug, Clone, Copy)]
pub struct Levelled {
    pub pid: Pid,
    /// `K_i / c^2` (1/s).
    pub weight: f64,
}

impl Levelled {
    /// `c` is the speed of sound (m/s) of the pid's Tait part; `diffused`, whether the run has
    /// density diffusion. Without it there is nothing to level and the weight is 0, so the
    /// packed density (which the viscosity's mean density reads too) is the density: `pid`
    /// exactly.
    pub fn new(pid: Pid, c: f64, diffused: bool) -> Self {
        Self {
            pid,
            weight: if diffused { pid.ki / (c * c) } else { 0.0 },
        }
    }
}

impl EquationOfState for Levelled {
    pid_pressure!();

    #[inline(always)]
    fn integral_rate(&self, local: Local) -> f64 {
        self.pid.integral_rate(local)
    }

    fn diffused_integral_weight(&self) -> f64 {
        self.weight
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eos::Tait;

    /// The levelled density carries the integral's pressure as Tait's linearised law would:
    /// `c^2 (rho* - rho) = K_i R`; pressure and integral are PID's, bit for bit.
    #[test]
    fn the_levelled_density_carries_the_integral_pressure() {
        let (rho0, c) = (1000.0, 23.2);
        let pid = Pid::new(Tait::new(rho0, c, 7.0), 850.0, 1.2);
        let levelled = Levelled::new(pid, c, true);
        let local = Local {
            rho: 1000.4,
            drho: -3.0,
            integral: 2.5,
            completeness: 1.0,
        };
        let rho_star = local.rho + levelled.diffused_integral_weight() * local.integral;
        let carried = c * c * (rho_star - local.rho);
        assert!((carried - pid.ki * local.integral).abs() < 1e-9 * carried);
        assert_eq!(levelled.pressure(local), pid.pressure(local));
        assert_eq!(levelled.integral_rate(local), pid.integral_rate(local));
        assert_eq!(levelled.derivative_gain(), pid.derivative_gain());
        // Without diffusion nothing is levelled; every other model diffuses the density itself.
        assert_eq!(Levelled::new(pid, c, false).diffused_integral_weight(), 0.0);
        assert_eq!(pid.diffused_integral_weight(), 0.0);
        assert_eq!(Tait::new(rho0, c, 7.0).diffused_integral_weight(), 0.0);
    }
}
