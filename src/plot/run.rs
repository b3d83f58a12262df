//! Figures of one run folder, and the readers the study figures share.

use std::path::{Path, PathBuf};

use super::{label, save, Csv, FieldChart, Figure, LineChart, Series};
use crate::cases::lobovsky::{Lobovsky, EXPERIMENT_WINDOW};
use crate::cases::measured::{koshizuka_oka_front, martin_moyce_front};
use crate::cases::spheric2;
use crate::config::{CaseConfig, DambreakCase};
use crate::error::Result;
use crate::input_error;
use crate::scores::series::moving_mean;

/// The run's case (the `[case]` section of its `config.toml`), when readable. Only the case is
/// read, so folders written by older versions, whose other sections differ, still plot.
pub fn config(run: &Path) -> Option<CaseConfig> {
    let text = std::fs::read_to_string(run.join("config.toml")).ok()?;
    let mut table: toml::Table = toml::from_str(&text).ok()?;
    table.remove("case")?.try_into().ok()
}

/// Time-series columns worth a figure (`ki_scale` only when it moved).
pub fn series_columns(table: &Csv) -> Vec<String> {
    table
        .header
        .iter()
        .filter(|c| c.as_str() != "t")
        .filter(|c| {
            c.as_str() != "ki_scale" || table.column(c).is_some_and(|v| v.iter().any(|&x| x != 1.0))
        })
        .cloned()
        .collect()
}

/// The experimental fronts of a dam break, in its own units (t in s, x in m): Koshizuka & Oka
/// and Martin & Moyce for a column of aspect ratio 2, the measured front in the Lobovsky tank.
pub fn front_references(case: &CaseConfig) -> Vec<Series> {
    let CaseConfig::Dambreak(case) = case else {
        return Vec::new();
    };
    let mark = |label: &str, points| Series {
        label: label.into(),
        points,
        dashed: false,
        marks: true,
        faint: false,
    };
    if Lobovsky::sensor1_probe(case).is_some() {
        let (height, time_scale) = froude_scales(case);
        let front = Lobovsky::load()
            .front
            .into_iter()
            .map(|(t, x)| (t * time_scale, case.column_width + x * height))
            .collect();
        return vec![mark(
            "Lobovsky et al. (2014), on the pressure's clock",
            front,
        )];
    }
    if (case.column_height / case.column_width - 2.0).abs() > 1e-6 {
        return Vec::new();
    }
    vec![
        mark(
            "Koshizuka & Oka (1996)",
            koshizuka_oka_front(case.column_width),
        ),
        mark(
            "Martin & Moyce (1952)",
            martin_moyce_front(case.column_width, case.gravity),
        ),
    ]
}

/// The moving mean's width (s) the experiment scores of a dam break's probes use: 20 ms at
/// SPHERIC test 2's instruments, `EXPERIMENT_WINDOW sqrt(H / g)` elsewhere (4 ms in the
/// Lobovsky tank).
pub fn experiment_window(case: &DambreakCase) -> f64 {
    if spheric2::instruments(case).is_some() {
        spheric2::WINDOW
    } else {
        EXPERIMENT_WINDOW * froude_scales(case).1
    }
}

/// A dam break's column height H (m) and time scale `sqrt(H / g)` (s).
fn froude_scales(case: &DambreakCase) -> (f64, f64) {
    let height = case.column_height;
    (height, (height / case.gravity).sqrt())
}

