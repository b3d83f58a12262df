//! The time integrators (`numerics.integrator`): each advances the run one step around its
//! force evaluations ([`Simulation::evaluate`]) with the stages of [`super::stages`]; the state
//! at a step's start that they keep.

use rayon::prelude::*;

use super::super::particles::{axis_chunks, axis_chunks_mut};
use super::super::step_stats::StatsContext;
use super::stages::{packing, stage_chunks, STEP_CHUNK};
use super::state::{built_of, Simulation};
use crate::lanes::MIN_LEN;

/// Where an explicit integrator stage puts the positions, velocities and pressures it
/// produces.
#[derive(Debug, Clone, Copy)]
pub(super) enum StageTarget {
    /// Into the store and the packed records: the stage produces the step's new state.
    Store,
    /// Only into the packed records, for the evaluation that follows (the symplectic predictor:
    /// the corrector recomputes the store's from the start state). Saves writing four arrays
    /// and the pressures a step (and reading them in first).
    PackedOnly,
}

impl<const D: usize> Simulation<D> {
    pub(super) fn step_symplectic(&mut self) {
        let t = self.time;
        let max_accel = self.evaluate(t);
        let dt = self.time_step(max_accel);
        let half = 0.5 * dt;
        self.saved.take_from(&mut self.particles, false);
        // Predictor: half step with the forces at n. The corrector recomputes every position
        // and velocity from the start state, so the half step's live only in the packed records.
        self.explicit_stage(half, [half, 0.0, half], StageTarget::PackedOnly);
        self.evaluate(t + half);
        // Corrector: full step with the forces at n + 1/2.
        let eos = &*self.eos;
        let (rho0, walls) = (self.params.rho0, self.params.walls);
        let packing = packing(&*self.eos, &self.params);
        let stats = StatsContext::of(&self.params, None);
        let start = self.saved.chunks();
        let built = built_of(&self.build_pos, &self.neighbours);
        stage_chunks(&mut self.particles, &mut self.packed)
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
            .collect_into_vec(&mut self.partial_stats);
        self.packed_current = true;
        self.end_step(dt, false);
    }

    pub(super) fn step_paper_verlet(&mut self) {
        let t = self.time;
        let max_accel = self.rates_at_start(t);
        let dt = self.time_step(max_accel);
        self.saved.take_from(&mut self.particles, true);
        // Eq. 10 (positions), eq. 11 (density), eq. 20 (integral); predicted velocity.
        self.explicit_stage(dt, [dt, 0.5 * dt * dt, dt], StageTarget::Store);
        self.max_accel = self.evaluate(t + dt);
        // Eq. 10 (velocity): the average of the old and new accelerations.
        let p = &mut self.particles;
        let s = &self.saved;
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
        self.packed_current = false;
        self.collect_stats();
        self.end_step(dt, true);
    }

    /// [`Integrator::KickDriftKick`]: the first half kick, the drift and the prediction in one
    /// pass, the evaluation at the step's end, and the second half kick with the step's
    /// statistics in another; the rates it leaves start the next step.
    pub(super) fn step_kick_drift_kick(&mut self) {
        let t = self.time;
        let max_accel = self.rates_at_start(t);
        let dt = self.time_step(max_accel);
        self.kick_drift_predict(dt);
        self.max_accel = self.evaluate(t + dt);
        let half = 0.5 * dt;
        let (rho0, walls) = (self.params.rho0, self.params.walls);
        // The second half kick with the new rates, the pressures of the new state, and the
        // step's statistics, while the chunk is in cache.
        let packing = packing(&*self.eos, &self.params);
        let stats = StatsContext::of(&self.params, Some(self.max_accel));
        let s = &self.saved;
        let built = built_of(&self.build_pos, &self.neighbours);
        stage_chunks(&mut self.particles, &mut self.packed)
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
            .collect_into_vec(&mut self.partial_stats);
        // The records hold the predicted state; the next step's first stage packs anew.
        self.packed_current = false;
        self.end_step(dt, true);
    }

