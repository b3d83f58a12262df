//! `pidsph trace`: what the particles that pass a point carry over time, read from a run's VTK
//! snapshots (issue 44's anatomy of the integral). The particles traced are the fluid particles
//! within `radius` of the point in at least one snapshot of a time span; for each of them, at
//! every snapshot of the run, its position, density, pressure and PID integral `R_i` (eq. 20),
//! with the integral's share of the pressure `K_i R_i` (eq. 19) from the run's own gain.
//! Written as `trace-<name>.csv` (one row a particle and snapshot) and a figure of `K_i R_i`
//! against time, each particle a thin line and their mean a thick one.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::cases::instruments::probe::probe_points;
use crate::config::{CaseConfig, Config};
use crate::error::{Error, Result};
use crate::input_error;
use crate::output::vtk::read_vtu_arrays;
use crate::output::write_csv_atomic;
use crate::plot::{save, Figure, LineChart, Series};

/// Which particles to trace: those within `radius` (m) of `at` (the particles' axes, z up in
/// 3D) in some snapshot with `from <= t <= to`.
#[derive(Debug, Clone, PartialEq)]
pub struct Selection {
    pub at: Vec<f64>,
    pub radius: f64,
    pub from: f64,
    pub to: f64,
    /// Trace wall particles instead of fluid ones (what a wall under `eos.walls = eos`
    /// carries).
    pub walls: bool,
}

impl Selection {
    /// Whether a sample lies within the radius of the point.
    pub fn holds(&self, s: &Sample) -> bool {
        let d2: f64 = self
            .at
            .iter()
            .zip(s.position)
            .map(|(a, x)| (a - x).powi(2))
            .sum();
        d2 <= self.radius * self.radius
    }
}

/// One particle at one snapshot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub position: [f64; 3],
    pub density: f64,
    pub pressure: f64,
    pub integral: f64,
}

/// The traced particles' samples: `samples[id][k]` at `times[k]`, `None` where the particle is
/// not in that snapshot (it left the tank).
#[derive(Debug, Clone)]
pub struct Trace {
    pub times: Vec<f64>,
    pub samples: BTreeMap<u64, Vec<Option<Sample>>>,
    /// The run's integral gain K_i (m^2/s^3), 0 when the run's EOS has no integral.
    pub ki: f64,
    /// What picked the particles.
    pub selection: Selection,
    /// Whether each snapshot is in the selection's span (by its nominal time).
    pub in_span: Vec<bool>,
}

/// The particles at the point over the span: means over the snapshots in the span of the
/// particles then within the radius (Pa, Pa, -).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AtPoint {
    pub pressure: f64,
    pub integral_pressure: f64,
    pub density_error: f64,
    /// Particles within the radius, on average over the span's snapshots.
    pub particles: f64,
}

/// The snapshots a run folder's `particles.pvd` lists, `(time, file)` in time order.
pub fn snapshots(run: &Path) -> Result<Vec<(f64, PathBuf)>> {
    let pvd = run.join("particles.pvd");
    let text = std::fs::read_to_string(&pvd).map_err(|e| {
        input_error!(
            "{}: {e}: the run wrote no VTK snapshots (run it with --set output.vtk_interval=...)",
            pvd.display()
        )
    })?;
    let attribute = |line: &str, name: &str| -> Option<String> {
        Some(
            line.split(&format!("{name}=\""))
                .nth(1)?
                .split('"')
                .next()?
                .to_string(),
        )
    };
    let mut list = Vec::new();
    for (k, line) in text
        .lines()
        .enumerate()
        .filter(|(_, l)| l.contains("<DataSet"))
    {
        let (Some(t), Some(file)) = (attribute(line, "timestep"), attribute(line, "file")) else {
            return Err(input_error!(
                "{}:{}: a DataSet without timestep or file",
                pvd.display(),
                k + 1
            ));
        };
        let t: f64 = t.parse().map_err(|_| {
            input_error!(
                "{}:{}: timestep `{t}` is not a number",
                pvd.display(),
                k + 1
            )
        })?;
        let path = Path::new(&file);
        if path.is_absolute()
            || path
                .components()
                .any(|c| c == std::path::Component::ParentDir)
        {
            return Err(input_error!(
                "{}:{}: snapshot `{file}` lies outside the run folder",
                pvd.display(),
                k + 1
            ));
        }
        list.push((t, run.join(path)));
    }
    list.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(list)
}