/// What was measured where `column` measures, in SI units, moving-meaned over `window` (s)
/// when given: the band of sensor 1 when `column` is its probe in the Lobovsky tank (p in Pa at
/// `rho0` = 1000 kg/m^3), SPHERIC test 2's P1 or H2 when it is their probe or gauge there.
pub fn measured_series(case: &CaseConfig, column: &str, window: Option<f64>) -> Vec<Series> {
    let CaseConfig::Dambreak(case) = case else {
        return Vec::new();
    };
    let smoothed = |points: Vec<(f64, f64)>| match window {
        Some(w) => moving_mean(&points, w),
        None => points,
    };
    if let Some(at) = spheric2::instruments(case) {
        let measured = |label: &str, points| {
            vec![Series {
                label: label.into(),
                points: smoothed(points),
                dashed: true,
                marks: false,
                faint: false,
            }]
        };
        let is = |prefix: &str, name: Option<&String>| {
            name.is_some_and(|n| column == format!("{prefix}_{n}"))
        };
        if is("probe", at.p1.map(|k| &case.probes[k].name)) {
            return measured(
                "Kleefsman et al. (2005), P1",
                spheric2::Measurement::load().pressure,
            );
        }
        let h2 = at.h2.map(|k| &case.gauges[k].name);
        if is("height", h2) || is("wetted", h2) {
            return measured(
                "Kleefsman et al. (2005), H2",
                spheric2::Measurement::load().height,
            );
        }
        return Vec::new();
    }
    let Some(k) = Lobovsky::sensor1_probe(case) else {
        return Vec::new();
    };
    if column != format!("probe_{}", case.probes[k].name) {
        return Vec::new();
    }
    let (height, time_scale) = froude_scales(case);
    let pressure_scale = 1000.0 * case.gravity * height;
    let band = Lobovsky::load().sensor1;
    [
        ("Lobovsky et al. (2014), 2.5%", band.low),
        ("median", band.median),
        ("97.5%", band.high),
    ]
    .into_iter()
    .map(|(label, curve)| {
        let si: Vec<_> = curve
            .into_iter()
            .map(|(t, p)| (t * time_scale, p * pressure_scale))
            .collect();
        Series {
            label: label.into(),
            points: smoothed(si),
            dashed: true,
            marks: false,
            faint: false,
        }
    })
    .collect()
}

/// A time series of `column` (one or several runs), with the experiments added to the front
/// and to sensor 1 of the Lobovsky tank, clipped to the runs' range (the experiments' fronts
/// run far past a 4 m tank and 1 s). `window` (s): the runs' series are moving means over it.
pub fn time_series_chart(
    title: String,
    column: &str,
    mut series: Vec<Series>,
    case: Option<&CaseConfig>,
    window: Option<f64>,
) -> Figure {
    let (t_max, y_max) = series
        .iter()
        .flat_map(|s| s.points.iter())
        .fold((0.0f64, 0.0f64), |(t, x), p| (t.max(p.0), x.max(p.1)));
    if let Some(c) = case {
        let references = if column == "front_x" {
            front_references(c)
                .into_iter()
                .map(|mut r| {
                    r.points.retain(|&(t, x)| t <= t_max && x <= 1.02 * y_max);
                    r
                })
                .collect()
        } else {
            measured_series(c, column, window)
                .into_iter()
                .map(|mut r| {
                    r.points.retain(|&(t, _)| t <= t_max);
                    r
                })
                .collect::<Vec<_>>()
        };
        series.extend(references);
    }
    let y_label = match case {
        Some(c) if c.dimensions() == 3 && column == "kinetic_energy" => {
            "kinetic_energy (J)".to_string()
        }
        _ => label(column),
    };
    Figure::Lines(LineChart {
        title,
        x_label: label("t"),
        y_label,
        series,
        log_y: false,
    })
}

/// A vertical profile of `quantity`: value across, height up.
pub fn profile_chart(title: String, quantity: &str, series: Vec<Series>) -> Figure {
    Figure::Lines(LineChart {
        title,
        x_label: label(quantity),
        y_label: label("y"),
        series,
        log_y: false,
    })
}

