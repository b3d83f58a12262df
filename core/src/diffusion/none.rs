//! No density diffusion (`density_diffusion.model = none`): the continuity equation as eq. 8
//! writes it. The pair loop compiles the term out.

use super::{DiffusionModel, Pair};
use crate::lanes::Lanes;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoDiffusion;

impl DiffusionModel for NoDiffusion {
    const NAME: &'static str = "none";
    const MEANING: &'static str = "no density diffusion: the continuity equation of eq. 8 (core/src/diffusion/none.rs)";
    const ACTIVE: bool = false;

    fn new(_delta_h_c: f64, _rho0_over_c2: f64) -> Self {
        NoDiffusion
    }

    fn delta_h_c(&self) -> f64 {
        0.0
    }

    #[inline(always)]
    fn pair(_: f64, _: &Pair) -> Lanes {
        Lanes::ZERO
    }
}
