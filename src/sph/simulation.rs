//! One run's owned state and the time loop: force evaluation (eq. 7-8), the integrators
//! (`Integrator`) and the adaptive time step (eq. 12). No globals: a `Simulation` is `Send`, so
//! a study can run many of them on a thread pool.

use std::time::{Duration, Instant};

use rayon::prelude::*;

use super::boundary::{self, WallPressure};
use super::diffusion::{self, DensityDiffusion};
use super::eos::EquationOfState;
use super::forces::{interact, interact_density, Packed, PairContext};
use super::kernel::WendlandC2;
use super::neighbours::{MinImage, NeighbourList, Periodicity};
use super::particles::{heap_bytes, Particles};
use super::skin::SkinRule;
pub use super::step_stats::StepStats;
use super::step_stats::{built_chunks, ChunkState, PartialStats, StatsContext};
use super::time_step::{self, DtBranchCounts, LatticeSpectrum};
use super::viscosity::{Inviscid, PairViscosity, Viscosity};

/// Time integration scheme (`numerics.integrator`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Integrator {
    /// Symplectic position-Verlet predictor-corrector (as DualSPHysics' "Symplectic"): a half
    /// step, forces at the half step, a full step; density closed with
    /// `rho^{n+1} = rho^n (2 - e) / (2 + e)`, `e = -(drho/dt)^{n+1/2} dt / rho^{n+1/2}`.
    /// Two force evaluations per step. Without damping its grid-scale acoustic amplification is
    /// 1.0003 per step at CFL 0.2 (docs/stability.md); any viscosity or `K_d` makes it stable,
    /// within the time step's diffusive branch.
    Symplectic,
    /// The paper's scheme, eq. 10-11: velocity Verlet for position and velocity, forward Euler for
    /// density and for the integral (eq. 20). One force evaluation per step; the density rate and
    /// viscosity at the new positions use the predicted velocity `v^n + dt a^n`. Kept for
    /// reproduction: undamped acoustic modes grow under it (NOTES.md).
    PaperVerlet,
}

/// The domain of the fluid (non-periodic axes only). Where the walls have a finite top, a fluid
/// particle outside the box above `wall_top`, or above `ymax`, has left the tank over its walls
/// (a splash): physics, and removed from the run, as DualSPHysics excludes its out-of-domain
/// particles. Any other particle outside the box went through a wall: a numerical failure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    pub xmin: f64,
    pub xmax: f64,
    pub ymin: f64,
    pub ymax: f64,
    /// Height of the walls' top (m); infinite where nothing can leave over a wall.
    pub wall_top: f64,
}

/// Where a fluid particle is with respect to the domain.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Place {
    Inside,
    /// Left over a wall's top or out of the top of the domain.
    Escaped,
    /// Through a wall or the bottom.
    Breached,
}

impl Bounds {
    pub(super) fn place(&self, x: f64, y: f64, periodic_x: bool, periodic_y: bool) -> Place {
        let inside_x = periodic_x || (x >= self.xmin && x <= self.xmax);
        let inside_y = periodic_y || (y >= self.ymin && y <= self.ymax);
        if inside_x && inside_y {
            Place::Inside
        } else if self.wall_top.is_finite()
            && !periodic_y
            && (y > self.ymax || (!inside_x && y > self.wall_top))
        {
            Place::Escaped
        } else {
            Place::Breached
        }
    }
}

/// Physical and numerical parameters of one simulation, fully resolved (SI units).
#[derive(Debug, Clone)]
pub struct SimParams {
    /// Smoothing length h (m).
    pub h: f64,
    /// Mass of every particle (kg).
    pub mass: f64,
    /// Reference density rho0 (kg/m^3).
    pub rho0: f64,
    /// Speed of sound c (m/s).
    pub sound_speed: f64,
    /// Gravitational acceleration vector at full strength (m/s^2).
    pub gravity: [f64; 2],
    /// Gravity ramps in smoothly, `g (1 - cos(pi t / T)) / 2`, over this time T (s); 0 = none.
    pub gravity_ramp: f64,
    /// CFL number of eq. 12.
    pub cfl: f64,
    /// Fraction of the derivative term's and viscosity's stability bound that the time step's
    /// diffusive branch allows ([`time_step`]); 0 switches the branch off (the paper's eq. 12).
    pub diffusive_cfl: f64,
    /// Smallest Verlet-list skin of a pair of fluid particles (m): each has half of it at least
    /// ([`super::skin`]; the list holds pairs closer than `2h + s_i + s_j`).
    pub skin: f64,
    /// Largest skin of a pair (m), lowered where a periodic axis is too short for it. At each
    /// rebuild each fluid particle's share is chosen from its own speed so that it lasts about
    /// [`super::skin::REBUILD_INTERVAL`] steps, within `[skin / 2, max_skin / 2]`: a still
    /// column keeps the thinnest list, and a fast particle widens only its own pairs.
    pub max_skin: f64,
    pub integrator: Integrator,
    /// The pressure law of wall particles.
    pub walls: WallPressure,
    /// Density diffusion in the continuity equation.
    pub diffusion: DensityDiffusion,
    /// The EOS reads `drho/dt` of the previous force evaluation instead of the current one,
    /// so density and forces fuse into one pass.
    pub lagged_density_rate: bool,
    /// Height of a symmetric (mirror) floor, if any (m): fluid particles near it see their
    /// ghosts ([`super::mirror`]).
    pub mirror_floor: Option<f64>,
    pub periodicity: Periodicity,
    /// Box that fluid must not leave.
    pub bounds: Bounds,
}

