//! One run's owned state and the time loop: force evaluation (eq. 7-8), the neighbour list's
//! upkeep, the adaptive time step (eq. 12) and the step's statistics; the integrators
//! (`Integrator`, one file each in `simulation/integrators/`) and the per-particle stages they are made of
//! (`simulation/stages.rs`) have files of their own. No globals: a `Simulation` is `Send`, so
//! a study can run many of them on a thread pool.

use std::time::Instant;

use rayon::prelude::*;

use super::diffusion::NoDiffusion;
use super::eos::EquationOfState;
use super::forces::{interact, interact_density, PairContext};
use super::kernel::WendlandC2;
use super::neighbours::NeighbourList;
use super::particles::{heap_bytes, Particles};
use super::skin::{Reach, SkinRule};
pub use super::step_stats::StepStats;
use super::step_stats::{PartialStats, StatsContext};
use super::time_step::{self, DtBranchCounts, LatticeSpectrum};
use super::vector::vertical;
use super::viscosity::{PairViscosity, Viscosity, WithViscosity};

mod integrators;
mod stages;
mod state;

use super::params::Place;
pub use super::params::{Bounds, Integrator, SimParams};
pub use integrators::AutoUse;
use stages::{pack, pack_pressures, packing, separate_density_pass, stage_chunks};
use state::{built_of, SavedState};
pub use state::{PhaseTimes, Simulation};

/// The heap memory of a run by what holds it (bytes, by capacity).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct HeapBytes {
    /// The particle store: positions, velocities, accelerations, densities and their rates,
    /// integrals, flags (`particles.rs`).
    pub particles: usize,
    /// The Verlet list (its offsets and indices by chunk), the cell grid and the skin's shares.
    pub neighbour_list: usize,
    /// The state at the start of a step that the scheme returns to.
    pub start_of_step: usize,
    /// The packed records the pair pass reads (`D` rows of four values a particle).
    pub packed: usize,
    /// The positions at the last neighbour build and the statistics' partial sums.
    pub at_last_build: usize,
}

impl HeapBytes {
    pub fn total(&self) -> usize {
        self.particles + self.neighbour_list + self.start_of_step + self.packed + self.at_last_build
    }
}

