//! Viscosity models, chosen by name (`viscosity.model`): `none`, `artificial` (Monaghan 1992)
//! and `laminar` (Morris et al. 1997, in the form of Lo & Shao 2002 used by DualSPHysics).
//!
//! Each model gives the momentum term (pressure and viscous) of particle i due to j per unit
//! mass `m_j`; the pair loop is compiled once per model, so `none` costs nothing.

use super::lanes::Lanes;
use super::vector::dot_lanes;

/// The pair's momentum term: the acceleration of i due to j, divided by `m_j`, pressure and
/// viscosity together, for one neighbour per lane of the pair loop, as two coefficients:
/// `a = along_dr dr + along_dv dv`. The pressure term joins the viscosity here because
/// Monaghan's is along `dr` too, so the loop adds one product (fused) per component (it is bound
/// by floating-point throughput; measured 6% faster than the two terms apart).
pub trait PairViscosity: Copy + Send + Sync {
    /// Whether `along_dv` can be nonzero (the loop skips it otherwise).
    const ALONG_DV: bool;

    /// `[along_dr, along_dv]` from `dv = v_i - v_j`, `dr = r_i - r_j`, `r2 = |dr|^2`, `f` with
    /// `grad_i W_ij = C f dr` (the kernel constant `C` applied to the sums),
    /// `inv_den = 1 / ((rho_i + rho_j)(r^2 + eta^2))` with `eta^2 =` [`ETA2_PER_H2`]` h^2` (the
    /// denominator both models share with density diffusion: one division a pair for all
    /// three) and `p_terms = p_i / rho_i^2 + p_j / rho_j^2`: `along_dr = -p_terms f + (viscous)`
    /// (paper eq. 8).
    fn momentum<const D: usize>(
        &self,
        dv: [Lanes; D],
        dr: [Lanes; D],
        r2: Lanes,
        f: Lanes,
        inv_den: Lanes,
        p_terms: Lanes,
    ) -> [Lanes; 2];
}

/// The regularisation `eta^2 / h^2` of `1 / (r^2 + eta^2)` in both viscosity models and in
/// density diffusion (0.01, as DualSPHysics).
pub const ETA2_PER_H2: f64 = 0.01;

/// No viscosity.
#[derive(Debug, Clone, Copy)]
pub struct Inviscid;

impl PairViscosity for Inviscid {
    const ALONG_DV: bool = false;

    #[inline(always)]
    fn momentum<const D: usize>(
        &self,
        _: [Lanes; D],
        _: [Lanes; D],
        _: Lanes,
        f: Lanes,
        _: Lanes,
        p_terms: Lanes,
    ) -> [Lanes; 2] {
        [-p_terms * f, Lanes::ZERO]
    }
}

/// Monaghan's artificial viscosity (Monaghan 1992, as in DualSPHysics):
/// `a_i -= m_j Pi_ij grad_i W_ij`, `Pi_ij = -alpha c mu_ij / rho_ij` for `v_ij . r_ij < 0`,
/// `mu_ij = h v_ij . r_ij / (r^2 + 0.01 h^2)`, `rho_ij = (rho_i + rho_j) / 2`.
#[derive(Debug, Clone, Copy)]
pub struct Artificial {
    /// `alpha c h` (m^2/s).
    alpha_c_h: f64,
}

impl Artificial {
    pub fn new(alpha: f64, c: f64, h: f64) -> Self {
        Self {
            alpha_c_h: alpha * c * h,
        }
    }
}

impl PairViscosity for Artificial {
    const ALONG_DV: bool = false;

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

/// Laminar viscosity (Morris et al. 1997; Lo & Shao 2002):
/// `a_i += m_j 4 nu (r_ij . grad_i W_ij) / ((rho_i + rho_j)(r^2 + 0.01 h^2)) v_ij`.
#[derive(Debug, Clone, Copy)]
pub struct Laminar {
    /// `4 nu` (m^2/s).
    four_nu: f64,
}

impl Laminar {
    /// `nu`: kinematic viscosity (m^2/s).
    pub fn new(nu: f64) -> Self {
        Self { four_nu: 4.0 * nu }
    }
}

impl PairViscosity for Laminar {
    const ALONG_DV: bool = true;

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

/// The viscosity model of a run.
#[derive(Debug, Clone, Copy)]
pub enum Viscosity {
    None,
    Artificial(Artificial),
    Laminar(Laminar),
}

impl Viscosity {
    /// The largest damping rate (1/s) of a lattice mode under this model times `h^2` (m^2/s),
    /// from the lattice's spectrum: Monaghan's term linearised as if every pair approached (an
    /// upper bound: it acts on approaching pairs only).
    pub fn grid_damping(&self, spectrum: &super::lattice::LatticeSpectrum) -> f64 {
        match self {
            Viscosity::None => 0.0,
            Viscosity::Artificial(a) => a.alpha_c_h * spectrum.artificial,
            Viscosity::Laminar(l) => 0.25 * l.four_nu * spectrum.laminar,
        }
    }
}