impl SimParams {
    /// The largest time step eq. 12 can ever give, `CFL h / c` (s).
    pub fn dt_cap(&self) -> f64 {
        self.cfl * self.h / self.sound_speed
    }
}

/// Wall-clock time spent in each phase of the step loop, for profiles and benchmarks.
#[derive(Debug, Clone, Copy, Default)]
pub struct PhaseTimes {
    /// Re-sorting and Verlet-list builds.
    pub neighbours: Duration,
    /// Density (continuity) passes, on their own or fused with the force pass.
    pub density_pass: Duration,
    /// Force passes (with the EOS evaluation before them).
    pub force_pass: Duration,
    /// Everything else inside `step`: integrator updates, statistics.
    pub integration: Duration,
}

/// The owned state of one run.
pub struct Simulation {
    pub params: SimParams,
    /// Read through [`Simulation::particles`]: the step keeps copies of the state (the packed
    /// pair-loop records, the start of a step) that outside writes would bypass.
    particles: Particles,
    pub kernel: WendlandC2,
    eos: Box<dyn EquationOfState>,
    viscosity: Viscosity,
    neighbours: NeighbourList,
    /// Simulated time (s).
    pub time: f64,
    /// Steps taken.
    pub steps: u64,
    /// Last time step (s).
    pub dt: f64,
    /// Neighbour-list rebuilds so far.
    pub rebuilds: u64,
    /// Steps whose `dt` each branch of the time step set.
    pub dt_branches: DtBranchCounts,
    /// Fluid particles removed so far because they left the tank over its walls.
    pub escaped: usize,
    /// When the first of them left (s).
    pub first_escape_time: Option<f64>,
    /// The diffusive branch of the time step (s), constant for a run; infinite when off.
    dt_diffusive: f64,
    /// Whether `particles.ax/ay/drho` hold the forces of the current state (paper scheme).
    forces_current: bool,
    /// Positions at the last neighbour-list build.
    build_x: Vec<f64>,
    build_y: Vec<f64>,
    /// The largest overrun of a fluid particle's share of the skin (m, [`SkinRule::overrun`]),
    /// measured after each step; 0 when none overran: the list is rebuilt when positive.
    skin_overrun: f64,
    last_stats: StepStats,
    saved: SavedState,
    /// What the pair loops read of each neighbour, packed into one cache line per particle
    /// by the stage that produced the state (see [`Packed`]).
    packed: Vec<Packed>,
    /// Whether `packed` (and `particles.p`, where pressures are packed) describe the current
    /// state; a rebuild re-sorts the store and clears it.
    packed_current: bool,
    /// Time spent per phase since the start.
    pub times: PhaseTimes,
    partial_stats: Vec<PartialStats>,
}

/// The state at the start of a step, kept by the integrators.
#[derive(Debug, Clone, Default)]
struct SavedState {
    x: Vec<f64>,
    y: Vec<f64>,
    vx: Vec<f64>,
    vy: Vec<f64>,
    ax: Vec<f64>,
    ay: Vec<f64>,
    rho: Vec<f64>,
    integral: Vec<f64>,
}

impl SavedState {
    /// The start state in chunks of [`STEP_CHUNK`], matching [`stage_chunks`]:
    /// `(integral, rho, x, y, vx, vy)`.
    #[allow(clippy::type_complexity)]
    fn chunks(
        &self,
    ) -> (
        rayon::slice::Chunks<'_, f64>,
        rayon::slice::Chunks<'_, f64>,
        rayon::slice::Chunks<'_, f64>,
        rayon::slice::Chunks<'_, f64>,
        rayon::slice::Chunks<'_, f64>,
        rayon::slice::Chunks<'_, f64>,
    ) {
        let c = STEP_CHUNK;
        (
            self.integral.par_chunks(c),
            self.rho.par_chunks(c),
            self.x.par_chunks(c),
            self.y.par_chunks(c),
            self.vx.par_chunks(c),
            self.vy.par_chunks(c),
        )
    }

    /// Makes the store's state the start state without copying it: the store's buffers and
    /// these trade places, and the stage that follows writes every particle of the store's.
    /// The accelerations are copied (`with_accel`), as the evaluation overwrites them.
    fn take_from(&mut self, p: &mut Particles, with_accel: bool) {
        let n = p.len();
        for (mine, store) in [
            (&mut self.x, &mut p.x),
            (&mut self.y, &mut p.y),
            (&mut self.vx, &mut p.vx),
            (&mut self.vy, &mut p.vy),
            (&mut self.rho, &mut p.rho),
            (&mut self.integral, &mut p.integral),
        ] {
            mine.resize(n, 0.0);
            std::mem::swap(mine, store);
        }
        if with_accel {
            self.ax.clone_from(&p.ax);
            self.ay.clone_from(&p.ay);
        }
    }
}

use super::MIN_LEN;

