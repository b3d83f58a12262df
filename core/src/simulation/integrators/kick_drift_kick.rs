//! Kick-drift-kick leapfrog (velocity Verlet) for velocity, density and position
//! (`numerics.integrator = kick-drift-kick`), one force evaluation a step: half a kick
//! `v + dt/2 a^n`, `rho + dt/2 drho^n`, a drift `x^{n+1} = x^n + dt v^{n+1/2}`, the evaluation at
//! the end of the step with velocity and density predicted by the rest of the old kick
//! (`v^n + dt a^n`, `rho^n + dt drho^n`), and the second half kick with its rates; the integral
//! (eq. 20) by the midpoint rule.
//!
//! Unlike the paper's scheme (eq. 10-11) the density is kicked like the velocity, so an undamped
//! grid-scale acoustic mode is amplified by 1.0007 a step at CFL 0.2 (the paper's scheme 1.013,
//! the symplectic 1.0003); on the lattice the cases' viscosity keeps it stable to CFL 0.35, but
//! Tait's dam break grows its divergence in a wall jet at CFL 0.2, so `auto` takes it only with
//! a derivative term (docs/stability.md).

use rayon::prelude::*;

use super::paper_verlet::PaperVerlet;
use super::{evaluated_at_the_end, AutoUse, Scheme};
use crate::linear_step::ModeRates;
use crate::params::SimParams;
use crate::particles::{axis_chunks, axis_chunks_mut};
use crate::simulation::stages::{packing, stage_chunks, STEP_CHUNK};
use crate::simulation::state::{built_of, Simulation};
use crate::skin::Reach;
use crate::step_stats::StatsContext;

pub struct KickDriftKick;

impl Scheme for KickDriftKick {
    const NAME: &'static str = "kick-drift-kick";
    const MEANING: &'static str =
        "velocity Verlet for velocity and density, one evaluation a step; 1.0007 a step undamped \
         at CFL 0.2, stable with the cases' viscosity to CFL 0.35, with the paper's K_d to 0.4 \
         (core/src/simulation/integrators/kick_drift_kick.rs)";
    const EVALUATIONS_PER_STEP: u32 = 1;
    const AUTO: AutoUse = AutoUse::WithDerivativeTerm {
        why: "Tait's wall jet, docs/stability.md",
    };

    fn reach<const D: usize>(params: &SimParams<D>) -> Reach {
        evaluated_at_the_end(params)
    }

    /// The paper-verlet's: its velocity update is the same; only the density, which carries
    /// no damping, is updated differently.
    fn damping_limit(lagged_density_rate: bool) -> f64 {
        PaperVerlet::damping_limit(lagged_density_rate)
    }

    fn linearised(m: &ModeRates, lagged: bool, dt: f64, [r, u, rate_prev, a_prev]: [f64; 4]) -> [f64; 4] {
        let (rh, uh) = (r + 0.5 * dt * rate_prev, u + 0.5 * dt * a_prev);
        let (r1, u1) = (rh + 0.5 * dt * rate_prev, uh + 0.5 * dt * a_prev);
        let rate1 = m.density_rate(r1, u1);
        let a1 = m.acceleration(r1, u1, if lagged { rate_prev } else { rate1 });
        [rh + 0.5 * dt * rate1, uh + 0.5 * dt * a1, rate1, a1]
    }

