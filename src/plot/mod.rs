//! Figures as PNG and SVG (`pidsph plot <folder>`, and at the end of every study): plotters with
//! the DejaVu Sans font embedded, so no system fonts are needed.
//!
//! - a run folder (`timeseries.csv`): every time-series column, the vertical profiles against
//!   the analytical ones (hydrostatic), the particle fields at each snapshot coloured by density,
//!   pressure and velocity divergence (dam break);
//! - a study folder (`runs.csv`): the same per run, overlaid with a legend, for each case with
//!   at most [`OVERLAY_MAX_RUNS`] runs; heatmaps of the scores over two swept dimensions (unstable runs
//!   crossed out, the predicted stability boundary drawn when `eos.ki_factor` is swept); the
//!   optimisation's convergence (`history.csv`).
//!
//! Figures go to `<folder>/figures/<name>.png` and `.svg`.

pub mod charts;
mod run;
mod study;

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::{Error, Result};
use crate::input_error;
use crate::output::Csv;

pub use charts::{Cell, FieldChart, Heatmap, LineChart, Series};
pub use run::figures as run_figures;

/// A study's case with at most this many runs gets its per-run curves overlaid in one figure.
pub const OVERLAY_MAX_RUNS: usize = 12;

/// Pixel size of every figure.
pub const SIZE: (u32, u32) = (1000, 650);

/// A figure that can draw itself on any backend.
pub enum Figure {
    Lines(LineChart),
    Field(FieldChart),
    Heat(Heatmap),
}

impl Figure {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> charts::DrawResult {
        match self {
            Figure::Lines(c) => charts::draw_lines(root, c),
            Figure::Field(f) => charts::draw_field(root, f),
            Figure::Heat(h) => charts::draw_heatmap(root, h),
        }
    }
}

fn register_font() {
    static FONT: Once = Once::new();
    FONT.call_once(|| {
        // The embedded font always parses; a failure would only leave text out.
        let _ = plotters::style::register_font(
            charts::FONT,
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
    });
}

/// Writes `figure` as `<dir>/<name>.png` and `.svg`; returns the PNG's path. Names come from
/// the data (column names, run ids, probe names), so they are made file names first: anything but
/// letters, digits, `.`, `_`, `=` and `-` becomes `_`, and no name starts with a dot, so every
/// figure lands in `dir`.
pub fn save(figure: &Figure, dir: &Path, name: &str) -> Result<PathBuf> {
    register_font();
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let name = file_name(name);
    let png = dir.join(format!("{name}.png"));
    let svg = dir.join(format!("{name}.svg"));
    let failed = |path: &Path, e: String| input_error!("{}: cannot draw: {e}", path.display());
    {
        let root = BitMapBackend::new(&png, SIZE).into_drawing_area();
        figure.draw(&root).map_err(|e| failed(&png, e))?;
    }
    {
        let root = SVGBackend::new(&svg, SIZE).into_drawing_area();
        figure.draw(&root).map_err(|e| failed(&svg, e))?;
    }
    Ok(png)
}

/// `figure` as SVG text, for pages that carry their figures inline (`pidsph report`).
pub fn svg(figure: &Figure) -> Result<String> {
    register_font();
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, SIZE).into_drawing_area();
        figure
            .draw(&root)
            .map_err(|e| input_error!("cannot draw a figure: {e}"))?;
    }
    Ok(text)
}

/// `name` as a file name of its own (see [`save`]).
pub fn file_name(name: &str) -> String {
    let safe: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '=' | '-') {
                c
            } else {
                '_'
            }
        })
        .collect();
    let safe = safe.trim_start_matches('.');
    if safe.is_empty() {
        "_".to_string()
    } else {
        safe.to_string()
    }
}

/// Axis label of a column: its quantity and unit.
pub fn label(column: &str) -> String {
    let unit = match column {
        "t" | "status_time" | "sim_time" | "mean_dt" | "wall_s" => "s",
        "mean_density" => "rho / rho0",
        "div_rms" => "1/s",
        // Per metre of depth in 2D; a 3D run's time series says J (`time_series_chart`).
        "kinetic_energy" => "J/m",
        "front_x" | "y" | "x" => "m",
        "density" => "kg/m^3",
        "pressure" | "pressure_analytic" => "Pa",
        "div" => "1/s",
        "ki_scale" => "K_i multiplier",
        c if c.starts_with("probe_") => "Pa",
        c if c.starts_with("height_") || c.starts_with("wetted_") => "m",
        c if c.starts_with("case.") || c.starts_with("eos.") || c.starts_with("numerics.") => {
            return crate::config::param_of("hydrostatic", c)
                .or_else(|| crate::config::param_of("dambreak", c))
                .map(|d| format!("{c} ({})", d.unit))
                .unwrap_or_else(|| c.to_string());
        }
        _ => "-",
    };
    format!("{column} ({unit})")
}

/// Draws every figure the folder's files allow; returns the PNG paths written.
pub fn plot_folder(folder: &Path) -> Result<Vec<PathBuf>> {
    if folder.join("runs.csv").is_file() || folder.join("history.csv").is_file() {
        study::plot(folder)
    } else if folder.join("timeseries.csv").is_file() {
        run::plot(folder, &folder.join("figures"))
    } else {
        Err(input_error!(
            "{}: neither a study folder (runs.csv) nor a run folder (timeseries.csv)",
            folder.display()
        ))
    }
}
