//! Every parameter of a run, declared once: its dotted path, unit, default, bound, which runs
//! read it, and its meaning. From this table come the configuration's defaults
//! ([`super::Config::defaults`]), `pidsph list` and docs/parameters.md, the range checks of
//! [`super::Config::validate`] (checks that relate parameters to each other stay there), and the
//! warning a study gets when its runs differ only in parameters that none of them reads
//! (`config::compare::same_physics`). A test checks the table against the configuration's
//! structs, path for path.

use super::declaration::{
    above, at_least, closed, open, open_closed, param, per_case, same, Bound, Param, Reader,
};
use super::eos_models::EQUATIONS_OF_STATE;
use super::paths::leaf_paths;
use super::types::{BottomName, CaseConfig, Config};
use crate::error::Result;

/// A parameter's readers are answered here, beside the list of every parameter: an
/// [`Reader::EosModel`] asks the models' list, which itself declares its parameters in
/// `config/declaration.rs`'s words (so neither file imports the other in a circle).
impl Param {
    /// Whether a run of `config` reads it.
    pub fn is_read_by(&self, config: &Config) -> bool {
        match self.reader {
            Reader::Runs { reads, .. } => reads(config),
            Reader::EosModel => config
                .eos
                .model
                .entry()
                .parameters
                .iter()
                .any(|p| p.path == self.path),
        }
    }

    /// The runs that read it, in words (empty: every run).
    pub fn readers(&self) -> String {
        match self.reader {
            Reader::Runs { words, .. } => words.to_string(),
            Reader::EosModel => EQUATIONS_OF_STATE
                .iter()
                .filter(|e| e.parameters.iter().any(|p| p.path == self.path))
                .map(|e| format!("eos.model = {}", e.name))
                .collect::<Vec<_>>()
                .join(" or "),
        }
    }
}

const EVERY_RUN: Reader = Reader::Runs {
    words: "",
    reads: |_| true,
};
const PID: Reader = Reader::Runs {
    words: "PID's equations of state (eos.model other than tait)",
    reads: |c| c.eos.model.entry().controlled,
};
const ARTIFICIAL: Reader = Reader::Runs {
    words: "viscosity.model = artificial",
    reads: |c| c.viscosity.model.name() == "artificial",
};
const LAMINAR: Reader = Reader::Runs {
    words: "viscosity.model = laminar",
    reads: |c| c.viscosity.model.name() == "laminar",
};
const DIFFUSION: Reader = Reader::Runs {
    words: "density_diffusion.model other than none",
    reads: |c| c.density_diffusion.model.diffuses(),
};
const C_FACTOR: Reader = Reader::Runs {
    words: "case.sound_speed = 0",
    reads: |c| match &c.case {
        CaseConfig::Hydrostatic(h) => h.sound_speed == 0.0,
        CaseConfig::Dambreak(d) => d.sound_speed == 0.0,
    },
};
const VTK: Reader = Reader::Runs {
    words: "output.vtk_interval > 0",
    reads: |c| c.output.vtk_interval > 0.0,
};
const WALLS: Reader = Reader::Runs {
    words: "case.bottom = walls",
    reads: |c| match &c.case {
        CaseConfig::Hydrostatic(h) => h.bottom == BottomName::Walls,
        CaseConfig::Dambreak(_) => true,
    },
};
const THREE_D: Reader = Reader::Runs {
    words: "case.dimensions = 3",
    reads: |c| c.case.dimensions() == 3,
};