impl Simulation {
    /// A simulation of `particles` (at rest or not) with the given models.
    pub fn new(
        params: SimParams,
        particles: Particles,
        eos: Box<dyn EquationOfState>,
        viscosity: Viscosity,
    ) -> Self {
        let kernel = WendlandC2::new(params.h);
        let mut particles = particles;
        particles.shrink_to_fit();
        let mut params = params;
        // A periodic axis needs three grid cells of a cutoff across its length.
        for axis in [params.periodicity.x, params.periodicity.y]
            .into_iter()
            .flatten()
        {
            let widest = axis.length / 3.0 - kernel.support();
            params.max_skin = params.max_skin.min(widest).max(params.skin);
        }
        let neighbours = NeighbourList::new(kernel.support());
        let dt_diffusive = diffusive_time_step(&params, &kernel, &*eos, &viscosity);
        let mut sim = Self {
            params,
            particles,
            kernel,
            eos,
            viscosity,
            neighbours,
            time: 0.0,
            steps: 0,
            dt: 0.0,
            rebuilds: 0,
            dt_branches: DtBranchCounts::default(),
            escaped: 0,
            first_escape_time: None,
            dt_diffusive,
            forces_current: false,
            build_x: Vec::new(),
            build_y: Vec::new(),
            skin_overrun: 0.0,
            last_stats: StepStats::default(),
            saved: SavedState::default(),
            packed: Vec::new(),
            packed_current: false,
            times: PhaseTimes::default(),
            partial_stats: Vec::new(),
        };
        sim.rebuild_neighbours();
        sim.last_stats = sim.measure();
        sim
    }

    /// The particle store (fluid and walls, sorted by cell; `id` gives the original order).
    pub fn particles(&self) -> &Particles {
        &self.particles
    }

    /// The equation of state of this run.
    pub fn eos(&self) -> &dyn EquationOfState {
        &*self.eos
    }

    /// Statistics of the current state (after the last step).
    pub fn stats(&self) -> &StepStats {
        &self.last_stats
    }

    /// The current neighbour list.
    pub fn neighbour_list(&self) -> &NeighbourList {
        &self.neighbours
    }

    /// Heap memory the run holds (bytes): the particle store, the neighbour list and search
    /// buffers, the start-of-step state, the packed copy and the positions at the last build,
    /// by capacity (reserved room included).
    pub fn heap_bytes(&self) -> usize {
        let s = &self.saved;
        let saved: usize = [&s.x, &s.y, &s.vx, &s.vy, &s.ax, &s.ay, &s.rho, &s.integral]
            .iter()
            .map(|v| heap_bytes(v))
            .sum();
        self.particles.heap_bytes()
            + self.neighbours.heap_bytes()
            + saved
            + heap_bytes(&self.packed)
            + heap_bytes(&self.build_x)
            + heap_bytes(&self.build_y)
            + heap_bytes(&self.partial_stats)
    }

    /// Number of directed pairs in the neighbour list.
    pub fn pair_count(&self) -> usize {
        self.neighbours.pair_count()
    }

    /// The largest time step eq. 12 can ever give, `CFL h / c` (s).
    pub fn dt_cap(&self) -> f64 {
        self.params.dt_cap()
    }

    /// The diffusive branch of the time step (s): infinite when it is off or nothing damps.
    pub fn dt_diffusive(&self) -> f64 {
        self.dt_diffusive
    }

    /// Gravity at time `t`, with the ramp.
    pub fn gravity_at(&self, t: f64) -> [f64; 2] {
        let ramp = self.params.gravity_ramp;
        let s = if ramp > 0.0 && t < ramp {
            0.5 * (1.0 - (std::f64::consts::PI * t / ramp).cos())
        } else {
            1.0
        };
        [self.params.gravity[0] * s, self.params.gravity[1] * s]
    }

    /// Advances one time step and returns the statistics of the new state.
    pub fn step(&mut self) -> StepStats {
        let start = Instant::now();
        let before = self.times;
        self.maybe_rebuild();
        match self.params.integrator {
            Integrator::Symplectic => self.step_symplectic(),
            Integrator::PaperVerlet => self.step_paper_verlet(),
        }
        self.steps += 1;
        // The last stage summed the statistics of each chunk (`partial_stats`).
        self.last_stats = self.finish_stats();
        if self.last_stats.escaped > 0 {
            self.remove_escaped();
        }
        self.eos.adapt(&self.last_stats, self.dt);
        let inner = (self.times.neighbours - before.neighbours)
            + (self.times.density_pass - before.density_pass)
            + (self.times.force_pass - before.force_pass);
        self.times.integration += start.elapsed().saturating_sub(inner);
        self.last_stats
    }

    /// Recomputes pressures and forces of the current state without advancing (for output).
    pub fn refresh_forces(&mut self) {
        let t = self.time;
        self.evaluate(t);
        self.forces_current = true;
    }

    /// Removes the fluid particles that left the tank over its walls, rebuilds the list and
    /// measures the rest; the step's statistics keep the count that left.
    fn remove_escaped(&mut self) {
        let stats = StatsContext::of(&self.params);
        let p = &self.particles;
        let escaped = |i: usize| p.fluid[i] && stats.place(p.x[i], p.y[i]) == Place::Escaped;
        let gone: Vec<bool> = (0..p.len()).map(escaped).collect();
        self.particles.retain(|i| !gone[i]);
        let left = self.last_stats.escaped;
        self.escaped += left;
        self.first_escape_time.get_or_insert(self.time);
        self.rebuild_neighbours();
        // The accelerations included the removed particles (paper scheme).
        self.forces_current = false;
        self.last_stats = self.measure();
        self.last_stats.escaped = left;
    }

