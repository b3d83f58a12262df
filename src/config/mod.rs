//! The run configuration: every parameter of one run, addressed by dotted paths
//! (`eos.ki_factor`, `case.dp`, `numerics.end_time`, ...).
//!
//! A configuration is resolved in one way for the command line and for studies alike
//! ([`Config::resolve`]): the chosen case's defaults, then `path = value` settings in order, then
//! deserialisation into the typed structs below (unknown keys refused) and range validation.
//! Every error names the parameter and what would be valid.

pub mod compare;
pub mod declaration;
pub mod eos_models;
pub mod params;
mod paths;
mod physics;
mod validate;

use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::sph::Integrator;

pub use declaration::Param;
pub use eos_models::{
    ClampConfig, ConditionalConfig, EosModel, LeakConfig, ScheduleConfig, TuningConfig, EOS_NAMES,
};
pub use params::{param_of, params};
pub use paths::{leaf_paths, parse_setting, Setting};

/// The fully resolved configuration of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    pub case: CaseConfig,
    pub eos: EosConfig,
    pub viscosity: ViscosityConfig,
    pub density_diffusion: DensityDiffusionConfig,
    pub numerics: NumericsConfig,
    pub scoring: ScoringConfig,
    pub output: OutputConfig,
}

/// Density diffusion in the continuity equation (`density_diffusion.model`), core/src/diffusion.rs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DensityDiffusionConfig {
    pub model: DensityDiffusionModel,
    /// The coefficient delta (-).
    pub delta: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DensityDiffusionModel {
    None,
    Molteni,
    Fourtakas,
}

pub const DENSITY_DIFFUSION_NAMES: &[&str] = &["none", "molteni", "fourtakas"];

/// The test case and its geometry (`case.name` selects it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "name", rename_all = "lowercase")]
pub enum CaseConfig {
    Hydrostatic(HydrostaticCase),
    Dambreak(DambreakCase),
}

/// Keys added since results were first committed, with their default: `(section, key,
/// default)`; [`Config::run_id`] leaves them out at their default.
/// The default is the key's TOML text (`"tait"` with its quotes, `2`, `0.0`).
const ADDED_KEYS: &[(&str, &str, &str)] = &[
    ("eos", "start", "\"tait\""),
    ("output", "vtk_format", "\"binary\""),
    ("case", "dimensions", "2"),
    ("case", "depth", "0.0"),
    ("case", "tank_width", "0.0"),
    ("case", "boxes", "[]"),
    ("case", "gauges", "[]"),
    ("scoring", "prune", "[]"),
];

/// The names of all cases, for messages and `pidsph list`: the two cases and the shipped
/// configurations of them (`lobovsky`, the dam break in the tank of Lobovsky et al. 2014;
/// `spheric2`, SPHERIC validation test 2, the 3D dam break on a box of Kleefsman et al. 2005).
pub const CASE_NAMES: &[&str] = &["hydrostatic", "dambreak", "lobovsky", "spheric2"];

/// The dam break of Lobovsky et al. (2014, J. Fluids Struct. 48, 407-434) in 2D: tank 1.61 m
/// long (walls 0.8 m high), water column 0.6 m wide and 0.3 m high (H = 300 mm), 20,000 fluid
/// particles at dp = 3 mm, c = 25 m/s (`c_factor` 14.57 of `sqrt(g H)`), 0.6 s, the
/// pressure sampled every millisecond at the centres of the experiment's sensors 1-4 on the
/// downstream wall, 3, 15, 30 and 80 mm above the floor (as used by tinySPH,
/// github.com/tomashalada/tinySPH, cases/dambreak2D_withBI/geometryLR/parameters.hpp).
fn lobovsky(mut config: Config) -> Config {
    use lobovsky_tank as tank;
    if let CaseConfig::Dambreak(case) = &mut config.case {
        case.tank_length = tank::LENGTH;
        case.tank_height = tank::WALL_HEIGHT;
        case.column_width = tank::COLUMN_WIDTH;
        case.column_height = tank::COLUMN_HEIGHT;
        case.dp = 0.003;
        case.c_factor = 14.57;
        case.probes = tank::SENSORS
            .into_iter()
            .map(|(name, y)| Probe {
                name: name.into(),
                x: tank::LENGTH,
                y,
                across: None,
                face: None,
            })
            .collect();
        case.field_times = vec![0.3];
    }
    config.numerics.end_time = 0.6;
    config.output.interval = 0.001;
    config
}