/// The parameters of the equation of state every case has; each model's own follow them
/// (`config/eos_models.rs`).
const EOS_SHARED: &[Param] = &[
    param(
        "eos.model",
        "-",
        same("\"pid\""),
        Bound::FREE,
        EVERY_RUN,
        "equation of state, by name: one of the list of src/config/eos_models.rs (tait, eq. 9; pid, eq. 19-20; its variants; `pidsph list` and docs/parameters.md say what each is; docs/eos.md)",
    ),
    param(
        "eos.rho0",
        "kg/m^3",
        same("1000.0"),
        above(0.0),
        EVERY_RUN,
        "reference density rho0",
    ),
    param(
        "eos.gamma",
        "-",
        same("7.0"),
        at_least(1.0),
        EVERY_RUN,
        "Tait exponent gamma (eq. 9)",
    ),
    param(
        "eos.ki_factor",
        "-",
        same("1.0"),
        at_least(0.0),
        PID,
        "integral gain K_i as a multiple of the paper's 1e-3 c^3/h (eq. 18), or see eos.gain_scaling",
    ),
    param(
        "eos.kd_factor",
        "-",
        same("1.0"),
        at_least(0.0),
        PID,
        "derivative gain K_d as a multiple of the paper's c h (eq. 18), or see eos.gain_scaling",
    ),
    param(
        "eos.gain_scaling",
        "-",
        same("\"paper\""),
        Bound::FREE,
        PID,
        "what the gain factors multiply: paper (eq. 18: 1e-3 c^3/h and c h), critical (K_d = kd_factor c h, K_i = ki_factor K_d c^2 k^2, a fraction of the lowest mode's stability limit) or body (eq. 18 with h replaced by the body's length / 50: the same gains at every resolution); docs/stability.md",
    ),
    param(
        "eos.walls",
        "-",
        per_case("\"eos\"", "\"tait\""),
        Bound::FREE,
        EVERY_RUN,
        "pressure law of the wall particles: tait (Tait of the wall density floored at rho0, as DualSPHysics' DBC: no integral, no derivative term), eos (the run's EOS with its integral, density floored at rho0) or eos-unfloored (the run's EOS without the floor); a dry wall (no fluid in its support) is reset to rho0 under each. Default: eos for the hydrostatic column (a steady load), tait for the dam break (docs/eos.md, Walls)",
    ),
    param(
        "eos.start",
        "-",
        same("\"tait\""),
        Bound::FREE,
        EVERY_RUN,
        "how a fluid under its own weight starts: tait (Tait's density of the hydrostatic pressure, integral zero: the paper's; the hydrostatic column starts at rho0 and ramps gravity in instead) or equilibrium (PID's own: density rho0, the integral holding rho0 g (H - y), so nothing is compressed to start with; eos.model = pid only, and the column needs case.gravity_ramp = 0); docs/eos.md, Start",
    ),
];

