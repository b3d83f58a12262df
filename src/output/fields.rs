//! Particle fields of one instant as CSV (`fields_<t>.csv`: the data of the paper's Fig. 7-8).

use std::path::{Path, PathBuf};

use super::{num, write_csv_atomic};
use crate::error::Result;
use crate::sph::Simulation;

/// Column names of a field file in `D` dimensions: `id, fluid`, the position and velocity
/// (`x, y` and `vx, vy` in 2D, y up; `x, y, z` and `vx, vy, vz` in 3D, z up), `density,
/// pressure, div`.
pub fn field_columns(dimensions: usize) -> Vec<String> {
    let axes = &["x", "y", "z"][..dimensions];
    ["id", "fluid"]
        .iter()
        .map(|s| s.to_string())
        .chain(axes.iter().map(|a| a.to_string()))
        .chain(axes.iter().map(|a| format!("v{a}")))
        .chain(["density", "pressure", "div"].iter().map(|s| s.to_string()))
        .collect()
}

/// Path of the field file for a requested time `t` (s).
pub fn field_path(dir: &Path, t: f64) -> PathBuf {
    dir.join(format!("fields_{t:.4}.csv"))
}

/// Writes every particle's fields, ordered by particle id, to `path`, one row at a time (a
/// table of strings held whole would cost about 500 bytes a particle at the peak). Particles
/// that left the tank are no longer in the store: their ids are missing.
pub fn write_fields<const D: usize>(path: &Path, sim: &Simulation<D>) -> Result<()> {
    let p = &sim.particles();
    let mut order: Vec<u32> = (0..p.len() as u32).collect();
    order.sort_unstable_by_key(|&i| p.id[i as usize]);
    let rows = order.into_iter().map(|i| {
        let i = i as usize;
        [p.id[i].to_string(), (p.fluid[i] as u8).to_string()]
            .into_iter()
            .chain(p.pos.iter().chain(&p.vel).map(|axis| num(axis[i])))
            .chain([num(p.rho[i]), num(p.p[i]), num(p.div[i])])
            .collect::<Vec<_>>()
    });
    write_csv_atomic(path, &field_columns(D), rows)
}
