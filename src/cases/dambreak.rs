//! 2D dam break (paper section 4.2, Fig. 4-8), the DualSPHysics `CaseDambreakVal2D` geometry:
//! a water column of width a and height H against the left wall of an open tank, at rest in
//! hydrostatic equilibrium (Tait density of `rho0 g (H - y)`), released at t = 0.
//!
//! Measurements: the surge front along the bottom (`front_x`), kernel-interpolated pressure
//! probes (`probe_<name>`), particle fields at `case.field_times`, and `front_error` against
//! the experiments of Koshizuka & Oka (1996) and Martin & Moyce (1952) (`front_error_mm`), both
//! Froude-scaled to the column, for columns of aspect ratio H/a = 2.

use std::path::Path;

use super::{simulation, CaseObserver, Setup};
#[cfg(test)]
use crate::config::CaseConfig;
use crate::config::{Config, DambreakCase, DensityRateName, Probe};
use crate::error::Result;
use crate::output::fields::{field_path, write_fields};
use crate::scores::Scores;
use crate::sph::eos::Tait;
use crate::sph::{Bounds, Particles, Periodicity, SimParams, Simulation, WendlandC2};

/// Koshizuka & Oka (1996) surge front, Froude-scaled to a 1 m column: (t in s, x in m).
const KOSHIZUKA_OKA: &str = include_str!("../../data/reference/koshizuka_oka_1996_front.csv");
/// Martin & Moyce (1952) surge front, dimensionless: (a in inches, T = t sqrt(2g/a), Z = x/a).
const MARTIN_MOYCE: &str = include_str!("../../data/reference/martin_moyce_1952_front.csv");

/// Numeric rows of an embedded reference table (comment lines start with `#`, one header).
fn reference_rows(text: &str) -> Vec<Vec<f64>> {
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .skip(1)
        .map(|l| l.split(',').filter_map(|v| v.trim().parse().ok()).collect())
        .collect()
}

/// The Koshizuka & Oka front for a column of width `a` (m): (t in s, x in m).
pub fn koshizuka_oka_front(a: f64) -> Vec<(f64, f64)> {
    reference_rows(KOSHIZUKA_OKA)
        .into_iter()
        .map(|r| (r[0] * a.sqrt(), r[1] * a))
        .collect()
}

/// The Martin & Moyce front for a column of width `a` (m) under gravity `g`: (t in s, x in m).
pub fn martin_moyce_front(a: f64, g: f64) -> Vec<(f64, f64)> {
    let time_scale = (2.0 * g / a).sqrt();
    reference_rows(MARTIN_MOYCE)
        .into_iter()
        .map(|r| (r[1] / time_scale, r[2] * a))
        .collect()
}

/// The tank's inner length as built (m): `case.tank_length` to the nearest particle spacing.
pub fn inner_length(case: &DambreakCase) -> f64 {
    (case.tank_length / case.dp).round() * case.dp
}