/// The parameters every case has after the equations of state's own.
const COMMON: &[Param] = &[
    param(
        "viscosity.model",
        "-",
        same("\"artificial\""),
        Bound::FREE,
        EVERY_RUN,
        "the viscosity model: one of those `pidsph list` names, with their meaning (one file each in core/src/viscosity/)",
    ),
    param(
        "viscosity.alpha",
        "-",
        same("0.02"),
        at_least(0.0),
        ARTIFICIAL,
        "artificial viscosity coefficient alpha",
    ),
    param(
        "viscosity.nu",
        "m^2/s",
        same("0.000001"),
        at_least(0.0),
        LAMINAR,
        "kinematic viscosity of the laminar model",
    ),
    param(
        "density_diffusion.model",
        "-",
        same("\"none\""),
        Bound::FREE,
        EVERY_RUN,
        "density diffusion in the continuity equation, fluid-fluid pairs: one of the models `pidsph list` names, with their meaning (one file each in core/src/diffusion/)",
    ),
    param(
        "density_diffusion.delta",
        "-",
        same("0.1"),
        closed(0.0, 1.0),
        DIFFUSION,
        "the coefficient delta of the diffusion term delta h c sum_j psi_ij . grad W_ij V_j (0.1 in DualSPHysics' examples)",
    ),
    param(
        "numerics.integrator",
        "-",
        same("\"auto\""),
        Bound::FREE,
        EVERY_RUN,
        "the time integrator: auto (the scheme of fewest force evaluations a simulated second among those stable at the run's settings, core/src/integrator_choice.rs: kick-drift-kick when the EOS has a derivative term, K_d > 0, while its steps are at least half the symplectic's; symplectic otherwise) or a scheme by name (`pidsph list` lists them with their stability; one file each in core/src/simulation/integrators/)",
    ),
    param(
        "numerics.density_rate",
        "-",
        same("\"previous\""),
        Bound::FREE,
        PID,
        "drho/dt of the PID derivative term: previous (the last evaluation's, half a step old under symplectic, a whole step under kick-drift-kick and paper-verlet; one fused pass, PID at Tait's cost) or current (a density pass before the forces, ~30% dearer)",
    ),
    param(
        "numerics.cfl",
        "-",
        same("0.2"),
        open_closed(0.0, 1.0),
        EVERY_RUN,
        "CFL number of the adaptive time step (eq. 12), in (0, 1]",
    ),
    param(
        "numerics.diffusive_cfl",
        "-",
        same("0.8"),
        closed(0.0, 1.0).noted(" (0 switches the diffusive branch off)"),
        EVERY_RUN,
        "our extension of eq. 12: dt <= diffusive_cfl z h^2 / ((G_max h)^2 (K_d + nu_eff)), the derived grid-scale stability bound of the derivative term and viscosity (docs/stability.md); in [0, 1], 0 = off (the paper's eq. 12)",
    ),
    param(
        "numerics.end_time",
        "s",
        per_case("6.0", "1.0"),
        above(0.0),
        EVERY_RUN,
        "simulated time",
    ),
    param(
        "numerics.coefh",
        "-",
        same("1.0"),
        open_closed(0.0, 4.0).noted(" (h = coefh sqrt(D) dp; 1 is the paper's)"),
        EVERY_RUN,
        "smoothing length h = coefh sqrt(D) dp (sqrt(2) dp in 2D, the paper's; sqrt(3) dp in 3D, DualSPHysics'), in (0, 4]",
    ),
    param(
        "numerics.neighbour_skin",
        "h",
        same("0.1"),
        open_closed(0.0, 2.0).noted(" (units of h)"),
        EVERY_RUN,
        "smallest Verlet-list skin of a pair of fluid particles: each particle has a share s_i of at least skin/2 (walls none), pairs closer than 2h + s_i + s_j are listed, and the list is rebuilt before any particle moves more than its share",
    ),
    param(
        "numerics.max_neighbour_skin",
        "h",
        same("0.5"),
        Bound::FREE,
        EVERY_RUN,
        "largest skin of a pair: at each rebuild a fluid particle's share grows with its own speed, within [skin/2, max_skin/2], so that it lasts about 8 steps",
    ),
    param(
        "numerics.max_steps",
        "-",
        same("0"),
        Bound::FREE,
        EVERY_RUN,
        "stop after this many steps (0: no limit), for smoke runs",
    ),
    param(
        "numerics.max_density_error",
        "-",
        same("0.3"),
        above(0.0),
        EVERY_RUN,
        "the run is unstable once max |rho/rho0 - 1| exceeds this",
    ),
    param(
        "numerics.min_dt_fraction",
        "-",
        same("0.001"),
        open(0.0, 1.0).noted(": a collapsing step must end the run"),
        EVERY_RUN,
        "the run is unstable once dt falls below this fraction of CFL h/c, in (0, 1)",
    ),
    param(
        "numerics.max_wall_s",
        "s",
        same("0.0"),
        at_least(0.0),
        EVERY_RUN,
        "a run ends as timeout after this much wall-clock time (0: no limit); a timed-out run is no longer a pure function of its configuration",
    ),
    param(
        "numerics.max_particles",
        "-",
        same("4000000"),
        Bound::FREE,
        EVERY_RUN,
        "the most particles a case may build, checked from its geometry before anything is allocated (about 300 bytes each)",
    ),
    param(
        "scoring.window_fraction",
        "-",
        same("0.25"),
        open_closed(0.0, 1.0),
        EVERY_RUN,
        "scores average over this last fraction of the simulated time, in (0, 1]",
    ),
    param(
        "scoring.max_grid_noise",
        "-",
        same("0.3"),
        above(0.0),
        EVERY_RUN,
        "a run is noisy when grid_noise = div_rms h / v_rms over the window exceeds this (a resolved flow ~0.01, grid-scale noise ~1) ...",
    ),
    param(
        "scoring.noise_floor",
        "U/h",
        same("0.0001"),
        at_least(0.0),
        EVERY_RUN,
        "... and div_rms over the window exceeds this many U/h, U = sqrt(g H) (a fluid at rest with a negligible jitter is not noisy)",
    ),
    param(
        "scoring.prune",
        "-",
        same("[]"),
        Bound::FREE,
        EVERY_RUN,
        "bounds [{ score, bound }] at which a run stops as pruned, as soon as the run so far keeps the score above its bound whatever follows: density_error_run, density_error_compression, density_error_expansion, density_error_mean, density_error_max, div_rms or particles_left (a study's [scoring] prune = true sets them from its constraints; docs/pruning.md)",
    ),
    param(
        "output.interval",
        "s",
        per_case("0.01", "0.005"),
        above(0.0),
        EVERY_RUN,
        "time between rows of timeseries.csv",
    ),
    param(
        "output.vtk_interval",
        "s",
        same("0.0"),
        at_least(0.0),
        EVERY_RUN,
        "time between VTK particle snapshots (vtk/*.vtu and particles.pvd); 0: none",
    ),
    param(
        "output.vtk_format",
        "-",
        same("\"binary\""),
        Bound::FREE,
        VTK,
        "how the VTK snapshots store their arrays: binary (raw bytes appended after the XML, as ParaView writes them: 94 bytes a particle) or ascii (text, about twice as large)",
    ),
];