/// The arrays of one snapshot by name.
fn read_snapshot(path: &Path) -> Result<BTreeMap<String, Vec<f64>>> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let arrays = read_vtu_arrays(&bytes).map_err(|e| input_error!("{}: {e}", path.display()))?;
    let map: BTreeMap<String, Vec<f64>> = arrays.into_iter().collect();
    for name in ["Points", "id", "fluid", "density", "pressure", "integral"] {
        if !map.contains_key(name) {
            return Err(input_error!("{}: no `{name}` array", path.display()));
        }
    }
    Ok(map)
}

/// The samples of one snapshot's fluid particles (or wall particles), by id.
fn samples_of(arrays: &BTreeMap<String, Vec<f64>>, walls: bool) -> BTreeMap<u64, Sample> {
    let (points, id, fluid) = (&arrays["Points"], &arrays["id"], &arrays["fluid"]);
    let (density, pressure, integral) =
        (&arrays["density"], &arrays["pressure"], &arrays["integral"]);
    (0..id.len())
        .filter(|&i| (fluid[i] != 0.0) != walls && 3 * i + 2 < points.len())
        .map(|i| {
            (
                id[i] as u64,
                Sample {
                    position: [points[3 * i], points[3 * i + 1], points[3 * i + 2]],
                    density: density[i],
                    pressure: pressure[i],
                    integral: integral[i],
                },
            )
        })
        .collect()
}

/// Traces the particles `selection` picks through every snapshot of the run in `run`, whose
/// snapshots were written every `interval` (s). A snapshot is written at the first step at or
/// after a multiple of the interval, so it counts in the span by that multiple, its nominal
/// time: `--to 1.7` takes the snapshot of 1.7 s written at 1.7003 s.
pub fn trace(run: &Path, selection: &Selection, interval: f64, ki: f64) -> Result<Trace> {
    let list = snapshots(run)?;
    if interval.is_nan() || interval <= 0.0 {
        return Err(input_error!(
            "{}: output.vtk_interval = {interval}: the run wrote no VTK snapshots",
            run.display()
        ));
    }
    let nominal = |t: f64| (t / interval).floor() * interval;
    let in_span = |t: f64| {
        let t = nominal(t);
        t >= selection.from - 1e-9 * interval && t <= selection.to + 1e-9 * interval
    };
    if !list.iter().any(|(t, _)| in_span(*t)) {
        return Err(input_error!(
            "{}: no snapshot between {} and {} s (the run's are from {} to {} s)",
            run.display(),
            selection.from,
            selection.to,
            list.first().map_or(f64::NAN, |s| s.0),
            list.last().map_or(f64::NAN, |s| s.0)
        ));
    }
    let frames: Vec<BTreeMap<u64, Sample>> = list
        .iter()
        .map(|(_, path)| read_snapshot(path).map(|a| samples_of(&a, selection.walls)))
        .collect::<Result<_>>()?;
    let mut chosen: Vec<u64> = list
        .iter()
        .zip(&frames)
        .filter(|((t, _), _)| in_span(*t))
        .flat_map(|(_, frame)| {
            frame
                .iter()
                .filter(|(_, s)| selection.holds(s))
                .map(|(id, _)| *id)
        })
        .collect();
    chosen.sort_unstable();
    chosen.dedup();
    let samples = chosen
        .into_iter()
        .map(|id| (id, frames.iter().map(|f| f.get(&id).copied()).collect()))
        .collect();
    Ok(Trace {
        times: list.iter().map(|(t, _)| *t).collect(),
        samples,
        ki,
        selection: selection.clone(),
        in_span: list.iter().map(|(t, _)| in_span(*t)).collect(),
    })
}

impl Trace {
    /// Whether a sample lies within the selection's radius of its point.
    pub fn is_near(&self, s: &Sample) -> bool {
        self.selection.holds(s)
    }

