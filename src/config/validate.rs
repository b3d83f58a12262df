//! Range checks of a resolved configuration. Each message names the parameter and what is valid.

use super::{CaseConfig, Config};
use crate::error::Result;
use crate::input_error;

/// Checks one value; `valid` describes the valid range for the message.
fn check(path: &str, value: f64, ok: bool, valid: &str) -> Result<()> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(input_error!(
            "parameter `{path}` = {value} is invalid: must be {valid}"
        ))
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
        let v = &self.viscosity;
        non_negative("viscosity.alpha", v.alpha)?;
        non_negative("viscosity.nu", v.nu)?;
        let n = &self.numerics;
        check(
            "numerics.cfl",
            n.cfl,
            n.cfl > 0.0 && n.cfl <= 1.0,
            "in (0, 1]",
        )?;
        positive("numerics.end_time", n.end_time)?;
        positive("numerics.coefh", n.coefh)?;
        check(
            "numerics.neighbour_skin",
            n.neighbour_skin,
            n.neighbour_skin > 0.0 && n.neighbour_skin <= 2.0,
            "in (0, 2] (units of h)",
        )?;
        positive("numerics.max_density_error", n.max_density_error)?;
        check(
            "numerics.min_dt_fraction",
            n.min_dt_fraction,
            n.min_dt_fraction >= 0.0 && n.min_dt_fraction < 1.0,
            "in [0, 1)",
        )?;
        let w = self.scoring.window_fraction;
        check(
            "scoring.window_fraction",
            w,
            w > 0.0 && w <= 1.0,
            "in (0, 1]",
        )?;
        positive("output.interval", self.output.interval)?;
        match &self.case {
            CaseConfig::Hydrostatic(c) => {
                positive("case.dp", c.dp)?;
                positive("case.height", c.height)?;
                positive("case.width", c.width)?;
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
                        "at least three neighbour cutoffs 3 (2h + skin) = {:.4} m for the periodic grid",
                        3.0 * cutoff
                    ),
                )?;
                let layers = c.wall_layers as f64;
                check("case.wall_layers", layers, layers >= 1.0, ">= 1")?;
                check(
                    "case.wall_layers",
                    layers,
                    layers * c.dp >= 2.0 * self.h() - 0.5 * c.dp,
                    &format!(
                        "enough to fill the kernel support under the fluid: at least {}",
                        ((2.0 * self.h() - 0.5 * c.dp) / c.dp).ceil()
                    ),
                )?;
            }
        }
        Ok(())
    }
}