    fn maybe_rebuild(&mut self) {
        // The list covers the positions this step evaluates at while no fluid particle would
        // move past its share of the skin (the last step's statistics measured the overrun).
        if self.skin_overrun > 0.0 {
            self.rebuild_neighbours();
        }
    }

    fn rebuild_neighbours(&mut self) {
        let start = Instant::now();
        self.neighbours.rebuild(
            &mut self.particles,
            &self.params.periodicity,
            &SkinRule::of(&self.params),
            // The start-of-step buffers hold nothing between steps.
            [
                &mut self.saved.x,
                &mut self.saved.y,
                &mut self.saved.vx,
                &mut self.saved.vy,
            ],
        );
        self.build_x.clone_from(&self.particles.x);
        self.build_y.clone_from(&self.particles.y);
        // Until measured, as no particle has moved.
        self.skin_overrun = 0.0;
        self.rebuilds += 1;
        // The store was re-sorted.
        self.packed_current = false;
        self.times.neighbours += start.elapsed();
    }

    /// Eq. 12 with the diffusive branch ([`time_step::time_step`]); counts the branch.
    fn time_step(&mut self, max_accel: f64) -> f64 {
        let p = &self.params;
        let (dt, branch) =
            time_step::time_step(p.cfl, p.h, p.sound_speed, max_accel, self.dt_diffusive);
        self.dt_branches.add(branch);
        dt
    }

    fn step_symplectic(&mut self) {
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
        let stats = StatsContext::of(&self.params);
        let start = self.saved.chunks();
        let built = built_chunks(
            &self.build_x,
            &self.build_y,
            self.neighbours.shares(),
            STEP_CHUNK,
        );
        stage_chunks(&mut self.particles, &mut self.packed)
            .zip(start)
            .zip(built)
            .map(|((mut k, (r0, rho_start, x0, y0, vx0, vy0)), built)| {
                // The integral from the half step's density, before the density moves on.
                eos.advance_integrals(k.integral, Some(r0), k.rho, k.drho, k.completeness, dt);
                for ((rho, &drho), &rho_start) in k.rho.iter_mut().zip(k.drho).zip(rho_start) {
                    let e = -drho * dt / *rho;
                    *rho = rho_start * (2.0 - e) / (2.0 + e);
                }
                k.update_walls(walls, rho0);
                let n = k.x.len();
                let (x0, y0, vx0, vy0) = (&x0[..n], &y0[..n], &vx0[..n], &vy0[..n]);
                let (ax, ay, fluid) = (&k.ax[..n], &k.ay[..n], &k.fluid[..n]);
                for i in 0..n {
                    // Walls keep the start state (the predictor left the store's positions
                    // of walls unwritten too). Both values and a select, over slices of one
                    // length: the loop vectorises.
                    let (vx, vy) = (vx0[i] + dt * ax[i], vy0[i] + dt * ay[i]);
                    let (x, y) = (x0[i] + half * (vx + vx0[i]), y0[i] + half * (vy + vy0[i]));
                    let f = fluid[i];
                    k.vx[i] = if f { vx } else { vx0[i] };
                    k.vy[i] = if f { vy } else { vy0[i] };
                    k.x[i] = if f { x } else { x0[i] };
                    k.y[i] = if f { y } else { y0[i] };
                }
                // The next step's first evaluation and this step's statistics, while the
                // chunk is in cache.
                k.pack(&packing);
                stats.chunk(&k.state(), &built)
            })
            .collect_into_vec(&mut self.partial_stats);
        self.packed_current = true;
        self.time = t + dt;
        self.dt = dt;
        self.forces_current = false;
    }

    fn step_paper_verlet(&mut self) {
        let t = self.time;
        if !self.forces_current {
            self.evaluate(t);
        }
        let max_accel = self.fluid_max_accel();
        let dt = self.time_step(max_accel);
        self.saved.take_from(&mut self.particles, true);
        // Eq. 10 (positions), eq. 11 (density), eq. 20 (integral); predicted velocity.
        self.explicit_stage(dt, [dt, 0.5 * dt * dt, dt], StageTarget::Store);
        self.evaluate(t + dt);
        // Eq. 10 (velocity): the average of the old and new accelerations.
        let p = &mut self.particles;
        let s = &self.saved;
        (
            &mut p.vx[..],
            &mut p.vy[..],
            &p.ax[..],
            &p.ay[..],
            &s.vx[..],
            &s.vy[..],
            &s.ax[..],
            &s.ay[..],
            &p.fluid[..],
        )
            .into_par_iter()
            .with_min_len(MIN_LEN)
            .for_each(|(vx, vy, ax, ay, vx0, vy0, ax0, ay0, &fluid)| {
                if fluid {
                    *vx = vx0 + 0.5 * dt * (ax0 + ax);
                    *vy = vy0 + 0.5 * dt * (ay0 + ay);
                }
            });
        // The velocities changed after the last packing.
        self.packed_current = false;
        self.collect_stats();
        self.time = t + dt;
        self.dt = dt;
        self.forces_current = true;
    }

