//! 2D dam break (paper section 4.2, Fig. 4-8), the DualSPHysics `CaseDambreakVal2D` geometry:
//! a water column of width a and height H against the left wall of an open tank, at rest in
//! hydrostatic equilibrium (Tait density of `rho0 g (H - y)`), released at t = 0.
//!
//! Measurements: the surge front along the bottom (`front_x`), kernel-interpolated pressure
//! probes (`probe_<name>`), particle fields at `case.field_times`, and `front_error` against
//! the experiments of Koshizuka & Oka (1996) and Martin & Moyce (1952) (`front_error_mm`), both
//! Froude-scaled to the column, for columns of aspect ratio H/a = 2.

use std::path::Path;

use super::instruments::{self, Instrument};
use super::lobovsky::Lobovsky;
use super::measured::{koshizuka_oka_front, martin_moyce_front};
use super::setup::{
    case_axis, push_with_state, run_params, simulation, CaseObserver, Domain, Setup,
};
use super::spheric2;
#[cfg(test)]
use crate::config::CaseConfig;
use crate::config::{Config, DambreakCase, Obstacle, WallsName};
use crate::error::Result;
use crate::output::fields::{field_path, write_fields};
use crate::scores::series::front_error;
use crate::scores::Scores;
use crate::sph::lattice;
use crate::sph::{Bounds, Particles, Periodicity, Simulation};

/// The tank's inner length as built (m): `case.tank_length` to the nearest particle spacing.
pub fn inner_length(case: &DambreakCase) -> f64 {
    (case.tank_length / case.dp).round() * case.dp
}

/// Builds the tank (inner region `[0, L] x [0, tank_height]`, in 3D `[0, L] x [0, W] x
/// [0, tank_height]`, walls of `wall_layers` layers outside it, corners filled) and the column
/// (lattice at dp/2 from the walls; in 3D spanning the tank's width), the boxes, the run's
/// parameters and the case's observer. The vertical axis is the last: y in 2D, z in 3D.
pub fn build<const D: usize>(config: &Config, case: &DambreakCase) -> Result<Setup<D>> {
    let particles = tank_particles::<D>(config, case);
    let params = run_params(config, case.dp, domain::<D>(config, case));
    let (c, h) = (config.case.sound_speed(), config.h());
    Ok(Setup {
        sim: simulation(config, params, particles, c, h),
        observer: Box::new(observer::<D>(config, case)),
    })
}

/// The column's cells along x, across (3D) and up (`across` the tank's cells across).
fn column_cells<const D: usize>(case: &DambreakCase, across: usize) -> [usize; D] {
    let cells = |length: f64| (length / case.dp).round().max(1.0) as usize;
    std::array::from_fn(|d| match d {
        0 => cells(case.column_width),
        _ if d == D - 1 => cells(case.column_height),
        _ => across,
    })
}

/// The tank's cells across (3D; 1 in 2D, where nothing is across).
fn across_cells(config: &Config, case: &DambreakCase) -> usize {
    (config.case.across() / case.dp).round().max(1.0) as usize
}