/// Builds the tank (inner region `[0, L] x [0, tank_height]`, walls of `wall_layers` rows
/// outside it, corners filled) and the column (lattice at dp/2 from the walls).
pub fn build(config: &Config, case: &DambreakCase) -> Result<Setup> {
    let dp = case.dp;
    let h = config.h();
    let c = config.case.sound_speed();
    let rho0 = config.eos.rho0;
    let tait = Tait::new(rho0, c, config.eos.gamma);
    let (g, column_h) = (case.gravity, case.column_height);
    // Hydrostatic density, zero pressure above the column.
    let density_at = |y: f64| tait.density_of(rho0 * g * (column_h - y).max(0.0));

    let mut particles = Particles::default();
    let nx = (case.column_width / dp).round().max(1.0) as usize;
    let ny = (case.column_height / dp).round().max(1.0) as usize;
    for j in 0..ny {
        for i in 0..nx {
            let y = (j as f64 + 0.5) * dp;
            particles.push((i as f64 + 0.5) * dp, y, density_at(y), true);
        }
    }
    let layers = case.wall_layers as usize;
    let n_len = (case.tank_length / dp).round() as usize;
    let n_height = (case.tank_height / dp).round() as usize;
    let tank_length = inner_length(case);
    let column_edge = nx as f64 * dp;
    // Walls next to the column start in equilibrium with it; the rest at rho0.
    let wall_density = |x: f64, y: f64| {
        if x <= column_edge {
            density_at(y)
        } else {
            rho0
        }
    };
    for k in 0..layers {
        let offset = (k as f64 + 0.5) * dp;
        for i in 0..n_len + 2 * layers {
            let x = (i as f64 - layers as f64 + 0.5) * dp;
            particles.push(x, -offset, wall_density(x, -offset), false);
        }
        for j in 0..n_height {
            let y = (j as f64 + 0.5) * dp;
            particles.push(-offset, y, wall_density(-offset, y), false);
            particles.push(tank_length + offset, y, rho0, false);
        }
    }
    let reach = layers as f64 * dp;
    let params = SimParams {
        h,
        mass: rho0 * dp * dp,
        rho0,
        sound_speed: c,
        gravity: [0.0, -g],
        gravity_ramp: 0.0,
        cfl: config.numerics.cfl,
        diffusive_cfl: config.numerics.diffusive_cfl,
        skin: config.numerics.neighbour_skin * h,
        max_skin: config.numerics.max_neighbour_skin * h,
        integrator: config.integrator(),
        walls: config.eos.walls.model(),
        diffusion: config.density_diffusion(c, h),
        lagged_density_rate: config.numerics.density_rate == DensityRateName::Previous,
        mirror_floor: None,
        periodicity: Periodicity::default(),
        bounds: Bounds {
            xmin: -reach,
            xmax: tank_length + reach,
            ymin: -reach,
            ymax: 10.0 * case.tank_height.max(column_h),
            wall_top: n_height as f64 * dp,
        },
    };
    let sim = simulation(config, params, particles, c, h);
    let mut field_times = case.field_times.clone();
    field_times.sort_by(f64::total_cmp);
    Ok(Setup {
        sim,
        observer: Box::new(DambreakObserver {
            case: case.clone(),
            tank_length,
            kernel: WendlandC2::new(h),
            front: Vec::new(),
            field_times,
            next_field: 0,
            band: Vec::new(),
        }),
    })
}

/// The surge front (m from the upstream wall): the right edge of the fluid body along the
/// bottom. Fluid particles below `3 dp` are taken in order of x; the front is the last one
/// before a gap wider than the kernel support `2h` (so isolated spray ahead of the body is
/// ignored), plus half a spacing.
pub fn surge_front(sim: &Simulation, dp: f64, band: &mut Vec<f64>) -> f64 {
    let p = &sim.particles();
    band.clear();
    band.extend(
        (0..p.len())
            .filter(|&i| p.fluid[i] && p.y[i] < 3.0 * dp)
            .map(|i| p.x[i]),
    );
    band.sort_by(f64::total_cmp);
    let gap = sim.kernel.support();
    let Some(&first) = band.first() else {
        return 0.0;
    };
    let mut front = first;
    for &x in &band[1..] {
        if x - front > gap {
            break;
        }
        front = x;
    }
    front + 0.5 * dp
}

/// Pressure at a point (Pa): the Shepard-normalised kernel interpolation of fluid pressure,
/// `sum_j V_j p_j W_j / sum_j V_j W_j`, as DualSPHysics' MeasureTool; zero where the kernel sum
/// is below 0.1 (no fluid near).
pub fn probe_pressure(sim: &Simulation, kernel: &WendlandC2, x: f64, y: f64) -> f64 {
    let p = &sim.particles();
    let support_sq = kernel.support_sq();
    let (mut sum_w, mut sum_pw) = (0.0, 0.0);
    for i in 0..p.len() {
        if !p.fluid[i] {
            continue;
        }
        let (dx, dy) = (p.x[i] - x, p.y[i] - y);
        let r2 = dx * dx + dy * dy;
        if r2 < support_sq {
            let vw = sim.params.mass / p.rho[i] * kernel.value(r2.sqrt());
            sum_w += vw;
            sum_pw += vw * p.p[i];
        }
    }
    if sum_w < 0.1 {
        0.0
    } else {
        sum_pw / sum_w
    }
}

/// RMS of `(x_sim - x_exp) / a` over experimental points `(t, x)` up to the time the front
/// reaches the far wall, with the simulated front interpolated linearly in time.
pub fn front_error(
    simulated: &[(f64, f64)],
    experiment: &[(f64, f64)],
    a: f64,
    tank_length: f64,
) -> Option<f64> {
    let end = simulated.last()?.0;
    let wall_time = simulated
        .iter()
        .find(|(_, x)| *x >= tank_length)
        .map_or(end, |(t, _)| *t);
    let (mut sum_sq, mut n) = (0.0, 0usize);
    for &(t, x_exp) in experiment {
        if t > wall_time || x_exp >= tank_length {
            continue;
        }
        let k = simulated.partition_point(|(ts, _)| *ts < t);
        let x_sim = match k {
            0 => simulated[0].1,
            k if k >= simulated.len() => simulated[simulated.len() - 1].1,
            k => {
                let (t0, x0) = simulated[k - 1];
                let (t1, x1) = simulated[k];
                x0 + (x1 - x0) * (t - t0) / (t1 - t0)
            }
        };
        sum_sq += ((x_sim - x_exp) / a).powi(2);
        n += 1;
    }
    (n > 0).then(|| (sum_sq / n as f64).sqrt())
}