impl<const D: usize> Simulation<D> {
    /// A simulation of `particles` (at rest or not) with the given models.
    pub fn new(
        params: SimParams<D>,
        particles: Particles<D>,
        eos: Box<dyn EquationOfState>,
        viscosity: Viscosity,
    ) -> Self {
        let kernel = WendlandC2::<D>::in_dimensions(params.h);
        let mut particles = particles;
        particles.shrink_to_fit();
        let mut params = params;
        // A periodic axis needs three grid cells of a cutoff across its length.
        for axis in params.periodicity.axes.into_iter().flatten() {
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
            evaluations: 0,
            dt_branches: DtBranchCounts::default(),
            escaped: 0,
            first_escape_time: None,
            dt_diffusive,
            forces_current: false,
            max_accel: 0.0,
            build_pos: std::array::from_fn(|_| Vec::new()),
            skin_overrun: 0.0,
            uncovered_reach: f64::NEG_INFINITY,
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

    /// The same run with the equation of state `eos` in place of its own, rebuilt as
    /// [`Simulation::new`] builds (the time step's diffusive branch and the packing follow the
    /// new model): how a model written outside the core runs a case built for another.
    pub fn with_equation_of_state(self, eos: Box<dyn EquationOfState>) -> Self {
        Simulation::new(self.params, self.particles, eos, self.viscosity)
    }

    /// The particle store (fluid and walls, sorted by cell; `id` gives the original order).
    pub fn particles(&self) -> &Particles<D> {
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
    pub fn neighbour_list(&self) -> &NeighbourList<D> {
        &self.neighbours
    }

    /// Heap memory the run holds (bytes): the particle store, the neighbour list and search
    /// buffers, the start-of-step state, the packed copy and the positions at the last build,
    /// by capacity (reserved room included).
    pub fn heap_bytes(&self) -> usize {
        self.heap_breakdown().total()
    }

    /// [`Simulation::heap_bytes`] by what holds it.
    pub fn heap_breakdown(&self) -> HeapBytes {
        HeapBytes {
            particles: self.particles.heap_bytes(),
            neighbour_list: self.neighbours.heap_bytes(),
            start_of_step: self.saved.heap_bytes(),
            packed: heap_bytes(&self.packed),
            at_last_build: self.build_pos.iter().map(heap_bytes).sum::<usize>()
                + heap_bytes(&self.partial_stats),
        }
    }

    /// Number of directed pairs in the neighbour list.
    pub fn pair_count(&self) -> usize {
        self.neighbours.pair_count()
    }

    /// The largest time step eq. 12 can ever give, `CFL h / c` (s).
    pub fn dt_cap(&self) -> f64 {
        self.params.dt_cap()
    }

    /// Whether a neighbour build could not cover a particle's next step (its share capped by
    /// a periodic axis below its reach, [`SkinRule::uncovered`]): pairs may have been missed
    /// since, and the run is not to be trusted.
    pub fn list_uncovered(&self) -> Option<f64> {
        (self.uncovered_reach > 0.0).then_some(self.uncovered_reach)
    }

    /// The diffusive branch of the time step (s): infinite when it is off or nothing damps.
    pub fn dt_diffusive(&self) -> f64 {
        self.dt_diffusive
    }

    /// Gravity at time `t`, with the ramp.
    pub fn gravity_at(&self, t: f64) -> [f64; D] {
        let ramp = self.params.gravity_ramp;
        let s = if ramp > 0.0 && t < ramp {
            0.5 * (1.0 - (std::f64::consts::PI * t / ramp).cos())
        } else {
            1.0
        };
        self.params.gravity.map(|g| g * s)
    }

    /// Advances one time step and returns the statistics of the new state.
    pub fn step(&mut self) -> StepStats {
        let start = Instant::now();
        let before = self.times;
        self.maybe_rebuild();
        self.integrate();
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
        self.max_accel = self.evaluate(t);
        self.forces_current = true;
    }

    /// Removes the fluid particles that left the tank over its walls, rebuilds the list and
    /// measures the rest; the step's statistics keep the count that left.
    fn remove_escaped(&mut self) {
        let stats = StatsContext::of(&self.params, self.reach(), None);
        let p = &self.particles;
        let escaped = |i: usize| p.fluid[i] && stats.place(p.position(i)) == Place::Escaped;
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

    /// How far the run's integrator moves a particle in a step before its last evaluation.
    fn reach(&self) -> Reach {
        self.params.integrator.reach(&self.params)
    }

    /// Rebuilds the Verlet list with shares that cover the next step's reach (from the largest
    /// acceleration of the last evaluation when current), and checks that they do.
    fn rebuild_neighbours(&mut self) {
        let start = Instant::now();
        let accel = self.forces_current.then_some(self.max_accel);
        let rule = SkinRule::of(&self.params, self.reach()).at_acceleration(accel);
        self.neighbours.rebuild(
            &mut self.particles,
            &self.params.periodicity,
            &rule,
            // The start-of-step buffers hold nothing between steps.
            self.saved.scratch(),
        );
        for (built, now) in self.build_pos.iter_mut().zip(&self.particles.pos) {
            built.clone_from(now);
        }
        // No particle has moved: only a share the grid capped below a reach can overrun.
        let uncovered = rule.uncovered(&self.particles, self.neighbours.shares());
        self.skin_overrun = uncovered.max(0.0);
        self.uncovered_reach = self.uncovered_reach.max(uncovered);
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

    /// Density rates, pressures and accelerations of the current state at time `t`
    /// (eq. 7-8 and the EOS). Returns the largest fluid acceleration.
    fn evaluate(&mut self, t: f64) -> f64 {
        self.evaluations += 1;
        let gravity = self.gravity_at(t);
        let viscosity = self.viscosity;
        viscosity.visit(Evaluation { sim: self, gravity })
    }

    fn evaluate_with<V: PairViscosity>(&mut self, visc: V, gravity: [f64; D]) -> f64 {
        let eos = &*self.eos;
        let ctx = PairContext {
            kernel: self.kernel,
            mass: self.params.mass,
            min_image: self.params.periodicity.min_images(),
            gravity,
            visc,
            delta_h_c: self.params.diffusion.delta_h_c(),
            hydrostatic_gradient: self
                .params
                .diffusion
                .hydrostatic_gradient(gravity[vertical(D)]),
            eta2: super::viscosity::ETA2_PER_H2 * self.params.h * self.params.h,
            mirror_floor: self.params.mirror_floor,
        };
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
                interact_density::<V, false, true, D>(
                    &self.params.diffusion,
                    &ctx,
                    list,
                    p,
                    &self.packed,
                );
            } else {
                interact_density::<V, false, false, D>(
                    &self.params.diffusion,
                    &ctx,
                    list,
                    p,
                    &self.packed,
                );
            }
            let mid = Instant::now();
            self.times.density_pass += mid - start;
            pack_pressures(&mut self.packed, p, eos, self.params.walls);
            let a = interact::<V, false, true, false, NoDiffusion, D>(&ctx, list, p, &self.packed);
            self.times.force_pass += mid.elapsed();
            a
        } else {
            // Tait, or PID with the previous evaluation's drho/dt: EOS while packing, then one
            // fused pair pass.
            let a = if shepard {
                interact_density::<V, true, true, D>(
                    &self.params.diffusion,
                    &ctx,
                    list,
                    p,
                    &self.packed,
                )
            } else {
                interact_density::<V, true, false, D>(
                    &self.params.diffusion,
                    &ctx,
                    list,
                    p,
                    &self.packed,
                )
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
        let accel = self.forces_current.then_some(self.max_accel);
        let stats = StatsContext::of(&self.params, self.reach(), accel);
        let built = built_of(&self.build_pos, &self.neighbours);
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

/// A force evaluation at `gravity`, done with the run's viscosity model's own type
/// ([`Viscosity::visit`]).
struct Evaluation<'a, const D: usize> {
    sim: &'a mut Simulation<D>,
    gravity: [f64; D],
}

impl<const D: usize> WithViscosity for Evaluation<'_, D> {
    type Output = f64;
    fn with<V: PairViscosity>(self, visc: V) -> f64 {
        self.sim.evaluate_with(visc, self.gravity)
    }
}

/// The diffusive branch of the time step of a run (s): `diffusive_cfl z / mu_max`, with
/// `mu_max` the largest grid-scale damping rate of the derivative term (`K_d (G_max h)^2 / h^2`),
/// the viscosity and density diffusion on the run's lattice (spacing `sqrt(m / rho0)`), `z` the integrator's
/// damping limit ([`Integrator::damping_limit`]).
fn diffusive_time_step<const D: usize>(
    params: &SimParams<D>,
    kernel: &WendlandC2<D>,
    eos: &dyn EquationOfState,
    viscosity: &Viscosity,
) -> f64 {
    if params.diffusive_cfl <= 0.0 {
        return f64::INFINITY;
    }
    let dp = super::lattice::spacing::<D>(params.mass / params.rho0);
    let spectrum = LatticeSpectrum::of(kernel, dp);
    let kd = if eos.uses_density_rate() {
        eos.derivative_gain()
    } else {
        0.0
    };
    let delta_h_c = params.diffusion.delta_h_c();
    let mu_max = time_step::grid_damping_rate(&spectrum, params.h, kd, viscosity, delta_h_c);
    let limit = params.integrator.damping_limit(params.lagged_density_rate);
    time_step::diffusive_dt(params.diffusive_cfl, limit, mu_max)
}

/// Compile-time check that a simulation can move to a worker thread.
const _: () = {
    const fn assert_send<T: Send>() {}
    assert_send::<Simulation<2>>();
    assert_send::<Simulation<3>>();
};

#[cfg(test)]
mod tests {
    use super::{Bounds, Integrator, Place, SimParams, Simulation};
    use crate::boundary::WallPressure;
    use crate::diffusion::DensityDiffusion;
    use crate::eos::Tait;
    use crate::neighbours::{PeriodicAxis, Periodicity};
    use crate::particles::Particles;
    use crate::viscosity::Artificial;
    use crate::viscosity::Viscosity;

    /// The tests' water density (kg/m^3).
    const RHO0: f64 = 1000.0;

    /// The paper's dam break at spacing `dp`, built here so the core's tests need no case files:
    /// a 1 m by 2 m column in hydrostatic balance in a 4 m tank with 3 m walls of three layers,
    /// `c = 10 sqrt(2 g H)`, Tait with Monaghan's viscosity (alpha 0.01), symplectic.
    fn dam_break(dp: f64) -> Simulation {
        let (rho0, g, column_h, tank_l, wall_h, layers) = (RHO0, 9.81_f64, 2.0, 4.0, 3.0, 3);
        let (h, c) = (
            std::f64::consts::SQRT_2 * dp,
            10.0 * (2.0 * g * column_h).sqrt(),
        );
        let tait = Tait::new(rho0, c, 7.0);
        let density_at = |y: f64| tait.density_of(rho0 * g * (column_h - y).max(0.0));
        let mut particles = Particles::default();
        let cells = |length: f64| (length / dp).round() as usize;
        for j in 0..cells(column_h) {
            for i in 0..cells(1.0) {
                let y = (j as f64 + 0.5) * dp;
                particles.push([(i as f64 + 0.5) * dp, y], density_at(y), true);
            }
        }
        for k in 0..layers {
            let offset = (k as f64 + 0.5) * dp;
            for i in 0..cells(tank_l) + 2 * layers {
                let x = (i as f64 - layers as f64 + 0.5) * dp;
                particles.push([x, -offset], rho0, false);
            }
            for j in 0..cells(wall_h) {
                let y = (j as f64 + 0.5) * dp;
                particles.push([-offset, y], density_at(y), false);
                particles.push([tank_l + offset, y], rho0, false);
            }
        }
        let reach = layers as f64 * dp;
        let bounds = Bounds {
            min: [-reach, -reach],
            max: [tank_l + reach, 10.0 * wall_h],
            wall_top: cells(wall_h) as f64 * dp,
        };
        let params = symplectic_params(dp, c, g, bounds);
        let viscosity = Viscosity::Artificial(Artificial::new(0.01, c, h));
        Simulation::new(params, particles, Box::new(tait), viscosity)
    }

    /// The tests' parameters at spacing `dp` (`h = sqrt 2 dp`, water), sound speed `c` and
    /// gravity `g` down: the symplectic scheme at CFL 0.2, Tait walls, no density diffusion,
    /// closed axes, no mirror floor.
    fn symplectic_params(dp: f64, c: f64, g: f64, bounds: Bounds) -> SimParams {
        let h = std::f64::consts::SQRT_2 * dp;
        SimParams {
            h,
            mass: RHO0 * dp * dp,
            rho0: RHO0,
            sound_speed: c,
            gravity: [0.0, -g],
            gravity_ramp: 0.0,
            cfl: 0.2,
            diffusive_cfl: 0.5,
            skin: 0.1 * h,
            max_skin: 0.5 * h,
            integrator: Integrator::Symplectic,
            walls: WallPressure::Tait,
            diffusion: DensityDiffusion::None(crate::diffusion::NoDiffusion),
            lagged_density_rate: false,
            mirror_floor: None,
            periodicity: Periodicity::default(),
            bounds,
        }
    }

    /// A column `0.48` m wide (periodic across) and high on a mirror floor at height 0 (no wall
    /// particles: the floor's ghosts hold it up), Tait with Monaghan's viscosity, set sloshing by
    /// a horizontal velocity `0.2 sin(2 pi x / L)` m/s.
    fn sloshing_column_on_a_mirror(dp: f64) -> Simulation {
        let (rho0, g, side) = (RHO0, 9.81_f64, 0.48);
        let (h, c) = (std::f64::consts::SQRT_2 * dp, 10.0 * (g * side).sqrt());
        let tait = Tait::new(rho0, c, 7.0);
        let cells = (side / dp).round() as usize;
        let mut particles = Particles::default();
        for j in 0..cells {
            for i in 0..cells {
                let (x, y) = ((i as f64 + 0.5) * dp, (j as f64 + 0.5) * dp);
                particles.push([x, y], tait.density_of(rho0 * g * (side - y)), true);
                let k = particles.len() - 1;
                particles.vel[0][k] = 0.2 * (std::f64::consts::TAU * x / side).sin();
            }
        }
        let mut params = symplectic_params(
            dp,
            c,
            g,
            Bounds {
                min: [f64::NEG_INFINITY, 0.0],
                max: [f64::INFINITY, 3.0 * side],
                wall_top: f64::INFINITY,
            },
        );
        params.mirror_floor = Some(0.0);
        let x = PeriodicAxis {
            origin: 0.0,
            length: side,
        };
        params.periodicity = Periodicity {
            axes: [Some(x), None],
        };
        let viscosity = Viscosity::Artificial(Artificial::new(0.01, c, h));
        Simulation::new(params, particles, Box::new(tait), viscosity)
    }

    /// The pair loops read 16-bit and 32-bit neighbour storage alike: a moving dam break (closed
    /// walls) and a sloshing column on a mirror floor (periodic, the ghosts' sums) give
    /// bit-identical states with every list chunk stored either way.
    #[test]
    fn wide_and_narrow_neighbour_storage_give_identical_runs() {
        assert_storages_agree("dam break", || dam_break(0.04));
        assert_storages_agree("mirror floor", || sloshing_column_on_a_mirror(0.02));
    }

    /// [`wide_and_narrow_neighbour_storage_give_identical_runs`] for the run `case` makes.
    fn assert_storages_agree(name: &str, case: impl Fn() -> Simulation) {
        let mut narrow = case();
        let mut wide = case();
        wide.neighbours.store_wide_indices();
        wide.rebuild_neighbours();
        for _ in 0..300 {
            narrow.step();
            wide.step();
        }
        assert!(
            wide.rebuilds > 2,
            "{name}: the lists must be rebuilt in the test"
        );
        let (wide_chunks, chunks) = wide.neighbours.wide_chunks();
        assert_eq!(
            wide_chunks, chunks,
            "{name}: every chunk must be stored wide"
        );
        assert_eq!(narrow.neighbours.wide_chunks().0, 0, "{name}");
        // Two identical runs hold buffers of the same sizes but for the indices, two bytes
        // wider each in 32 bits, and each stored index has its room beside it (at most about
        // 32 a particle and an eighth more).
        let (pairs, particles) = (narrow.pair_count(), narrow.particles().len());
        assert_eq!(wide.pair_count(), pairs, "{name}");
        let extra = wide
            .neighbours
            .heap_bytes()
            .checked_sub(narrow.neighbours.heap_bytes());
        assert!(
            extra.is_some_and(|e| e >= 2 * pairs && e < 4 * (pairs + 33 * particles)),
            "{name}: 32-bit indices reported {extra:?} B more than 16-bit ones for {pairs} pairs"
        );
        let (a, b) = (narrow.particles(), wide.particles());
        assert!(
            a.vel[0].iter().any(|&v| v != 0.0),
            "{name}: the flow must move"
        );
        let fields = [
            ("x", &a.pos[0], &b.pos[0]),
            ("y", &a.pos[1], &b.pos[1]),
            ("vx", &a.vel[0], &b.vel[0]),
            ("rho", &a.rho, &b.rho),
            ("ax", &a.acc[0], &b.acc[0]),
        ];
        for (field, a, b) in fields {
            let first = a.iter().zip(b.iter()).position(|(x, y)| x != y);
            assert!(
                first.is_none() && a.len() == b.len(),
                "{name}: {field} differs first at particle {first:?}"
            );
        }
    }

    /// The statistics a step sums chunk by chunk, in lanes with the walls selected out, are
    /// a plain loop's over the fluid alone, bit for bit, and so is the skin's overrun that
    /// decides each rebuild: a dam break (walls interleaved with the fluid in the store) and a
    /// sloshing column (periodic, its displacements taken by the minimum image), each through
    /// several rebuilds.
    #[test]
    fn step_statistics_are_the_plain_loops_over_the_fluid() {
        for (name, mut sim) in [
            ("dam break", dam_break(0.04)),
            ("mirror floor", sloshing_column_on_a_mirror(0.02)),
        ] {
            let mut overruns = 0;
            for _ in 0..300 {
                let stats = sim.step();
                let (expected, overrun) = plain_statistics(&sim);
                assert_eq!(stats, expected, "{name} at step {}", sim.steps);
                assert_eq!(sim.skin_overrun, overrun, "{name} at step {}", sim.steps);
                overruns += usize::from(overrun > 0.0);
            }
            assert!(overruns > 2, "{name}: only {overruns} overruns");
        }
    }

    /// [`super::StepStats`] and the skin's overrun of `sim`'s state (a symplectic run's: no
    /// acceleration bounds its reach), one fluid particle after another.
    fn plain_statistics(sim: &Simulation) -> (super::StepStats, f64) {
        let p = sim.particles();
        let rule = crate::skin::SkinRule::of(&sim.params, sim.reach()).at_acceleration(None);
        let min_image = sim.params.periodicity.min_images();
        let periodic = sim.params.periodicity.axes.map(|a| a.is_some());
        let (mut n, mut rho, mut err, mut compressed, mut expanded) = (0, 0.0, 0.0, 0.0, 0.0);
        let (mut max_err, mut div2, mut v2, mut max_v2, mut overrun) =
            (0.0_f64, 0.0, 0.0, 0.0_f64, 0.0_f64);
        let (mut breached, mut escaped) = (0, 0);
        for i in (0..p.len()).filter(|&i| p.fluid[i]) {
            n += 1;
            let ratio = p.rho[i] * (1.0 / sim.params.rho0);
            rho += ratio;
            err += (ratio - 1.0).abs();
            compressed += (ratio - 1.0).max(0.0);
            expanded += (1.0 - ratio).max(0.0);
            max_err = max_err.max((ratio - 1.0).abs());
            div2 += p.div[i] * p.div[i];
            let speed2 = p.vel[0][i] * p.vel[0][i] + p.vel[1][i] * p.vel[1][i];
            v2 += speed2;
            max_v2 = max_v2.max(speed2);
            let moved: [f64; 2] =
                std::array::from_fn(|d| min_image[d].wrap(p.pos[d][i] - sim.build_pos[d][i]));
            let moved = (moved[0] * moved[0] + moved[1] * moved[1]).sqrt();
            let share = sim.neighbours.shares()[i];
            overrun = overrun.max(rule.overrun(moved, speed2.sqrt(), share));
            match sim.params.bounds.place(p.position(i), periodic) {
                Place::Inside => {}
                Place::Escaped => escaped += 1,
                Place::Breached => breached += 1,
            }
        }
        let nf = n as f64;
        let stats = super::StepStats {
            mean_density: rho / nf,
            density_error_mean: err / nf,
            density_error_max: max_err,
            density_compression_mean: compressed / nf,
            density_expansion_mean: expanded / nf,
            div_rms: (div2 / nf).sqrt(),
            kinetic_energy: 0.5 * sim.params.mass * v2,
            velocity_rms: (v2 / nf).sqrt(),
            max_speed: max_v2.sqrt(),
            breached,
            escaped,
            non_finite: false,
        };
        (stats, overrun)
    }

    /// Fluid thrown over a wall leaves the run, counted; fluid through a wall is a breach. The
    /// top of a coarse dam-break column is lifted 0.9 m clear of it and thrown up at 5 m/s and
    /// left at 3 m/s: it clears the 3 m left wall and is removed, every other particle stays,
    /// nothing breaches.
    #[test]
    fn fluid_thrown_over_a_wall_is_removed_and_counted() {
        let mut sim = dam_break(0.04);
        let p = &mut sim.particles;
        let mut thrown = 0;
        for i in 0..p.len() {
            if p.fluid[i] && p.pos[1][i] > 1.9 && p.pos[0][i] > 0.3 && p.pos[0][i] < 0.6 {
                // Lifted clear of the column (no tension holds it), then thrown.
                p.pos[1][i] += 0.9;
                p.vel[0][i] = -3.0;
                p.vel[1][i] = 5.0;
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
            assert!(
                p.pos[0][i] >= b.min[0] && p.pos[0][i] <= b.max[0],
                "x = {}",
                p.pos[0][i]
            );
        }
        // Outside the box below the walls' top, or below the bottom: through a wall.
        let place = |x, y| b.place([x, y], [false; 2]);
        assert_eq!(place(b.min[0] - 0.1, 0.5 * b.wall_top), Place::Breached);
        assert_eq!(place(b.max[0] + 0.1, 0.5 * b.wall_top), Place::Breached);
        assert_eq!(place(1.0, b.min[1] - 0.1), Place::Breached);
        assert_eq!(place(b.max[0] + 0.1, b.wall_top + 0.1), Place::Escaped);
        assert_eq!(place(1.0, b.max[1] + 0.1), Place::Escaped);
        assert_eq!(place(1.0, 1.0), Place::Inside);
        // Without a wall top (the column), anything outside is a breach.
        let closed = Bounds {
            wall_top: f64::INFINITY,
            ..b
        };
        assert_eq!(
            closed.place([1.0, b.max[1] + 0.1], [false; 2]),
            Place::Breached
        );
    }
}
