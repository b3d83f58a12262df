//! One run's owned state and the time loop: force evaluation (eq. 7-8), the integrators
//! (`Integrator`) and the adaptive time step (eq. 12). No globals: a `Simulation` is `Send`, so
//! a study can run many of them on a thread pool.

use rayon::prelude::*;

use super::eos::EquationOfState;
use super::kernel::WendlandC2;
use super::neighbours::{MinImage, NeighbourList, Periodicity};
use super::particles::Particles;
use super::viscosity::{Inviscid, PairViscosity, Viscosity};

/// Time integration scheme (`numerics.integrator`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Integrator {
    /// Symplectic position-Verlet predictor-corrector (as DualSPHysics' "Symplectic"): a half
    /// step, forces at the half step, a full step; density closed with
    /// `rho^{n+1} = rho^n (2 - e) / (2 + e)`, `e = -(drho/dt)^{n+1/2} dt / rho^{n+1/2}`.
    /// Two force evaluations per step; stable for Tait and PID alike (NOTES.md).
    Symplectic,
    /// The paper's scheme, eq. 10-11: velocity Verlet for position and velocity, forward Euler for
    /// density and for the integral (eq. 20). One force evaluation per step; the density rate and
    /// viscosity at the new positions use the predicted velocity `v^n + dt a^n`. Kept for
    /// reproduction: undamped acoustic modes grow under it (NOTES.md).
    PaperVerlet,
}

/// Axis-aligned box that fluid particles must stay in (non-periodic axes only).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    pub xmin: f64,
    pub xmax: f64,
    pub ymin: f64,
    pub ymax: f64,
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
    /// Verlet-list skin (m): the list holds pairs closer than `2h + skin`.
    pub skin: f64,
    pub integrator: Integrator,
    pub periodicity: Periodicity,
    /// Box that fluid must not leave.
    pub bounds: Bounds,
}

/// Reductions over the particles after a step, computed in the step's last pass.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepStats {
    /// `mean_i rho_i / rho0` over fluid particles.
    pub mean_density: f64,
    /// `mean_i |rho_i / rho0 - 1|` over fluid particles.
    pub density_error_mean: f64,
    /// `max_i |rho_i / rho0 - 1|` over fluid particles.
    pub density_error_max: f64,
    /// RMS of the velocity divergence over fluid particles (1/s).
    pub div_rms: f64,
    /// Kinetic energy of the fluid per unit depth (J/m).
    pub kinetic_energy: f64,
    /// Largest fluid speed (m/s).
    pub max_speed: f64,
    /// Number of fluid particles outside `SimParams::bounds`.
    pub outside: usize,
    /// Whether any fluid position, velocity or density is NaN or infinite.
    pub non_finite: bool,
}

/// The owned state of one run.
pub struct Simulation {
    pub params: SimParams,
    pub particles: Particles,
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
    /// Whether `particles.ax/ay/drho` hold the forces of the current state (paper scheme).
    forces_current: bool,
    /// Positions at the last neighbour-list build.
    build_x: Vec<f64>,
    build_y: Vec<f64>,
    /// Largest fluid displacement since the last build (m), measured after each step.
    max_displacement: f64,
    last_stats: StepStats,
    saved: SavedState,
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

/// Particles per parallel work item of the pair loops.
const CHUNK: usize = 256;

impl Simulation {
    /// A simulation of `particles` (at rest or not) with the given models.
    pub fn new(
        params: SimParams,
        particles: Particles,
        eos: Box<dyn EquationOfState>,
        viscosity: Viscosity,
    ) -> Self {
        let kernel = WendlandC2::new(params.h);
        let neighbours = NeighbourList::new(kernel.support() + params.skin);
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
            forces_current: false,
            build_x: Vec::new(),
            build_y: Vec::new(),
            max_displacement: 0.0,
            last_stats: StepStats::default(),
            saved: SavedState::default(),
        };
        sim.rebuild_neighbours();
        sim.last_stats = sim.measure();
        sim
    }

    /// The equation of state of this run.
    pub fn eos(&self) -> &dyn EquationOfState {
        &*self.eos
    }

    /// Statistics of the current state (after the last step).
    pub fn stats(&self) -> &StepStats {
        &self.last_stats
    }

    /// Number of directed pairs in the neighbour list.
    pub fn pair_count(&self) -> usize {
        self.neighbours.pair_count()
    }

