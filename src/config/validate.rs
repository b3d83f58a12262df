//! The checks of a resolved configuration: each parameter's own range (declared with it in
//! `params.rs`), then those that relate parameters to each other and to the case's geometry.
//! Each message names the parameter and what is valid.

use super::declaration::short;
use super::eos_models::EQUATIONS_OF_STATE;
use super::names::shown;
use super::types::{CaseConfig, Config, StartName};
use crate::error::Result;
use crate::input_error;

/// Checks one value; `valid` describes the valid range for the message.
fn check(path: &str, value: f64, ok: bool, valid: &str) -> Result<()> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(input_error!(
            "parameter `{path}` = {} is invalid: must be {valid}",
            short(value)
        ))
    }
}

fn non_negative(path: &str, v: f64) -> Result<()> {
    check(path, v, v >= 0.0, ">= 0")
}

impl Config {
    /// Checks every parameter: its own range, declared with it (`params.rs`), then the checks
    /// that relate parameters to each other and to the case's geometry.
    pub fn validate(&self) -> Result<()> {
        super::params::check_bounds(self)?;
        self.check_start()?;
        self.check_skin()?;
        self.check_dimensions()?;
        self.check_geometry()?;
        self.check_prune()?;
        self.check_particle_budget()
    }

    /// `scoring.prune`: each score one that can prune, at most once, its bound a finite number.
    fn check_prune(&self) -> Result<()> {
        let names: Vec<&str> = super::PRUNABLE.iter().map(|(name, _)| *name).collect();
        for (k, b) in self.scoring.prune.iter().enumerate() {
            let here = format!("scoring.prune[{k}]");
            if !names.contains(&b.score.as_str()) {
                return Err(input_error!(
                    "{here}: score `{}` cannot prune a run (its value can still fall, or is taken at the end); valid: {} (docs/pruning.md)",
                    shown(&b.score),
                    names.join(", ")
                ));
            }
            if self.scoring.prune[..k].iter().any(|o| o.score == b.score) {
                return Err(input_error!(
                    "{here}: score `{}` is bounded twice; give each score once",
                    b.score
                ));
            }
            check(&format!("{here}.bound"), b.bound, true, "a finite number")?;
        }
        Ok(())
    }

    /// `eos.start = equilibrium` only where the integral can hold the load from the start.
    fn check_start(&self) -> Result<()> {
        let e = &self.eos;
        if e.start == StartName::Equilibrium {
            // Where the integral law is eq. 20's alone, `R = p / K_i` is the equilibrium.
            if !e.model.entry().starts_at_equilibrium {
                let valid: Vec<String> = EQUATIONS_OF_STATE
                    .iter()
                    .filter(|m| m.starts_at_equilibrium)
                    .map(|m| format!("\"{}\"", m.name))
                    .collect();
                return Err(input_error!(
                    "parameter `eos.start` = \"equilibrium\" holds the hydrostatic pressure in PID's integral; `eos.model` = \"{}\" has none that starts so (valid: eos.model = {}, or eos.start = \"tait\")",
                    e.model.name(),
                    valid.join(" or ")
                ));
            }
            if let CaseConfig::Hydrostatic(c) = &self.case {
                if c.gravity_ramp != 0.0 {
                    return Err(input_error!(
                        "parameter `eos.start` = \"equilibrium\" starts the column loaded under full gravity; `case.gravity_ramp` = {} would ramp gravity in on top of it (valid: case.gravity_ramp = 0)",
                        c.gravity_ramp
                    ));
                }
            }
        }
        Ok(())
    }

    /// The largest Verlet skin between the smallest and 2 h.
    fn check_skin(&self) -> Result<()> {
        let n = &self.numerics;
        check(
            "numerics.max_neighbour_skin",
            n.max_neighbour_skin,
            n.max_neighbour_skin >= n.neighbour_skin && n.max_neighbour_skin <= 2.0,
            &format!(
                "between numerics.neighbour_skin = {} and 2 (units of h)",
                n.neighbour_skin
            ),
        )?;
        Ok(())
    }