    /// The mean at each snapshot of `value` over the traced particles present there (`near`:
    /// only those then within the radius of the point).
    pub fn mean(&self, near: bool, value: impl Fn(&Sample) -> f64) -> Vec<(f64, f64)> {
        (0..self.times.len())
            .filter_map(|k| {
                let present: Vec<f64> = self
                    .samples
                    .values()
                    .filter_map(|s| s[k].as_ref())
                    .filter(|s| !near || self.is_near(s))
                    .map(&value)
                    .collect();
                (!present.is_empty()).then(|| {
                    (
                        self.times[k],
                        present.iter().sum::<f64>() / present.len() as f64,
                    )
                })
            })
            .collect()
    }

    /// The particles at the point over the span ([`AtPoint`]); `None` when no snapshot in the
    /// span has one there.
    pub fn at_point(&self, rho0: f64) -> Option<AtPoint> {
        let over_span = |series: Vec<(f64, f64)>| {
            let v: Vec<f64> = series
                .into_iter()
                .filter(|(t, _)| {
                    let k = self.times.iter().position(|u| u == t);
                    k.is_some_and(|k| self.in_span[k])
                })
                .map(|(_, v)| v)
                .collect();
            (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
        };
        let counts: Vec<(f64, f64)> = (0..self.times.len())
            .map(|k| {
                let n = self
                    .samples
                    .values()
                    .filter_map(|s| s[k].as_ref())
                    .filter(|s| self.is_near(s))
                    .count();
                (self.times[k], n as f64)
            })
            .collect();
        Some(AtPoint {
            pressure: over_span(self.mean(true, |s| s.pressure))?,
            integral_pressure: over_span(self.mean(true, |s| self.ki * s.integral))?,
            density_error: over_span(self.mean(true, |s| s.density / rho0 - 1.0))?,
            particles: over_span(counts)?,
        })
    }

    /// `t, id, near, x, y, z, density, pressure, integral, integral_pressure` rows (`near` 1
    /// where the particle is within the radius of the point) (z up in 3D, 0
    /// in 2D's third column), by particle and time.
    pub fn write_csv(&self, path: &Path) -> Result<()> {
        let header: Vec<String> = [
            "t",
            "id",
            "near",
            "x",
            "y",
            "z",
            "density",
            "pressure",
            "integral",
            "integral_pressure",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        let rows = self.samples.iter().flat_map(|(id, samples)| {
            samples.iter().zip(&self.times).filter_map(move |(s, t)| {
                let s = s.as_ref()?;
                let numbers = s.position.into_iter().chain([
                    s.density,
                    s.pressure,
                    s.integral,
                    self.ki * s.integral,
                ]);
                Some(
                    [
                        format!("{t:e}"),
                        id.to_string(),
                        (self.is_near(s) as u8).to_string(),
                    ]
                    .into_iter()
                    .chain(numbers.map(|v| format!("{v:e}")))
                    .collect::<Vec<_>>(),
                )
            })
        });
        write_csv_atomic(path, &header, rows)
    }

    /// The figure: each particle's `K_i R_i` (kPa) against time, thin, and the mean, thick.
    pub fn figure(&self, title: String) -> Figure {
        let kpa = |v: f64| v / 1000.0;
        let mut series: Vec<Series> = self
            .samples
            .values()
            .map(|s| {
                let points = s
                    .iter()
                    .zip(&self.times)
                    .filter_map(|(s, t)| Some((*t, kpa(self.ki * s.as_ref()?.integral))))
                    .collect();
                Series::thin(points)
            })
            .collect();
        series.push(Series::line(
            format!(
                "K_i R_i, mean of those within {:.3} m",
                self.selection.radius
            ),
            self.mean(true, |s| kpa(self.ki * s.integral)),
        ));
        series.push(Series::line(
            "pressure, mean of the same",
            self.mean(true, |s| kpa(s.pressure)),
        ));
        Figure::Lines(LineChart {
            title,
            x_label: "t (s)".into(),
            y_label: "K_i R_i, pressure (kPa)".into(),
            series,
            log_y: false,
        })
    }
}

/// What `pidsph trace` found and wrote.
#[derive(Debug, Clone)]
pub struct Traced {
    pub trace: Trace,
    pub at_point: Option<AtPoint>,
    pub written: Vec<PathBuf>,
}

/// The run's resolved configuration, from its `config.toml`.
fn run_config(run: &Path) -> Result<Config> {
    let config_path = run.join("config.toml");
    let text = std::fs::read_to_string(&config_path).map_err(|e| Error::io(&config_path, e))?;
    let config: Config =
        toml::from_str(&text).map_err(|e| input_error!("{}: {e}", config_path.display()))?;
    Ok(config)
}

/// The point to trace (m, the particles' axes): `--at` as given, or `--probe`'s sampling point,
/// with as many coordinates as the run has dimensions.
fn traced_point(config: &Config, at: Option<Vec<f64>>, probe: Option<&str>) -> Result<Vec<f64>> {
    let dimensions = config.case.dimensions();
    let at = match (at, probe) {
        (Some(at), None) => at,
        (None, Some(probe)) => {
            let CaseConfig::Dambreak(case) = &config.case else {
                return Err(input_error!(
                    "--probe: the run's case has no probes (a dam break has)"
                ));
            };
            let Some(k) = case.probes.iter().position(|p| p.name == probe) else {
                let names: Vec<&str> = case.probes.iter().map(|p| p.name.as_str()).collect();
                return Err(input_error!(
                    "--probe {probe}: no such probe; the run's are: {}",
                    names.join(", ")
                ));
            };
            if dimensions == 3 {
                probe_points::<3>(config, case)[k].to_vec()
            } else {
                probe_points::<2>(config, case)[k].to_vec()
            }
        }
        _ => return Err(input_error!("give either --at or --probe")),
    };
    if at.len() != dimensions {
        return Err(input_error!(
            "--at: {} coordinates for a {dimensions}D run",
            at.len()
        ));
    }
    Ok(at)
}

/// `pidsph trace`: traces the particles that pass a point (or the named probe's sampling
/// point) in a run folder, writes `trace-<name>.csv` and `trace-<name>.png/.svg` into it, and
/// returns the paths written.
pub fn run(
    run: &Path,
    name: &str,
    at: Option<Vec<f64>>,
    probe: Option<&str>,
    radius: Option<f64>,
    span: (f64, f64),
    walls: bool,
) -> Result<Traced> {
    if !crate::config::is_plain_name(name, true) {
        return Err(input_error!(
            "--name {:?} ({} characters): must be 1 to {} letters, digits, - or _ (it names trace-<name>.csv and its figures)",
            crate::config::shown(name),
            name.chars().count(),
            crate::config::MAX_NAME_LEN
        ));
    }
    let config = run_config(run)?;
    let at = traced_point(&config, at, probe)?;
    let radius = radius.unwrap_or_else(|| config.h());
    if !(radius > 0.0 && radius.is_finite()) {
        return Err(input_error!(
            "--radius {radius}: must be a positive length (m)"
        ));
    }
    if span.0.is_nan() || span.1.is_nan() || span.0 > span.1 {
        return Err(input_error!(
            "--from {} --to {}: the span must not be empty",
            span.0,
            span.1
        ));
    }
    let mut at3 = at.clone();
    at3.resize(3, 0.0);
    let ki = if config.eos.model.entry().controlled {
        config.gains().0
    } else {
        0.0
    };
    let selection = Selection {
        at: at3,
        radius,
        from: span.0,
        to: span.1,
        walls,
    };
    let trace = trace(run, &selection, config.output.vtk_interval, ki)?;
    let csv = run.join(format!("trace-{name}.csv"));
    trace.write_csv(&csv)?;
    let figure = trace.figure(format!(
        "{}{}particles within {:.3} m of ({}), {}-{} s",
        run.file_name()
            .map_or_else(String::new, |n| format!("{}: ", n.to_string_lossy())),
        if walls { "wall " } else { "" },
        radius,
        at.iter()
            .map(|v| format!("{v:.3}"))
            .collect::<Vec<_>>()
            .join(", "),
        span.0,
        span.1
    ));
    let png = save(&figure, run, &format!("trace-{name}"))?;
    Ok(Traced {
        at_point: trace.at_point(config.eos.rho0),
        trace,
        written: vec![csv, png],
    })
}