/// The hydrostatic column's own parameters.
const HYDROSTATIC: &[Param] = &[
    param(
        "case.height",
        "m",
        same("1.0"),
        above(0.0),
        EVERY_RUN,
        "fluid height H",
    ),
    param(
        "case.width",
        "m",
        same("0.2"),
        above(0.0),
        EVERY_RUN,
        "periodic width of the column (along x)",
    ),
    param(
        "case.dimensions",
        "-",
        same("2"),
        Bound::FREE,
        EVERY_RUN,
        "2 (the paper's column: x across, y up) or 3 (x and y across, both periodic, z up; core/src/vector.rs: the vertical axis is the last)",
    ),
    param(
        "case.depth",
        "m",
        same("0.0"),
        Bound::FREE,
        THREE_D,
        "3D only: periodic depth of the column along y; 0 means case.width (a square section). Must stay 0 in 2D",
    ),
    param(
        "case.dp",
        "m",
        same("0.02"),
        above(0.0),
        EVERY_RUN,
        "particle spacing dp",
    ),
    param(
        "case.c_factor",
        "-",
        same("10.0"),
        above(0.0),
        C_FACTOR,
        "speed of sound c = c_factor sqrt(g H)",
    ),
    param(
        "case.sound_speed",
        "m/s",
        same("0.0"),
        at_least(0.0),
        EVERY_RUN,
        "absolute speed of sound; 0 means c_factor sqrt(g H)",
    ),
    param(
        "case.gravity",
        "m/s^2",
        same("9.81"),
        above(0.0),
        EVERY_RUN,
        "gravitational acceleration, downwards",
    ),
    param(
        "case.gravity_ramp",
        "s",
        same("0.5"),
        at_least(0.0),
        EVERY_RUN,
        "gravity ramps in as (1 - cos(pi t/T))/2 over this time; 0: at once",
    ),
    param(
        "case.wall_layers",
        "-",
        same("3"),
        Bound::FREE,
        WALLS,
        "layers of dynamic-boundary wall particles under the fluid (case.bottom = walls)",
    ),
    param(
        "case.bottom",
        "-",
        same("\"walls\""),
        Bound::FREE,
        EVERY_RUN,
        "what the column stands on: walls (case.wall_layers rows of dynamic boundary particles) or mirror (the paper's symmetric boundary: mirrored ghosts of the fluid, normal velocity reflected; core/src/forces.rs, `ghosts`)",
    ),
];

