//! The figure kinds, each drawn by one generic function on any plotters backend (PNG and SVG
//! share the code): line charts, particle fields with a colour bar, heatmaps of a score over two
//! swept axes.

use plotters::coord::Shift;
use plotters::prelude::*;

/// Drawing errors, as text (plotters' error types are generic over the backend).
pub type DrawResult = std::result::Result<(), String>;

fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

pub const FONT: &str = "sans-serif";

/// Distinct line colours (Okabe-Ito, readable in print and by colour-blind readers), cycled.
const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 0, 0),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 158, 115),
    RGBColor(213, 94, 0),
    RGBColor(0, 114, 178),
    RGBColor(204, 121, 167),
    RGBColor(120, 120, 120),
];

pub fn colour(k: usize) -> RGBColor {
    PALETTE[k % PALETTE.len()]
}

/// One curve of a line chart.
#[derive(Debug, Clone)]
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    /// Dashed (for analytical references and experiments) instead of solid.
    pub dashed: bool,
    /// Marks only (experimental points), no line.
    pub marks: bool,
    /// A thin light line without a legend entry, one of many (particles' histories) drawn
    /// under the labelled curves; it takes no colour of the palette.
    pub faint: bool,
}

impl Series {
    pub fn line(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            points,
            dashed: false,
            marks: false,
            faint: false,
        }
    }

    /// A faint line: one of many unlabelled histories.
    pub fn thin(points: Vec<(f64, f64)>) -> Self {
        Self {
            faint: true,
            ..Self::line(String::new(), points)
        }
    }
}

/// A line chart: several series over shared axes, with a legend.
#[derive(Debug, Clone)]
pub struct LineChart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    /// Plot `log10 |y|` with power-of-ten tick labels.
    pub log_y: bool,
}

/// `(min, max)` of finite values, widened when flat, padded by 5%.
fn padded_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let span = if hi > lo {
        hi - lo
    } else {
        lo.abs().max(1e-12) * 1e-3
    };
    (lo - 0.05 * span, hi + 0.05 * span)
}

/// Draws a line chart: plotters' chart builder, mesh, series and legend in the order its
/// builder takes them (about 110 lines of one builder chain, each call a piece of the figure).
pub fn draw_lines<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, c: &LineChart) -> DrawResult {
    root.fill(&WHITE).map_err(err)?;
    let transform = |y: f64| {
        if c.log_y {
            y.abs().log10()
        } else {
            y
        }
    };
    let series: Vec<Vec<(f64, f64)>> = c
        .series
        .iter()
        .map(|s| {
            s.points
                .iter()
                .map(|&(x, y)| (x, transform(y)))
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .collect()
        })
        .collect();
    let (x0, x1) = padded_range(series.iter().flatten().map(|p| p.0));
    let (y0, y1) = padded_range(series.iter().flatten().map(|p| p.1));
    let mut chart = ChartBuilder::on(root)
        .caption(&c.title, (FONT, 24))
        .margin(16)
        .x_label_area_size(55)
        .y_label_area_size(95)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    let log = c.log_y;
    let y_format = move |v: &f64| {
        if log {
            log_tick(*v)
        } else {
            format_tick(*v)
        }
    };
    chart
        .configure_mesh()
        .x_desc(&c.x_label)
        .y_desc(&c.y_label)
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 18))
        .x_label_formatter(&|v| format_tick(*v))
        .y_label_formatter(&y_format)
        .light_line_style(TRANSPARENT)
        .bold_line_style(RGBColor(225, 225, 225))
        .draw()
        .map_err(err)?;
    let faint: Vec<&Vec<(f64, f64)>> = c
        .series
        .iter()
        .zip(&series)
        .filter(|(s, _)| s.faint)
        .map(|(_, p)| p)
        .collect();
    for points in faint {
        chart
            .draw_series(LineSeries::new(
                points.iter().copied(),
                RGBColor(190, 190, 190).stroke_width(1),
            ))
            .map_err(err)?;
    }
    let labelled = c.series.iter().zip(series).filter(|(s, _)| !s.faint);
    for (k, (s, points)) in labelled.enumerate() {
        let style = colour(k).stroke_width(2);
        let legend_style = style;
        if s.marks {
            chart
                .draw_series(
                    points
                        .iter()
                        .map(|&p| Circle::new(p, 4, colour(k).stroke_width(2))),
                )
                .map_err(err)?
                .label(&s.label)
                .legend(move |(x, y)| Circle::new((x + 10, y), 4, legend_style));
        } else if s.dashed || k >= PALETTE.len() {
            // The second cycle of colours is dashed, so no two curves look alike.
            chart
                .draw_series(DashedLineSeries::new(points, 8, 5, style))
                .map_err(err)?
                .label(&s.label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], legend_style));
        } else {
            chart
                .draw_series(LineSeries::new(points, style))
                .map_err(err)?
                .label(&s.label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], legend_style));
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT, 15))
        .position(emptiest_corner(
            c.series
                .iter()
                .flat_map(|s| s.points.iter())
                .map(|&(x, y)| (x, transform(y))),
            (x0, x1),
            (y0, y1),
        ))
        .draw()
        .map_err(err)?;
    root.present().map_err(err)
}

