//! The configuration's types: every section of a run's parameters as serde structs (unknown keys
//! refused), below everything that reads them. The names of models are [`ModelName`]s checked
//! against their lists (the core's for integrators, viscosity and diffusion; `eos_models.rs`'
//! for the equations of state); each equation of state's own section is here too, so that the
//! list of models, which builds from a `Config`, can stand above the type it builds from.

use serde::{Deserialize, Serialize};

use super::model_name::{ModelList, ModelName};
use crate::sph::viscosity::ViscosityParameters;
use crate::sph::{DensityDiffusion, Integrator, Viscosity};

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

/// Density diffusion in the continuity equation (`density_diffusion.model`), core/src/diffusion/.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DensityDiffusionConfig {
    pub model: DensityDiffusionModel,
    /// The coefficient delta (-).
    pub delta: f64,
}

/// The core's list of density diffusion models ([`DensityDiffusion::NAMES`]).
pub struct DiffusionModels;

impl ModelList for DiffusionModels {
    const NAMES: &'static [&'static str] = DensityDiffusion::NAMES;
}

/// `density_diffusion.model`: a model of the core's list by name.
pub type DensityDiffusionModel = ModelName<DiffusionModels>;

impl DensityDiffusionModel {
    /// The core's model at `delta h c` (m^2/s) in a fluid of `rho0 / c^2` (kg s^2/m^5).
    pub fn build(self, delta_h_c: f64, rho0_over_c2: f64) -> DensityDiffusion {
        DensityDiffusion::named(self.name(), delta_h_c, rho0_over_c2)
            .expect("a name is checked against the core's list when it is read")
    }

    /// Whether it adds to the density rate (every model but `none`).
    pub fn diffuses(self) -> bool {
        self.build(0.0, 0.0).is_active()
    }
}

/// The test case and its geometry (`case.name` selects it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "name", rename_all = "lowercase")]
pub enum CaseConfig {
    Hydrostatic(HydrostaticCase),
    Dambreak(DambreakCase),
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

/// The core's list of viscosity models ([`Viscosity::NAMES`]).
pub struct ViscosityModels;

impl ModelList for ViscosityModels {
    const NAMES: &'static [&'static str] = Viscosity::NAMES;
}

/// `viscosity.model`: a model of the core's list by name.
pub type ViscosityModel = ModelName<ViscosityModels>;

impl ViscosityModel {
    /// The core's model of a run with these parameters.
    pub fn build(self, parameters: &ViscosityParameters) -> Viscosity {
        Viscosity::named(self.name(), parameters)
            .expect("a name is checked against the core's list when it is read")
    }
}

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

/// The values of `numerics.integrator` ([`INTEGRATOR_NAMES`]).
pub struct IntegratorNames;

impl ModelList for IntegratorNames {
    const NAMES: &'static [&'static str] = INTEGRATOR_NAMES;
}

/// `numerics.integrator`: a scheme of the core's list by name (`Integrator::NAMES`), or `auto`
/// (the default), which [`Config::resolve`] replaces with the cheapest scheme inside its
/// stability limits at the run's settings ([`crate::sph::integrator_choice`]). Written as its
/// name.
pub type IntegratorName = ModelName<IntegratorNames>;

impl IntegratorName {
    /// `auto`.
    pub fn auto() -> Self {
        Self::named(INTEGRATOR_NAMES[0]).expect("listed")
    }

    /// The name of the core's scheme `integrator`.
    pub fn of(integrator: Integrator) -> Self {
        Self::named(integrator.name()).expect("the core's schemes are listed")
    }

    /// The scheme it names; `None` for `auto`.
    pub fn scheme(self) -> Option<Integrator> {
        Integrator::named(self.name())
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

/// The list of equations of state (`eos_models::EQUATIONS_OF_STATE`, whose names it takes).
pub struct EosModels;

/// `eos.model`: an equation of state of the list by name.
pub type EosModel = ModelName<EosModels>;

// The equations of state's own sections (each read by its model alone, `eos_models.rs`).

/// `eos.clamp.*` (core/src/eos/clamped.rs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClampConfig {
    /// Bound on `|K_i R|` as a fraction of `rho0 c^2` (-).
    pub limit: f64,
}

/// `eos.conditional.*` (core/src/eos/conditional.rs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConditionalConfig {
    /// Kernel completeness below which the integral stops accumulating (-).
    pub threshold: f64,
    /// Decay rate of the integral while it does not accumulate (c/h).
    pub release_rate: f64,
}

/// `eos.leak.*` (core/src/eos/leaky.rs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LeakConfig {
    /// Time constant of the integral's forgetting (h/c).
    pub time: f64,
}

/// `eos.schedule.*` (core/src/eos/scheduled.rs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScheduleConfig {
    /// Exponent n of the weight `min(s, 1)^n` of the control terms (-).
    pub exponent: f64,
}

/// `eos.tuning.*` (core/src/eos/self_tuning.rs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TuningConfig {
    /// Adaptation rate a of `ln g` (1/s).
    pub rate: f64,
    /// Time constant of the offset and oscillation filters (s).
    pub filter_time: f64,
    /// Error scale e_ref of the adaptation law (-).
    pub error_scale: f64,
    /// Smallest multiplier g of the integral gain (-).
    pub min: f64,
    /// Largest multiplier g of the integral gain (-).
    pub max: f64,
}