/// The tank of Lobovsky et al. (2014) (m), in one place: the shipped configuration builds it,
/// and `cases::lobovsky` recognises a dam break as this experiment by its proportions.
pub mod lobovsky_tank {
    /// From the upstream wall to the downstream one.
    pub const LENGTH: f64 = 1.61;
    /// The walls' height.
    pub const WALL_HEIGHT: f64 = 0.8;
    /// The water column's width and height (H).
    pub const COLUMN_WIDTH: f64 = 0.6;
    pub const COLUMN_HEIGHT: f64 = 0.3;
    /// The centres of sensors 1-4 on the downstream wall, above the floor.
    pub const SENSORS: [(&str, f64); 4] =
        [("s1", 0.003), ("s2", 0.015), ("s3", 0.03), ("s4", 0.08)];
}

/// SPHERIC validation test 2 (Kleefsman et al. 2005, J. Comput. Phys. 206, 363-393; the
/// SPHERIC test-case document of Issa and Violeau, 2006): the MARIN dam break in 3D, a tank
/// 3.22 m long, 1.0 m wide and 1.0 m high, a water column 1.228 m long and 0.55 m high across
/// its width, a box 0.161 x 0.403 x 0.161 m on the floor downstream, dp = 0.02 m (85,400 fluid
/// particles), c = 10 sqrt(g H) = 23.2 m/s, 6 s, sampled every millisecond. Positions are the
/// experiment's mirrored so that the column stands against the upstream wall: `x` here is
/// 3.22 m less the experiment's. The probe `p1` on the box's front face 0.021 m up, on its
/// centre line across (the drawing puts it 0.176 m from a side, 0.025 m off the centre),
/// sampled `h` off the face in the fluid (`face = "-x"`), and
/// the gauge `h2` 0.992 m from the wall behind the box, on the tank's centre line.
fn spheric2(mut config: Config) -> Config {
    // The experiment's x of a point, mirrored onto this tank's (3.22 m long).
    let mirrored = |x: f64| 3.22 - x;
    if let CaseConfig::Dambreak(case) = &mut config.case {
        case.dimensions = 3;
        case.tank_length = 3.22;
        case.tank_width = 1.0;
        case.tank_height = 1.0;
        case.column_width = 1.228;
        case.column_height = 0.55;
        case.dp = 0.02;
        case.c_factor = 10.0;
        case.boxes = vec![Obstacle {
            x: [mirrored(0.8245), mirrored(0.6635)],
            y: [0.0, 0.161],
            across: Some([0.295, 0.698]),
        }];
        case.probes = vec![Probe {
            name: "p1".into(),
            x: mirrored(0.8245),
            y: 0.021,
            across: Some(0.5 * (0.295 + 0.698)),
            face: Some(Inward::MinusX),
        }];
        case.gauges = vec![Gauge {
            name: "h2".into(),
            x: mirrored(0.992),
            across: Some(0.5),
        }];
        case.field_times = vec![0.5];
    }
    config.numerics.end_time = 6.0;
    config.output.interval = 0.001;
    config
}

impl CaseConfig {
    pub fn name(&self) -> &'static str {
        match self {
            CaseConfig::Hydrostatic(_) => "hydrostatic",
            CaseConfig::Dambreak(_) => "dambreak",
        }
    }

    /// Particle spacing dp (m).
    pub fn dp(&self) -> f64 {
        match self {
            CaseConfig::Hydrostatic(c) => c.dp,
            CaseConfig::Dambreak(c) => c.dp,
        }
    }

    /// Dimensions of the run (`case.dimensions`: 2 or 3; validation refuses any other).
    pub fn dimensions(&self) -> usize {
        let d = match self {
            CaseConfig::Hydrostatic(c) => c.dimensions,
            CaseConfig::Dambreak(c) => c.dimensions,
        };
        if d == 3 {
            3
        } else {
            2
        }
    }

    /// The extent across (along y) of a 3D run (m): the column's depth (its width when 0), the
    /// tank's width; 0 in 2D.
    pub fn across(&self) -> f64 {
        match self {
            _ if self.dimensions() == 2 => 0.0,
            CaseConfig::Hydrostatic(c) if c.depth > 0.0 => c.depth,
            CaseConfig::Hydrostatic(c) => c.width,
            CaseConfig::Dambreak(c) => c.tank_width,
        }
    }

    /// The number of particles (fluid and wall) the case's builder makes, from its geometry
    /// alone, in floating point (so an absurd size cannot overflow): the lattice counts of
    /// `cases::hydrostatic::build` and `cases::dambreak::build`.
    pub fn estimated_particles(&self) -> f64 {
        let cells = |length: f64, dp: f64| (length / dp).round().max(1.0);
        let three = self.dimensions() == 3;
        match self {
            CaseConfig::Hydrostatic(c) => {
                // Periodic across: the section is a row (2D) or a rectangle (3D) of cells.
                let section = cells(c.width, c.dp)
                    * if three {
                        cells(self.across(), c.dp)
                    } else {
                        1.0
                    };
                let layers = match c.bottom {
                    BottomName::Walls => c.wall_layers as f64,
                    BottomName::Mirror => 0.0,
                };
                section * (cells(c.height, c.dp) + layers)
            }
            CaseConfig::Dambreak(c) => {
                let layers = c.wall_layers as f64;
                let (nx, nz) = (
                    (c.tank_length / c.dp).round(),
                    (c.tank_height / c.dp).round(),
                );
                let fluid = cells(c.column_width, c.dp) * cells(c.column_height, c.dp);
                let boxes: f64 = c
                    .boxes
                    .iter()
                    .map(|b| b.cells(c.dp, three).iter().product::<f64>())
                    .sum();
                boxes
                    + if three {
                        // The tank closed by walls on all four sides; the column spans the width.
                        let ny = cells(c.tank_width, c.dp);
                        let (outer_x, outer_y) = (nx + 2.0 * layers, ny + 2.0 * layers);
                        let bottom = layers * outer_x * outer_y;
                        let sides = layers * nz * (2.0 * outer_x + 2.0 * ny);
                        fluid * ny + bottom + sides
                    } else {
                        let bottom = layers * (nx + 2.0 * layers);
                        let sides = 2.0 * layers * nz;
                        fluid + bottom + sides
                    }
            }
        }
    }
}