    /// The largest time step eq. 12 can ever give, `CFL h / c` (s).
    pub fn dt_cap(&self) -> f64 {
        self.params.cfl * self.params.h / self.params.sound_speed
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
        self.maybe_rebuild();
        match self.params.integrator {
            Integrator::Symplectic => self.step_symplectic(),
            Integrator::PaperVerlet => self.step_paper_verlet(),
        }
        self.steps += 1;
        self.last_stats = self.measure();
        self.last_stats
    }

    /// Recomputes pressures and forces of the current state without advancing (for output).
    pub fn refresh_forces(&mut self) {
        let t = self.time;
        self.evaluate(t);
        self.forces_current = true;
    }

    fn maybe_rebuild(&mut self) {
        // The list stays valid while no pair can have closed in by more than the skin: each of
        // two particles may move `skin / 2`. Cover the positions this step will evaluate at.
        let dt_cap = self.dt_cap();
        let this_step = match self.params.integrator {
            Integrator::Symplectic => 0.5 * dt_cap * self.last_stats.max_speed,
            Integrator::PaperVerlet => {
                dt_cap * self.last_stats.max_speed
                    + 0.5 * self.params.cfl * self.params.cfl * self.params.h
            }
        };
        if 2.0 * (self.max_displacement + this_step) > self.params.skin {
            self.rebuild_neighbours();
        }
    }

    fn rebuild_neighbours(&mut self) {
        self.neighbours
            .rebuild(&mut self.particles, &self.params.periodicity);
        self.build_x.clone_from(&self.particles.x);
        self.build_y.clone_from(&self.particles.y);
        self.max_displacement = 0.0;
        self.rebuilds += 1;
    }

    /// Eq. 12: `dt = CFL min(sqrt(h / max|a|), h / c)`.
    fn time_step(&self, max_accel: f64) -> f64 {
        let h = self.params.h;
        let by_force = if max_accel > 0.0 {
            (h / max_accel).sqrt()
        } else {
            f64::INFINITY
        };
        self.params.cfl * by_force.min(h / self.params.sound_speed)
    }

    fn step_symplectic(&mut self) {
        let t = self.time;
        let max_accel = self.evaluate(t);
        let dt = self.time_step(max_accel);
        let half = 0.5 * dt;
        self.save_state();
        let eos = &*self.eos;
        let rho0 = self.params.rho0;
        let p = &mut self.particles;
        // Predictor: half step with the forces at n.
        for i in 0..p.len() {
            p.integral[i] += half * eos.integral_rate(p.rho[i], p.integral[i]);
            p.rho[i] += half * p.drho[i];
            if p.fluid[i] {
                p.x[i] += half * p.vx[i];
                p.y[i] += half * p.vy[i];
                p.vx[i] += half * p.ax[i];
                p.vy[i] += half * p.ay[i];
            } else {
                p.rho[i] = p.rho[i].max(rho0);
            }
        }
        self.evaluate(t + half);
        // Corrector: full step with the forces at n + 1/2.
        let eos = &*self.eos;
        let p = &mut self.particles;
        let s = &self.saved;
        for i in 0..p.len() {
            let rho_half = p.rho[i];
            let e = -p.drho[i] * dt / rho_half;
            p.integral[i] = s.integral[i] + dt * eos.integral_rate(rho_half, p.integral[i]);
            p.rho[i] = s.rho[i] * (2.0 - e) / (2.0 + e);
            if p.fluid[i] {
                p.vx[i] = s.vx[i] + dt * p.ax[i];
                p.vy[i] = s.vy[i] + dt * p.ay[i];
                p.x[i] = s.x[i] + half * (p.vx[i] + s.vx[i]);
                p.y[i] = s.y[i] + half * (p.vy[i] + s.vy[i]);
            } else {
                p.rho[i] = p.rho[i].max(rho0);
            }
        }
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
        self.save_state();
        let eos = &*self.eos;
        let rho0 = self.params.rho0;
        let p = &mut self.particles;
        // Eq. 10 (positions), eq. 11 (density), eq. 20 (integral); predicted velocity.
        for i in 0..p.len() {
            p.integral[i] += dt * eos.integral_rate(p.rho[i], p.integral[i]);
            p.rho[i] += dt * p.drho[i];
            if p.fluid[i] {
                p.x[i] += dt * p.vx[i] + 0.5 * dt * dt * p.ax[i];
                p.y[i] += dt * p.vy[i] + 0.5 * dt * dt * p.ay[i];
                p.vx[i] += dt * p.ax[i];
                p.vy[i] += dt * p.ay[i];
            } else {
                p.rho[i] = p.rho[i].max(rho0);
            }
        }
        self.evaluate(t + dt);
        // Eq. 10 (velocity): the average of the old and new accelerations.
        let p = &mut self.particles;
        let s = &self.saved;
        for i in 0..p.len() {
            if p.fluid[i] {
                p.vx[i] = s.vx[i] + 0.5 * dt * (s.ax[i] + p.ax[i]);
                p.vy[i] = s.vy[i] + 0.5 * dt * (s.ay[i] + p.ay[i]);
            }
        }
        self.time = t + dt;
        self.dt = dt;
        self.forces_current = true;
    }

