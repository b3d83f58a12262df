//! The symmetric (mirror) floor of the paper's hydrostatic column (section 4.1, Fig. 1: "periodic
//! at the vertical and symmetric at the bottom boundaries"), `case.bottom = "mirror"`.
//!
//! Each fluid particle `j` within the kernel's support of the floor plane `z = z_f` (`z` the
//! vertical axis: y in 2D) has a ghost `j'` at the height `2 z_f - z_j` with the velocity
//! reflected, its vertical component reversed and the horizontal ones kept (a free-slip floor),
//! and `j`'s mass, density and pressure.
//! Ghosts are not stored. A fluid particle `i` near the floor adds the pairs `(i, j')` for the
//! `j` of its own neighbour list and its own ghost `i'`: both above the floor, `|r_i - r_j'| >=
//! |r_i - r_j|`, so every ghost within reach is the image of a listed neighbour and the Verlet
//! list's skin covers ghosts as it covers their sources.
//!
//! Ghost pairs enter every sum of the pair pass: the divergence and continuity (eq. 7-8), the
//! pressure and viscous force, the kernel completeness, and density diffusion, whose
//! hydrostatic part (Fourtakas') is the source's: a ghost carries `j`'s density, the density at
//! `j`'s depth. A mirror has no wall particles; wall particles get no ghosts.
//!
//! What the mirror gets wrong, and the reason DBC walls exist: the ghosts' pressure is the
//! fluid's reflected, so the pressure gradient across the floor is zero in the SPH sum where
//! the hydrostatic one is `rho g`; the bottom layer carries less than its weight and settles
//! until the density jump makes up for it (measured in `results/paper-hydrostatic`).

use super::forces::{accumulate_records, Own, Packed, PairContext, Sums};
use super::lanes::LANES;
use super::neighbours::NeighbourIndex;
use super::viscosity::PairViscosity;

/// The [`Sums`] (as `forces::neighbour_sums`, which calls this with `MIRROR`) of fluid
/// particle `i` (`own`) over the ghosts in the floor at height `floor` of its neighbours
/// `base + neighbours[k]` and of itself.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) fn ghosts<
    V: PairViscosity,
    const DENSITY: bool,
    const FORCE: bool,
    const SHEPARD: bool,
    const DIFFUSION: u8,
    const D: usize,
    N: NeighbourIndex,
>(
    ctx: &PairContext<V, D>,
    own: &Own<D>,
    packed: &[Packed<D>],
    i: usize,
    base: u32,
    neighbours: &[N],
    floor: f64,
) -> Sums<D> {
    let base = base as usize;
    let mut sums = Sums::ZERO;
    let far = Packed::far_below();
    let record = |j: usize| -> &Packed<D> { &packed[j] };
    for group in neighbours.chunks(LANES) {
        let nb: [&Packed<D>; LANES] =
            std::array::from_fn(|l| group.get(l).map_or(&far, |j| record(base + j.get())));
        accumulate_records::<V, DENSITY, FORCE, SHEPARD, DIFFUSION, true, true, D>(
            ctx, own, nb, floor, &mut sums,
        );
    }
    // Its own ghost, at 2 (z_i - floor) below it.
    let nb = [record(i), &far, &far, &far];
    accumulate_records::<V, DENSITY, FORCE, SHEPARD, DIFFUSION, true, true, D>(
        ctx, own, nb, floor, &mut sums,
    );
    sums
}