/// 2D dam break (paper section 4.2, Fig. 4-8), after DualSPHysics' `CaseDambreakVal2D`: a water
/// column against the left wall of an open tank, released at t = 0.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DambreakCase {
    /// Inner length of the tank (m).
    pub tank_length: f64,
    /// Height of the tank walls (m).
    pub tank_height: f64,
    /// Width a of the water column (m).
    pub column_width: f64,
    /// Height of the water column (m).
    pub column_height: f64,
    /// Particle spacing dp (m).
    pub dp: f64,
    /// Speed of sound as a multiple of `sqrt(g column_height)`.
    pub c_factor: f64,
    /// Absolute speed of sound (m/s); 0 means `c_factor sqrt(g column_height)`.
    pub sound_speed: f64,
    /// Gravitational acceleration (m/s^2), downwards.
    pub gravity: f64,
    /// Layers of wall particles.
    pub wall_layers: i64,
    /// Dimensions of the run: 2 (the paper's) or 3.
    pub dimensions: i64,
    /// Inner width of the tank across the flow in 3D (m), the column spanning it; 0 in 2D.
    pub tank_width: f64,
    /// Pressure probes, kernel-interpolated from the fluid (in 3D at `across`, by default on
    /// the tank's middle plane).
    pub probes: Vec<Probe>,
    /// Water-height gauges: the free surface's height over a vertical line.
    #[serde(default)]
    pub gauges: Vec<Gauge>,
    /// Obstacles of wall particles standing in the tank.
    #[serde(default)]
    pub boxes: Vec<Obstacle>,
    /// Times at which particle fields are written (s).
    pub field_times: Vec<f64>,
}

/// A pressure probe at a point (m): `x` along the tank, `y` up, and in 3D `across` (the
/// particles' y; the tank's middle plane when absent).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Probe {
    pub name: String,
    pub x: f64,
    pub y: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub across: Option<f64>,
    /// A probe on a face of a wall or box: the direction from the face into the fluid. The
    /// pressure is then sampled a smoothing length `h` that way, in the first layers of fluid
    /// (a DBC wall holds the fluid about 1.5 dp off its face, where a point on the face sees
    /// too little fluid in a corner).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub face: Option<Inward>,
}

impl Probe {
    /// Where the probe samples, in the case's axes (x along, y up, across; m): its point, across
    /// at `middle` unless given, and on a face a smoothing length `h` into the fluid, where the
    /// fluid a dynamic boundary holds about 1.5 dp off its face is.
    pub fn sampled_at(&self, middle: f64, h: f64) -> [f64; 3] {
        let mut r = [self.x, self.y, self.across.unwrap_or(middle)];
        if let Some((axis, sign)) = self.face.map(Inward::axis_and_sign) {
            r[axis] += sign * h;
        }
        r
    }
}

/// The direction from a face into the fluid, along a case axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Inward {
    #[serde(rename = "-x")]
    MinusX,
    #[serde(rename = "+x")]
    PlusX,
    #[serde(rename = "+y")]
    PlusY,
    #[serde(rename = "-y")]
    MinusY,
    #[serde(rename = "-across")]
    MinusAcross,
    #[serde(rename = "+across")]
    PlusAcross,
}

impl Inward {
    /// Every face direction, in the order the documentation lists them.
    pub const ALL: [Inward; 6] = [
        Inward::MinusX,
        Inward::PlusX,
        Inward::MinusY,
        Inward::PlusY,
        Inward::MinusAcross,
        Inward::PlusAcross,
    ];

