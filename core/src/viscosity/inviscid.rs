//! No viscosity (`viscosity.model = none`): the momentum pair term is the pressure gradient of
//! eq. 8 alone.

use super::{PairViscosity, ViscosityParameters};
use crate::lanes::Lanes;
use crate::lattice::LatticeSpectrum;

#[derive(Debug, Clone, Copy)]
pub struct Inviscid;

impl PairViscosity for Inviscid {
    const NAME: &'static str = "none";
    const MEANING: &'static str = "no viscosity: the pressure gradient of eq. 8 alone (core/src/viscosity/inviscid.rs)";
    const ALONG_DV: bool = false;

    fn new(_: &ViscosityParameters) -> Self {
        Inviscid
    }

    fn grid_damping(&self, _: &LatticeSpectrum) -> f64 {
        0.0
    }

    fn equivalent_nu(&self, _dimensions: usize) -> f64 {
        0.0
    }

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