    /// The case's geometry.
    fn check_geometry(&self) -> Result<()> {
        match &self.case {
            CaseConfig::Hydrostatic(c) => self.check_column(c),
            CaseConfig::Dambreak(c) => self.check_tank(c),
        }
    }

    /// The column: the spacing against its height, its periodic width (and depth in 3D)
    /// against three neighbour cutoffs, the wall layers.
    fn check_column(&self, c: &super::HydrostaticCase) -> Result<()> {
        let n = &self.numerics;
        check(
            "case.dp",
            c.dp,
            c.dp <= 0.5 * c.height,
            &format!("at most case.height / 2 = {} m", 0.5 * c.height),
        )?;
        check(
            "case.height",
            c.height,
            c.height >= 2.0 * c.dp,
            &format!("at least two particle spacings (2 dp = {})", 2.0 * c.dp),
        )?;
        let cutoff = (2.0 + n.neighbour_skin) * self.h();
        let width = (c.width / c.dp).round() * c.dp;
        check(
            "case.width",
            c.width,
            width >= 3.0 * cutoff,
            &format!(
                "at least three neighbour cutoffs 3 (2h + skin) = {:.4} m for the periodic grid (h = numerics.coefh sqrt(D) dp, numerics.coefh = {})",
                3.0 * cutoff,
                n.coefh
            ),
        )?;
        if self.case.dimensions() == 3 {
            let depth = (self.case.across() / c.dp).round() * c.dp;
            check(
                "case.depth",
                c.depth,
                depth >= 3.0 * cutoff,
                &format!(
                    "0 (the width) or at least three neighbour cutoffs 3 (2h + skin) = {:.4} m for the periodic grid",
                    3.0 * cutoff
                ),
            )?;
        }
        wall_layers(c.wall_layers, c.dp, self.h())?;
        Ok(())
    }

    /// The dam break: the spacing against the column, the column inside the tank, the width in
    /// 3D, the wall layers, the boxes, probes, gauges and field times.
    fn check_tank(&self, c: &super::DambreakCase) -> Result<()> {
        let smallest = c.column_width.min(c.column_height);
        check(
            "case.dp",
            c.dp,
            c.dp <= 0.5 * smallest,
            &format!(
                "at most half the column's smaller side, {} m",
                0.5 * smallest
            ),
        )?;
        check(
            "case.column_width",
            c.column_width,
            c.column_width <= c.tank_length && c.column_width >= 2.0 * c.dp,
            &format!("between 2 dp and case.tank_length = {} m", c.tank_length),
        )?;
        check(
            "case.column_height",
            c.column_height,
            c.column_height <= c.tank_height && c.column_height >= 2.0 * c.dp,
            &format!("between 2 dp and case.tank_height = {} m", c.tank_height),
        )?;
        if self.case.dimensions() == 3 {
            check(
                "case.tank_width",
                c.tank_width,
                c.tank_width >= 2.0 * c.dp,
                &format!(
                    "the tank's width across the flow in 3D, at least 2 dp = {} m",
                    2.0 * c.dp
                ),
            )?;
        }
        wall_layers(c.wall_layers, c.dp, self.h())?;
        let width = (self.case.dimensions() == 3).then_some(c.tank_width);
        check_boxes(c, width)?;
        check_probes(c, width, self.h())?;
        check_gauges(c, width)?;
        for &t in &c.field_times {
            check("case.field_times", t, t >= 0.0, "a list of times >= 0 (s)")?;
        }
        Ok(())
    }

