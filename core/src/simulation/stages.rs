//! The per-particle stages around the pair passes: the particle store and its packed records
//! in chunks of [`STEP_CHUNK`] (one parallel region a stage, plain loops inside), packing the
//! state an evaluation reads (with the pressures, one dynamic EOS call a chunk), and the walls'
//! density and integral after an update.

use rayon::prelude::*;

use super::super::boundary::{self, WallPressure};
use super::super::eos::EquationOfState;
use super::super::forces::Packed;
use super::super::params::SimParams;
use super::super::particles::{axis_chunks, axis_chunks_mut, Particles};
use super::super::step_stats::ChunkState;
use crate::lanes::MIN_LEN;

/// How a stage computes the pressures it packs.
pub(super) struct Packing<'a> {
    /// The EOS to compute pressures with while packing: none when a density pass must come
    /// first.
    pub(super) eos: Option<&'a dyn EquationOfState>,
    /// The walls' pressure law.
    pub(super) walls: WallPressure,
    /// The integral's weight in the density the diffusion levels
    /// ([`EquationOfState::diffused_integral_weight`]): 0 but for `pid-levelled`.
    pub(super) levelled: f64,
}

/// Whether an evaluation runs a density pass before the force pass: the pressure needs this
/// evaluation's `drho/dt`.
pub(super) fn separate_density_pass<const D: usize>(
    eos: &dyn EquationOfState,
    params: &SimParams<D>,
) -> bool {
    eos.uses_density_rate() && !params.lagged_density_rate
}

pub(super) fn packing<'a, const D: usize>(
    eos: &'a dyn EquationOfState,
    params: &SimParams<D>,
) -> Packing<'a> {
    Packing {
        eos: (!separate_density_pass(eos, params)).then_some(eos),
        walls: params.walls,
        levelled: eos.diffused_integral_weight(),
    }
}

/// Particles per work item of the per-particle passes around the pair loops. Each stage of the
/// step is one parallel region over such chunks, with plain (vectorisable) loops inside and one
/// dynamic EOS call per chunk: many small parallel regions cost two threads more in wake-ups than
/// they save.
pub(super) const STEP_CHUNK: usize = MIN_LEN;

/// Packs positions, velocities and densities; with `eos`, also computes the pressures (into
/// `p.p`) and packs their terms in the same pass (otherwise [`pack_pressures`] follows). The
/// integrator stages pack as they go ([`StageChunk::pack`]); this is for a state they did not
/// produce (the first, and one just re-sorted).
pub(super) fn pack<const D: usize>(
    packed: &mut Vec<Packed<D>>,
    p: &mut Particles<D>,
    packing: &Packing,
) {
    stage_chunks(p, packed).for_each(|mut k| k.pack(packing));
}

/// The pressures (into `p.p`) and their packed terms `p / rho^2`, after a separate density pass.
pub(super) fn pack_pressures<const D: usize>(
    packed: &mut Vec<Packed<D>>,
    p: &mut Particles<D>,
    eos: &dyn EquationOfState,
    walls: WallPressure,
) {
    let packing = Packing {
        eos: Some(eos),
        walls,
        levelled: eos.diffused_integral_weight(),
    };
    stage_chunks(p, packed).for_each(|mut k| k.pack_aux(&packing, None));
}

