//! What the core's test binaries share: the parameters of their particle boxes.

use pidsph_core::{Bounds, DensityDiffusion, Integrator, Periodicity, SimParams};

/// The reference density of every test box (kg/m^3).
pub const RHO0: f64 = 1000.0;

/// The parameters of the test boxes: spacing `dp`, `h = sqrt(D) dp`, sound speed `c`,
/// CFL 0.2 with the diffusive branch off, no gravity, no density diffusion, no mirror, no bounds.
pub fn box_params<const D: usize>(
    dp: f64,
    c: f64,
    integrator: Integrator,
    periodicity: Periodicity<D>,
) -> SimParams<D> {
    let h = (D as f64).sqrt() * dp;
    SimParams {
        h,
        mass: RHO0 * dp.powi(D as i32),
        rho0: RHO0,
        sound_speed: c,
        gravity: [0.0; D],
        gravity_ramp: 0.0,
        cfl: 0.2,
        diffusive_cfl: 0.0,
        skin: 0.1 * h,
        max_skin: 0.5 * h,
        integrator,
        walls: pidsph_core::WallPressure::Tait,
        diffusion: DensityDiffusion::None(pidsph_core::diffusion::NoDiffusion),
        lagged_density_rate: false,
        mirror_floor: None,
        periodicity,
        bounds: Bounds {
            min: [f64::NEG_INFINITY; D],
            max: [f64::INFINITY; D],
            wall_top: f64::INFINITY,
        },
    }
}