/// The corner of the plot (a third of each axis) with the fewest data points, for the legend.
fn emptiest_corner(
    points: impl Iterator<Item = (f64, f64)>,
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> SeriesLabelPosition {
    let mut counts = [0usize; 4]; // upper right, upper left, lower right, lower left
    for (x, y) in points {
        let fx = (x - x0) / (x1 - x0);
        let fy = (y - y0) / (y1 - y0);
        let right = fx > 2.0 / 3.0;
        let left = fx < 1.0 / 3.0;
        let upper = fy > 0.6;
        let lower = fy < 0.4;
        for (k, inside) in [upper && right, upper && left, lower && right, lower && left]
            .into_iter()
            .enumerate()
        {
            counts[k] += usize::from(inside);
        }
    }
    let best = (0..4).min_by_key(|&k| counts[k]).unwrap_or(0);
    match best {
        1 => SeriesLabelPosition::UpperLeft,
        2 => SeriesLabelPosition::LowerRight,
        3 => SeriesLabelPosition::LowerLeft,
        _ => SeriesLabelPosition::UpperRight,
    }
}

/// The label of a tick at `log10 y = v` on a log axis: `1e5` at a whole decade, otherwise the
/// value to two significant digits (`2.5e5`), so that a tick between decades reads as where it
/// stands (one digit labelled 10^5.4 as `3e5`).
pub fn log_tick(v: f64) -> String {
    if (v - v.round()).abs() < 1e-9 {
        format!("1e{}", v.round() as i64)
    } else {
        format!("{:.1e}", 10f64.powf(v))
    }
}

/// A tick label: plain for moderate magnitudes, scientific otherwise.
pub fn format_tick(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if (1e-3..1e5).contains(&a) {
        let s = format!("{v:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    } else {
        format!("{v:.2e}")
    }
}

/// Particles coloured by one field.
#[derive(Debug, Clone)]
pub struct FieldChart {
    pub title: String,
    /// `(x, y, value)` of each fluid particle (m, m, unit of `value_label`).
    pub points: Vec<(f64, f64, f64)>,
    /// `(x, y)` of each wall particle (m), drawn in grey apart from the fluid's colour scale.
    pub walls: Vec<(f64, f64)>,
    /// Particle spacing (m): the size of each drawn square.
    pub dp: f64,
    pub value_label: String,
    /// Colour scale limits.
    pub range: (f64, f64),
    /// The vertical axis' name: `y` in 2D, `z` for a 3D run's slice.
    pub vertical: &'static str,
}

pub fn draw_field<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, f: &FieldChart) -> DrawResult {
    root.fill(&WHITE).map_err(err)?;
    let (width, _) = root.dim_in_pixel();
    let (main, bar) = root.split_horizontally(width.saturating_sub(150));
    let xs = f
        .points
        .iter()
        .map(|p| p.0)
        .chain(f.walls.iter().map(|w| w.0));
    let ys = f
        .points
        .iter()
        .map(|p| p.1)
        .chain(f.walls.iter().map(|w| w.1));
    let (x0, x1) = padded_range(xs);
    let (y0, y1) = padded_range(ys);
    // Equal scales on both axes: widen the range that has fewer metres per pixel.
    let (w, h) = main.dim_in_pixel();
    let (plot_w, plot_h) = (
        w.saturating_sub(70 + 32).max(1) as f64,
        h.saturating_sub(55 + 32 + 40).max(1) as f64,
    );
    let per_pixel = ((x1 - x0) / plot_w).max((y1 - y0) / plot_h);
    let (xc, yc) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let (x0, x1) = (xc - 0.5 * per_pixel * plot_w, xc + 0.5 * per_pixel * plot_w);
    let (y0, y1) = (yc - 0.5 * per_pixel * plot_h, yc + 0.5 * per_pixel * plot_h);
    let mut chart = ChartBuilder::on(&main)
        .caption(&f.title, (FONT, 24))
        .margin(16)
        .x_label_area_size(55)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("x (m)")
        .y_desc(format!("{} (m)", f.vertical))
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 18))
        .disable_mesh()
        .draw()
        .map_err(err)?;
    let (lo, hi) = f.range;
    // Slightly larger than dp, so a disordered but complete fluid reads as continuous.
    let half = 0.6 * f.dp;
    let wall_grey = RGBColor(150, 150, 150);
    chart
        .draw_series(f.walls.iter().map(|&(x, y)| {
            Rectangle::new(
                [(x - half, y - half), (x + half, y + half)],
                wall_grey.filled(),
            )
        }))
        .map_err(err)?;
    chart
        .draw_series(f.points.iter().map(|&(x, y, v)| {
            Rectangle::new(
                [(x - half, y - half), (x + half, y + half)],
                ViridisRGB::get_color_normalized(v.clamp(lo, hi), lo, hi).filled(),
            )
        }))
        .map_err(err)?;
    colour_bar(&bar, &f.value_label, f.range, false)?;
    root.present().map_err(err)
}