/// Snapshots `fields_<t>.csv` of a run, by time.
pub fn field_files(run: &Path) -> Vec<(f64, PathBuf)> {
    let mut files: Vec<(f64, PathBuf)> = std::fs::read_dir(run)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            let t = name
                .strip_prefix("fields_")?
                .strip_suffix(".csv")?
                .parse()
                .ok()?;
            Some((t, e.path()))
        })
        .collect();
    files.sort_by(|a, b| a.0.total_cmp(&b.0));
    files
}

/// `(lo, hi)` percentiles of `values` (fractions in [0, 1]).
fn percentiles(values: &[f64], lo: f64, hi: f64) -> (f64, f64) {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return (0.0, 1.0);
    }
    v.sort_by(f64::total_cmp);
    let at = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
    (at(lo), at(hi))
}

/// The three field figures of one snapshot: density, pressure, velocity divergence of the fluid,
/// the walls drawn in grey.
/// Colour limits are the 1st and 99th percentiles (symmetric for the divergence), so a few
/// impact spikes do not wash the picture out.
///
/// A 3D snapshot (with a `z` column, z up) is drawn as its middle slice across: the particles
/// within 3/4 of a spacing of the middle of the fluid's `y` range, in the x-z plane.
pub fn field_figures(path: &Path, dp: f64, title: &str) -> Result<Vec<(String, Figure)>> {
    let table = Csv::read(path)?;
    let (Some(fluid), Some(x), Some(across)) =
        (table.column("fluid"), table.column("x"), table.column("y"))
    else {
        return Ok(Vec::new());
    };
    // In 3D the height is z, and only the middle slice across is drawn.
    let vertical = if table.column("z").is_some() {
        "z"
    } else {
        "y"
    };
    let (y, in_slice): (Vec<f64>, Vec<bool>) = match table.column("z") {
        Some(z) => {
            let fluid_y = (0..fluid.len())
                .filter(|&k| fluid[k] == 1.0)
                .map(|k| across[k]);
            let (lo, hi) = fluid_y.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            });
            let middle = 0.5 * (lo + hi);
            // Within 3/4 of a spacing of the middle: the lattice plane at it (an odd count
            // across) or the two either side (an even count).
            let slice = across
                .iter()
                .map(|&v| (v - middle).abs() < 0.75 * dp)
                .collect();
            (z, slice)
        }
        None => (across, vec![true; fluid.len()]),
    };
    let walls: Vec<(f64, f64)> = (0..fluid.len())
        .filter(|&k| fluid[k] == 0.0 && in_slice[k])
        .map(|k| (x[k], y[k]))
        .collect();
    let mut figures = Vec::new();
    for (column, name) in [
        ("density", "density"),
        ("pressure", "pressure"),
        ("div", "velocity divergence"),
    ] {
        let Some(values) = table.column(column) else {
            continue;
        };
        let points: Vec<(f64, f64, f64)> = (0..values.len())
            .filter(|&k| fluid[k] == 1.0 && in_slice[k])
            .map(|k| (x[k], y[k], values[k]))
            .collect();
        let field: Vec<f64> = points.iter().map(|p| p.2).collect();
        let range = if column == "div" {
            let (_, a) = percentiles(
                &field.iter().map(|v| v.abs()).collect::<Vec<_>>(),
                0.0,
                0.99,
            );
            (-a, a)
        } else {
            percentiles(&field, 0.01, 0.99)
        };
        let slice = if vertical == "z" {
            ", middle slice across"
        } else {
            ""
        };
        figures.push((
            column.to_string(),
            Figure::Field(FieldChart {
                title: format!("{name}, {title}{slice}"),
                points,
                walls: walls.clone(),
                dp,
                value_label: label(column),
                range,
                vertical,
            }),
        ));
    }
    Ok(figures)
}

/// One quantity's vertical profile: the measured and the analytical curve, as `(value, y)`.
pub struct Profile {
    pub quantity: &'static str,
    pub measured: Series,
    pub analytic: Series,
}