    /// One explicit stage from the start state (`saved`): the integral (eq. 20,
    /// `R = R0 + dt_rho dR/dt`), then forward Euler on the density (eq. 11,
    /// `rho = rho0 + dt_rho drho/dt`, wall densities kept at or above the reference density, the
    /// dynamic boundary's floor as in DualSPHysics), then for fluid particles
    /// `x = x0 + dt_x v0 + dt2_x a` and `v = v0 + dt_v a` (`[dt_x, dt2_x, dt_v]`); walls stay
    /// put. The rates are those of the last evaluation, at the start state. Packs the result
    /// for the next evaluation; the integral and density always go to the store, positions,
    /// velocities and pressures only for [`StageTarget::Store`].
    fn explicit_stage(&mut self, dt_rho: f64, [dt_x, dt2_x, dt_v]: [f64; 3], target: StageTarget) {
        let eos = &*self.eos;
        let (rho0, walls) = (self.params.rho0, self.params.walls);
        let packing = packing(&*self.eos, &self.params);
        let start = self.saved.chunks();
        stage_chunks(&mut self.particles, &mut self.packed)
            .zip(start)
            .for_each(|(mut k, (r0, rho_start, x0, y0, vx0, vy0))| {
                // The rate reads the integral itself: start from R0 in place.
                k.integral.copy_from_slice(r0);
                eos.advance_integrals(k.integral, None, rho_start, k.drho, k.completeness, dt_rho);
                for ((rho, &rho_start), &drho) in k.rho.iter_mut().zip(rho_start).zip(k.drho) {
                    *rho = rho_start + dt_rho * drho;
                }
                k.update_walls(walls, rho0);
                // The two targets' loops are written out: one closure giving `[x, y, vx, vy]`
                // for both made these stages measurably slower (their share of the column's time
                // 1-2.5 points higher at every bench size).
                match target {
                    StageTarget::Store => {
                        for i in 0..k.x.len() {
                            if k.fluid[i] {
                                k.x[i] = x0[i] + (dt_x * vx0[i] + dt2_x * k.ax[i]);
                                k.y[i] = y0[i] + (dt_x * vy0[i] + dt2_x * k.ay[i]);
                                k.vx[i] = vx0[i] + dt_v * k.ax[i];
                                k.vy[i] = vy0[i] + dt_v * k.ay[i];
                            } else {
                                k.x[i] = x0[i];
                                k.y[i] = y0[i];
                                k.vx[i] = vx0[i];
                                k.vy[i] = vy0[i];
                            }
                        }
                        k.pack(&packing);
                    }
                    StageTarget::PackedOnly => {
                        for i in 0..k.x.len() {
                            k.packed[i].kin = if k.fluid[i] {
                                [
                                    x0[i] + (dt_x * vx0[i] + dt2_x * k.ax[i]),
                                    y0[i] + (dt_x * vy0[i] + dt2_x * k.ay[i]),
                                    vx0[i] + dt_v * k.ax[i],
                                    vy0[i] + dt_v * k.ay[i],
                                ]
                            } else {
                                [x0[i], y0[i], vx0[i], vy0[i]]
                            };
                        }
                        let mut pressure = [0.0; STEP_CHUNK];
                        k.pack_aux(&packing, Some(&mut pressure[..k.x.len()]));
                    }
                }
            });
        self.packed_current = true;
    }

    fn fluid_max_accel(&self) -> f64 {
        let p = &self.particles;
        let mut a2: f64 = 0.0;
        for i in 0..p.len() {
            if p.fluid[i] {
                a2 = a2.max(p.ax[i] * p.ax[i] + p.ay[i] * p.ay[i]);
            }
        }
        a2.sqrt()
    }

    /// Density rates, pressures and accelerations of the current state at time `t`
    /// (eq. 7-8 and the EOS). Returns the largest fluid acceleration.
    fn evaluate(&mut self, t: f64) -> f64 {
        let gravity = self.gravity_at(t);
        match self.viscosity {
            Viscosity::None => self.evaluate_with(Inviscid, gravity),
            Viscosity::Artificial(v) => self.evaluate_with(v, gravity),
            Viscosity::Laminar(v) => self.evaluate_with(v, gravity),
        }
    }

