//! The embedded SPH core: kernel, particle store, neighbour search, equations of state,
//! viscosity and the time loop. It knows nothing of studies, files or progress bars. One core
//! for two and three dimensions: the dimension `D` is a const generic of the particle store,
//! the neighbour list, the pair loops and the simulation (`Simulation<2>`, the default, and
//! `Simulation<3>`), so no loop branches on it at run time; the vertical axis is the last.

// Loops over the `D` axes index several per-axis arrays at once (positions, velocities,
// accelerations, the start state): an index reads better than zipped iterators there.
#![allow(clippy::needless_range_loop)]

pub mod boundary;
pub mod diffusion;
pub mod eos;
pub mod forces;
pub mod integrator_choice;
pub mod kernel;
pub mod lanes;
pub mod lattice;
pub mod linear_step;
pub mod neighbours;
pub mod params;
pub mod particles;
pub mod periodic;
pub mod pressure_noise;
pub mod simulation;
pub mod skin;
mod step_stats;
pub mod time_step;
pub mod vector;
pub mod viscosity;

pub use boundary::WallPressure;
pub use diffusion::DensityDiffusion;
pub use eos::EquationOfState;
pub use kernel::WendlandC2;
pub use neighbours::{PeriodicAxis, Periodicity};
pub use particles::Particles;
pub use simulation::{Bounds, HeapBytes, Integrator, PhaseTimes, SimParams, Simulation, StepStats};
pub use time_step::{DtBranch, DtBranchCounts};
pub use viscosity::Viscosity;