/// A vertical colour bar of `label` over `range` (`log`: the range is `log10` of the values).
pub fn colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    label: &str,
    (lo, hi): (f64, f64),
    log: bool,
) -> DrawResult {
    let hi = if hi > lo {
        hi
    } else {
        lo + 1e-12_f64.max(lo.abs() * 1e-9)
    };
    let mut bar = ChartBuilder::on(area)
        .margin_top(60)
        .margin_bottom(70)
        .margin_right(8)
        .y_label_area_size(80)
        .build_cartesian_2d(0.0..1.0, lo..hi)
        .map_err(err)?;
    let format = move |v: &f64| {
        if log {
            log_tick(*v)
        } else {
            format_tick(*v)
        }
    };
    bar.configure_mesh()
        .disable_x_axis()
        .disable_mesh()
        .y_desc(label)
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 16))
        .y_label_formatter(&format)
        .draw()
        .map_err(err)?;
    let steps = 100;
    bar.draw_series((0..steps).map(|k| {
        let a = lo + (hi - lo) * k as f64 / steps as f64;
        let b = lo + (hi - lo) * (k + 1) as f64 / steps as f64;
        Rectangle::new(
            [(0.0, a), (1.0, b)],
            ViridisRGB::get_color_normalized(0.5 * (a + b), lo, hi).filled(),
        )
    }))
    .map_err(err)?;
    Ok(())
}

/// One cell of a heatmap.
#[derive(Debug, Clone, Copy)]
pub struct Cell {
    pub x: usize,
    pub y: usize,
    /// The score, when the run has one.
    pub value: Option<f64>,
    /// The run was unstable or failed (drawn crossed out).
    pub unstable: bool,
}