    fn evaluate_with<V: PairViscosity>(&mut self, visc: V, gravity: [f64; 2]) -> f64 {
        let eos = &*self.eos;
        let ctx = PairContext {
            kernel: self.kernel,
            mass: self.params.mass,
            mx: MinImage::new(self.params.periodicity.x),
            my: MinImage::new(self.params.periodicity.y),
            gravity,
            visc,
            delta_h_c: self.params.diffusion.delta_h_c(),
            hydrostatic_gradient: self.params.diffusion.hydrostatic_gradient(gravity[1]),
            eta2: super::viscosity::ETA2_PER_H2 * self.params.h * self.params.h,
            mirror_floor: self.params.mirror_floor,
        };
        let kind = self.params.diffusion.kind();
        let start = Instant::now();
        let density_first = separate_density_pass(eos, &self.params);
        let packing = packing(eos, &self.params);
        let p = &mut self.particles;
        // The last integrator stage packed the state it produced, unless a rebuild re-sorted it.
        if !self.packed_current {
            pack(&mut self.packed, p, &packing);
            self.packed_current = true;
        }
        let list = &self.neighbours;
        let shepard = eos.uses_completeness();
        if density_first {
            // The pressure needs drho/dt: density pass, EOS, then the force pass.
            if shepard {
                interact_density::<V, false, true>(kind, &ctx, list, p, &self.packed);
            } else {
                interact_density::<V, false, false>(kind, &ctx, list, p, &self.packed);
            }
            let mid = Instant::now();
            self.times.density_pass += mid - start;
            pack_pressures(&mut self.packed, p, eos, self.params.walls);
            let a =
                interact::<V, false, true, false, { diffusion::NONE }>(&ctx, list, p, &self.packed);
            self.times.force_pass += mid.elapsed();
            a
        } else {
            // Tait, or PID with the previous evaluation's drho/dt: EOS while packing, then one
            // fused pair pass.
            let a = if shepard {
                interact_density::<V, true, true>(kind, &ctx, list, p, &self.packed)
            } else {
                interact_density::<V, true, false>(kind, &ctx, list, p, &self.packed)
            };
            self.times.force_pass += start.elapsed();
            a
        }
    }

    /// Statistics of the current state, in a pass of their own (at the start, and after a
    /// paper-scheme step; the symplectic corrector sums them while updating).
    fn measure(&mut self) -> StepStats {
        self.collect_stats();
        self.finish_stats()
    }

    /// Sums the statistics of each chunk of the store into `partial_stats`.
    fn collect_stats(&mut self) {
        let stats = StatsContext::of(&self.params);
        let built = built_chunks(
            &self.build_x,
            &self.build_y,
            self.neighbours.shares(),
            STEP_CHUNK,
        );
        stage_chunks(&mut self.particles, &mut self.packed)
            .zip(built)
            .map(|(k, built)| stats.chunk(&k.state(), &built))
            .collect_into_vec(&mut self.partial_stats);
    }

    /// Combines `partial_stats` in chunk order, so that the sums do not depend on the thread
    /// count, and keeps the displacement since the last neighbour build.
    fn finish_stats(&mut self) -> StepStats {
        let t = self
            .partial_stats
            .iter()
            .fold(PartialStats::default(), |a, c| a.combine(c));
        self.skin_overrun = t.skin_overrun;
        t.finish(self.params.mass)
    }
}

/// The diffusive branch of the time step of a run (s): `diffusive_cfl z / mu_max`, with
/// `mu_max` the largest grid-scale damping rate of the derivative term (`K_d (G_max h)^2 / h^2`),
/// the viscosity and density diffusion on the run's lattice (spacing `sqrt(m / rho0)`), `z` the integrator's
/// damping limit ([`time_step::damping_limit`]).
fn diffusive_time_step(
    params: &SimParams,
    kernel: &WendlandC2,
    eos: &dyn EquationOfState,
    viscosity: &Viscosity,
) -> f64 {
    if params.diffusive_cfl <= 0.0 {
        return f64::INFINITY;
    }
    let dp = (params.mass / params.rho0).sqrt();
    let spectrum = LatticeSpectrum::of(kernel, dp);
    let h2 = params.h * params.h;
    let kd = if eos.uses_density_rate() {
        eos.derivative_gain()
    } else {
        0.0
    };
    // Density diffusion damps a density mode with the laminar operator's spectrum, at
    // `delta h c` times it (src/sph/diffusion.rs); its limit under both integrators is z = 2,
    // not below the velocity modes' limits, so one sum of the rates is conservative.
    let diffusion = params.diffusion.delta_h_c() * spectrum.laminar;
    let mu_max = (kd * spectrum.grad_div + viscosity.grid_damping(&spectrum) + diffusion) / h2;
    let limit = time_step::damping_limit(params.integrator, params.lagged_density_rate);
    time_step::diffusive_dt(params.diffusive_cfl, limit, mu_max)
}

/// Whether an evaluation runs a density pass before the force pass: the pressure needs this
/// evaluation's `drho/dt`.
fn separate_density_pass(eos: &dyn EquationOfState, params: &SimParams) -> bool {
    eos.uses_density_rate() && !params.lagged_density_rate
}

/// How a stage computes the pressures it packs.
struct Packing<'a> {
    /// The EOS to compute pressures with while packing: none when a density pass must come
    /// first.
    eos: Option<&'a dyn EquationOfState>,
    /// The walls' pressure law.
    walls: WallPressure,
}

fn packing<'a>(eos: &'a dyn EquationOfState, params: &SimParams) -> Packing<'a> {
    Packing {
        eos: (!separate_density_pass(eos, params)).then_some(eos),
        walls: params.walls,
    }
}

/// Where an explicit integrator stage puts the positions, velocities and pressures it
/// produces.
#[derive(Debug, Clone, Copy)]
enum StageTarget {
    /// Into the store and the packed records: the stage produces the step's new state.
    Store,
    /// Only into the packed records, for the evaluation that follows (the symplectic predictor:
    /// the corrector recomputes the store's from the start state). Saves writing four arrays
    /// and the pressures a step (and reading them in first).
    PackedOnly,
}

/// Particles per work item of the per-particle passes around the pair loops. Each stage of the
/// step is one parallel region over such chunks, with plain (vectorisable) loops inside and one
/// dynamic EOS call per chunk: many small parallel regions cost two threads more in wake-ups than
/// they save.
const STEP_CHUNK: usize = MIN_LEN;