    /// The name a configuration gives it (`-x`, `+across`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Inward::MinusX => "-x",
            Inward::PlusX => "+x",
            Inward::PlusY => "+y",
            Inward::MinusY => "-y",
            Inward::MinusAcross => "-across",
            Inward::PlusAcross => "+across",
        }
    }

    /// The case axis (0: x, 1: y up, 2: across) and the sign of the direction.
    pub fn axis_and_sign(self) -> (usize, f64) {
        match self {
            Inward::MinusX => (0, -1.0),
            Inward::PlusX => (0, 1.0),
            Inward::PlusY => (1, 1.0),
            Inward::MinusY => (1, -1.0),
            Inward::MinusAcross => (2, -1.0),
            Inward::PlusAcross => (2, 1.0),
        }
    }
}

impl DambreakCase {
    /// The middle plane across the tank (m, 3D), where probes and gauges stand unless given:
    /// half the tank's whole cells across.
    pub fn middle_across(&self) -> f64 {
        0.5 * (self.tank_width / self.dp).round().max(1.0) * self.dp
    }
}

/// A water-height gauge over the vertical line at `x` along the tank and, in 3D, `across`
/// (the middle plane when absent), m.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gauge {
    pub name: String,
    pub x: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub across: Option<f64>,
}

/// A box of wall particles, its extents `[from, to]` (m): `x` along the tank, `y` up, and in
/// 3D `across` (required there).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Obstacle {
    pub x: [f64; 2],
    pub y: [f64; 2],
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub across: Option<[f64; 2]>,
}

impl Obstacle {
    /// The box's extent along the case axis `axis` (0: x, 1: y up, 2: across; `[0, 0]` across
    /// in 2D).
    pub fn extent(&self, axis: usize) -> [f64; 2] {
        match axis {
            0 => self.x,
            1 => self.y,
            _ => self.across.unwrap_or([0.0, 0.0]),
        }
    }

    /// Whether the point `(x, y, across)` lies strictly inside the box (in 2D `across` is
    /// ignored).
    pub fn contains(&self, x: f64, y: f64, across: Option<f64>) -> bool {
        let within = |[lo, hi]: [f64; 2], v: f64| v > lo && v < hi;
        within(self.x, x)
            && within(self.y, y)
            && match (self.across, across) {
                (Some(range), Some(v)) => within(range, v),
                _ => true,
            }
    }

    /// The number of particles of its lattice along each case axis: the extent over dp,
    /// rounded, at least one.
    pub fn cells(&self, dp: f64, three: bool) -> [f64; 3] {
        let n = |[lo, hi]: [f64; 2]| ((hi - lo) / dp).round().max(1.0);
        [
            n(self.x),
            n(self.y),
            if three { n(self.extent(2)) } else { 1.0 },
        ]
    }
}

/// Hydrostatic column: periodic sides, solid bottom (paper section 4.1, Fig. 1-3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HydrostaticCase {
    /// Fluid height H (m).
    pub height: f64,
    /// Periodic width W (m).
    pub width: f64,
    /// Particle spacing dp (m).
    pub dp: f64,
    /// Speed of sound as a multiple of `sqrt(g H)`.
    pub c_factor: f64,
    /// Absolute speed of sound (m/s); 0 means `c_factor sqrt(g H)`.
    pub sound_speed: f64,
    /// Gravitational acceleration (m/s^2), downwards.
    pub gravity: f64,
    /// Time over which gravity ramps in (s); 0 switches it on at once.
    pub gravity_ramp: f64,
    /// Layers of wall particles under the fluid (`bottom = "walls"`).
    pub wall_layers: i64,
    /// What the column stands on.
    pub bottom: BottomName,
    /// Dimensions of the run: 2 (the paper's) or 3.
    pub dimensions: i64,
    /// Periodic depth of the column in 3D (m, along y); 0: the width (a square section) in 3D,
    /// and 0 in 2D.
    pub depth: f64,
}

/// `case.bottom` of the hydrostatic column.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BottomName {
    /// `case.wall_layers` rows of dynamic boundary particles (core/src/boundary.rs).
    Walls,
    /// The paper's symmetric boundary: mirrored ghosts of the fluid (core/src/forces.rs, `ghosts`).
    Mirror,
}

/// Equation of state (`eos.model`) and its parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EosConfig {
    pub model: EosModel,
    /// Reference density rho0 (kg/m^3).
    pub rho0: f64,
    /// Tait exponent gamma (-).
    pub gamma: f64,
    /// `K_i` as a multiple of the paper's `1e-3 c^3 / h` (eq. 18).
    pub ki_factor: f64,
    /// `K_d` as a multiple of the paper's `c h` (eq. 18).
    pub kd_factor: f64,
    /// What the two factors multiply ([`Config::gains`]).
    pub gain_scaling: GainScaling,
    /// The pressure law of the wall particles ([`crate::sph::WallPressure`]).
    pub walls: WallsName,
    /// The initial state of a loaded fluid ([`StartName`]).
    #[serde(default)]
    pub start: StartName,
    /// `pid-clamped`: anti-windup bound.
    pub clamp: ClampConfig,
    /// `pid-conditional`: integration only with a complete kernel support.
    pub conditional: ConditionalConfig,
    /// `pid-leaky`: forgetting integral.
    pub leak: LeakConfig,
    /// `pid-scheduled`: gains weighted by kernel completeness.
    pub schedule: ScheduleConfig,
    /// `pid-self-tuning`: adaptation law of the integral gain.
    pub tuning: TuningConfig,
}