    fn save_state(&mut self) {
        let p = &self.particles;
        let s = &mut self.saved;
        s.x.clone_from(&p.x);
        s.y.clone_from(&p.y);
        s.vx.clone_from(&p.vx);
        s.vy.clone_from(&p.vy);
        s.ax.clone_from(&p.ax);
        s.ay.clone_from(&p.ay);
        s.rho.clone_from(&p.rho);
        s.integral.clone_from(&p.integral);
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
        };
        let p = &mut self.particles;
        if eos.uses_density_rate() {
            // The pressure needs drho/dt: density pass, EOS, then the force pass.
            interact::<V, true, false>(&ctx, &self.neighbours, p);
            eos.pressures(&p.rho, &p.drho, &p.integral, &mut p.p);
            interact::<V, false, true>(&ctx, &self.neighbours, p)
        } else {
            eos.pressures(&p.rho, &p.drho, &p.integral, &mut p.p);
            interact::<V, true, true>(&ctx, &self.neighbours, p)
        }
    }

    /// Statistics over fluid particles, and the displacement since the last neighbour build.
    /// Sequential, so that sums do not depend on the thread count.
    fn measure(&mut self) -> StepStats {
        let p = &self.particles;
        let b = self.params.bounds;
        let px = self.params.periodicity.x.is_some();
        let py = self.params.periodicity.y.is_some();
        let (mx, my) = (
            MinImage::new(self.params.periodicity.x),
            MinImage::new(self.params.periodicity.y),
        );
        let inv_rho0 = 1.0 / self.params.rho0;
        let mut n = 0usize;
        let (mut sum_rho, mut sum_err, mut max_err, mut sum_div2, mut sum_v2) =
            (0.0, 0.0, 0.0f64, 0.0, 0.0);
        let (mut max_v2, mut max_d2) = (0.0f64, 0.0f64);
        let mut outside = 0;
        let mut non_finite = false;
        for i in 0..p.len() {
            if !p.fluid[i] {
                continue;
            }
            n += 1;
            let ratio = p.rho[i] * inv_rho0;
            sum_rho += ratio;
            let err = (ratio - 1.0).abs();
            sum_err += err;
            max_err = max_err.max(err);
            sum_div2 += p.div[i] * p.div[i];
            let v2 = p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i];
            sum_v2 += v2;
            max_v2 = max_v2.max(v2);
            let dx = mx.wrap(p.x[i] - self.build_x[i]);
            let dy = my.wrap(p.y[i] - self.build_y[i]);
            max_d2 = max_d2.max(dx * dx + dy * dy);
            let inside_x = px || (p.x[i] >= b.xmin && p.x[i] <= b.xmax);
            let inside_y = py || (p.y[i] >= b.ymin && p.y[i] <= b.ymax);
            if !(inside_x && inside_y) {
                outside += 1;
            }
            if !(p.x[i].is_finite() && p.y[i].is_finite() && v2.is_finite() && ratio.is_finite()) {
                non_finite = true;
            }
        }
        self.max_displacement = max_d2.sqrt();
        let nf = n.max(1) as f64;
        StepStats {
            mean_density: sum_rho / nf,
            density_error_mean: sum_err / nf,
            density_error_max: max_err,
            div_rms: (sum_div2 / nf).sqrt(),
            kinetic_energy: 0.5 * self.params.mass * sum_v2,
            max_speed: max_v2.sqrt(),
            outside,
            non_finite: non_finite || !max_d2.is_finite(),
        }
    }
}