/// The density and pressure profiles of a hydrostatic run (`None` without `profile.csv`).
pub fn profile_series(run: &Path) -> Result<Option<Vec<Profile>>> {
    let path = run.join("profile.csv");
    if !path.is_file() {
        return Ok(None);
    }
    let table = Csv::read(&path)?;
    let mut out = Vec::new();
    for (quantity, analytic, analytic_label) in [
        ("density", "density_tait_analytic", "Tait, analytic"),
        ("pressure", "pressure_analytic", "rho0 g (H - y)"),
    ] {
        let (Some(measured), Some(reference)) =
            (table.pairs(quantity, "y"), table.pairs(analytic, "y"))
        else {
            continue;
        };
        out.push(Profile {
            quantity,
            measured: Series::line(quantity, measured),
            analytic: Series {
                label: analytic_label.into(),
                points: reference,
                dashed: true,
                marks: false,
                faint: false,
            },
        });
    }
    Ok(Some(out))
}

/// The figures of a run folder, named: every time-series column (and, for sensor 1 of the
/// Lobovsky tank, its moving mean against the measured band), then with `fields` the profiles
/// and the particle fields.
pub fn figures(run: &Path, fields: bool) -> Result<Vec<(String, Figure)>> {
    let mut figures = Vec::new();
    let series_path = run.join("timeseries.csv");
    let config = config(run);
    if series_path.is_file() {
        let table = Csv::read(&series_path)?;
        for column in series_columns(&table) {
            let Some(points) = table.pairs("t", &column) else {
                continue;
            };
            // Where an experiment measured (sensor 1 of the Lobovsky tank, SPHERIC's P1 and
            // H2): also the moving mean over the experiment scores' window against the
            // measured one's, the comparison the `exp_*` scores make.
            let window = match config.as_ref() {
                Some(case @ CaseConfig::Dambreak(c))
                    if !measured_series(case, &column, None).is_empty() =>
                {
                    Some(experiment_window(c))
                }
                _ => None,
            };
            let figure = time_series_chart(
                column.clone(),
                &column,
                vec![Series::line(column.clone(), points.clone())],
                config.as_ref(),
                None,
            );
            figures.push((format!("timeseries-{column}"), figure));
            if let Some(w) = window {
                let figure = time_series_chart(
                    format!("{column}, {:.0} ms moving mean", w * 1e3),
                    &column,
                    vec![Series::line(column.clone(), moving_mean(&points, w))],
                    config.as_ref(),
                    Some(w),
                );
                figures.push((format!("timeseries-{column}-mean"), figure));
            }
        }
    }
    if !fields {
        return Ok(figures);
    }
    if let Some(profiles) = profile_series(run)? {
        for Profile {
            quantity,
            measured,
            analytic,
        } in profiles
        {
            let figure = profile_chart(
                format!("{quantity} profile"),
                quantity,
                vec![measured, analytic],
            );
            figures.push((format!("profile-{quantity}"), figure));
        }
    }
    let dp = config.as_ref().map(CaseConfig::dp).unwrap_or(0.01);
    for (t, path) in field_files(run) {
        for (column, figure) in field_figures(&path, dp, &format!("t = {t} s"))? {
            figures.push((format!("field-{t}-{column}"), figure));
        }
    }
    Ok(figures)
}

