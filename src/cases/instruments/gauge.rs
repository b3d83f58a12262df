//! Wave gauges (columns `height_<name>` and `wetted_<name>`, m): on the vertical line through
//! each of `case.gauges`, the depth to the highest wet point and the wetted length
//! (docs/spheric2.md, "The instruments").

use super::{middle_across, Instrument};
use crate::config::{Config, DambreakCase};
use crate::sph::{Particles, Simulation, WendlandC2};

/// The case's gauges on their lines.
pub struct Gauges<const D: usize> {
    names: Vec<String>,
    /// A point of each line, at height 0.
    lines: Vec<[f64; D]>,
    kernel: WendlandC2<D>,
    dp: f64,
    /// Scratch: the fluid near a line.
    near: Vec<(usize, f64)>,
}

impl<const D: usize> Gauges<D> {
    pub fn of(config: &Config, case: &DambreakCase) -> Self {
        let middle = middle_across(config, case);
        let lines = case
            .gauges
            .iter()
            .map(|gauge| {
                let mut r = [0.0; D];
                r[0] = gauge.x;
                if D == 3 {
                    r[1] = gauge.across.unwrap_or(middle);
                }
                r
            })
            .collect();
        Self {
            names: case.gauges.iter().map(|g| g.name.clone()).collect(),
            lines,
            kernel: WendlandC2::<D>::in_dimensions(config.h()),
            dp: case.dp,
            near: Vec::new(),
        }
    }
}

impl<const D: usize> Instrument<D> for Gauges<D> {
    /// Every gauge's height, then every gauge's wetted length.
    fn columns(&self) -> Vec<String> {
        let heights = self.names.iter().map(|name| format!("height_{name}"));
        let wetted = self.names.iter().map(|name| format!("wetted_{name}"));
        heights.chain(wetted).collect()
    }

    fn sample(&mut self, sim: &Simulation<D>, row: &mut Vec<f64>) {
        let (p, mass) = (sim.particles(), sim.params.mass);
        let readings: Vec<GaugeReading> = self
            .lines
            .iter()
            .map(|&at| gauge_reading(p, mass, &self.kernel, at, self.dp, &mut self.near))
            .collect();
        row.extend(readings.iter().map(|r| r.top));
        row.extend(readings.iter().map(|r| r.wetted));
    }
}

/// What a gauge reads on the vertical line through its point, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GaugeReading {
    /// The highest point of the line where the fluid's kernel sum is at least 1/2: the depth
    /// of the water, a splash sheet over the line counted with the air below it.
    pub top: f64,
    /// The wetted length: `top` less the dry stretches of the line below it (where the kernel
    /// sum is under 1/2 between wet ones), so a sheet in the air adds its own thickness, not the
    /// gap under it; the line's lowest `h` counts as wet under water (the walls hold the fluid
    /// about 1.5 dp off the floor), a higher dry stretch at the floor is dry.
    pub wetted: f64,
}

