//! Monaghan's artificial viscosity (Monaghan 1992, as in DualSPHysics; `viscosity.model =
//! artificial`): `a_i -= m_j Pi_ij grad_i W_ij`, `Pi_ij = -alpha c mu_ij / rho_ij` for
//! `v_ij . r_ij < 0`, `mu_ij = h v_ij . r_ij / (r^2 + 0.01 h^2)`, `rho_ij = (rho_i + rho_j) / 2`.

use super::{PairViscosity, ViscosityParameters};
use crate::lanes::Lanes;
use crate::lattice::LatticeSpectrum;
use crate::vector::dot_lanes;

#[derive(Debug, Clone, Copy)]
pub struct Artificial {
    /// `alpha` (-), and `c` (m/s) and `h` (m) of the run.
    alpha: f64,
    c: f64,
    h: f64,
    /// `alpha c h` (m^2/s).
    alpha_c_h: f64,
}

impl Artificial {
    pub fn new(alpha: f64, c: f64, h: f64) -> Self {
        Self {
            alpha,
            c,
            h,
            alpha_c_h: alpha * c * h,
        }
    }
}

impl PairViscosity for Artificial {
    const NAME: &'static str = "artificial";
    const MEANING: &'static str =
        "Monaghan 1992, alpha c h on approaching pairs (core/src/viscosity/artificial.rs)";
    const ALONG_DV: bool = false;

    fn new(p: &ViscosityParameters) -> Self {
        Artificial::new(p.alpha, p.c, p.h)
    }

    /// Linearised as if every pair approached (an upper bound: it acts on approaching pairs
    /// only).
    fn grid_damping(&self, spectrum: &LatticeSpectrum) -> f64 {
        self.alpha_c_h * spectrum.artificial
    }

    /// `alpha h c / (2 (d + 2))` (Monaghan 2005): / 8 in 2D, / 10 in 3D.
    fn equivalent_nu(&self, dimensions: usize) -> f64 {
        let d = dimensions as f64;
        self.alpha * self.h * self.c / (2.0 * (d + 2.0))
    }

    #[inline(always)]
    fn momentum<const D: usize>(
        &self,
        dv: [Lanes; D],
        dr: [Lanes; D],
        _r2: Lanes,
        f: Lanes,
        inv_den: Lanes,
        p_terms: Lanes,
    ) -> [Lanes; 2] {
        // Only approaching pairs (v_ij . r_ij < 0).
        let vr = dot_lanes(dv, dr).fast_min(Lanes::ZERO);
        // -Pi_ij = alpha c h vr / ((r2 + eta2) rho_ij), with rho_ij = (ri + rj) / 2.
        let minus_pi = Lanes::splat(2.0 * self.alpha_c_h) * vr * inv_den;
        [(minus_pi - p_terms) * f, Lanes::ZERO]
    }
}