/// Draws every figure of a run folder into `out` ([`figures`]); returns the PNG paths.
pub fn plot(run: &Path, out: &Path) -> Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    for (name, figure) in figures(run, true)? {
        written.push(save(&figure, out, &name)?);
    }
    if written.is_empty() {
        return Err(input_error!(
            "{}: nothing to plot (no timeseries.csv, profile.csv or fields_*.csv)",
            run.display()
        ));
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;

    /// The experiments' fronts are drawn only where the runs are: up to their last time and
    /// furthest front (the tank's 4 m, not the experiments' 14 m).
    #[test]
    fn front_references_are_clipped_to_the_runs_range() {
        let config = Config::resolve("dambreak", &[]).unwrap();
        let run = Series::line("run", vec![(0.0, 1.0), (0.5, 3.0), (0.8, 4.0)]);
        let Figure::Lines(chart) = time_series_chart(
            "front".into(),
            "front_x",
            vec![run],
            Some(&config.case),
            None,
        ) else {
            panic!("a line chart");
        };
        let references = &chart.series[1..];
        assert_eq!(references.len(), 2);
        let unclipped: usize = front_references(&config.case)
            .iter()
            .map(|s| s.points.len())
            .sum();
        let kept: usize = references.iter().map(|s| s.points.len()).sum();
        assert!(kept > 0 && kept < unclipped, "{kept} of {unclipped}");
        for s in references {
            assert!(s.points.iter().all(|&(t, x)| t <= 0.8 && x <= 1.02 * 4.0));
        }
    }

    /// A 2D run's kinetic energy is per metre of depth, a 3D run's is the whole.
    #[test]
    fn kinetic_energy_is_labelled_in_the_runs_units() {
        let unit = |dimensions: i64| {
            use crate::config::Setting;
            let mut settings = vec![Setting::new("case.dimensions", dimensions)];
            if dimensions == 3 {
                settings.extend([
                    Setting::new("case.dp", 0.1),
                    Setting::new("case.tank_width", 0.5),
                ]);
            }
            let config = Config::resolve("dambreak", &settings).unwrap();
            let run = Series::line("run", vec![(0.0, 1.0), (0.5, 3.0)]);
            match time_series_chart(
                "e".into(),
                "kinetic_energy",
                vec![run],
                Some(&config.case),
                None,
            ) {
                Figure::Lines(chart) => chart.y_label,
                _ => panic!("a line chart"),
            }
        };
        assert!(unit(2).ends_with("(J/m)"), "{}", unit(2));
        assert!(unit(3).ends_with("(J)"), "{}", unit(3));
    }

    /// A 3D snapshot (an `x, y, z` file) is drawn as its middle slice across, in the x-z plane:
    /// of five planes of particles across (y = 0.01 to 0.09 m), only the middle one (within a
    /// spacing of y = 0.05) is drawn, at its height z; a 2D snapshot draws every particle.
    #[test]
    fn a_3d_snapshot_is_drawn_as_its_middle_slice() {
        let dir = std::env::temp_dir().join(format!("pidsph-slice-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let dp = 0.02;
        let write = |name: &str, three: bool| {
            let mut text = String::from(if three {
                "id,fluid,x,y,z,vx,vy,vz,density,pressure,div\n"
            } else {
                "id,fluid,x,y,vx,vy,density,pressure,div\n"
            });
            for k in 0..25 {
                let (x, across, up) = (0.01 + dp * (k % 5) as f64, 0.01 + dp * (k / 5) as f64, 0.3);
                text += &if three {
                    format!("{k},1,{x},{across},{up},0,0,0,1000,{k},0\n")
                } else {
                    format!("{k},1,{x},{across},0,0,1000,{k},0\n")
                };
            }
            let path = dir.join(name);
            std::fs::write(&path, text).unwrap();
            field_figures(&path, dp, "t").unwrap()
        };
        // The second figure is the pressure's.
        let points = |figures: &[(String, Figure)]| match &figures[1].1 {
            Figure::Field(f) => (f.points.clone(), f.vertical),
            _ => panic!("a field figure"),
        };
        let (slice, vertical) = points(&write("fields3.csv", true));
        assert_eq!(vertical, "z");
        assert_eq!(slice.len(), 5, "{slice:?}");
        assert!(slice
            .iter()
            .all(|&(_, z, p)| z == 0.3 && (10.0..15.0).contains(&p)));
        let (all, vertical) = points(&write("fields2.csv", false));
        assert_eq!((all.len(), vertical), (25, "y"));
        std::fs::remove_dir_all(&dir).ok();
    }
}
