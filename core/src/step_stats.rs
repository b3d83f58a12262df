//! The statistics of a step ([`StepStats`]): sums and extremes over the fluid particles, taken
//! chunk by chunk in the step's last pass while the chunk is in cache, and combined in chunk
//! order so that they never depend on the thread count. The chunk's pass also measures how far
//! each fluid particle has overrun its share of the list's skin ([`SkinRule::overrun`]).

use rayon::prelude::*;

use super::neighbours::MinImage;
use super::params::{Bounds, Place, SimParams};
use super::particles::axis_chunks;
use super::skin::{Reach, SkinRule};
use super::vector::norm2_lanes;
use crate::lanes::{Lanes, LANES};

/// Reductions over the particles after a step, computed in the step's last pass.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepStats {
    /// `mean_i rho_i / rho0` over fluid particles.
    pub mean_density: f64,
    /// `mean_i |rho_i / rho0 - 1|` over fluid particles.
    pub density_error_mean: f64,
    /// `max_i |rho_i / rho0 - 1|` over fluid particles.
    pub density_error_max: f64,
    /// `mean_i max(rho_i / rho0 - 1, 0)` over fluid particles: compression only (the density
    /// error of SPlisHSPlasH's DFSPH and of implicit solvers, which ignore expansion).
    pub density_compression_mean: f64,
    /// `mean_i max(1 - rho_i / rho0, 0)` over fluid particles: expansion only.
    pub density_expansion_mean: f64,
    /// RMS of the velocity divergence over fluid particles (1/s).
    pub div_rms: f64,
    /// Kinetic energy of the fluid per unit depth (J/m).
    pub kinetic_energy: f64,
    /// RMS of the fluid speed (m/s).
    pub velocity_rms: f64,
    /// Largest fluid speed (m/s).
    pub max_speed: f64,
    /// Fluid particles that went through a wall (outside `SimParams::bounds`, see [`Bounds`]).
    pub breached: usize,
    /// Fluid particles that left the tank over its walls in this step (removed after it).
    pub escaped: usize,
    /// Whether any fluid position, velocity or density is NaN or infinite.
    pub non_finite: bool,
}

/// One chunk of the state the statistics read.
pub(super) struct ChunkState<'a, const D: usize> {
    pub(super) pos: [&'a [f64]; D],
    pub(super) vel: [&'a [f64]; D],
    pub(super) rho: &'a [f64],
    pub(super) div: &'a [f64],
    pub(super) fluid: &'a [bool],
}

/// One chunk of the positions at the last neighbour build and of the skin's shares.
pub(super) struct Built<'a, const D: usize> {
    pos: [&'a [f64]; D],
    shares: &'a [f32],
}

/// The positions at the last neighbour build and the skin's shares in chunks of `chunk`,
/// matching the chunks of the state.
pub(super) fn built_chunks<'a, const D: usize>(
    pos: &'a [Vec<f64>; D],
    shares: &'a [f32],
    chunk: usize,
) -> impl IndexedParallelIterator<Item = Built<'a, D>> {
    axis_chunks(pos, chunk)
        .into_par_iter()
        .zip(shares.par_chunks(chunk))
        .map(|(pos, shares)| Built { pos, shares })
}

/// Constants of the statistics (see [`StepStats`]).
pub(super) struct StatsContext<const D: usize> {
    bounds: Bounds<D>,
    periodic: [bool; D],
    min_image: [MinImage; D],
    inv_rho0: f64,
    skin: SkinRule,
}

impl<const D: usize> StatsContext<D> {
    /// The statistics of a run's step; `max_accel`, the largest fluid acceleration of the rates
    /// the next step starts from when they are known, bounds that step's motion more tightly
    /// ([`SkinRule::at_acceleration`]); `reach` is the run's integrator's.
    pub(super) fn of(params: &SimParams<D>, reach: Reach, max_accel: Option<f64>) -> Self {
        Self {
            bounds: params.bounds,
            periodic: params.periodicity.axes.map(|a| a.is_some()),
            min_image: params.periodicity.min_images(),
            inv_rho0: 1.0 / params.rho0,
            skin: SkinRule::of(params, reach).at_acceleration(max_accel),
        }
    }

    pub(super) fn place(&self, r: [f64; D]) -> Place {
        self.bounds.place(r, self.periodic)
    }