    /// The particles the geometry asks for within `numerics.max_particles`, checked before
    /// anything is allocated.
    fn check_particle_budget(&self) -> Result<()> {
        let n = &self.numerics;
        let particles = self.case.estimated_particles();
        if particles > n.max_particles as f64 {
            let mut sizes: Vec<(&str, f64)> = match &self.case {
                CaseConfig::Hydrostatic(c) => {
                    vec![("dp", c.dp), ("width", c.width), ("height", c.height)]
                }
                CaseConfig::Dambreak(c) => vec![
                    ("dp", c.dp),
                    ("column_width", c.column_width),
                    ("column_height", c.column_height),
                    ("tank_length", c.tank_length),
                    ("tank_height", c.tank_height),
                ],
            };
            if self.case.dimensions() == 3 {
                sizes.push(match &self.case {
                    CaseConfig::Hydrostatic(_) => ("depth", self.case.across()),
                    CaseConfig::Dambreak(_) => ("tank_width", self.case.across()),
                });
                sizes.push(("dimensions", 3.0));
            }
            let sizes: Vec<String> = sizes
                .iter()
                .map(|(k, v)| format!("case.{k} = {}", short(*v)))
                .collect();
            return Err(input_error!(
                "the case's geometry ({}) asks for about {particles:.3e} particles, above numerics.max_particles = {} (about 300 bytes of memory each); raise numerics.max_particles to run it",
                sizes.join(", "),
                n.max_particles
            ));
        }
        Ok(())
    }
}

impl Config {
    /// `case.dimensions` is 2 or 3, and the keys of one dimension are not set on a case of the
    /// other: the across extent (`case.depth`, `case.tank_width`) only in 3D.
    fn check_dimensions(&self) -> Result<()> {
        let (dimensions, key, across) = match &self.case {
            CaseConfig::Hydrostatic(c) => (c.dimensions, "case.depth", c.depth),
            CaseConfig::Dambreak(c) => (c.dimensions, "case.tank_width", c.tank_width),
        };
        check(
            "case.dimensions",
            dimensions as f64,
            dimensions == 2 || dimensions == 3,
            "2 (the paper's) or 3",
        )?;
        if dimensions == 2 && across != 0.0 {
            return Err(input_error!(
                "parameter `{key}` = {across} is a 3D key (the extent across the flow), but case.dimensions = 2: set case.dimensions = 3, or leave {key} at 0"
            ));
        }
        non_negative(key, across)
    }
}

/// A probe's or gauge's name: 1 to [`super::MAX_NAME_LEN`] letters, digits or `_`, unique in
/// its list (it names a column of `timeseries.csv` and the files of its figures).
fn check_name<'a>(
    key: &str,
    what: &str,
    k: usize,
    name: &'a str,
    names: &mut std::collections::HashSet<&'a str>,
) -> Result<()> {
    if super::is_plain_name(name, false) && names.insert(name) {
        return Ok(());
    }
    Err(input_error!(
        "parameter `{key}`: {what} {} has name `{}` ({} characters); names must be unique, 1 to {} letters, digits or _",
        k + 1,
        super::shown(name),
        name.chars().count(),
        super::MAX_NAME_LEN
    ))
}

/// A position across the tank (`across`): only in 3D (`width` the tank's), within `[0, width]`;
/// `None` when absent (the middle plane).
fn check_across(key: &str, label: &str, across: Option<f64>, width: Option<f64>) -> Result<()> {
    match (across, width) {
        (None, _) => Ok(()),
        (Some(a), None) => Err(input_error!(
            "parameter `{key}`: {label} has `across = {a}`, a 3D key, but case.dimensions = 2: leave it out"
        )),
        (Some(a), Some(w)) if (0.0..=w).contains(&a) => Ok(()),
        (Some(a), Some(w)) => Err(input_error!(
            "parameter `{key}`: {label} has `across = {a}` m, outside the tank's width [0, {w}] m"
        )),
    }
}