/// The mean of the samples `(t, v)` (sorted by time) with `|t - at| <= half`, `None` when
/// there are none.
fn window_mean(series: &[(f64, f64)], at: f64, half: f64) -> Option<f64> {
    let lo = series.partition_point(|(t, _)| *t < at - half);
    let hi = series.partition_point(|(t, _)| *t <= at + half);
    (hi > lo).then(|| series[lo..hi].iter().map(|(_, v)| v).sum::<f64>() / (hi - lo) as f64)
}

/// The moving mean of a history over `window` (s), at each of its samples.
pub fn moving_mean(series: &[(f64, f64)], window: f64) -> Vec<(f64, f64)> {
    series
        .iter()
        .filter_map(|&(t, _)| Some((t, window_mean(series, t, 0.5 * window)?)))
        .collect()
}

/// How far a pressure history departs from a reference one: the RMS, over the reference's
/// samples from its first non-zero pressure (the flow's arrival at the probe) to the end of the
/// shorter history, of the difference of the two histories' moving means over `window` (s),
/// divided by `scale` (Pa). The moving mean is what makes two impact histories comparable: a
/// weakly compressible fluid's wall pressure rings at the acoustic period, so single samples
/// of two good runs differ by their peak height (measured in results/README.md). `None` when
/// the reference never sees the flow or the run ends before it arrives.
pub fn probe_deviation(
    run: &[(f64, f64)],
    reference: &[(f64, f64)],
    window: f64,
    scale: f64,
) -> Option<f64> {
    let arrival = reference.iter().find(|(_, p)| *p != 0.0)?.0;
    let end = run.last()?.0.min(reference.last()?.0);
    let half = 0.5 * window;
    let (mut sum_sq, mut n) = (0.0, 0usize);
    for &(t, _) in reference.iter().filter(|(t, _)| *t >= arrival && *t <= end) {
        let (Some(a), Some(b)) = (window_mean(run, t, half), window_mean(reference, t, half))
        else {
            continue;
        };
        sum_sq += ((a - b) / scale).powi(2);
        n += 1;
    }
    (n > 0).then(|| (sum_sq / n as f64).sqrt())
}

struct DambreakObserver {
    case: DambreakCase,
    tank_length: f64,
    kernel: WendlandC2,
    /// Sampled front history (t, x).
    front: Vec<(f64, f64)>,
    field_times: Vec<f64>,
    next_field: usize,
    band: Vec<f64>,
}

impl CaseObserver for DambreakObserver {
    fn columns(&self) -> Vec<String> {
        std::iter::once("front_x".to_string())
            .chain(self.case.probes.iter().map(|p| format!("probe_{}", p.name)))
            .collect()
    }

    fn sample(&mut self, sim: &Simulation, row: &mut Vec<f64>) {
        let front = surge_front(sim, self.case.dp, &mut self.band);
        self.front.push((sim.time, front));
        row.push(front);
        for Probe { x, y, .. } in &self.case.probes {
            row.push(probe_pressure(sim, &self.kernel, *x, *y));
        }
    }