/// The dam break's own parameters (and its shipped configurations', `lobovsky` and `spheric2`).
const DAMBREAK: &[Param] = &[
    param(
        "case.tank_length",
        "m",
        same("4.0"),
        above(0.0),
        EVERY_RUN,
        "inner length of the tank (open top)",
    ),
    param(
        "case.tank_height",
        "m",
        same("3.0"),
        above(0.0),
        EVERY_RUN,
        "height of the tank walls",
    ),
    param(
        "case.dimensions",
        "-",
        same("2"),
        Bound::FREE,
        EVERY_RUN,
        "2 (the paper's dam break: x along the tank, y up) or 3 (x along, y across between side walls, z up); positions in the case's keys stay x along and y up, with `across` for the third axis (probes and gauges on the middle plane when it is absent)",
    ),
    param(
        "case.tank_width",
        "m",
        same("0.0"),
        Bound::FREE,
        THREE_D,
        "3D only: inner width of the tank across the flow (along y), the water column spanning it; must be set in 3D and stay 0 in 2D",
    ),
    param(
        "case.column_width",
        "m",
        same("1.0"),
        above(0.0),
        EVERY_RUN,
        "width a of the water column against the left wall",
    ),
    param(
        "case.column_height",
        "m",
        same("2.0"),
        above(0.0),
        EVERY_RUN,
        "height of the water column",
    ),
    param(
        "case.dp",
        "m",
        same("0.01"),
        above(0.0),
        EVERY_RUN,
        "particle spacing dp",
    ),
    param(
        "case.c_factor",
        "-",
        same("20.0"),
        above(0.0),
        C_FACTOR,
        "speed of sound c = c_factor sqrt(g column_height)",
    ),
    param(
        "case.sound_speed",
        "m/s",
        same("0.0"),
        at_least(0.0),
        EVERY_RUN,
        "absolute speed of sound; 0 means c_factor sqrt(g column_height)",
    ),
    param(
        "case.gravity",
        "m/s^2",
        same("9.81"),
        above(0.0),
        EVERY_RUN,
        "gravitational acceleration, downwards",
    ),
    param(
        "case.wall_layers",
        "-",
        same("3"),
        Bound::FREE,
        EVERY_RUN,
        "layers of dynamic-boundary wall particles",
    ),
    param(
        "case.probes",
        "m",
        same("[{ name = \"p1\", x = 3.979, y = 0.2 }]"),
        Bound::FREE,
        EVERY_RUN,
        "pressure probes [{ name, x, y, across, face }] (across in 3D only, default the middle plane): the Shepard-normalised kernel interpolation of the fluid's pressure at the point (0 where no fluid is near), as DualSPHysics' MeasureTool; a probe on a wall's or box's face names the direction into the fluid (face = \"-x\", \"+x\", \"+y\", \"-y\", \"-across\" or \"+across\") and is sampled a smoothing length h that way, in the fluid the DBC wall holds about 1.5 dp off its face: the pressure the fluid exerts there (docs/spheric2.md); p1 sits 1.5 h off the right wall, 0.2 m up (move it with the tank); a probe outside the tank or inside a box is refused",
    ),
    param(
        "case.gauges",
        "m",
        same("[]"),
        Bound::FREE,
        EVERY_RUN,
        "water-height gauges [{ name, x, across }] (across in 3D only, default the middle plane): the free surface's height over the vertical line there, the highest point where the fluid's kernel sum sum_j V_j W_ij is at least 1/2 (column height_<name>; docs/spheric2.md); refused outside the tank or over a box",
    ),
    param(
        "case.boxes",
        "m",
        same("[]"),
        Bound::FREE,
        EVERY_RUN,
        "obstacles of wall particles [{ x = [from, to], y = [from, to], across = [from, to] }] (across required in 3D, absent in 2D), filled on a lattice of spacing dp from their lower corner; inside the tank (the top may rise above its walls), at least dp thick, clear of the water column",
    ),
    param(
        "case.field_times",
        "s",
        same("[0.8]"),
        Bound::FREE,
        EVERY_RUN,
        "times at which particle fields are written (fields_<t>.csv)",
    ),
];

/// The parameters of a case (its own, then the common ones); none for an unknown case.
pub fn params(case: &str) -> Vec<&'static Param> {
    let own: &[Param] = match case {
        "hydrostatic" => HYDROSTATIC,
        "dambreak" | "lobovsky" | "spheric2" => DAMBREAK,
        _ => &[],
    };
    let models = EQUATIONS_OF_STATE.iter().flat_map(|e| e.parameters);
    own.iter()
        .chain(EOS_SHARED)
        .chain(models)
        .chain(COMMON)
        .collect()
}

/// The parameter at `path` of `case`.
pub fn param_of(case: &str, path: &str) -> Option<&'static Param> {
    params(case).into_iter().find(|p| p.path == path)
}

/// The defaults of `hydrostatic` or `dambreak` as a configuration table: `case.name` and every
/// parameter's default at its path.
pub fn default_table(case: &str) -> toml::Table {
    let mut table = toml::Table::new();
    insert(
        &mut table,
        "case.name",
        toml::Value::String(case.to_string()),
    );
    for p in params(case) {
        insert(&mut table, p.path, p.default.value(case));
    }
    table
}

fn insert(table: &mut toml::Table, path: &str, value: toml::Value) {
    let mut node = table;
    let mut keys = path.split('.').peekable();
    while let Some(key) = keys.next() {
        if keys.peek().is_none() {
            node.insert(key.to_string(), value);
            return;
        }
        let entry = node
            .entry(key.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        match entry {
            toml::Value::Table(t) => node = t,
            _ => unreachable!("{path}: `{key}` is a value and a section"),
        }
    }
}

/// The parameters of `config` that it does not read (their values change nothing).
pub fn ignored(config: &Config) -> Vec<&'static Param> {
    params(config.case.name())
        .into_iter()
        .filter(|p| !p.is_read_by(config))
        .collect()
}