    /// The first half kick, the drift and the prediction in one pass, the evaluation at the
    /// step's end, and the second half kick with the step's statistics in another; the rates it
    /// leaves start the next step.
    fn step<const D: usize>(sim: &mut Simulation<D>) {
        let t = sim.time;
        let max_accel = sim.rates_at_start(t);
        let dt = sim.time_step(max_accel);
        kick_drift_predict(sim, dt);
        sim.max_accel = sim.evaluate(t + dt);
        let half = 0.5 * dt;
        let (rho0, walls) = (sim.params.rho0, sim.params.walls);
        // The second half kick with the new rates, the pressures of the new state, and the
        // step's statistics, while the chunk is in cache.
        let packing = packing(&*sim.eos, &sim.params);
        let stats = StatsContext::of(&sim.params, Self::reach(&sim.params), Some(sim.max_accel));
        let s = &sim.saved;
        let built = built_of(&sim.build_pos, &sim.neighbours);
        stage_chunks(&mut sim.particles, &mut sim.packed)
            .zip(s.rho.par_chunks(STEP_CHUNK))
            .zip(axis_chunks(&s.vel, STEP_CHUNK))
            .zip(built)
            .map(|(((mut k, rho_h), vel_h), built)| {
                let len = k.len();
                kick_density(k.rho, rho_h, k.drho, half);
                k.update_walls(walls, rho0);
                let fluid = &k.fluid[..len];
                for d in 0..D {
                    let (a, v_h, v) = (&k.acc[d][..len], &vel_h[d][..len], &mut k.vel[d][..len]);
                    for i in 0..len {
                        v[i] = if fluid[i] { v_h[i] + half * a[i] } else { v[i] };
                    }
                }
                if let Some(eos) = packing.eos {
                    k.store_pressures(eos, walls);
                }
                stats.chunk(&k.state(), &built)
            })
            .collect_into_vec(&mut sim.partial_stats);
        // The records hold the predicted state; the next step's first stage packs anew.
        sim.packed_current = false;
        sim.end_step(dt, true);
    }
}

/// The first stage over a step `dt`: the half kick with the last evaluation's rates (kept in
/// `saved` for the second), the drift, and the state the evaluation reads, the half kick
/// continued to the step's end, packed.
fn kick_drift_predict<const D: usize>(sim: &mut Simulation<D>, dt: f64) {
    let half = 0.5 * dt;
    let eos = &*sim.eos;
    let (rho0, walls) = (sim.params.rho0, sim.params.walls);
    let packing = packing(&*sim.eos, &sim.params);
    let n = sim.particles.len();
    let s = &mut sim.saved;
    for half_kicked in s.vel.iter_mut().chain([&mut s.rho]) {
        half_kicked.resize(n, 0.0);
    }
    stage_chunks(&mut sim.particles, &mut sim.packed)
        .zip(s.rho.par_chunks_mut(STEP_CHUNK))
        .zip(axis_chunks_mut(&mut s.vel, STEP_CHUNK))
        .for_each(|((mut k, rho_h), vel_h)| {
            let len = k.len();
            for ((rho_h, &rho), &drho) in rho_h.iter_mut().zip(&*k.rho).zip(k.drho) {
                *rho_h = rho + half * drho;
            }
            // Eq. 20 by the midpoint rule, then the predicted density. The walls' integrand is
            // their half-kicked density as the wall model keeps it (floored where it floors),
            // while `rho_h` stays as kicked for the second half kick.
            let mut integrand = [0.0; STEP_CHUNK];
            let integrand = &mut integrand[..len];
            k.wall_model_densities(rho_h, walls, rho0, integrand);
            eos.advance_integrals(k.integral, None, integrand, k.drho, k.completeness, dt);
            kick_density(k.rho, rho_h, k.drho, half);
            k.update_walls(walls, rho0);
            let fluid = &k.fluid[..len];
            for d in 0..D {
                let a = &k.acc[d][..len];
                let (x, v, v_h) = (
                    &mut k.pos[d][..len],
                    &mut k.vel[d][..len],
                    &mut vel_h[d][..len],
                );
                for i in 0..len {
                    // Walls never move (the pair pass leaves their acceleration zero).
                    let f = fluid[i];
                    let v_half = v[i] + half * a[i];
                    v_h[i] = if f { v_half } else { v[i] };
                    x[i] = if f { x[i] + dt * v_half } else { x[i] };
                    v[i] = if f { v_half + half * a[i] } else { v[i] };
                }
            }
            k.pack(&packing);
        });
    sim.packed_current = true;
}

/// `rho = rho_h + half drho`: a half kick of the density from the half-kicked `rho_h`.
fn kick_density(rho: &mut [f64], rho_h: &[f64], drho: &[f64], half: f64) {
    for ((rho, &rho_h), &drho) in rho.iter_mut().zip(rho_h).zip(drho) {
        *rho = rho_h + half * drho;
    }
}
