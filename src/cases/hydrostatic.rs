//! Hydrostatic column (paper section 4.1, Fig. 1-3): a fluid column of height H on a bottom of
//! DBC wall particles or, as in the paper, a symmetric (mirror) floor (`case.bottom`), periodic
//! at the sides, starting from a lattice at exactly rho0 and at rest.
//!
//! References: the hydrostatic pressure `p = rho0 g (H - y)`; Tait's steady density
//! `rho(p)` (the inverse of eq. 9), whose linearised mean offset is `g H / (2 c^2)` (NOTES.md).
//!
//! Damping defaults: switched on at once, gravity excites the column's lowest sloshing mode
//! (period 4H/c, 0.13 s at the defaults), which alpha = 0.02 barely damps (NOTES.md). The case
//! therefore ramps gravity in over `case.gravity_ramp = 0.5 s`, several sloshing periods, so the
//! mode is hardly excited, and keeps DualSPHysics' alpha = 0.02, the dam break's, so that both
//! cases compare the EOS under the same viscosity. Measured at t = 6 s (Tait / PID):
//!
//! | alpha | ramp | density_oscillation | pressure_error |
//! | --- | --- | --- | --- |
//! | 0.02 | 0 | 3.3e-3 / 1.1e-5 | 0.25 / 0.039 |
//! | 0.10 | 0 | 3.2e-3 / 1.9e-5 | 0.40 / 0.050 |
//! | 0.02 | 0.5 s | 5.4e-5 / 1.1e-5 | 0.023 / 0.013 |
//! | 0.24 | 1.0 s | 6.8e-6 / 1.4e-5 | 0.020 / 0.013 |
//!
//! (PySPH's hydrostatic tank uses alpha = 0.24 and a 1 s ramp.) The ramp, not the viscosity,
//! is what settles the column.

use std::path::Path;

use super::setup::{push_with_state, run_params, simulation, CaseObserver, Domain, Setup};
use crate::config::{BottomName, Config, HydrostaticCase, StartName, WallsName};
use crate::error::{Error, Result};
use crate::scores::Scores;
use crate::sph::eos::Tait;
use crate::sph::lattice;
use crate::sph::{Bounds, Particles, PeriodicAxis, Periodicity, Simulation};

/// Builds the column: `round(W/dp)` (by `round(depth/dp)` in 3D) by `round(H/dp)` fluid
/// particles on a lattice offset by dp/2 from the bottom (height 0) and the periodic sides, and
/// `wall_layers` layers of wall particles below height 0, or nothing below it where the bottom
/// is a mirror. The vertical axis is the last: y in 2D, z in 3D.
pub fn build<const D: usize>(config: &Config, case: &HydrostaticCase) -> Result<Setup<D>> {
    let dp = case.dp;
    let h = config.h();
    let c = config.case.sound_speed();
    let rho0 = config.eos.rho0;
    let up = D - 1;
    let cells = |length: f64| (length / dp).round().max(1.0) as usize;
    // Cells along each axis: the width, the depth in 3D, the height.
    let counts: [usize; D] = std::array::from_fn(|d| match d {
        _ if d == up => cells(case.height),
        0 => cells(case.width),
        _ => cells(config.case.across()),
    });
    // Unloaded at rho0 while gravity ramps in (the paper's start), or in PID's equilibrium
    // under full gravity (`eos.start = equilibrium`).
    let loaded = config.eos.start == StartName::Equilibrium;
    let column_top = counts[up] as f64 * dp;
    let walls_tait = config.eos.walls == WallsName::Tait;
    let state = |z: f64, tait_law: bool| {
        if loaded {
            config.initial_state(rho0 * case.gravity * (column_top - z), tait_law)
        } else {
            (rho0, 0.0)
        }
    };
    let at = |cell: [usize; D]| cell.map(|i| (i as f64 + 0.5) * dp);
    let mut particles = Particles::<D>::default();
    for cell in lattice::block(counts) {
        let r = at(cell);
        push_with_state(&mut particles, r, state(r[up], false), true);
    }
    let mirror = case.bottom == BottomName::Mirror;
    let wall_layers = if mirror { 0 } else { case.wall_layers };
    let mut floor = counts;
    floor[up] = wall_layers as usize;
    for cell in lattice::block(floor) {
        let mut r = at(cell);
        r[up] = -r[up];
        push_with_state(&mut particles, r, state(r[up], walls_tait), false);
    }
    let extent = counts.map(|n| n as f64 * dp);
    let height = extent[up];
    let (mut min, mut max) = ([f64::NEG_INFINITY; D], [f64::INFINITY; D]);
    (min[up], max[up]) = (-(wall_layers as f64) * dp, 3.0 * height);
    let domain = Domain {
        gravity: case.gravity,
        gravity_ramp: case.gravity_ramp,
        mirror_floor: mirror.then_some(0.0),
        // Periodic across, closed vertically.
        periodicity: Periodicity {
            axes: std::array::from_fn(|d| {
                (d != up).then_some(PeriodicAxis {
                    origin: 0.0,
                    length: extent[d],
                })
            }),
        },
        bounds: Bounds {
            min,
            max,
            wall_top: f64::INFINITY,
        },
    };
    let params = run_params(config, dp, domain);
    let sim = simulation(config, params, particles, c, h);
    Ok(Setup {
        sim,
        observer: Box::new(HydrostaticObserver {
            height,
            dp,
            gravity: case.gravity,
            tait: Tait::new(rho0, c, config.eos.gamma),
        }),
    })
}