/// Every parameter of `config` with a range of its own, checked.
pub fn check_bounds(config: &Config) -> Result<()> {
    for (path, value) in leaf_paths(&config.to_table()) {
        let number = match value {
            toml::Value::Float(v) => v,
            toml::Value::Integer(i) => i as f64,
            _ => continue,
        };
        if let Some(p) = param_of(config.case.name(), &path) {
            if p.bound != Bound::FREE {
                p.bound.check(&path, number)?;
            }
        }
    }
    Ok(())
}

/// Every parameter of every case as Markdown (docs/parameters.md): a table a case.
pub fn markdown() -> String {
    let mut text = String::from(
        "# Parameters\n\nEvery parameter of a run, from the one table that declares them \
         (`src/config/params.rs`; `pidsph list` prints the same). A run that is not among the \
         runs that read a parameter ignores it: two runs that differ only there are the same \
         physics.\n",
    );
    text.push_str(
        "\n## Equations of state (`eos.model`)\n\nFrom the list of `src/config/eos_models.rs`; \
         each reads the parameters of the tables below that name it.\n\n| name | what |\n| --- | --- |\n",
    );
    for model in EQUATIONS_OF_STATE {
        text.push_str(&format!("| `{}` | {} |\n", model.name, model.meaning));
    }
    for case in ["hydrostatic", "dambreak"] {
        let title = if case == "hydrostatic" {
            "`hydrostatic`"
        } else {
            "`dambreak` (and `lobovsky`, `spheric2`, its shipped configurations)"
        };
        text.push_str(&format!(
            "\n## {title}\n\n| path | default | unit | valid | read by | meaning |\n| --- | --- | --- | --- | --- | --- |\n"
        ));
        for p in params(case) {
            let cell = |s: &str| s.replace('|', "\\|");
            text.push_str(&format!(
                "| `{}` | `{}` | {} | {} | {} | {} |\n",
                p.path,
                cell(p.default.text(case)),
                cell(p.unit),
                cell(&p.bound.words()),
                match p.readers() {
                    readers if readers.is_empty() => "every run".to_string(),
                    readers => cell(&readers),
                },
                cell(p.meaning)
            ));
        }
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::shipped::CASE_NAMES;

    #[test]
    fn every_parameter_is_declared_and_every_declaration_exists() {
        for case in CASE_NAMES {
            let table = Config::defaults(case).unwrap().to_table();
            let mut paths: Vec<String> = leaf_paths(&table)
                .into_iter()
                .map(|(p, _)| p)
                .filter(|p| p != "case.name")
                .collect();
            let mut declared: Vec<String> =
                params(case).iter().map(|d| d.path.to_string()).collect();
            paths.sort();
            declared.sort();
            assert_eq!(paths, declared, "case {case}");
        }
    }

    /// The bounds say what they test: each admits its edge when closed and refuses it when
    /// open, and refuses what is not finite.
    #[test]
    fn bounds_admit_what_their_words_say() {
        assert!(above(0.0).contains(1e-300) && !above(0.0).contains(0.0));
        assert!(at_least(1.0).contains(1.0) && !at_least(1.0).contains(0.999));
        assert!(closed(0.0, 1.0).contains(0.0) && closed(0.0, 1.0).contains(1.0));
        assert!(!open(0.0, 1.0).contains(0.0) && !open(0.0, 1.0).contains(1.0));
        assert!(open_closed(0.0, 4.0).contains(4.0) && !open_closed(0.0, 4.0).contains(0.0));
        assert!(!Bound::FREE.contains(f64::NAN) && !at_least(0.0).contains(f64::INFINITY));
        assert_eq!(open_closed(0.0, 1.0).words(), "in (0, 1]");
        assert_eq!(at_least(0.0).noted(" (s)").words(), ">= 0 (s)");
        assert_eq!(above(0.0).words(), "> 0");
    }

    /// The committed docs/parameters.md is this table's.
    #[test]
    fn docs_parameters_md_is_the_table() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/parameters.md");
        let committed = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            committed == markdown(),
            "docs/parameters.md is stale: `pidsph list --markdown > docs/parameters.md`"
        );
    }
}
