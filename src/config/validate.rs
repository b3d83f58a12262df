//! Range checks of a resolved configuration. Each message names the parameter and what is valid.

use super::{CaseConfig, Config, EosModel, StartName};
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

/// A number as written, or in scientific notation when that is long (1e300 has 301 digits).
fn short(v: f64) -> String {
    let plain = v.to_string();
    if plain.len() > 12 {
        format!("{v:e}")
    } else {
        plain
    }
}

fn positive(path: &str, v: f64) -> Result<()> {
    check(path, v, v > 0.0, "> 0")
}

fn non_negative(path: &str, v: f64) -> Result<()> {
    check(path, v, v >= 0.0, ">= 0")
}

impl Config {
    /// Checks every parameter's range and the case's geometry.
    pub fn validate(&self) -> Result<()> {
        let e = &self.eos;
        positive("eos.rho0", e.rho0)?;
        check("eos.gamma", e.gamma, e.gamma >= 1.0, ">= 1")?;
        non_negative("eos.ki_factor", e.ki_factor)?;
        non_negative("eos.kd_factor", e.kd_factor)?;
        positive("eos.clamp.limit", e.clamp.limit)?;
        check(
            "eos.conditional.threshold",
            e.conditional.threshold,
            (0.0..=1.0).contains(&e.conditional.threshold),
            "in [0, 1]",
        )?;
        check(
            "eos.conditional.release_rate",
            e.conditional.release_rate,
            (0.0..=1.0).contains(&e.conditional.release_rate),
            "in [0, 1] (units of c/h; a step is CFL h/c)",
        )?;
        check(
            "eos.leak.time",
            e.leak.time,
            e.leak.time >= 1.0,
            ">= 1 (units of h/c; a step is CFL h/c)",
        )?;
        non_negative("eos.schedule.exponent", e.schedule.exponent)?;
        if e.start == StartName::Equilibrium {
            if e.model != EosModel::Pid {
                return Err(input_error!(
                    "parameter `eos.start` = \"equilibrium\" holds the hydrostatic pressure in PID's integral; `eos.model` = \"{}\" has none that starts so (valid: eos.model = \"pid\", or eos.start = \"tait\")",
                    e.model.name()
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
        let t = &e.tuning;
        non_negative("eos.tuning.rate", t.rate)?;
        positive("eos.tuning.filter_time", t.filter_time)?;
        positive("eos.tuning.error_scale", t.error_scale)?;
        check(
            "eos.tuning.min",
            t.min,
            t.min > 0.0 && t.min <= 1.0,
            "in (0, 1]",
        )?;
        check("eos.tuning.max", t.max, t.max >= 1.0, ">= 1")?;
        let v = &self.viscosity;
        non_negative("viscosity.alpha", v.alpha)?;
        non_negative("viscosity.nu", v.nu)?;
        check(
            "density_diffusion.delta",
            self.density_diffusion.delta,
            (0.0..=1.0).contains(&self.density_diffusion.delta),
            "in [0, 1]",
        )?;
        let n = &self.numerics;
        check(
            "numerics.cfl",
            n.cfl,
            n.cfl > 0.0 && n.cfl <= 1.0,
            "in (0, 1]",
        )?;
        check(
            "numerics.diffusive_cfl",
            n.diffusive_cfl,
            (0.0..=1.0).contains(&n.diffusive_cfl),
            "in [0, 1] (0 switches the diffusive branch off)",
        )?;
        positive("numerics.end_time", n.end_time)?;
        non_negative("numerics.max_wall_s", n.max_wall_s)?;
        // Past a sensible kernel the smoothing length is what is wrong, not a width it outgrows.
        check(
            "numerics.coefh",
            n.coefh,
            n.coefh > 0.0 && n.coefh <= 4.0,
            "in (0, 4] (h = coefh sqrt(D) dp; 1 is the paper's)",
        )?;
        check(
            "numerics.neighbour_skin",
            n.neighbour_skin,
            n.neighbour_skin > 0.0 && n.neighbour_skin <= 2.0,
            "in (0, 2] (units of h)",
        )?;
        check(
            "numerics.max_neighbour_skin",
            n.max_neighbour_skin,
            n.max_neighbour_skin >= n.neighbour_skin && n.max_neighbour_skin <= 2.0,
            &format!(
                "between numerics.neighbour_skin = {} and 2 (units of h)",
                n.neighbour_skin
            ),
        )?;
        positive("numerics.max_density_error", n.max_density_error)?;
        check(
            "numerics.min_dt_fraction",
            n.min_dt_fraction,
            n.min_dt_fraction > 0.0 && n.min_dt_fraction < 1.0,
            "in (0, 1): a collapsing step must end the run",
        )?;
        let w = self.scoring.window_fraction;
        check(
            "scoring.window_fraction",
            w,
            w > 0.0 && w <= 1.0,
            "in (0, 1]",
        )?;
        positive("scoring.max_grid_noise", self.scoring.max_grid_noise)?;
        non_negative("scoring.noise_floor", self.scoring.noise_floor)?;
        positive("output.interval", self.output.interval)?;
        non_negative("output.vtk_interval", self.output.vtk_interval)?;
        self.check_dimensions()?;
        match &self.case {
            CaseConfig::Hydrostatic(c) => {
                positive("case.dp", c.dp)?;
                positive("case.height", c.height)?;
                positive("case.width", c.width)?;
                check(
                    "case.dp",
                    c.dp,
                    c.dp <= 0.5 * c.height,
                    &format!("at most case.height / 2 = {} m", 0.5 * c.height),
                )?;
                positive("case.c_factor", c.c_factor)?;
                non_negative("case.sound_speed", c.sound_speed)?;
                positive("case.gravity", c.gravity)?;
                non_negative("case.gravity_ramp", c.gravity_ramp)?;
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
            }
            CaseConfig::Dambreak(c) => {
                positive("case.dp", c.dp)?;
                positive("case.tank_length", c.tank_length)?;
                positive("case.tank_height", c.tank_height)?;
                positive("case.column_width", c.column_width)?;
                positive("case.column_height", c.column_height)?;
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
                positive("case.c_factor", c.c_factor)?;
                non_negative("case.sound_speed", c.sound_speed)?;
                positive("case.gravity", c.gravity)?;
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
                let mut names = std::collections::HashSet::new();
                for (k, probe) in c.probes.iter().enumerate() {
                    let valid_name = !probe.name.is_empty()
                        && probe
                            .name
                            .chars()
                            .all(|ch| ch.is_ascii_alphanumeric() || ch == '_');
                    if !valid_name || !names.insert(probe.name.as_str()) {
                        return Err(input_error!(
                            "parameter `case.probes`: probe {} has name `{}`; names must be unique, non-empty, letters, digits or _",
                            k + 1,
                            probe.name
                        ));
                    }
                    let inside = (0.0..=c.tank_length).contains(&probe.x)
                        && (0.0..=c.tank_height).contains(&probe.y);
                    if !inside {
                        return Err(input_error!(
                            "parameter `case.probes`: probe `{}` at ({}, {}) is outside the tank [0, {}] x [0, {}] m",
                            probe.name, probe.x, probe.y, c.tank_length, c.tank_height
                        ));
                    }
                }
                for &t in &c.field_times {
                    check("case.field_times", t, t >= 0.0, "a list of times >= 0 (s)")?;
                }
            }
        }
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
