//! Particle fields of one instant as CSV (`fields_<t>.csv`: the data of the paper's Fig. 7-8).

use std::path::{Path, PathBuf};

use super::{num, write_csv_atomic};
use crate::error::Result;
use crate::sph::Simulation;

/// Column names of a field file.
pub const FIELD_COLUMNS: &[&str] = &[
    "id", "fluid", "x", "y", "vx", "vy", "density", "pressure", "div",
];

/// Path of the field file for a requested time `t` (s).
pub fn field_path(dir: &Path, t: f64) -> PathBuf {
    dir.join(format!("fields_{t:.4}.csv"))
}

/// Writes every particle's fields, ordered by particle id, to `path`, one row at a time (a
/// table of strings held whole would cost about 500 bytes a particle at the peak). Particles
/// that left the tank are no longer in the store: their ids are missing.
pub fn write_fields(path: &Path, sim: &Simulation) -> Result<()> {
    let p = &sim.particles();
    let mut order: Vec<u32> = (0..p.len() as u32).collect();
    order.sort_unstable_by_key(|&i| p.id[i as usize]);
    let rows = order.into_iter().map(|i| {
        let i = i as usize;
        [
            p.id[i].to_string(),
            (p.fluid[i] as u8).to_string(),
            num(p.pos[0][i]),
            num(p.pos[1][i]),
            num(p.vel[0][i]),
            num(p.vel[1][i]),
            num(p.rho[i]),
            num(p.p[i]),
            num(p.div[i]),
        ]
    });
    let header: Vec<String> = FIELD_COLUMNS.iter().map(|s| s.to_string()).collect();
    write_csv_atomic(path, &header, rows)
}