/// The gauge's readings over the vertical line through `at` (its vertical component ignored):
/// the fluid's kernel sum `sum_j V_j W(|r - r_j|)` (a point on a flat free surface has half its
/// support filled) sampled every quarter of `dp` from above the highest fluid particle near the
/// line down to the floor, crossings of 1/2 interpolated linearly between samples; 0 where the
/// line holds no such point. `top` is DualSPHysics' MeasureTool `-height` (its kclimit 0.5);
/// `wetted` is what a wire gauge of the experiment reads, the length of it under water
/// (docs/spheric2.md, "The instruments").
pub fn gauge_reading<const D: usize>(
    p: &Particles<D>,
    mass: f64,
    kernel: &WendlandC2<D>,
    at: [f64; D],
    dp: f64,
    near: &mut Vec<(usize, f64)>,
) -> GaugeReading {
    let up = D - 1;
    let support = kernel.support();
    let dry = GaugeReading {
        top: 0.0,
        wetted: 0.0,
    };
    // The fluid within the support of the line, and its horizontal distances squared.
    near.clear();
    near.extend((0..p.len()).filter(|&i| p.fluid[i]).filter_map(|i| {
        let across_sq: f64 = (0..up).map(|d| (p.pos[d][i] - at[d]).powi(2)).sum();
        (across_sq < support * support).then_some((i, across_sq))
    }));
    let Some(highest) = near.iter().map(|&(i, _)| p.pos[up][i]).reduce(f64::max) else {
        return dry;
    };
    let completeness = |z: f64| -> f64 {
        near.iter()
            .map(|&(i, across_sq)| {
                let r2 = across_sq + (p.pos[up][i] - z).powi(2);
                if r2 < support * support {
                    mass / p.rho[i] * kernel.value(r2.sqrt())
                } else {
                    0.0
                }
            })
            .sum()
    };
    // Where the sum crosses 1/2 between the samples at `z` (sum `above`) and `below_z`, one
    // of them at least 1/2 and the other under it (so they differ).
    let crossing = |z: f64, above: f64, below_z: f64, below: f64| {
        below_z + (z - below_z) * (below - 0.5) / (below - above)
    };
    // From above the highest particle down to the floor: the first wet sample sets the top;
    // each dry stretch below it, once wet again under it, is taken off.
    let step = 0.25 * dp;
    let mut z = highest + support;
    let mut above = completeness(z);
    let mut reading: Option<GaugeReading> = None;
    let mut dry_from: Option<f64> = None;
    while z > 0.0 {
        let below_z = (z - step).max(0.0);
        let below = completeness(below_z);
        let wet = below >= 0.5;
        match (&mut reading, wet, above >= 0.5) {
            (None, true, _) => {
                let top = crossing(z, above, below_z, below);
                reading = Some(GaugeReading { top, wetted: top });
            }
            (Some(_), false, true) => dry_from = Some(crossing(z, above, below_z, below)),
            (Some(r), true, false) => {
                let wet_from = crossing(z, above, below_z, below);
                r.wetted -= dry_from.take().unwrap_or(wet_from) - wet_from;
            }
            _ => {}
        }
        (z, above) = (below_z, below);
    }
    match (reading, dry_from) {
        (None, _) => dry,
        // A dry stretch reaching the floor: water held off it, or a sheet with air under it.
        (Some(r), Some(from)) if from > kernel.h => GaugeReading {
            wetted: r.wetted - from,
            ..r
        },
        (Some(r), _) => r,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A wire gauge reads the length of it under water: over a resting 2D column both readings
    /// are its depth; a sheet of four layers flying over it with air between adds its top to
    /// `top` and only its thickness to `wetted`; the sheet alone is wet over its thickness. The
    /// references are the lattices' own extents (within a spacing).
    #[test]
    fn a_gauge_reads_the_wetted_length_not_the_air_under_a_sheet() {
        let (dp, rho0) = (0.01, 1000.0);
        let kernel = WendlandC2::<2>::in_dimensions(1.2 * 2f64.sqrt() * dp);
        let layers = |p: &mut Particles<2>, from: f64, count: usize| {
            for j in 0..count {
                for i in 0..100 {
                    let x = (i as f64 + 0.5) * dp;
                    p.push([x, from + (j as f64 + 0.5) * dp], rho0, true);
                }
            }
        };
        let read = |p: &Particles<2>| {
            gauge_reading(p, rho0 * dp * dp, &kernel, [0.5, 0.0], dp, &mut Vec::new())
        };
        let mut column = Particles::<2>::default();
        layers(&mut column, 0.0, 30);
        let rest = read(&column);
        assert!((rest.top - 0.3).abs() < 0.5 * dp, "{rest:?}");
        assert_eq!(rest.wetted, rest.top);
        let mut sheet_over = column.clone();
        layers(&mut sheet_over, 0.5, 4);
        let r = read(&sheet_over);
        assert!((r.top - 0.54).abs() < 0.5 * dp, "{r:?}");
        assert!((r.wetted - 0.34).abs() < dp, "{r:?}");
        let mut sheet = Particles::<2>::default();
        layers(&mut sheet, 0.5, 4);
        let alone = read(&sheet);
        assert!((alone.top - 0.54).abs() < 0.5 * dp, "{alone:?}");
        assert!((alone.wetted - 0.04).abs() < dp, "{alone:?}");
        assert_eq!(read(&Particles::<2>::default()).wetted, 0.0);
    }
}