    fn after_step(&mut self, sim: &Simulation, out: Option<&Path>) -> Result<()> {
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

    fn finish(&mut self, _: &mut Simulation, scores: &mut Scores, _: Option<&Path>) -> Result<()> {
        let a = self.case.column_width;
        let aspect = self.case.column_height / a;
        if (aspect - 2.0).abs() < 1e-6 {
            let ko = koshizuka_oka_front(a);
            let mm = martin_moyce_front(a, self.case.gravity);
            scores.front_error = front_error(&self.front, &ko, a, self.tank_length);
            scores.front_error_mm = front_error(&self.front, &mm, a, self.tank_length);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn references_load_and_scale() {
        let ko = koshizuka_oka_front(1.0);
        assert!(ko.len() >= 10);
        assert!((ko[0].0 - 0.092031603).abs() < 1e-12 && (ko[0].1 - 1.128).abs() < 1e-12);
        let mm = martin_moyce_front(1.0, 9.81);
        assert_eq!(mm.len(), 25);
        // T = t sqrt(2 g / a): the first point T = 0.849 is t = 0.1917 s for a = 1 m.
        assert!((mm[0].0 - 0.849 / (2.0f64 * 9.81).sqrt()).abs() < 1e-12);
        // Both experiments stay below Ritter's inviscid bound x <= a + 2 sqrt(g H) t.
        for (t, x) in ko.iter().chain(&mm) {
            assert!(*x <= 1.0 + 2.0 * (9.81f64 * 2.0).sqrt() * t, "({t}, {x})");
        }
    }

    #[test]
    fn front_error_of_the_experiment_itself_is_zero() {
        let ko = koshizuka_oka_front(1.0);
        assert_eq!(front_error(&ko, &ko, 1.0, 4.0), Some(0.0));
        // A front 0.1 a ahead everywhere scores 0.1.
        let ahead: Vec<_> = ko.iter().map(|(t, x)| (*t, x + 0.1)).collect();
        let e = front_error(&ahead, &ko, 1.0, 10.0).unwrap();
        assert!((e - 0.1).abs() < 1e-12);
    }

    /// A history against itself deviates by zero; against a copy shifted by a constant `d`
    /// by `d / scale`, whatever the window; a sine of period T averaged over whole periods
    /// vanishes, so a ringing on top of a shared mean is not counted, while with a window
    /// much shorter than T it is counted nearly in full (RMS of a sine: amplitude / sqrt 2).
    #[test]
    fn probe_deviation_compares_moving_means() {
        let dt = 1e-3;
        let base: Vec<(f64, f64)> = (0..600)
            .map(|k| {
                let t = k as f64 * dt;
                (t, if t < 0.2 { 0.0 } else { 3000.0 * (1.0 - t) })
            })
            .collect();
        assert_eq!(probe_deviation(&base, &base, 0.04, 1000.0), Some(0.0));
        let shifted: Vec<_> = base.iter().map(|(t, p)| (*t, p + 500.0)).collect();
        let d = probe_deviation(&shifted, &base, 0.04, 1000.0).unwrap();
        assert!((d - 0.5).abs() < 1e-12, "{d}");
        let period = 0.01;
        let ringing: Vec<_> = base
            .iter()
            .map(|(t, p)| {
                (
                    *t,
                    p + 800.0 * (2.0 * std::f64::consts::PI * t / period).sin(),
                )
            })
            .collect();
        let whole_periods = probe_deviation(&ringing, &base, 4.0 * period, 1000.0).unwrap();
        assert!(whole_periods < 0.03, "{whole_periods}");
        let short = probe_deviation(&ringing, &base, 0.0, 1000.0).unwrap();
        assert!((short - 0.8 / 2f64.sqrt()).abs() < 0.01, "{short}");
        // The comparison starts where the flow reaches the probe in the reference.
        let late: Vec<_> = base
            .iter()
            .map(|(t, p)| (*t, if *t < 0.3 { 0.0 } else { *p }))
            .collect();
        assert!(probe_deviation(&late, &base, 0.0, 1000.0).unwrap() > 0.5);
        assert_eq!(probe_deviation(&base, &[(0.0, 0.0); 3], 0.04, 1000.0), None);
    }

    /// The shipped copies of the reference data equal `shared/reference/` where it is present.
    #[test]
    fn embedded_references_equal_the_shared_ones() {
        let shared = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/reference");
        for (name, embedded) in [
            ("koshizuka_oka_1996_front.csv", KOSHIZUKA_OKA),
            ("martin_moyce_1952_front.csv", MARTIN_MOYCE),
        ] {
            if let Ok(text) = std::fs::read_to_string(shared.join(name)) {
                assert_eq!(text, embedded, "{name} differs from shared/reference");
            }
        }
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
        let setup = build(&config, case).expect("builds");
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
        let (x, y) = (extent(&p.x), extent(&p.y));
        let dp = case.dp;
        assert!((x.1 + 0.5 * dp - 0.6).abs() < 1e-9 && (y.1 + 0.5 * dp - 0.3).abs() < 1e-9);
        assert!(
            (config.case.sound_speed() - 25.0).abs() < 0.01,
            "c = {}",
            config.case.sound_speed()
        );
        // The downstream wall's inner face: the side walls' lowest x beyond the column.
        let face = (0..p.len())
            .filter(|&i| !p.fluid[i] && p.x[i] > 1.0 && p.y[i] > 0.0)
            .map(|i| p.x[i] - 0.5 * dp)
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