/// Packs positions, velocities and densities; with `eos`, also computes the pressures (into
/// `p.p`) and packs their terms in the same pass (otherwise [`pack_pressures`] follows). The
/// integrator stages pack as they go ([`StageChunk::pack`]); this is for a state they did not
/// produce (the first, and one just re-sorted).
fn pack(packed: &mut Vec<Packed>, p: &mut Particles, packing: &Packing) {
    stage_chunks(p, packed).for_each(|mut k| k.pack(packing));
}

/// The pressures (into `p.p`) and their packed terms `p / rho^2`, after a separate density pass.
fn pack_pressures(
    packed: &mut Vec<Packed>,
    p: &mut Particles,
    eos: &dyn EquationOfState,
    walls: WallPressure,
) {
    let packing = Packing {
        eos: Some(eos),
        walls,
    };
    stage_chunks(p, packed).for_each(|mut k| k.pack_aux(&packing, None));
}

/// One chunk of what an integrator stage updates (integral, density, position, velocity, and
/// the packed copy with the pressure) and reads (density rate, completeness, acceleration,
/// fluid flag, divergence).
struct StageChunk<'a> {
    integral: &'a mut [f64],
    rho: &'a mut [f64],
    x: &'a mut [f64],
    y: &'a mut [f64],
    vx: &'a mut [f64],
    vy: &'a mut [f64],
    pressure: &'a mut [f64],
    packed: &'a mut [Packed],
    drho: &'a [f64],
    completeness: &'a [f64],
    ax: &'a [f64],
    ay: &'a [f64],
    fluid: &'a [bool],
    div: &'a [f64],
}

impl StageChunk<'_> {
    /// What the statistics read of the chunk.
    fn state(&self) -> ChunkState<'_> {
        ChunkState {
            x: self.x,
            y: self.y,
            vx: self.vx,
            vy: self.vy,
            rho: self.rho,
            div: self.div,
            fluid: self.fluid,
        }
    }

    /// Packs the chunk's state for the next evaluation; with `eos`, the pressures too (into
    /// `pressure`, one dynamic call for the chunk).
    fn pack(&mut self, packing: &Packing) {
        for k in 0..self.packed.len() {
            self.packed[k].kin = [self.x[k], self.y[k], self.vx[k], self.vy[k]];
        }
        self.pack_aux(packing, None);
    }

    /// The wall model after a density and integral update ([`WallPressure`]): dry walls reset
    /// to `rho0` with no integral, wet ones floored (unless unfloored), the integral kept only
    /// where the model keeps it. The pair pass left each wall's completeness at 1 (wet) or 0.
    fn update_walls(&mut self, walls: WallPressure, rho0: f64) {
        for i in 0..self.rho.len() {
            if !self.fluid[i] {
                let wet = self.completeness[i] > boundary::WET;
                self.rho[i] = walls.density(self.rho[i], rho0, wet);
                if !walls.keeps_integral(wet) {
                    self.integral[i] = 0.0;
                }
            }
        }
    }

    /// Packs the density terms of the chunk's records; with `eos`, computes the pressures (one
    /// dynamic call for the chunk) into `scratch`, or the store's `pressure` without, and packs
    /// their terms (otherwise zero, for [`pack_pressures`] to fill in after the density pass).
    fn pack_aux(&mut self, packing: &Packing, scratch: Option<&mut [f64]>) {
        let pressure = match scratch {
            Some(s) => s,
            None => &mut *self.pressure,
        };
        let eos = packing.eos;
        if let Some(eos) = eos {
            eos.pressures(
                pressure,
                self.rho,
                self.drho,
                self.integral,
                self.completeness,
            );
            if packing.walls == WallPressure::Tait {
                for ((p, &rho), &fluid) in pressure.iter_mut().zip(&*self.rho).zip(self.fluid) {
                    if !fluid {
                        *p = eos.proportional_pressure(rho);
                    }
                }
            }
        }
        for (((record, &rho), &p), &fluid) in self
            .packed
            .iter_mut()
            .zip(&*self.rho)
            .zip(&*pressure)
            .zip(self.fluid)
        {
            let inv_rho = 1.0 / rho;
            let p_term = if eos.is_some() {
                p * inv_rho * inv_rho
            } else {
                0.0
            };
            record.aux = [inv_rho, p_term, rho, if fluid { 1.0 } else { 0.0 }];
        }
    }
}