/// A score over two swept axes.
#[derive(Debug, Clone)]
pub struct Heatmap {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub x_ticks: Vec<String>,
    pub y_ticks: Vec<String>,
    pub value_label: String,
    pub cells: Vec<Cell>,
    /// Colour by `log10` of the value.
    pub log: bool,
    /// A predicted boundary in cell coordinates (cell `i` spans `i - 0.5 .. i + 0.5`), drawn as a
    /// line, with its legend label.
    pub boundary: Option<(String, Vec<(f64, f64)>)>,
    /// Points drawn on top, in cell coordinates.
    pub points: Vec<Marked>,
    /// The colour scale's range (of the values, before `log`); `None`: the values' own. A
    /// probability is drawn on [0, 1], so that its colours read the same in every figure.
    pub range: Option<(f64, f64)>,
}

/// A point on a heatmap, in cell coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Marked {
    pub x: f64,
    pub y: f64,
    pub mark: Mark,
}

/// What a point on a heatmap was.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mark {
    /// An evaluation within every bound (a white disc).
    Feasible,
    /// An evaluation past a bound (a black ring).
    Infeasible,
    /// An evaluation whose run did not finish `ok` (a red ring).
    NotOk,
    /// The best evaluation (a large magenta disc).
    Best,
}

impl Mark {
    const ALL: [Mark; 4] = [Mark::Feasible, Mark::Infeasible, Mark::NotOk, Mark::Best];

    /// The two circles (radius in pixels, style) the mark is drawn as.
    fn circles(self) -> [(i32, ShapeStyle); 2] {
        match self {
            Mark::Feasible => [(5, WHITE.filled()), (5, BLACK.into())],
            Mark::Infeasible => [(5, BLACK.stroke_width(2)), (1, BLACK.filled())],
            Mark::NotOk => [(6, RED.stroke_width(3)), (1, RED.filled())],
            Mark::Best => [(9, MAGENTA.filled()), (9, BLACK.stroke_width(2))],
        }
    }

    fn label(self) -> &'static str {
        match self {
            Mark::Feasible => "evaluated, within every bound",
            Mark::Infeasible => "evaluated, past a bound",
            Mark::NotOk => "evaluated, not ok",
            Mark::Best => "the best (the map's other parameters)",
        }
    }
}