/// Constants of one force evaluation.
struct PairContext<V> {
    kernel: WendlandC2,
    mass: f64,
    mx: MinImage,
    my: MinImage,
    gravity: [f64; 2],
    visc: V,
}

/// The SPH sums in gather form, each particle over its own neighbours (deterministic whatever
/// the thread count):
/// - `DENSITY`: velocity divergence (eq. 7) `div_i = sum_j V_j (v_j - v_i) . grad_i W_ij` and
///   density rate (eq. 8) `drho_i = -rho_i div_i`, for all particles;
/// - `FORCE`: acceleration (eq. 8)
///   `a_i = -sum_j m_j (p_i/rho_i^2 + p_j/rho_j^2) grad_i W_ij + viscosity + g` for fluid
///   particles (walls stay at zero).
///
/// Returns the largest fluid acceleration magnitude (0 without `FORCE`).
fn interact<V: PairViscosity, const DENSITY: bool, const FORCE: bool>(
    ctx: &PairContext<V>,
    list: &NeighbourList,
    p: &mut Particles,
) -> f64 {
    let Particles {
        fluid,
        x,
        y,
        vx,
        vy,
        ax,
        ay,
        rho,
        drho,
        div,
        p: pressure,
        ..
    } = p;
    let (fluid, x, y, vx, vy, rho, pressure) = (&*fluid, &*x, &*y, &*vx, &*vy, &*rho, &*pressure);
    let support_sq = ctx.kernel.support_sq();
    let mass = ctx.mass;
    let max_a2 = div
        .par_chunks_mut(CHUNK)
        .zip(drho.par_chunks_mut(CHUNK))
        .zip(ax.par_chunks_mut(CHUNK))
        .zip(ay.par_chunks_mut(CHUNK))
        .enumerate()
        .map(|(chunk, (((div_c, drho_c), ax_c), ay_c))| {
            let mut max_a2: f64 = 0.0;
            for k in 0..div_c.len() {
                let i = chunk * CHUNK + k;
                let is_fluid = fluid[i];
                let (xi, yi, vxi, vyi, rhoi) = (x[i], y[i], vx[i], vy[i], rho[i]);
                let p_term_i = pressure[i] / (rhoi * rhoi);
                let do_force = FORCE && is_fluid;
                let (mut sum_div, mut sum_ax, mut sum_ay) = (0.0, 0.0, 0.0);
                for &j in list.of(i) {
                    let j = j as usize;
                    let dx = ctx.mx.wrap(xi - x[j]);
                    let dy = ctx.my.wrap(yi - y[j]);
                    let r2 = dx * dx + dy * dy;
                    if r2 >= support_sq {
                        continue;
                    }
                    let f = ctx.kernel.grad_factor(r2.sqrt());
                    let dvx = vxi - vx[j];
                    let dvy = vyi - vy[j];
                    if DENSITY {
                        sum_div += (dvx * dx + dvy * dy) * f / rho[j];
                    }
                    if do_force {
                        let rhoj = rho[j];
                        let pij = p_term_i + pressure[j] / (rhoj * rhoj);
                        let [vax, vay] = ctx.visc.accel([dvx, dvy], [dx, dy], r2, f, rhoi, rhoj);
                        sum_ax += vax - pij * f * dx;
                        sum_ay += vay - pij * f * dy;
                    }
                }
                if DENSITY {
                    // (v_j - v_i) = -dv
                    let d = -mass * sum_div;
                    div_c[k] = d;
                    drho_c[k] = -rhoi * d;
                }
                if FORCE {
                    if is_fluid {
                        let a = [
                            mass * sum_ax + ctx.gravity[0],
                            mass * sum_ay + ctx.gravity[1],
                        ];
                        ax_c[k] = a[0];
                        ay_c[k] = a[1];
                        max_a2 = max_a2.max(a[0] * a[0] + a[1] * a[1]);
                    } else {
                        ax_c[k] = 0.0;
                        ay_c[k] = 0.0;
                    }
                }
            }
            max_a2
        })
        .reduce(|| 0.0, f64::max);
    max_a2.sqrt()
}

/// Compile-time check that a simulation can move to a worker thread.
const _: () = {
    const fn assert_send<T: Send>() {}
    assert_send::<Simulation>();
};