/// What `eos.ki_factor` and `eos.kd_factor` multiply (`eos.gain_scaling`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GainScaling {
    /// The paper's eq. 18: `1e-3 c^3 / h` and `c h`.
    Paper,
    /// `K_d = f_d c h`, `K_i = f_i K_d c^2 k^2` (a fraction of the lowest mode's stability limit).
    Critical,
    /// Eq. 18 with `h` replaced by the body's length over 50: independent of the resolution.
    Body,
}

pub const GAIN_SCALING_NAMES: &[&str] = &["paper", "critical", "body"];

/// `eos.start`: how a fluid under its own weight starts.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StartName {
    /// Tait's density of the hydrostatic pressure, the integral zero (the paper's start); the
    /// hydrostatic column starts at `rho0` and ramps gravity in instead.
    #[default]
    Tait,
    /// PID's own equilibrium: density `rho0`, the integral holding the hydrostatic pressure,
    /// `R = rho0 g (H - y) / K_i`, under full gravity from t = 0 (`eos.model = pid` only).
    Equilibrium,
}

/// `eos.walls`: the pressure law of the wall particles (core/src/boundary.rs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum WallsName {
    Tait,
    Eos,
    EosUnfloored,
}

impl WallsName {
    pub fn model(self) -> crate::sph::WallPressure {
        match self {
            WallsName::Tait => crate::sph::WallPressure::Tait,
            WallsName::Eos => crate::sph::WallPressure::Eos,
            WallsName::EosUnfloored => crate::sph::WallPressure::EosUnfloored,
        }
    }
}

/// Viscosity model (`viscosity.model`) and its parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ViscosityConfig {
    pub model: ViscosityModel,
    /// Artificial viscosity coefficient alpha (-).
    pub alpha: f64,
    /// Kinematic viscosity nu of the laminar model (m^2/s).
    pub nu: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ViscosityModel {
    None,
    Artificial,
    Laminar,
}

pub const VISCOSITY_NAMES: &[&str] = &["none", "artificial", "laminar"];

/// Numerical parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NumericsConfig {
    pub integrator: IntegratorName,
    /// Which `drho/dt` the PID derivative term uses.
    pub density_rate: DensityRateName,
    /// CFL number of eq. 12.
    pub cfl: f64,
    /// Fraction of the derived stability bound of the derivative term and viscosity allowed by
    /// the time step's diffusive branch (our extension of eq. 12); 0 switches it off.
    pub diffusive_cfl: f64,
    /// Simulated time (s).
    pub end_time: f64,
    /// `h = coefh sqrt(D) dp`.
    pub coefh: f64,
    /// Smallest Verlet-list skin of a pair of fluid particles in units of h (each particle's
    /// share is half of it at least).
    pub neighbour_skin: f64,
    /// Largest Verlet-list skin of a pair in units of h.
    pub max_neighbour_skin: f64,
    /// Stop after this many steps (0: no limit); for smoke runs.
    pub max_steps: u64,
    /// A run is unstable once `max_i |rho_i/rho0 - 1|` exceeds this.
    pub max_density_error: f64,
    /// A run is unstable once dt falls below this fraction of `CFL h / c`.
    pub min_dt_fraction: f64,
    /// A run ends as `timeout` after this many seconds of wall-clock time (0: no limit).
    pub max_wall_s: f64,
    /// The most particles a case may build (refused before anything is allocated).
    pub max_particles: u64,
    /// What `auto` took and why, kept from [`Config::resolve`] for the run's messages (not
    /// part of the configuration: `integrator` names the scheme taken).
    #[serde(skip)]
    pub integrator_note: Option<String>,
}

/// `numerics.integrator`: a scheme of the core's list by name (`Integrator::NAMES`), or `auto`
/// (the default), which [`Config::resolve`] replaces with the cheapest scheme inside its
/// stability limits at the run's settings ([`crate::sph::integrator_choice`]). Written as its
/// name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IntegratorName {
    Auto,
    Scheme(Integrator),
}

impl IntegratorName {
    /// Its spelling in a configuration.
    pub fn name(self) -> &'static str {
        match self {
            IntegratorName::Auto => "auto",
            IntegratorName::Scheme(integrator) => integrator.name(),
        }
    }
}

