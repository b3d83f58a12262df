//! The symplectic position-Verlet predictor-corrector (`numerics.integrator = symplectic`, as
//! DualSPHysics' "Symplectic"): a half step with the forces at `n`, the forces at the half
//! step, and a full step from the start state with them; the density closed with
//! `rho^{n+1} = rho^n (2 - e) / (2 + e)`, `e = -(drho/dt)^{n+1/2} dt / rho^{n+1/2}`. Two force
//! evaluations a step. Without damping its grid-scale acoustic amplification is 1.0003 a step
//! at CFL 0.2 (docs/stability.md); any viscosity or `K_d` makes it stable, within the time
//! step's diffusive branch; stable to CFL 0.5 with the cases' viscosity.

use rayon::prelude::*;

use super::{AutoUse, Scheme, StageTarget};
use crate::linear_step::ModeRates;
use crate::params::SimParams;
use crate::simulation::stages::{packing, stage_chunks};
use crate::simulation::state::{built_of, Simulation};
use crate::skin::Reach;
use crate::step_stats::StatsContext;

pub struct Symplectic;

impl Scheme for Symplectic {
    const NAME: &'static str = "symplectic";
    const MEANING: &'static str =
        "predictor-corrector, two evaluations a step; 1.0003 a step undamped at CFL 0.2, stable \
         to CFL 0.5 with the cases' viscosity (core/src/simulation/integrators/symplectic.rs)";
    const EVALUATIONS_PER_STEP: u32 = 2;
    const AUTO: AutoUse = AutoUse::Always;

    /// The predictor evaluates at `x + dt/2 v`.
    fn reach<const D: usize>(params: &SimParams<D>) -> Reach {
        Reach {
            per_speed: 0.5 * params.dt_cap(),
            extra: 0.0,
            per_accel: 0.0,
        }
    }

    /// 2 with either density rate (docs/stability.md): `current`, `v' = (1 - z + z^2/2) v`;
    /// `previous`, the corrector's force reads the rate of the step's start, `v' = (1 - z) v`.
    fn damping_limit(_lagged_density_rate: bool) -> f64 {
        2.0
    }

    /// Stores only the rate.
    fn linearised(m: &ModeRates, lagged: bool, dt: f64, [r, u, rate_prev, _]: [f64; 4]) -> [f64; 4] {
        let rate = m.density_rate(r, u);
        let a = m.acceleration(r, u, if lagged { rate_prev } else { rate });
        let (rh, uh) = (r + 0.5 * dt * rate, u + 0.5 * dt * a);
        let rate_h = m.density_rate(rh, uh);
        let ah = m.acceleration(rh, uh, if lagged { rate } else { rate_h });
        [r + dt * rate_h, u + dt * ah, rate_h, 0.0]
    }

    fn step<const D: usize>(sim: &mut Simulation<D>) {
        let t = sim.time;
        let max_accel = sim.evaluate(t);
        let dt = sim.time_step(max_accel);
        let half = 0.5 * dt;
        sim.saved.take_from(&mut sim.particles, false);
        // Predictor: half step with the forces at n. The corrector recomputes every position
        // and velocity from the start state, so the half step's live only in the packed records.
        sim.explicit_stage(half, [half, 0.0, half], StageTarget::PackedOnly);
        sim.evaluate(t + half);
        // Corrector: full step with the forces at n + 1/2.
        let eos = &*sim.eos;
        let (rho0, walls) = (sim.params.rho0, sim.params.walls);
        let packing = packing(&*sim.eos, &sim.params);
        let stats = StatsContext::of(&sim.params, Self::reach(&sim.params), None);
        let start = sim.saved.chunks();
        let built = built_of(&sim.build_pos, &sim.neighbours);
        stage_chunks(&mut sim.particles, &mut sim.packed)
            .zip(start)
            .zip(built)
            .map(|((mut k, (r0, rho_start, pos0, vel0)), built)| {
                // The integral from the half step's density, before the density moves on.
                eos.advance_integrals(k.integral, Some(r0), k.rho, k.drho, k.completeness, dt);
                for ((rho, &drho), &rho_start) in k.rho.iter_mut().zip(k.drho).zip(rho_start) {
                    let e = -drho * dt / *rho;
                    *rho = rho_start * (2.0 - e) / (2.0 + e);
                }
                k.update_walls(walls, rho0);
                let n = k.len();
                let fluid = &k.fluid[..n];
                for d in 0..D {
                    let (x0, v0, a) = (&pos0[d][..n], &vel0[d][..n], &k.acc[d][..n]);
                    let (x, v) = (&mut k.pos[d][..n], &mut k.vel[d][..n]);
                    for i in 0..n {
                        // Walls keep the start state (the predictor left the store's positions
                        // of walls unwritten too). Both values and a select, over slices of one
                        // length: the loop vectorises.
                        let v_new = v0[i] + dt * a[i];
                        let x_new = x0[i] + half * (v_new + v0[i]);
                        let f = fluid[i];
                        v[i] = if f { v_new } else { v0[i] };
                        x[i] = if f { x_new } else { x0[i] };
                    }
                }
                // The next step's first evaluation and this step's statistics, while the
                // chunk is in cache.
                k.pack(&packing);
                stats.chunk(&k.state(), &built)
            })
            .collect_into_vec(&mut sim.partial_stats);
        sim.packed_current = true;
        sim.end_step(dt, false);
    }
}