struct HydrostaticObserver {
    /// Fluid height of the lattice (m).
    height: f64,
    dp: f64,
    gravity: f64,
    tait: Tait,
}

impl HydrostaticObserver {
    fn analytic_pressure(&self, y: f64) -> f64 {
        self.tait.rho0 * self.gravity * (self.height - y)
    }
}

impl<const D: usize> CaseObserver<D> for HydrostaticObserver {
    /// `pressure_error`: RMS of `p - rho0 g (H - z)` over fluid particles at the end, divided
    /// by `rho0 g H`; and `profile.csv`, the density and pressure along the vertical (Fig. 3;
    /// its column `y` is the height, the last axis).
    fn finish(
        &mut self,
        sim: &mut Simulation<D>,
        scores: &mut Scores,
        out: Option<&Path>,
    ) -> Result<()> {
        sim.refresh_forces();
        let p = &sim.particles();
        let (mut sum_sq, mut n) = (0.0, 0usize);
        let bins = (self.height / self.dp).round() as usize;
        let mut rho_sum = vec![0.0; bins];
        let mut p_sum = vec![0.0; bins];
        let mut count = vec![0usize; bins];
        for i in 0..p.len() {
            if !p.fluid[i] {
                continue;
            }
            let err = p.p[i] - self.analytic_pressure(p.height(i));
            sum_sq += err * err;
            n += 1;
            let bin = (p.height(i) / self.dp).floor();
            if bin >= 0.0 && (bin as usize) < bins {
                let b = bin as usize;
                rho_sum[b] += p.rho[i];
                p_sum[b] += p.p[i];
                count[b] += 1;
            }
        }
        let scale = self.tait.rho0 * self.gravity * self.height;
        scores.pressure_error = Some((sum_sq / n.max(1) as f64).sqrt() / scale);
        if let Some(dir) = out {
            let path = dir.join("profile.csv");
            let mut w = csv::Writer::from_path(&path).map_err(|e| Error::csv(&path, e))?;
            let header = [
                "y",
                "particles",
                "density",
                "pressure",
                "pressure_analytic",
                "density_tait_analytic",
            ];
            w.write_record(header).map_err(|e| Error::csv(&path, e))?;
            for b in 0..bins {
                let y = (b as f64 + 0.5) * self.dp;
                let pa = self.analytic_pressure(y);
                let k = count[b].max(1) as f64;
                let row = [
                    format!("{y}"),
                    count[b].to_string(),
                    format!("{}", rho_sum[b] / k),
                    format!("{}", p_sum[b] / k),
                    format!("{pa}"),
                    format!("{}", self.tait.density_of(pa)),
                ];
                w.write_record(&row).map_err(|e| Error::csv(&path, e))?;
            }
            w.flush().map_err(|e| Error::io(&path, e))?;
        }
        Ok(())
    }
}