    /// The kick-drift-kick's first stage over a step `dt`: the half kick with the last
    /// evaluation's rates (kept in `saved` for the second), the drift, and the state the
    /// evaluation reads, the half kick continued to the step's end, packed.
    fn kick_drift_predict(&mut self, dt: f64) {
        let half = 0.5 * dt;
        let eos = &*self.eos;
        let (rho0, walls) = (self.params.rho0, self.params.walls);
        let packing = packing(&*self.eos, &self.params);
        let n = self.particles.len();
        let s = &mut self.saved;
        for half_kicked in s.vel.iter_mut().chain([&mut s.rho]) {
            half_kicked.resize(n, 0.0);
        }
        stage_chunks(&mut self.particles, &mut self.packed)
            .zip(s.rho.par_chunks_mut(STEP_CHUNK))
            .zip(axis_chunks_mut(&mut s.vel, STEP_CHUNK))
            .for_each(|((mut k, rho_h), vel_h)| {
                let len = k.len();
                for ((rho_h, &rho), &drho) in rho_h.iter_mut().zip(&*k.rho).zip(k.drho) {
                    *rho_h = rho + half * drho;
                }
                // Eq. 20 by the midpoint rule, then the predicted density. The walls'
                // integrand is their half-kicked density as the wall model keeps it (floored
                // where it floors), while `rho_h` stays as kicked for the second half kick.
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
        self.packed_current = true;
    }

    /// Moves the clock on by the step `dt` just taken; `rates_current`: whether the rates in
    /// the store start the next step (the schemes of one evaluation a step).
    fn end_step(&mut self, dt: f64, rates_current: bool) {
        self.time += dt;
        self.dt = dt;
        self.forces_current = rates_current;
    }

    /// One explicit stage from the start state (`saved`): the integral (eq. 20,
    /// `R = R0 + dt_rho dR/dt`), then forward Euler on the density (eq. 11,
    /// `rho = rho0 + dt_rho drho/dt`, wall densities kept at or above the reference density, the
    /// dynamic boundary's floor as in DualSPHysics), then for fluid particles
    /// `x = x0 + dt_x v0 + dt2_x a` and `v = v0 + dt_v a` (`[dt_x, dt2_x, dt_v]`); walls stay
    /// put. The rates are those of the last evaluation, at the start state. Packs the result
    /// for the next evaluation; the integral and density always go to the store, positions,
    /// velocities and pressures only for [`StageTarget::Store`].
    pub(super) fn explicit_stage(
        &mut self,
        dt_rho: f64,
        [dt_x, dt2_x, dt_v]: [f64; 3],
        target: StageTarget,
    ) {
        let eos = &*self.eos;
        let (rho0, walls) = (self.params.rho0, self.params.walls);
        let packing = packing(&*self.eos, &self.params);
        let start = self.saved.chunks();
        stage_chunks(&mut self.particles, &mut self.packed)
            .zip(start)
            .for_each(|(mut k, (r0, rho_start, pos0, vel0))| {
                // The rate reads the integral itself: start from R0 in place.
                k.integral.copy_from_slice(r0);
                eos.advance_integrals(k.integral, None, rho_start, k.drho, k.completeness, dt_rho);
                for ((rho, &rho_start), &drho) in k.rho.iter_mut().zip(rho_start).zip(k.drho) {
                    *rho = rho_start + dt_rho * drho;
                }
                k.update_walls(walls, rho0);
                // The two targets' loops are written out: one closure giving the new position and
                // velocity for both made these stages measurably slower in 2D (their share of the
                // column's time 1-2.5 points higher at every bench size).
                let n = k.len();
                let fluid = &k.fluid[..n];
                match target {
                    StageTarget::Store => {
                        for d in 0..D {
                            let (x0, v0, a) = (&pos0[d][..n], &vel0[d][..n], &k.acc[d][..n]);
                            let (x, v) = (&mut k.pos[d][..n], &mut k.vel[d][..n]);
                            for i in 0..n {
                                if fluid[i] {
                                    x[i] = x0[i] + (dt_x * v0[i] + dt2_x * a[i]);
                                    v[i] = v0[i] + dt_v * a[i];
                                } else {
                                    x[i] = x0[i];
                                    v[i] = v0[i];
                                }
                            }
                        }
                        k.pack(&packing);
                    }
                    StageTarget::PackedOnly => {
                        for i in 0..n {
                            let (r, v) = if fluid[i] {
                                (
                                    std::array::from_fn(|d| {
                                        pos0[d][i] + (dt_x * vel0[d][i] + dt2_x * k.acc[d][i])
                                    }),
                                    std::array::from_fn(|d| vel0[d][i] + dt_v * k.acc[d][i]),
                                )
                            } else {
                                (
                                    std::array::from_fn(|d| pos0[d][i]),
                                    std::array::from_fn(|d| vel0[d][i]),
                                )
                            };
                            k.packed[i].set_kinematics(r, v);
                        }
                        let mut pressure = [0.0; STEP_CHUNK];
                        k.pack_aux(&packing, Some(&mut pressure[..n]));
                    }
                }
            });
        self.packed_current = true;
    }

    /// The rates a step of one evaluation starts from (evaluated now unless the last step left
    /// them) and their largest fluid acceleration.
    pub(super) fn rates_at_start(&mut self, t: f64) -> f64 {
        if !self.forces_current {
            self.max_accel = self.evaluate(t);
            self.forces_current = true;
        }
        self.max_accel
    }
}

/// `rho = rho_h + half drho`: a half kick of the density from the half-kicked `rho_h`.
fn kick_density(rho: &mut [f64], rho_h: &[f64], drho: &[f64], half: f64) {
    for ((rho, &rho_h), &drho) in rho.iter_mut().zip(rho_h).zip(drho) {
        *rho = rho_h + half * drho;
    }
}