/// Boxes lie in the tank (their tops may rise above its walls), each at least one spacing
/// thick, clear of the water column, with `across` given in 3D and absent in 2D.
fn check_boxes(c: &super::DambreakCase, width: Option<f64>) -> Result<()> {
    for (k, b) in c.boxes.iter().enumerate() {
        let label = format!("box {}", k + 1);
        let range = |axis: &str, [lo, hi]: [f64; 2], max: f64| {
            if lo.is_finite() && hi.is_finite() && lo >= 0.0 && hi <= max && hi - lo >= c.dp {
                Ok(())
            } else {
                Err(input_error!(
                    "parameter `case.boxes`: {label} has {axis} = [{lo}, {hi}] m, outside the tank [0, {max}] m or thinner than case.dp = {} m",
                    c.dp
                ))
            }
        };
        range("x", b.x, c.tank_length)?;
        range("y", b.y, f64::INFINITY)?;
        match (b.across, width) {
            (Some(across), Some(w)) => range("across", across, w)?,
            (None, Some(_)) => {
                return Err(input_error!(
                    "parameter `case.boxes`: {label} needs `across = [from, to]` (m) in 3D"
                ))
            }
            (Some(_), None) => {
                return Err(input_error!(
                    "parameter `case.boxes`: {label} has `across`, a 3D key, but case.dimensions = 2: leave it out"
                ))
            }
            (None, None) => {}
        }
        if b.x[0] < c.column_width && b.y[0] < c.column_height {
            return Err(input_error!(
                "parameter `case.boxes`: {label} at x = [{}, {}], y = [{}, {}] m overlaps the water column [0, {}] x [0, {}] m: move it past x = {} m",
                b.x[0], b.x[1], b.y[0], b.y[1], c.column_width, c.column_height, c.column_width
            ));
        }
    }
    Ok(())
}

/// Probes lie in the tank and outside every box (a probe on a box's face is outside), and so
/// does the point each samples (a smoothing length `h` off its face, along `face`): a face that
/// points out of the fluid would sample inside a wall or a box, where no fluid ever is.
fn check_probes(c: &super::DambreakCase, width: Option<f64>, h: f64) -> Result<()> {
    let mut names = std::collections::HashSet::new();
    for (k, probe) in c.probes.iter().enumerate() {
        check_name("case.probes", "probe", k, &probe.name, &mut names)?;
        let label = format!("probe `{}`", probe.name);
        let inside =
            (0.0..=c.tank_length).contains(&probe.x) && (0.0..=c.tank_height).contains(&probe.y);
        if !inside {
            return Err(input_error!(
                "parameter `case.probes`: {label} at ({}, {}) is outside the tank [0, {}] x [0, {}] m",
                probe.x, probe.y, c.tank_length, c.tank_height
            ));
        }
        check_across("case.probes", &label, probe.across, width)?;
        let across_face = matches!(
            probe.face,
            Some(super::Inward::MinusAcross | super::Inward::PlusAcross)
        );
        if across_face && width.is_none() {
            return Err(input_error!(
                "parameter `case.probes`: {label} has a face across (`-across` or `+across`), a 3D key, but case.dimensions = 2: use -x, +x, -y or +y"
            ));
        }
        let across = width.map(|w| probe.across.unwrap_or(0.5 * w));
        if let Some(b) = c
            .boxes
            .iter()
            .position(|b| b.contains(probe.x, probe.y, across))
        {
            return Err(input_error!(
                "parameter `case.probes`: {label} at ({}, {}) m lies inside box {}: put it on a face or in the fluid",
                probe.x, probe.y, b + 1
            ));
        }
        if let Some(face) = probe.face {
            check_sampled_in_fluid(c, width, h, &label, face, probe)?;
        }
    }
    Ok(())
}

