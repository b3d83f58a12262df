//! The owned state of one run: every field the time loop (`simulation.rs`), the integrators
//! (`integrators.rs`) and the stages (`stages.rs`) read and write, and the state at a step's
//! start that the integrators keep. The methods live with the loop and the schemes; this file
//! holds only the data, so that each of them reads it from below.

use std::time::Duration;

use rayon::prelude::*;

use super::super::eos::EquationOfState;
use super::super::forces::Packed;
use super::super::kernel::WendlandC2;
use super::super::neighbours::NeighbourList;
use super::super::params::SimParams;
use super::super::particles::{axis_chunks, heap_bytes, Particles};
use super::super::step_stats::{built_chunks, Built, PartialStats, StepStats};
use super::super::time_step::DtBranchCounts;
use super::super::viscosity::Viscosity;
use super::stages::STEP_CHUNK;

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

/// The owned state of one run, in `D` dimensions (2 or 3).
pub struct Simulation<const D: usize = 2> {
    pub params: SimParams<D>,
    /// Read through [`Simulation::particles`]: the step keeps copies of the state (the packed
    /// pair-loop records, the start of a step) that outside writes would bypass.
    pub(super) particles: Particles<D>,
    pub kernel: WendlandC2<D>,
    pub(super) eos: Box<dyn EquationOfState>,
    pub(super) viscosity: Viscosity,
    pub(super) neighbours: NeighbourList<D>,
    /// Simulated time (s).
    pub time: f64,
    /// Steps taken.
    pub steps: u64,
    /// Last time step (s).
    pub dt: f64,
    /// Neighbour-list rebuilds so far.
    pub rebuilds: u64,
    /// Force evaluations (pair passes of eq. 7-8, with the EOS) so far.
    pub evaluations: u64,
    /// Steps whose `dt` each branch of the time step set.
    pub dt_branches: DtBranchCounts,
    /// Fluid particles removed so far because they left the tank over its walls.
    pub escaped: usize,
    /// When the first of them left (s).
    pub first_escape_time: Option<f64>,
    /// The diffusive branch of the time step (s), constant for a run; infinite when off.
    pub(super) dt_diffusive: f64,
    /// Whether `particles.acc` and `drho` hold the rates a step starts from (the schemes of one
    /// evaluation a step: of the current state, or of the state the last step predicted).
    pub(super) forces_current: bool,
    /// The largest fluid acceleration of those rates (m/s^2), while `forces_current`.
    pub(super) max_accel: f64,
    /// Positions at the last neighbour-list build.
    pub(super) build_pos: [Vec<f64>; D],
    /// The largest overrun of a fluid particle's share of the skin (m, [`super::super::skin::SkinRule::overrun`]),
    /// measured after each step; 0 when none overran: the list is rebuilt when positive.
    pub(super) skin_overrun: f64,
    /// The largest shortfall of a share below its particle's reach right after a build (m,
    /// [`super::super::skin::SkinRule::uncovered`]); positive means a pair may have been missed.
    pub(super) uncovered_reach: f64,
    pub(super) last_stats: StepStats,
    pub(super) saved: SavedState<D>,
    /// What the pair loops read of each neighbour, packed into one cache line per particle
    /// (two in 3D) by the stage that produced the state (see [`Packed`]).
    pub(super) packed: Vec<Packed<D>>,
    /// Whether `packed` (and `particles.p`, where pressures are packed) describe the current
    /// state; a rebuild re-sorts the store and clears it.
    pub(super) packed_current: bool,
    /// Time spent per phase since the start.
    pub times: PhaseTimes,
    pub(super) partial_stats: Vec<PartialStats>,
}

/// The state at the start of a step, kept by the integrators.
#[derive(Debug, Clone)]
pub(super) struct SavedState<const D: usize> {
    pub(super) pos: [Vec<f64>; D],
    pub(super) vel: [Vec<f64>; D],
    pub(super) acc: [Vec<f64>; D],
    pub(super) rho: Vec<f64>,
    pub(super) integral: Vec<f64>,
}

impl<const D: usize> Default for SavedState<D> {
    fn default() -> Self {
        Self {
            pos: std::array::from_fn(|_| Vec::new()),
            vel: std::array::from_fn(|_| Vec::new()),
            acc: std::array::from_fn(|_| Vec::new()),
            rho: Vec::new(),
            integral: Vec::new(),
        }
    }
}

/// One chunk of the start state: `(integral, rho, pos, vel)`.
pub(super) type StartChunk<'a, const D: usize> =
    (&'a [f64], &'a [f64], [&'a [f64]; D], [&'a [f64]; D]);

impl<const D: usize> SavedState<D> {
    /// The start state in chunks of [`STEP_CHUNK`], matching [`stage_chunks`].
    pub(super) fn chunks(&self) -> impl IndexedParallelIterator<Item = StartChunk<'_, D>> {
        let c = STEP_CHUNK;
        (
            self.integral.par_chunks(c),
            self.rho.par_chunks(c),
            axis_chunks(&self.pos, c),
            axis_chunks(&self.vel, c),
        )
            .into_par_iter()
    }

    /// Four buffers that hold nothing between steps, for a neighbour rebuild's scratch.
    pub(super) fn scratch(&mut self) -> [&mut Vec<f64>; 4] {
        let mut buffers = self.pos.iter_mut().chain(&mut self.vel);
        std::array::from_fn(|_| buffers.next().expect("2 D >= 4 buffers"))
    }

    /// Heap memory the state holds (bytes).
    pub(super) fn heap_bytes(&self) -> usize {
        self.pos
            .iter()
            .chain(&self.vel)
            .chain(&self.acc)
            .chain([&self.rho, &self.integral])
            .map(heap_bytes)
            .sum()
    }

    /// Makes the store's state the start state without copying it: the store's buffers and
    /// these trade places, and the stage that follows writes every particle of the store's.
    /// The accelerations are copied (`with_accel`), as the evaluation overwrites them.
    pub(super) fn take_from(&mut self, p: &mut Particles<D>, with_accel: bool) {
        let n = p.len();
        let mine = self
            .pos
            .iter_mut()
            .chain(&mut self.vel)
            .chain([&mut self.rho, &mut self.integral]);
        let store = p
            .pos
            .iter_mut()
            .chain(&mut p.vel)
            .chain([&mut p.rho, &mut p.integral]);
        for (mine, store) in mine.zip(store) {
            mine.resize(n, 0.0);
            std::mem::swap(mine, store);
        }
        if with_accel {
            for (mine, store) in self.acc.iter_mut().zip(&p.acc) {
                mine.clone_from(store);
            }
        }
    }
}

/// The last neighbour build's positions and skin shares in the chunks of [`super::stages::stage_chunks`], for
/// the statistics' displacement and overrun.
pub(super) fn built_of<'a, const D: usize>(
    build_pos: &'a [Vec<f64>; D],
    list: &'a NeighbourList<D>,
) -> impl IndexedParallelIterator<Item = Built<'a, D>> {
    built_chunks(build_pos, list.shares(), STEP_CHUNK)
}