/// Draws a heatmap: the chart builder, the cells, the boundary line and the colour bar in the
/// order plotters' builder takes them (about 105 lines of one builder chain).
pub fn draw_heatmap<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, h: &Heatmap) -> DrawResult {
    root.fill(&WHITE).map_err(err)?;
    let (width, _) = root.dim_in_pixel();
    let (main, bar) = root.split_horizontally(width.saturating_sub(160));
    let nx = h.x_ticks.len().max(1);
    let ny = h.y_ticks.len().max(1);
    let mut chart = ChartBuilder::on(&main)
        .caption(&h.title, (FONT, 24))
        .margin(16)
        .x_label_area_size(60)
        .y_label_area_size(90)
        .build_cartesian_2d(-0.5..nx as f64 - 0.5, -0.5..ny as f64 - 0.5)
        .map_err(err)?;
    let tick = |ticks: &[String], v: f64| {
        let k = v.round();
        if (v - k).abs() < 1e-6 && k >= 0.0 && (k as usize) < ticks.len() {
            ticks[k as usize].clone()
        } else {
            String::new()
        }
    };
    let xt = |v: &f64| tick(&h.x_ticks, *v);
    let yt = |v: &f64| tick(&h.y_ticks, *v);
    chart
        .configure_mesh()
        .x_desc(&h.x_label)
        .y_desc(&h.y_label)
        .x_labels(nx)
        .y_labels(ny)
        .x_label_formatter(&xt)
        .y_label_formatter(&yt)
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 18))
        .disable_mesh()
        .draw()
        .map_err(err)?;
    let transform = |v: f64| if h.log { v.abs().log10() } else { v };
    let values: Vec<f64> = h
        .cells
        .iter()
        .filter_map(|c| c.value.map(transform))
        .filter(|v| v.is_finite())
        .collect();
    let (lo, hi) = values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let (lo, hi) = match h.range {
        Some((lo, hi)) => (transform(lo), transform(hi)),
        None if lo.is_finite() => (lo, hi),
        None => (0.0, 1.0),
    };
    chart
        .draw_series(h.cells.iter().map(|c| {
            let (x, y) = (c.x as f64, c.y as f64);
            let fill = match c.value.map(transform).filter(|v| v.is_finite()) {
                Some(v) if hi > lo => {
                    ViridisRGB::get_color_normalized(v.clamp(lo, hi), lo, hi).filled()
                }
                Some(_) => ViridisRGB::get_color(0.5).filled(),
                None => RGBColor(200, 200, 200).filled(),
            };
            Rectangle::new([(x - 0.5, y - 0.5), (x + 0.5, y + 0.5)], fill)
        }))
        .map_err(err)?;
    if h.cells.iter().any(|c| c.unstable) {
        chart
            .draw_series(h.cells.iter().filter(|c| c.unstable).flat_map(|c| {
                let (x, y) = (c.x as f64, c.y as f64);
                let style = RED.stroke_width(3);
                [
                    PathElement::new(vec![(x - 0.3, y - 0.3), (x + 0.3, y + 0.3)], style),
                    PathElement::new(vec![(x - 0.3, y + 0.3), (x + 0.3, y - 0.3)], style),
                ]
            }))
            .map_err(err)?
            .label("unstable run")
            .legend(|(x, y)| {
                PathElement::new(vec![(x, y - 5), (x + 10, y + 5)], RED.stroke_width(3))
            });
    }
    if let Some((label, line)) = &h.boundary {
        chart
            .draw_series(std::iter::once(PathElement::new(
                line.clone(),
                WHITE.stroke_width(4),
            )))
            .map_err(err)?;
        chart
            .draw_series(DashedLineSeries::new(
                line.clone(),
                10,
                6,
                BLACK.stroke_width(2),
            ))
            .map_err(err)?
            .label(label)
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], BLACK.stroke_width(2)));
    }
    for mark in Mark::ALL {
        let at: Vec<(f64, f64)> = h
            .points
            .iter()
            .filter(|p| p.mark == mark)
            .map(|p| (p.x, p.y))
            .collect();
        if at.is_empty() {
            continue;
        }
        let [(r0, s0), (r1, s1)] = mark.circles();
        let shape = move |c: (f64, f64)| {
            EmptyElement::at(c) + Circle::new((0, 0), r0, s0) + Circle::new((0, 0), r1, s1)
        };
        chart
            .draw_series(at.into_iter().map(shape))
            .map_err(err)?
            .label(mark.label())
            .legend(move |(x, y)| {
                EmptyElement::at((x + 6, y))
                    + Circle::new((0, 0), r0, s0)
                    + Circle::new((0, 0), r1, s1)
            });
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT, 14))
        .position(SeriesLabelPosition::UpperLeft)
        .draw()
        .map_err(err)?;
    colour_bar(&bar, &h.value_label, (lo, hi), h.log)?;
    root.present().map_err(err)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A log axis' tick reads as the value where it stands: decades as `1eN`, others to two
    /// significant digits (10^5.4 is 2.5e5, not the one digit's 3e5).
    #[test]
    fn log_ticks_read_as_their_values() {
        assert_eq!(log_tick(5.0), "1e5");
        assert_eq!(log_tick(-3.0), "1e-3");
        assert_eq!(log_tick(5.4), "2.5e5");
        assert_eq!(log_tick(5.5), "3.2e5");
        for v in [-2.7, 0.3, 5.4, 6.9] {
            let shown: f64 = log_tick(v).parse().unwrap();
            assert!((shown.log10() - v).abs() < 0.01, "{v}: {}", log_tick(v));
        }
    }
}