/// The point a probe on a face samples lies in the tank and outside every box.
fn check_sampled_in_fluid(
    c: &super::DambreakCase,
    width: Option<f64>,
    h: f64,
    label: &str,
    face: super::Inward,
    probe: &super::Probe,
) -> Result<()> {
    let [x, y, across] = probe.sampled_at(c.middle_across(), h);
    let extents = [c.tank_length, c.tank_height, width.unwrap_or(f64::INFINITY)];
    let in_tank = [x, y, across]
        .iter()
        .zip(extents)
        .take(if width.is_some() { 3 } else { 2 })
        .all(|(&v, max)| (0.0..=max).contains(&v));
    let in_box = c
        .boxes
        .iter()
        .position(|b| b.contains(x, y, width.map(|_| across)));
    let place = match (in_tank, in_box) {
        (false, _) => "outside the tank, in a wall".to_string(),
        (true, Some(b)) => format!("inside box {}", b + 1),
        (true, None) => return Ok(()),
    };
    let at = if width.is_some() {
        format!("({x:.4}, {y:.4}, across {across:.4})")
    } else {
        format!("({x:.4}, {y:.4})")
    };
    Err(input_error!(
        "parameter `case.probes`: {label} on face `{}` samples h = {h:.4} m off its face, at {at} m, {place}, where it would read 0 for the whole run: `face` names the direction from the face into the fluid ({})",
        face.name(),
        super::Inward::ALL.map(super::Inward::name).join(", ")
    ))
}

/// Gauges stand in the tank and not over a box (their vertical line would cross it).
fn check_gauges(c: &super::DambreakCase, width: Option<f64>) -> Result<()> {
    let mut names = std::collections::HashSet::new();
    for (k, gauge) in c.gauges.iter().enumerate() {
        check_name("case.gauges", "gauge", k, &gauge.name, &mut names)?;
        let label = format!("gauge `{}`", gauge.name);
        if !(0.0..=c.tank_length).contains(&gauge.x) {
            return Err(input_error!(
                "parameter `case.gauges`: {label} at x = {} m is outside the tank [0, {}] m",
                gauge.x,
                c.tank_length
            ));
        }
        if gauge.x <= 0.0 || gauge.x >= c.tank_length {
            return Err(input_error!(
                "parameter `case.gauges`: {label} at x = {} m lies on a wall's face, where half its kernel is in the wall: put it inside the tank, 0 < x < {} m",
                gauge.x,
                c.tank_length
            ));
        }
        check_across("case.gauges", &label, gauge.across, width)?;
        if let (Some(a), Some(w)) = (gauge.across, width) {
            if a <= 0.0 || a >= w {
                return Err(input_error!(
                    "parameter `case.gauges`: {label} at across = {a} m lies on a side wall's face: put it inside the tank, 0 < across < {w} m"
                ));
            }
        }
        let across = width.map(|w| gauge.across.unwrap_or(0.5 * w));
        let over = |b: &super::Obstacle| {
            let within = |[lo, hi]: [f64; 2], v: f64| v > lo && v < hi;
            within(b.x, gauge.x) && across.is_none_or(|a| within(b.extent(2), a))
        };
        if let Some(b) = c.boxes.iter().position(over) {
            return Err(input_error!(
                "parameter `case.gauges`: {label} at x = {} m stands over box {}: its vertical line would cross the box",
                gauge.x, b + 1
            ));
        }
    }
    Ok(())
}

/// At least one wall layer, and at most as many as the kernel support can see (more would only
/// cost). Filling the support next to the fluid takes `ceil(2h/dp - 1/2)` layers (3 at coefh = 1);
/// fewer, as DualSPHysics' single layer, is allowed.
fn wall_layers(layers: i64, dp: f64, h: f64) -> Result<()> {
    let l = layers as f64;
    let most = ((2.0 * h - 0.5 * dp) / dp).ceil().max(1.0) + 2.0;
    check(
        "case.wall_layers",
        l,
        l >= 1.0 && l <= most,
        &format!("a whole number from 1 to {most} (3 fill the kernel support at coefh = 1)"),
    )
}

#[cfg(test)]
mod tests {
    use super::super::types::Inward;

    /// The face names the messages list are the ones a configuration writes.
    #[test]
    fn face_names_are_the_configurations() {
        for face in Inward::ALL {
            let written = toml::Value::try_from(face).unwrap();
            assert_eq!(written.as_str(), Some(face.name()));
        }
    }
}