/// The column's fluid, the walls' layers and the boxes, each particle in the state
/// `eos.start` gives its hydrostatic pressure (walls next to the column start in equilibrium
/// with it; the rest of the walls at rho0).
fn tank_particles<const D: usize>(config: &Config, case: &DambreakCase) -> Particles<D> {
    let dp = case.dp;
    let rho0 = config.eos.rho0;
    let up = D - 1;
    let (g, column_h) = (case.gravity, case.column_height);
    // Hydrostatic pressure, zero above the column; the state holding it as `eos.start` says.
    let pressure_at = |z: f64| rho0 * g * (column_h - z).max(0.0);
    let walls_tait = config.eos.walls == WallsName::Tait;
    let fluid_state = |z: f64| config.initial_state(pressure_at(z), false);
    let wall_state = |z: f64| config.initial_state(pressure_at(z), walls_tait);
    let across = across_cells(config, case);
    let column = column_cells::<D>(case, across);
    let n_len = (case.tank_length / dp).round() as usize;
    let n_height = (case.tank_height / dp).round() as usize;
    let at = |cell: [usize; D]| cell.map(|i| (i as f64 + 0.5) * dp);
    let mut particles = Particles::<D>::default();
    for cell in lattice::block(column) {
        let r = at(cell);
        push_with_state(&mut particles, r, fluid_state(r[up]), true);
    }
    let layers = case.wall_layers as usize;
    let column_edge = column[0] as f64 * dp;
    let wall = |r: [f64; D]| {
        if r[0] <= column_edge {
            wall_state(r[up])
        } else {
            (rho0, 0.0)
        }
    };
    // Layer `k` outside the inner region, below 0 or past `inner` cells (m).
    let outside = |k: usize, below: bool, inner: usize| {
        let offset = (k as f64 + 0.5) * dp;
        if below {
            -offset
        } else {
            inner as f64 * dp + offset
        }
    };
    let widen = |count: usize| count + 2 * layers;
    let shifted = |i: usize| (i as f64 - layers as f64 + 0.5) * dp;
    for k in 0..layers {
        // The floor, under the walls too.
        let mut floor: [usize; D] = std::array::from_fn(|d| match d {
            0 => widen(n_len),
            _ => widen(across),
        });
        floor[up] = 1;
        for cell in lattice::block(floor) {
            let mut r = cell.map(shifted);
            r[up] = outside(k, true, 0);
            push_with_state(&mut particles, r, wall(r), false);
        }
        // The upstream and downstream walls, across the width and the side walls' corners.
        let mut end: [usize; D] = std::array::from_fn(|_| widen(across));
        (end[0], end[up]) = (1, n_height);
        for cell in lattice::block(end) {
            for downstream in [false, true] {
                let r: [f64; D] = std::array::from_fn(|d| match d {
                    0 => outside(k, !downstream, n_len),
                    _ if d == up => (cell[d] as f64 + 0.5) * dp,
                    _ => shifted(cell[d]),
                });
                if downstream {
                    particles.push(r, rho0, false);
                } else {
                    push_with_state(&mut particles, r, wall(r), false);
                }
            }
        }
        // In 3D the side walls along the tank, between the end walls.
        if D == 3 {
            for cell in lattice::block([n_len, 1, n_height]) {
                for far in [false, true] {
                    let r: [f64; D] = std::array::from_fn(|d| match d {
                        0 => (cell[0] as f64 + 0.5) * dp,
                        1 => outside(k, !far, across),
                        _ => (cell[2] as f64 + 0.5) * dp,
                    });
                    push_with_state(&mut particles, r, wall(r), false);
                }
            }
        }
    }
    for obstacle in &case.boxes {
        push_box(&mut particles, obstacle, dp, rho0);
    }
    particles
}

/// The tank's domain: gravity at once, closed axes, and the bounds the fluid must not leave
/// but over the walls' top (a splash, removed from the run).
fn domain<const D: usize>(config: &Config, case: &DambreakCase) -> Domain<D> {
    let dp = case.dp;
    let up = D - 1;
    let reach = case.wall_layers as f64 * dp;
    let n_height = (case.tank_height / dp).round() as usize;
    let (min, mut max) = ([-reach; D], [0.0; D]);
    max[0] = inner_length(case) + reach;
    if D == 3 {
        max[1] = across_cells(config, case) as f64 * dp + reach;
    }
    max[up] = 10.0 * case.tank_height.max(case.column_height);
    Domain {
        gravity: case.gravity,
        gravity_ramp: 0.0,
        mirror_floor: None,
        periodicity: Periodicity::default(),
        bounds: Bounds {
            min,
            max,
            wall_top: n_height as f64 * dp,
        },
    }
}

/// The case's observer: its instruments ([`instruments::of_dambreak`]), the field
/// snapshots' times, and the experiment the tank is, if any (SPHERIC test 2's P1 and H2,
/// Lobovsky's sensor 1), which reads its instruments' columns.
fn observer<const D: usize>(config: &Config, case: &DambreakCase) -> DambreakObserver<D> {
    let mut field_times = case.field_times.clone();
    field_times.sort_by(f64::total_cmp);
    let instruments = instruments::of_dambreak::<D>(config, case);
    let columns: Vec<String> = instruments.iter().flat_map(|i| i.columns()).collect();
    let column = |name: &str| columns.iter().position(|c| c == name);
    DambreakObserver {
        case: case.clone(),
        tank_length: inner_length(case),
        front_column: column("front_x").expect("a dam break's instruments read its front"),
        spheric2: spheric2::Record::of(case, &columns),
        pressure_scale: config.pressure_scale(),
        experiment: Lobovsky::sensor1_probe(case).and_then(|probe| {
            Some(SensorRecord {
                lobovsky: Lobovsky::load(),
                column: column(&format!("probe_{}", case.probes[probe].name))?,
                history: Vec::new(),
            })
        }),
        instruments,
        columns,
        front: Vec::new(),
        field_times,
        next_field: 0,
    }
}

