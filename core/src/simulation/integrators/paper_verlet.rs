//! The paper's scheme, eq. 10-11 (`numerics.integrator = paper-verlet`): velocity Verlet for
//! position and velocity, forward Euler for density and for the integral (eq. 20). One force
//! evaluation a step; the density rate and viscosity at the new positions use the predicted
//! velocity `v^n + dt a^n`. Kept for reproduction: undamped acoustic modes grow under it, 1.013
//! a step at CFL 0.2 (NOTES.md, docs/stability.md).

use rayon::prelude::*;

use super::{evaluated_at_the_end, AutoUse, Scheme, StageTarget};
use crate::lanes::MIN_LEN;
use crate::linear_step::ModeRates;
use crate::params::SimParams;
use crate::simulation::state::Simulation;
use crate::skin::Reach;

pub struct PaperVerlet;

impl Scheme for PaperVerlet {
    const NAME: &'static str = "paper-verlet";
    const MEANING: &'static str = "eq. 10-11, one evaluation a step; undamped acoustic modes grow \
         (core/src/simulation/integrators/paper_verlet.rs)";
    const EVALUATIONS_PER_STEP: u32 = 1;
    const AUTO: AutoUse = AutoUse::Never;

    fn reach<const D: usize>(params: &SimParams<D>) -> Reach {
        evaluated_at_the_end(params)
    }

    /// `current`: 1; `previous` (the rate a whole step old): `2 (sqrt 2 - 1)`
    /// (docs/stability.md).
    fn damping_limit(lagged_density_rate: bool) -> f64 {
        if lagged_density_rate {
            2.0 * (std::f64::consts::SQRT_2 - 1.0)
        } else {
            1.0
        }
    }

    fn linearised(m: &ModeRates, lagged: bool, dt: f64, [r, u, rate_prev, a_prev]: [f64; 4]) -> [f64; 4] {
        let r1 = r + dt * rate_prev;
        let u_pred = u + dt * a_prev;
        let rate1 = m.density_rate(r1, u_pred);
        let a1 = m.acceleration(r1, u_pred, if lagged { rate_prev } else { rate1 });
        [r1, u + 0.5 * dt * (a_prev + a1), rate1, a1]
    }

    fn step<const D: usize>(sim: &mut Simulation<D>) {
        let t = sim.time;
        let max_accel = sim.rates_at_start(t);
        let dt = sim.time_step(max_accel);
        sim.saved.take_from(&mut sim.particles, true);
        // Eq. 10 (positions), eq. 11 (density), eq. 20 (integral); predicted velocity.
        sim.explicit_stage(dt, [dt, 0.5 * dt * dt, dt], StageTarget::Store);
        sim.max_accel = sim.evaluate(t + dt);
        // Eq. 10 (velocity): the average of the old and new accelerations.
        let p = &mut sim.particles;
        let s = &sim.saved;
        for d in 0..D {
            (
                &mut p.vel[d][..],
                &p.acc[d][..],
                &s.vel[d][..],
                &s.acc[d][..],
                &p.fluid[..],
            )
                .into_par_iter()
                .with_min_len(MIN_LEN)
                .for_each(|(v, a, v0, a0, &fluid)| {
                    if fluid {
                        *v = v0 + 0.5 * dt * (a0 + a);
                    }
                });
        }
        // The velocities changed after the last packing.
        sim.packed_current = false;
        sim.collect_stats();
        sim.end_step(dt, true);
    }
}