impl Serialize for IntegratorName {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> Deserialize<'de> for IntegratorName {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let name = String::deserialize(d)?;
        match name.as_str() {
            "auto" => Ok(IntegratorName::Auto),
            _ => Integrator::named(&name)
                .map(IntegratorName::Scheme)
                .ok_or_else(|| serde::de::Error::unknown_variant(&name, INTEGRATOR_NAMES)),
        }
    }
}

/// The values of `numerics.integrator`: `auto`, then the core's schemes in their list's order.
pub const INTEGRATOR_NAMES: &[&str] = &integrator_names::<{ Integrator::NAMES.len() + 1 }>();

const fn integrator_names<const N: usize>() -> [&'static str; N] {
    let mut out = ["auto"; N];
    let mut i = 1;
    while i < N {
        out[i] = Integrator::NAMES[i - 1];
        i += 1;
    }
    out
}

/// The density rate in the PID derivative term: of the previous force evaluation (`previous`,
/// the default: half a step old in the symplectic scheme, a whole step in the paper's, one fused pass, so PID costs what
/// Tait costs, as the paper states) or of the same evaluation (`current`: a density pass before
/// the force pass, about 30% more per step). Both damp an acoustic mode at the linear rate
/// `K_d k^2 / 2` (tested) and give the same hydrostatic and dam-break scores to a few percent.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DensityRateName {
    Current,
    Previous,
}

/// How a run is scored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScoringConfig {
    /// The scoring window: this last fraction of the simulated time.
    pub window_fraction: f64,
    /// A run is `noisy` when its window's `grid_noise` exceeds this ...
    pub max_grid_noise: f64,
    /// ... and its window's `div_rms` exceeds this many `U / h` (`U = sqrt(g H)`).
    pub noise_floor: f64,
    /// Bounds on scores whose final value the run so far already bounds from below
    /// ([`PRUNABLE`]): the run stops as `pruned` once one is broken for good.
    #[serde(default)]
    pub prune: Vec<PruneBound>,
}

/// The scores a run can be stopped on before its end (`scoring.prune`), each with why the run so
/// far bounds its final value from below (`scores::WindowStats::floor`). The others cannot prune: a
/// signed mean or a spread (`mean_density_offset`, `density_oscillation`) and a ratio
/// (`grid_noise`) can still fall; the pressure noise, the case's and the experiment's scores
/// are taken at the end or from the whole history (docs/pruning.md).
pub const PRUNABLE: &[(&str, &str)] = &[
    (
        "density_error_run",
        "a time average of a non-negative error over the whole run: at least the sum so far over the longest the run can last",
    ),
    (
        "density_error_compression",
        "the same, of the compression alone",
    ),
    (
        "density_error_expansion",
        "the same, of the expansion alone",
    ),
    (
        "density_error_mean",
        "a time average of a non-negative error over the scoring window: at least the window's sum so far over the longest the window can last",
    ),
    ("div_rms", "the same, of the divergence's RMS"),
    (
        "density_error_max",
        "the largest over the scoring window: at least the largest so far, once the window has begun",
    ),
    ("particles_left", "a count that only grows: at least the count so far"),
];

/// A bound a run is stopped at (`scoring.prune`): `score` at most `bound`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PruneBound {
    pub score: String,
    pub bound: f64,
}

/// What a run writes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputConfig {
    /// Interval between rows of `timeseries.csv` (s).
    pub interval: f64,
    /// Interval between VTK particle snapshots (s); 0 switches them off.
    pub vtk_interval: f64,
    /// How the snapshots store their arrays ([`VtkFormat`]).
    #[serde(default)]
    pub vtk_format: VtkFormat,
}

/// `output.vtk_format`: how a `.vtu` snapshot stores its arrays.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum VtkFormat {
    /// Raw little-endian bytes appended after the XML (`<AppendedData encoding="raw">`), as
    /// ParaView writes them: 94 bytes a particle, 0.55 of the ASCII size once the flow moves (docs/output.md).
    #[default]
    Binary,
    /// Every value as text (shortest round-trip form): readable, about twice as large.
    Ascii,
}

/// Whether `text` has the form of a run id ([`Config::run_id`]: 16 lower-case hex digits).
pub fn is_run_id(text: &str) -> bool {
    text.len() == 16
        && text
            .bytes()
            .all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b))
}

/// FNV-1a hash of a text as 16 hex digits: stable across runs, platforms and versions.
pub fn fnv_hex(text: &str) -> String {
    let mut hash: u64 = 0xcbf29ce484222325;
    for b in text.bytes() {
        hash ^= b as u64;
        hash = hash.wrapping_mul(0x100000001b3);
    }
    format!("{hash:016x}")
}