/// Fills a box with wall particles at rest on a lattice of spacing `dp` from its lower corner
/// (its extents rounded to whole spacings, at least one), so that its faces lie where the
/// configuration puts them, half a spacing outside the outer particles, as the tank's walls'.
fn push_box<const D: usize>(particles: &mut Particles<D>, b: &Obstacle, dp: f64, rho0: f64) {
    let cells = b.cells(dp, D == 3);
    let counts: [usize; D] = std::array::from_fn(|d| cells[case_axis::<D>(d)] as usize);
    for cell in lattice::block(counts) {
        let r =
            std::array::from_fn(|d| b.extent(case_axis::<D>(d))[0] + (cell[d] as f64 + 0.5) * dp);
        particles.push(r, rho0, false);
    }
}

/// The experiment a probe is compared with, the probe's column and its history (t, p).
struct SensorRecord {
    lobovsky: Lobovsky,
    column: usize,
    history: Vec<(f64, f64)>,
}

struct DambreakObserver<const D: usize> {
    case: DambreakCase,
    tank_length: f64,
    instruments: Vec<Box<dyn Instrument<D>>>,
    /// The instruments' columns, in order.
    columns: Vec<String>,
    /// The column of the surge front, whose history the front's scores read.
    front_column: usize,
    /// SPHERIC test 2's measurement and the histories of its probe and gauge, when the case is
    /// its tank.
    spheric2: Option<spheric2::Record>,
    /// `rho0 g H` (Pa).
    pressure_scale: f64,
    /// The Lobovsky experiment and its sensor 1's probe, when the case is its tank.
    experiment: Option<SensorRecord>,
    /// Sampled front history (t, x).
    front: Vec<(f64, f64)>,
    field_times: Vec<f64>,
    next_field: usize,
}

impl<const D: usize> CaseObserver<D> for DambreakObserver<D> {
    fn columns(&self) -> Vec<String> {
        self.columns.clone()
    }

    fn sample(&mut self, sim: &Simulation<D>, row: &mut Vec<f64>) {
        let first = row.len();
        for instrument in &mut self.instruments {
            instrument.sample(sim, row);
        }
        let readings = &row[first..];
        self.front.push((sim.time, readings[self.front_column]));
        if let Some(sensor) = &mut self.experiment {
            sensor.history.push((sim.time, readings[sensor.column]));
        }
        if let Some(record) = &mut self.spheric2 {
            record.sample(sim.time, readings);
        }
    }

    fn after_step(&mut self, sim: &Simulation<D>, out: Option<&Path>) -> Result<()> {
        while self.next_field < self.field_times.len()
            && sim.time >= self.field_times[self.next_field]
        {
            if let Some(dir) = out {
                write_fields(&field_path(dir, self.field_times[self.next_field]), sim)?;
            }
            self.next_field += 1;
        }
        Ok(())
    }