/// The particle store and its packed copy (resized to the store) in chunks of [`STEP_CHUNK`],
/// in parallel, for an integrator stage.
fn stage_chunks<'a>(
    p: &'a mut Particles,
    packed: &'a mut Vec<Packed>,
) -> impl IndexedParallelIterator<Item = StageChunk<'a>> {
    packed.resize(p.len(), Packed::default());
    let Particles {
        x,
        y,
        vx,
        vy,
        ax,
        ay,
        rho,
        drho,
        integral,
        completeness,
        fluid,
        div,
        p: pressure,
        ..
    } = p;
    let c = STEP_CHUNK;
    (
        (
            integral.par_chunks_mut(c),
            rho.par_chunks_mut(c),
            x.par_chunks_mut(c),
            y.par_chunks_mut(c),
            vx.par_chunks_mut(c),
            vy.par_chunks_mut(c),
            pressure.par_chunks_mut(c),
            packed.par_chunks_mut(c),
        ),
        (
            drho.par_chunks(c),
            completeness.par_chunks(c),
            ax.par_chunks(c),
            ay.par_chunks(c),
            fluid.par_chunks(c),
            div.par_chunks(c),
        ),
    )
        .into_par_iter()
        .map(
            |(
                (integral, rho, x, y, vx, vy, pressure, packed),
                (drho, completeness, ax, ay, fluid, div),
            )| StageChunk {
                integral,
                rho,
                x,
                y,
                vx,
                vy,
                pressure,
                packed,
                drho,
                completeness,
                ax,
                ay,
                fluid,
                div,
            },
        )
}

/// Compile-time check that a simulation can move to a worker thread.
const _: () = {
    const fn assert_send<T: Send>() {}
    assert_send::<Simulation>();
};

#[cfg(test)]
mod tests {
    use super::{Bounds, Place};
    use crate::cases;
    use crate::config::{Config, Setting};

    /// The pair loops read 16-bit and 32-bit neighbour storage alike: a moving dam break gives
    /// bit-identical states with every list chunk stored either way.
    #[test]
    fn wide_and_narrow_neighbour_storage_give_identical_runs() {
        let config =
            Config::resolve("dambreak", &[Setting::new("case.dp", 0.04)]).expect("valid settings");
        let mut narrow = cases::build(&config).expect("case builds").sim;
        let mut wide = cases::build(&config).expect("case builds").sim;
        wide.neighbours.store_wide_indices();
        wide.rebuild_neighbours();
        for _ in 0..300 {
            narrow.step();
            wide.step();
        }
        assert!(wide.rebuilds > 2, "the lists must be rebuilt in the test");
        let (wide_chunks, chunks) = wide.neighbours.wide_chunks();
        assert_eq!(wide_chunks, chunks, "every chunk must be stored wide");
        assert_eq!(narrow.neighbours.wide_chunks().0, 0);
        let (a, b) = (narrow.particles(), wide.particles());
        assert!(a.vx.iter().any(|&v| v != 0.0), "the flow must move");
        assert_eq!(a.x, b.x);
        assert_eq!(a.y, b.y);
        assert_eq!(a.vx, b.vx);
        assert_eq!(a.rho, b.rho);
        assert_eq!(a.ax, b.ax);
    }

    /// Fluid thrown over a wall leaves the run, counted; fluid through a wall is a breach. The
    /// top of a coarse dam-break column is lifted 0.9 m clear of it and thrown up at 5 m/s and
    /// left at 3 m/s: it clears the 3 m left wall and is removed, every other particle stays,
    /// nothing breaches.
    #[test]
    fn fluid_thrown_over_a_wall_is_removed_and_counted() {
        let config =
            Config::resolve("dambreak", &[Setting::new("case.dp", 0.04)]).expect("valid settings");
        let mut sim = cases::build(&config).expect("case builds").sim;
        let p = &mut sim.particles;
        let mut thrown = 0;
        for i in 0..p.len() {
            if p.fluid[i] && p.y[i] > 1.9 && p.x[i] > 0.3 && p.x[i] < 0.6 {
                // Lifted clear of the column (no tension holds it), then thrown.
                p.y[i] += 0.9;
                p.vx[i] = -3.0;
                p.vy[i] = 5.0;
                thrown += 1;
            }
        }
        sim.packed_current = false;
        let fluid = sim.particles().fluid_count();
        let mut breached = 0;
        while sim.time < 0.8 {
            let s = sim.step();
            breached += s.breached;
            assert_eq!(sim.particles().fluid_count() + sim.escaped, fluid);
        }
        assert_eq!(breached, 0);
        assert!(
            sim.escaped > thrown / 2 && sim.escaped <= thrown,
            "{} of {thrown} thrown left",
            sim.escaped
        );
        let first = sim.first_escape_time.expect("a first escape time");
        assert!(first > 0.1 && first < 0.8, "{first}");
        let b = sim.params.bounds;
        let p = sim.particles();
        for i in (0..p.len()).filter(|&i| p.fluid[i]) {
            assert!(p.x[i] >= b.xmin && p.x[i] <= b.xmax, "x = {}", p.x[i]);
        }
        // Outside the box below the walls' top, or below the bottom: through a wall.
        let place = |x, y| b.place(x, y, false, false);
        assert_eq!(place(b.xmin - 0.1, 0.5 * b.wall_top), Place::Breached);
        assert_eq!(place(b.xmax + 0.1, 0.5 * b.wall_top), Place::Breached);
        assert_eq!(place(1.0, b.ymin - 0.1), Place::Breached);
        assert_eq!(place(b.xmax + 0.1, b.wall_top + 0.1), Place::Escaped);
        assert_eq!(place(1.0, b.ymax + 0.1), Place::Escaped);
        assert_eq!(place(1.0, 1.0), Place::Inside);
        // Without a wall top (the column), anything outside is a breach.
        let closed = Bounds {
            wall_top: f64::INFINITY,
            ..b
        };
        assert_eq!(
            closed.place(1.0, b.ymax + 0.1, false, false),
            Place::Breached
        );
    }
}