/// Where a type error inside the `case` section is: its parameter path, the entry it is in
/// when it is inside a list (`probe `p1``, `box 2`), and the entry's own message.
struct CaseError {
    path: String,
    entry: Option<String>,
    message: Option<String>,
}

/// Finds a type error inside the `case` section. serde buffers the section to read its `name`
/// tag, which loses the spans, so the section is read again as its concrete struct; an error
/// inside an entry of a list (`case.probes`, `case.boxes`, `case.gauges`) is found by reading
/// each entry alone, and named by its index, its name and the field.
fn case_error(table: &toml::Table) -> Option<CaseError> {
    let mut case = table.get("case")?.as_table()?.clone();
    let name = case.remove("name")?;
    let text = toml::to_string(&case).ok()?;
    let error = match name.as_str()? {
        "hydrostatic" => toml::from_str::<HydrostaticCase>(&text).err(),
        "dambreak" => {
            if let Some(found) = list_entry_error(&case) {
                return Some(found);
            }
            toml::from_str::<DambreakCase>(&text).err()
        }
        _ => None,
    }?;
    let key = error
        .span()
        .and_then(|span| paths::path_at(&text, span.start))?;
    // In a list of numbers (`case.field_times`), the first entry that is not one.
    let not_a_number = case
        .get(&key)
        .and_then(toml::Value::as_array)
        .and_then(|list| {
            list.iter()
                .position(|v| !matches!(v, toml::Value::Float(_) | toml::Value::Integer(_)))
        });
    Some(CaseError {
        path: match not_a_number {
            Some(i) => format!("case.{key}[{i}]"),
            None => format!("case.{key}"),
        },
        entry: None,
        message: None,
    })
}

/// The first entry of a dam break's lists that does not read as its type.
fn list_entry_error(case: &toml::Table) -> Option<CaseError> {
    /// The field at fault (`None`: a missing field or not a table) and the message.
    fn entry_error<T: serde::de::DeserializeOwned>(
        entry: &toml::Value,
    ) -> Option<(Option<String>, String)> {
        let Some(table) = entry.as_table() else {
            return Some((
                None,
                format!("expected a table of the entry's keys ({{ x = ..., ... }}), got {entry}"),
            ));
        };
        let text = toml::to_string(table).ok()?;
        let error = toml::from_str::<T>(&text).err()?;
        let message = error.message().trim().to_string();
        // A missing field's span is the whole entry's, not a field's.
        let field = error
            .span()
            .filter(|_| !message.starts_with("missing field"))
            .and_then(|span| paths::path_at(&text, span.start));
        Some((field, message))
    }
    for (key, what) in [("probes", "probe"), ("boxes", "box"), ("gauges", "gauge")] {
        let Some(entries) = case.get(key).and_then(toml::Value::as_array) else {
            continue;
        };
        for (i, entry) in entries.iter().enumerate() {
            let error = match key {
                "probes" => entry_error::<Probe>(entry),
                "boxes" => entry_error::<Obstacle>(entry),
                _ => entry_error::<Gauge>(entry),
            };
            let Some((field, message)) = error else {
                continue;
            };
            let label = match entry.get("name").and_then(toml::Value::as_str) {
                Some(name) => format!("{what} `{}`", shown(name)),
                None => format!("{what} {}", i + 1),
            };
            let path = match field {
                Some(field) => format!("case.{key}[{i}].{field}"),
                None => format!("case.{key}[{i}]"),
            };
            return Some(CaseError {
                path,
                entry: Some(label),
                message: Some(message),
            });
        }
    }
    None
}

/// The longest name of a study, a probe, a gauge or a trace: each names a file or a folder (file
/// systems allow 255 bytes, and the names get prefixes and suffixes) and a study's, a column.
pub const MAX_NAME_LEN: usize = 100;

/// Whether `name` can name a file, a folder and a CSV column as it is: 1 to [`MAX_NAME_LEN`]
/// ASCII letters, digits, `_` and, where `dash`, `-`.
pub fn is_plain_name(name: &str, dash: bool) -> bool {
    !name.is_empty()
        && name.len() <= MAX_NAME_LEN
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || (dash && c == '-'))
}

/// A name as an error message shows it: its first 40 characters, then `...` if there are more.
pub(crate) fn shown(name: &str) -> String {
    let mut shown: String = name.chars().take(40).collect();
    if name.chars().count() > 40 {
        shown.push_str("...");
    }
    shown
}

impl Config {
    /// The defaults of a case, by name.
    pub fn defaults(case: &str) -> Result<Config> {
        match case {
            // Each parameter's default is declared once, with the parameter (`params.rs`).
            "hydrostatic" | "dambreak" => Config::from_table(&params::default_table(case)),
            "lobovsky" => Ok(lobovsky(Config::defaults("dambreak")?)),
            "spheric2" => Ok(spheric2(Config::defaults("dambreak")?)),
            other => Err(crate::input_error!(
                "unknown case `{other}`; valid cases: {}",
                CASE_NAMES.join(", ")
            )),
        }
    }