    fn finish(
        &mut self,
        _: &mut Simulation<D>,
        scores: &mut Scores,
        _: Option<&Path>,
    ) -> Result<()> {
        let a = self.case.column_width;
        let aspect = self.case.column_height / a;
        if (aspect - 2.0).abs() < 1e-6 {
            let ko = koshizuka_oka_front(a);
            let mm = martin_moyce_front(a, self.case.gravity);
            scores.front_error = front_error(&self.front, &ko, a, self.tank_length);
            scores.front_error_mm = front_error(&self.front, &mm, a, self.tank_length);
        }
        if let Some(sensor) = &self.experiment {
            sensor.lobovsky.score(
                &self.case,
                self.pressure_scale,
                self.tank_length,
                &sensor.history,
                &self.front,
                scores,
            );
        }
        if let Some(record) = &self.spheric2 {
            record.score(self.pressure_scale, self.case.column_height, scores);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Inward;
    use crate::config::Setting;

    /// The shipped SPHERIC test 2 configuration builds the experiment's tank (mirrored: the
    /// column against x = 0): a column of 31 x 25 x 14 fluid particles at dp = 0.04 m, the box
    /// of 4 x 10 x 4 wall particles whose faces lie where the configuration puts them (half a
    /// spacing outside its outer particles); a step after the release, the gauge over the
    /// column reads its height and H2 reads nothing, the probe on the upstream wall reads the
    /// hydrostatic pressure there and P1 nothing.
    #[test]
    fn spheric2_builds_the_tank_its_box_and_its_instruments() {
        let mut config =
            Config::resolve("spheric2", &[Setting::new("case.dp", 0.04)]).expect("valid");
        let CaseConfig::Dambreak(case) = &mut config.case else {
            panic!("a dam break");
        };
        case.gauges.push(crate::config::Gauge {
            name: "column".into(),
            x: 0.6,
            across: Some(0.31),
        });
        case.probes.push(crate::config::Probe {
            name: "wall".into(),
            x: 0.0,
            y: 0.1,
            across: None,
            face: Some(Inward::PlusX),
        });
        let case = case.clone();
        let mut setup = build::<3>(&config, &case).expect("builds");
        let dp = case.dp;
        let p = setup.sim.particles();
        let fluid = (0..p.len()).filter(|&i| p.fluid[i]).count();
        assert_eq!(fluid, 31 * 25 * 14);
        let b = &case.boxes[0];
        let inside = |i: usize| {
            let r = [p.pos[0][i], p.pos[2][i], p.pos[1][i]];
            (0..3).all(|a| r[a] > b.extent(a)[0] && r[a] < b.extent(a)[1])
        };
        let in_box: Vec<usize> = (0..p.len()).filter(|&i| inside(i)).collect();
        assert_eq!(in_box.len(), 4 * 10 * 4);
        assert!(in_box.iter().all(|&i| !p.fluid[i]));
        for (axis, d) in [(0, 0), (1, 2), (2, 1)] {
            let lowest = in_box.iter().map(|&i| p.pos[d][i]).fold(f64::MAX, f64::min);
            assert!(
                (lowest - 0.5 * dp - b.extent(axis)[0]).abs() < 1e-12,
                "axis {axis}"
            );
        }
        // One step sets the pressures (the first evaluation's); the fluid has hardly moved.
        setup.sim.step();
        let mut row = Vec::new();
        setup.observer.sample(&setup.sim, &mut row);
        let columns = setup.observer.columns();
        let value = |name: &str| row[columns.iter().position(|c| c == name).expect(name)];
        let height = 14.0 * dp;
        let column = value("height_column");
        assert!(
            (column - height).abs() < 0.25 * dp,
            "{column} against {height}"
        );
        assert_eq!(value("wetted_column"), column);
        assert_eq!(value("height_h2"), 0.0);
        assert_eq!(value("wetted_h2"), 0.0);
        assert_eq!(value("probe_p1"), 0.0);
        let hydrostatic = 1000.0 * 9.81 * (height - 0.1);
        let wall = value("probe_wall");
        assert!(
            (wall / hydrostatic - 1.0).abs() < 0.1,
            "{wall} against {hydrostatic}"
        );
    }

    /// The shipped Lobovsky et al. (2014) configuration builds the experiment's 2D tank: a
    /// 0.6 x 0.3 m column of 20,000 fluid particles in a tank 1.61 m long (to the nearest dp),
    /// c = 25 m/s, and the four sensor probes on the downstream wall's inner face, inside the
    /// fluid's kernel reach; the aspect ratio H/a = 1/2 has no Koshizuka & Oka front.
    #[test]
    fn lobovsky_configuration_builds_the_experiments_tank() {
        let config = Config::resolve("lobovsky", &[]).expect("the shipped configuration is valid");
        let CaseConfig::Dambreak(case) = &config.case else {
            panic!("the Lobovsky configuration is a dam break");
        };
        let setup = build::<2>(&config, case).expect("builds");
        let p = setup.sim.particles();
        let fluid: Vec<usize> = (0..p.len()).filter(|&i| p.fluid[i]).collect();
        assert_eq!(fluid.len(), 20_000);
        let extent = |v: &[f64]| {
            fluid
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &i| {
                    (lo.min(v[i]), hi.max(v[i]))
                })
        };
        let (x, y) = (extent(&p.pos[0]), extent(&p.pos[1]));
        let dp = case.dp;
        assert!((x.1 + 0.5 * dp - 0.6).abs() < 1e-9 && (y.1 + 0.5 * dp - 0.3).abs() < 1e-9);
        assert!(
            (config.case.sound_speed() - 25.0).abs() < 0.01,
            "c = {}",
            config.case.sound_speed()
        );
        // The downstream wall's inner face: the side walls' lowest x beyond the column.
        let face = (0..p.len())
            .filter(|&i| !p.fluid[i] && p.pos[0][i] > 1.0 && p.pos[1][i] > 0.0)
            .map(|i| p.pos[0][i] - 0.5 * dp)
            .fold(f64::INFINITY, f64::min);
        assert!((face - 1.61).abs() <= 0.5 * dp, "wall face at {face} m");
        let heights: Vec<f64> = case.probes.iter().map(|q| q.y).collect();
        assert_eq!(heights, [0.003, 0.015, 0.03, 0.08]);
        for probe in &case.probes {
            assert!(probe.x <= face && face - probe.x < config.h(), "{probe:?}");
        }
        assert!((case.column_height / case.column_width - 2.0).abs() > 0.1);
    }
}