/// One chunk of what an integrator stage updates (integral, density, position, velocity, and
/// the packed copy with the pressure) and reads (density rate, completeness, acceleration,
/// fluid flag, divergence).
pub(super) struct StageChunk<'a, const D: usize> {
    pub(super) integral: &'a mut [f64],
    pub(super) rho: &'a mut [f64],
    pub(super) pos: [&'a mut [f64]; D],
    pub(super) vel: [&'a mut [f64]; D],
    pub(super) pressure: &'a mut [f64],
    pub(super) packed: &'a mut [Packed<D>],
    pub(super) drho: &'a [f64],
    pub(super) completeness: &'a [f64],
    pub(super) acc: [&'a [f64]; D],
    pub(super) fluid: &'a [bool],
    pub(super) div: &'a [f64],
}

impl<const D: usize> StageChunk<'_, D> {
    /// Particles in the chunk.
    pub(super) fn len(&self) -> usize {
        self.rho.len()
    }

    /// What the statistics read of the chunk.
    pub(super) fn state(&self) -> ChunkState<'_, D> {
        ChunkState {
            pos: self.pos.each_ref().map(|a| &**a),
            vel: self.vel.each_ref().map(|a| &**a),
            rho: self.rho,
            div: self.div,
            fluid: self.fluid,
        }
    }

    /// Packs the chunk's state for the next evaluation; with `eos`, the pressures too (into
    /// `pressure`, one dynamic call for the chunk).
    pub(super) fn pack(&mut self, packing: &Packing) {
        for k in 0..self.packed.len() {
            let (r, v) = (
                std::array::from_fn(|d| self.pos[d][k]),
                std::array::from_fn(|d| self.vel[d][k]),
            );
            self.packed[k].set_kinematics(r, v);
        }
        self.pack_aux(packing, None);
    }

    /// The wall model after a density and integral update ([`WallPressure`]): dry walls reset
    /// to `rho0` with no integral, wet ones floored (unless unfloored), the integral kept only
    /// where the model keeps it. The pair pass left each wall's completeness at 1 (wet) or 0.
    pub(super) fn update_walls(&mut self, walls: WallPressure, rho0: f64) {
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

    /// `rho` (the chunk's densities in the middle of an update) into `out` as the wall model
    /// would keep them ([`WallPressure::density`]): unchanged for fluid, `rho0` for dry walls,
    /// floored at `rho0` for wet ones unless unfloored.
    pub(super) fn wall_model_densities(
        &self,
        rho: &[f64],
        walls: WallPressure,
        rho0: f64,
        out: &mut [f64],
    ) {
        for (i, (out, &rho)) in out.iter_mut().zip(rho).enumerate() {
            let wet = self.completeness[i] > boundary::WET;
            *out = if self.fluid[i] {
                rho
            } else {
                walls.density(rho, rho0, wet)
            };
        }
    }

    /// The chunk's pressures into the store (one dynamic call for the chunk).
    pub(super) fn store_pressures(&mut self, eos: &dyn EquationOfState, walls: WallPressure) {
        let pressure = std::mem::take(&mut self.pressure);
        self.pressures_into(&mut *pressure, eos, walls);
        self.pressure = pressure;
    }

    /// The chunk's pressures into `pressure`: the EOS for fluid and for walls that follow it,
    /// Tait's law for Tait-law walls ([`WallPressure`]).
    fn pressures_into(&self, pressure: &mut [f64], eos: &dyn EquationOfState, walls: WallPressure) {
        eos.pressures(
            pressure,
            self.rho,
            self.drho,
            self.integral,
            self.completeness,
        );
        if walls == WallPressure::Tait {
            for ((p, &rho), &fluid) in pressure.iter_mut().zip(&*self.rho).zip(self.fluid) {
                if !fluid {
                    *p = eos.proportional_pressure(rho);
                }
            }
        }
    }

    /// Packs the density terms of the chunk's records; with `eos`, computes the pressures (one
    /// dynamic call for the chunk) into `scratch`, or the store's `pressure` without, and packs
    /// their terms (otherwise zero, for [`pack_pressures`] to fill in after the density pass).
    pub(super) fn pack_aux(&mut self, packing: &Packing, scratch: Option<&mut [f64]>) {
        let own = std::mem::take(&mut self.pressure);
        let pressure = match scratch {
            Some(s) => s,
            None => &mut *own,
        };
        let eos = packing.eos;
        if let Some(eos) = eos {
            self.pressures_into(pressure, eos, packing.walls);
        }
        let levelled = packing.levelled;
        for ((((record, &rho), &p), &fluid), &integral) in self
            .packed
            .iter_mut()
            .zip(&*self.rho)
            .zip(&*pressure)
            .zip(self.fluid)
            .zip(&*self.integral)
        {
            let inv_rho = 1.0 / rho;
            let p_term = if eos.is_some() {
                p * inv_rho * inv_rho
            } else {
                0.0
            };
            // The record's density is what the diffusion levels (and the viscosity's mean):
            // the density itself but for a fluid particle under `pid-levelled`.
            let diffused = if levelled != 0.0 && fluid {
                rho + levelled * integral
            } else {
                rho
            };
            record.set_aux([inv_rho, p_term, diffused, if fluid { 1.0 } else { 0.0 }]);
        }
        self.pressure = own;
    }
}

/// The particle store and its packed copy (resized to the store) in chunks of [`STEP_CHUNK`],
/// in parallel, for an integrator stage.
pub(super) fn stage_chunks<'a, const D: usize>(
    p: &'a mut Particles<D>,
    packed: &'a mut Vec<Packed<D>>,
) -> impl IndexedParallelIterator<Item = StageChunk<'a, D>> {
    packed.resize(p.len(), Packed::default());
    let Particles {
        pos,
        vel,
        acc,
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
            axis_chunks_mut(pos, c),
            axis_chunks_mut(vel, c),
            pressure.par_chunks_mut(c),
            packed.par_chunks_mut(c),
        ),
        (
            drho.par_chunks(c),
            completeness.par_chunks(c),
            axis_chunks(acc, c),
            fluid.par_chunks(c),
            div.par_chunks(c),
        ),
    )
        .into_par_iter()
        .map(
            |(
                (integral, rho, pos, vel, pressure, packed),
                (drho, completeness, acc, fluid, div),
            )| StageChunk {
                integral,
                rho,
                pos,
                vel,
                pressure,
                packed,
                drho,
                completeness,
                acc,
                fluid,
                div,
            },
        )
}