    /// The sums and extremes of one chunk; `built` is its part of the last neighbour build.
    ///
    /// Particles go in blocks of [`LANES`], the terms of a block computed in lanes with a
    /// wall's selected to zero (walls and fluid interleave in the cell-sorted store, so a
    /// branch on them mispredicts), then added to the sums one particle after another: adding
    /// an exact zero leaves a sum unchanged, so every sum is the one a loop over the fluid
    /// alone gives, bit for bit. The skin's overrun takes its two square roots only for a
    /// particle [`SkinRule::surely_covered`] does not clear (near a rebuild): the others cannot
    /// raise the chunk's overrun above its start, 0. The rare particle outside the domain or
    /// not finite is told apart after the block.
    pub(super) fn chunk(&self, k: &ChunkState<D>, built: &Built<D>) -> PartialStats {
        let mut s = PartialStats::default();
        let n = k.rho.len();
        let (zero, one) = (Lanes::splat(0.0), Lanes::splat(1.0));
        for start in (0..n).step_by(LANES) {
            let len = LANES.min(n - start);
            let lanes = |x: &[f64], fill: f64| block(x, start, fill);
            let fluid_bits = (0..len).fold(0u32, |b, l| b | u32::from(k.fluid[start + l]) << l);
            let fluid =
                Lanes::new(std::array::from_fn(|l| f64::from((fluid_bits >> l) & 1))).simd_eq(one);
            let r: [Lanes; D] = std::array::from_fn(|d| lanes(k.pos[d], 0.0));
            let vel: [Lanes; D] = std::array::from_fn(|d| lanes(k.vel[d], 0.0));
            let moved: [Lanes; D] = std::array::from_fn(|d| {
                self.min_image[d].wrap_lanes(r[d] - lanes(built.pos[d], 0.0))
            });
            let share = block(built.shares, start, 0.0);
            let ratio = lanes(k.rho, 1.0 / self.inv_rho0) * Lanes::splat(self.inv_rho0);
            let excess = ratio - one;
            let div = lanes(k.div, 0.0);
            let (v2, moved2) = (norm2_lanes(vel), norm2_lanes(moved));
            let only = |x: Lanes| fluid.select(x, zero).to_array();
            let err = only(excess.abs());
            let terms = [
                only(ratio),
                err,
                only(excess.max(zero)),
                only((one - ratio).max(zero)),
                only(div * div),
                only(v2),
            ];
            for l in 0..LANES {
                s.sum_rho += terms[0][l];
                s.sum_err += terms[1][l];
                s.sum_compression += terms[2][l];
                s.sum_expansion += terms[3][l];
                s.sum_div2 += terms[4][l];
                s.sum_v2 += terms[5][l];
                // The extremes start at 0 and their terms are not negative: a wall's 0 is none.
                s.max_err = s.max_err.max(err[l]);
                s.max_v2 = s.max_v2.max(terms[5][l]);
            }
            s.n += fluid_bits.count_ones() as usize;
            let bits = |mask: Lanes| mask.to_bitmask() & fluid_bits;
            let overrun = fluid_bits & !self.skin.surely_covered(moved2, v2, share).to_bitmask();
            let outside = fluid_bits & !bits(self.bounds.within(&r, self.periodic, 0..D));
            let finite = r.iter().fold(v2.is_finite() & ratio.is_finite(), |all, c| {
                all & c.is_finite()
            });
            s.non_finite |= fluid_bits & !bits(finite) != 0;
            if overrun | outside == 0 {
                continue;
            }
            let (v2, moved2, share) = (v2.to_array(), moved2.to_array(), share.to_array());
            for l in (0..len).filter(|l| overrun >> l & 1 == 1) {
                let exact = self
                    .skin
                    .overrun(moved2[l].sqrt(), v2[l].sqrt(), share[l] as f32);
                s.skin_overrun = s.skin_overrun.max(exact);
            }
            for l in (0..len).filter(|l| outside >> l & 1 == 1) {
                match self.place(std::array::from_fn(|d| k.pos[d][start + l])) {
                    Place::Inside => {}
                    Place::Escaped => s.escaped += 1,
                    Place::Breached => s.breached += 1,
                }
            }
        }
        s
    }
}

/// The [`LANES`] values of `x` from `start` as one vector, `fill` past its end. A whole block
/// loads as one vector: a gather of scalars into lanes would stall on its stores.
#[inline(always)]
fn block<T: Copy + Into<f64>>(x: &[T], start: usize, fill: f64) -> Lanes {
    match x.get(start..start + LANES) {
        Some(x) => Lanes::new(std::array::from_fn(|l| x[l].into())),
        None => Lanes::new(std::array::from_fn(|l| {
            x.get(start + l).map_or(fill, |&v| v.into())
        })),
    }
}

/// Sums and extremes of the statistics over one chunk of particles.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct PartialStats {
    n: usize,
    sum_rho: f64,
    sum_err: f64,
    sum_compression: f64,
    sum_expansion: f64,
    max_err: f64,
    sum_div2: f64,
    sum_v2: f64,
    max_v2: f64,
    /// The largest overrun of a share of the skin, 0 when none overran.
    pub(super) skin_overrun: f64,
    breached: usize,
    escaped: usize,
    non_finite: bool,
}

impl PartialStats {
    pub(super) fn combine(self, o: &PartialStats) -> PartialStats {
        PartialStats {
            n: self.n + o.n,
            sum_rho: self.sum_rho + o.sum_rho,
            sum_err: self.sum_err + o.sum_err,
            sum_compression: self.sum_compression + o.sum_compression,
            sum_expansion: self.sum_expansion + o.sum_expansion,
            max_err: self.max_err.max(o.max_err),
            sum_div2: self.sum_div2 + o.sum_div2,
            sum_v2: self.sum_v2 + o.sum_v2,
            max_v2: self.max_v2.max(o.max_v2),
            skin_overrun: self.skin_overrun.max(o.skin_overrun),
            breached: self.breached + o.breached,
            escaped: self.escaped + o.escaped,
            non_finite: self.non_finite || o.non_finite,
        }
    }

    /// The statistics of the whole store from its chunks' (`mass`: of each particle, kg).
    pub(super) fn finish(&self, mass: f64) -> StepStats {
        let nf = self.n.max(1) as f64;
        StepStats {
            mean_density: self.sum_rho / nf,
            density_error_mean: self.sum_err / nf,
            density_error_max: self.max_err,
            density_compression_mean: self.sum_compression / nf,
            density_expansion_mean: self.sum_expansion / nf,
            div_rms: (self.sum_div2 / nf).sqrt(),
            kinetic_energy: 0.5 * mass * self.sum_v2,
            velocity_rms: (self.sum_v2 / nf).sqrt(),
            max_speed: self.max_v2.sqrt(),
            breached: self.breached,
            escaped: self.escaped,
            non_finite: self.non_finite || !self.skin_overrun.is_finite(),
        }
    }
}