    /// The case's defaults with `settings` applied in order, checked. A setting of `case.name`
    /// chooses the case (whose defaults the other settings then modify).
    pub fn resolve(case: &str, settings: &[Setting]) -> Result<Config> {
        let case = settings
            .iter()
            .rev()
            .find(|s| s.path == "case.name")
            .map(|s| match &s.value {
                toml::Value::String(name) => Ok(name.as_str()),
                other => Err(crate::input_error!(
                    "parameter `case.name`: expected a case name ({}), got {other}",
                    CASE_NAMES.join(", ")
                )),
            })
            .transpose()?
            .unwrap_or(case);
        let defaults = Config::defaults(case)?;
        let mut table = defaults.to_table();
        for s in settings.iter().filter(|s| s.path != "case.name") {
            paths::set(&mut table, s)?;
        }
        let mut config = Config::from_table(&table)?;
        config.validate()?;
        config.resolve_integrator();
        Ok(config)
    }

    /// The settings of a configuration file, such as a run's resolved `config.toml`: its case
    /// (`case.name`) and every parameter it sets, as settings over that case's defaults. A run's
    /// `config.toml` is complete, so [`Config::resolve`] of these reproduces the run, run id
    /// included; a file that sets fewer parameters leaves the others at their defaults, and an
    /// unknown one is refused by name. Errors name the file.
    pub fn file_settings(path: &std::path::Path) -> Result<(String, Vec<Setting>)> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            crate::input_error!("{}: cannot be read as a configuration: {e}", path.display())
        })?;
        let table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
            crate::input_error!("{}: not TOML: {}", path.display(), e.to_string().trim())
        })?;
        let case = table
            .get("case")
            .and_then(|c| c.get("name"))
            .and_then(toml::Value::as_str)
            .ok_or_else(|| {
                crate::input_error!(
                    "{}: no `case.name` (one of {}): the file does not say which case it configures",
                    path.display(),
                    CASE_NAMES.join(", ")
                )
            })?
            .to_string();
        let settings = leaf_paths(&table)
            .into_iter()
            .filter(|(p, _)| p != "case.name")
            .map(|(p, v)| Setting::new(p, v))
            .collect();
        Ok((case, settings))
    }

    /// Deserialises a complete table. A type error is reported with the parameter path it is
    /// at, found through the span of the value in the table's TOML text.
    fn from_table(table: &toml::Table) -> Result<Config> {
        let text = toml::to_string(table).unwrap_or_default();
        toml::from_str::<Config>(&text).map_err(|e| {
            let message = e.message().trim().to_string();
            let located = e
                .span()
                .and_then(|span| paths::path_at(&text, span.start))
                .map(|path| CaseError {
                    path,
                    entry: None,
                    message: None,
                })
                .or_else(|| case_error(table));
            match located {
                Some(CaseError {
                    path,
                    entry,
                    message: own,
                }) => {
                    let entry = entry.map_or(String::new(), |e| format!(" ({e})"));
                    let message = own.unwrap_or(message);
                    crate::input_error!("parameter `{path}`{entry}: {message}")
                }
                None => crate::input_error!("{message}"),
            }
        })
    }

    /// The configuration as a TOML table (the form settings are applied to).
    pub fn to_table(&self) -> toml::Table {
        match toml::Table::try_from(self) {
            Ok(t) => t,
            Err(e) => unreachable!("a Config always serialises: {e}"),
        }
    }

    /// The configuration as TOML text, canonical: the same configuration gives the same text.
    pub fn to_toml(&self) -> String {
        toml::to_string(&self.to_table()).unwrap_or_default()
    }

    /// A stable identifier of the configuration: 16 hex digits of the FNV-1a hash of its
    /// canonical TOML text.
    pub fn run_id(&self) -> String {
        let mut table = self.to_table();
        // Keys added after results were committed leave, at their default, the run id as it
        // was, so those results stay reusable (a resumed study, a reference run).
        for (section, key, default) in ADDED_KEYS {
            if let Some(toml::Value::Table(t)) = table.get_mut(*section) {
                if t.get(*key).map(toml::Value::to_string).as_deref() == Some(*default) {
                    t.remove(*key);
                }
            }
        }
        fnv_hex(&toml::to_string(&table).unwrap_or_default())
    }

    /// Smoothing length `h = coefh sqrt(D) dp` (m): `sqrt(2) dp` in 2D (the paper's),
    /// `sqrt(3) dp` in 3D (DualSPHysics' `h = coefh sqrt(3 dp^2)`).
    pub fn h(&self) -> f64 {
        self.numerics.coefh * (self.case.dimensions() as f64).sqrt() * self.case.dp()
    }
}
