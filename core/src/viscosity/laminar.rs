//! Laminar viscosity (Morris et al. 1997, in the form of Lo & Shao 2002 used by DualSPHysics;
//! `viscosity.model = laminar`):
//! `a_i += m_j 4 nu (r_ij . grad_i W_ij) / ((rho_i + rho_j)(r^2 + 0.01 h^2)) v_ij`.

use super::{PairViscosity, ViscosityParameters};
use crate::lanes::Lanes;
use crate::lattice::LatticeSpectrum;

#[derive(Debug, Clone, Copy)]
pub struct Laminar {
    /// `nu` (m^2/s).
    nu: f64,
    /// `4 nu` (m^2/s).
    four_nu: f64,
}

impl Laminar {
    /// `nu`: kinematic viscosity (m^2/s).
    pub fn new(nu: f64) -> Self {
        Self {
            nu,
            four_nu: 4.0 * nu,
        }
    }
}

impl PairViscosity for Laminar {
    const NAME: &'static str = "laminar";
    const MEANING: &'static str =
        "Morris et al. 1997 (Lo & Shao 2002), kinematic nu (core/src/viscosity/laminar.rs)";
    const ALONG_DV: bool = true;

    fn new(p: &ViscosityParameters) -> Self {
        Laminar::new(p.nu)
    }

    fn grid_damping(&self, spectrum: &LatticeSpectrum) -> f64 {
        0.25 * self.four_nu * spectrum.laminar
    }

    fn equivalent_nu(&self, _dimensions: usize) -> f64 {
        self.nu
    }

    #[inline(always)]
    fn momentum<const D: usize>(
        &self,
        _: [Lanes; D],
        _: [Lanes; D],
        r2: Lanes,
        f: Lanes,
        inv_den: Lanes,
        p_terms: Lanes,
    ) -> [Lanes; 2] {
        // r_ij . grad W = f r^2.
        [-p_terms * f, Lanes::splat(self.four_nu) * f * r2 * inv_den]
    }
}
