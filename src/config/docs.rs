//! Unit and meaning of every parameter path, for `pidsph list` and for messages.
//! A unit test checks that this table and the configuration structs name the same paths.

/// Documentation of one parameter path.
#[derive(Debug, Clone, Copy)]
pub struct ParamDoc {
    pub path: &'static str,
    pub unit: &'static str,
    pub meaning: &'static str,
}

const fn doc(path: &'static str, unit: &'static str, meaning: &'static str) -> ParamDoc {
    ParamDoc {
        path,
        unit,
        meaning,
    }
}

const COMMON: &[ParamDoc] = &[
    doc(
        "eos.model",
        "-",
        "equation of state: tait (eq. 9), pid (eq. 19-20), or the adaptive-gain variants pid-clamped, pid-conditional, pid-leaky, pid-scheduled, pid-self-tuning, and pid-levelled (pid whose density diffusion levels rho + K_i R / c^2, the density that carries its pressure: issue 44) (docs/eos.md)",
    ),
    doc("eos.rho0", "kg/m^3", "reference density rho0"),
    doc("eos.gamma", "-", "Tait exponent gamma (eq. 9)"),
    doc(
        "eos.ki_factor",
        "-",
        "integral gain K_i as a multiple of the paper's 1e-3 c^3/h (eq. 18), or see eos.gain_scaling",
    ),
    doc(
        "eos.kd_factor",
        "-",
        "derivative gain K_d as a multiple of the paper's c h (eq. 18), or see eos.gain_scaling",
    ),
    doc(
        "eos.gain_scaling",
        "-",
        "what the gain factors multiply: paper (eq. 18: 1e-3 c^3/h and c h), critical (K_d = kd_factor c h, K_i = ki_factor K_d c^2 k^2, a fraction of the lowest mode's stability limit) or body (eq. 18 with h replaced by the body's length / 50: the same gains at every resolution); docs/stability.md",
    ),
    doc(
        "eos.walls",
        "-",
        "pressure law of the wall particles: tait (Tait of the wall density floored at rho0, as DualSPHysics' DBC: no integral, no derivative term), eos (the run's EOS with its integral, density floored at rho0) or eos-unfloored (the run's EOS without the floor); a dry wall (no fluid in its support) is reset to rho0 under each. Default: eos for the hydrostatic column (a steady load), tait for the dam break (docs/eos.md, Walls)",
    ),
    doc(
        "eos.start",
        "-",
        "how a fluid under its own weight starts: tait (Tait's density of the hydrostatic pressure, integral zero: the paper's; the hydrostatic column starts at rho0 and ramps gravity in instead) or equilibrium (PID's own: density rho0, the integral holding rho0 g (H - y), so nothing is compressed to start with; eos.model = pid only, and the column needs case.gravity_ramp = 0); docs/eos.md, Start",
    ),
    doc(
        "eos.clamp.limit",
        "rho0 c^2",
        "pid-clamped: bound on |K_i R|; the integral is clamped to it after every update",
    ),
    doc(
        "eos.conditional.threshold",
        "-",
        "pid-conditional: kernel completeness below which the integral stops accumulating (0: always, as pid)",
    ),
    doc(
        "eos.conditional.release_rate",
        "c/h",
        "pid-conditional: decay rate of the integral below the threshold (0: held)",
    ),
    doc(
        "eos.leak.time",
        "h/c",
        "pid-leaky: time constant of the integral's forgetting, >= 1",
    ),
    doc(
        "eos.schedule.exponent",
        "-",
        "pid-scheduled: the control terms are weighted by min(completeness, 1)^exponent (0: as pid)",
    ),
    doc(
        "eos.tuning.rate",
        "1/s",
        "pid-self-tuning: adaptation rate of ln g, the integral gain's multiplier (0: as pid)",
    ),
    doc(
        "eos.tuning.filter_time",
        "s",
        "pid-self-tuning: time constant of the filters splitting the mean density error into offset and oscillation",
    ),
    doc(
        "eos.tuning.error_scale",
        "-",
        "pid-self-tuning: density error at which the adaptation saturates",
    ),
    doc("eos.tuning.min", "-", "pid-self-tuning: smallest multiplier g"),
    doc("eos.tuning.max", "-", "pid-self-tuning: largest multiplier g"),
    doc(
        "viscosity.model",
        "-",
        "none, artificial (Monaghan 1992) or laminar (Morris et al. 1997)",
    ),
    doc("viscosity.alpha", "-", "artificial viscosity coefficient alpha"),
    doc("viscosity.nu", "m^2/s", "kinematic viscosity of the laminar model"),
    doc(
        "density_diffusion.model",
        "-",
        "density diffusion in the continuity equation, fluid-fluid pairs: none, molteni (Molteni & Colagrossi 2009) or fourtakas (Fourtakas et al. 2019: less the hydrostatic density difference, DualSPHysics' DensityDT = 2)",
    ),
    doc(
        "density_diffusion.delta",
        "-",
        "the coefficient delta of the diffusion term delta h c sum_j psi_ij . grad W_ij V_j (0.1 in DualSPHysics' examples)",
    ),
    doc(
        "numerics.integrator",
        "-",
        "auto (kick-drift-kick when the EOS has a derivative term, K_d > 0, while its steps are at least half the symplectic's; symplectic otherwise), kick-drift-kick (velocity Verlet for velocity and density, one force evaluation a step; amplification 1.0007 per step without damping at CFL 0.2, stable with the cases' viscosity to CFL 0.35, with the paper's K_d to 0.4), symplectic (predictor-corrector, two evaluations a step; 1.0003, stable to CFL 0.5) or paper-verlet (eq. 10-11; undamped acoustic modes grow)",
    ),
    doc(
        "numerics.density_rate",
        "-",
        "drho/dt of the PID derivative term: previous (the last evaluation's, half a step old under symplectic, a whole step under kick-drift-kick and paper-verlet; one fused pass, PID at Tait's cost) or current (a density pass before the forces, ~30% dearer)",
    ),
    doc("numerics.cfl", "-", "CFL number of the adaptive time step (eq. 12), in (0, 1]"),
    doc(
        "numerics.diffusive_cfl",
        "-",
        "our extension of eq. 12: dt <= diffusive_cfl z h^2 / ((G_max h)^2 (K_d + nu_eff)), the derived grid-scale stability bound of the derivative term and viscosity (docs/stability.md); in [0, 1], 0 = off (the paper's eq. 12)",
    ),
    doc("numerics.end_time", "s", "simulated time"),
    doc(
        "numerics.coefh",
        "-",
        "smoothing length h = coefh sqrt(D) dp (sqrt(2) dp in 2D, the paper's; sqrt(3) dp in 3D, DualSPHysics'), in (0, 4]",
    ),
    doc(
        "numerics.neighbour_skin",
        "h",
        "smallest Verlet-list skin of a pair of fluid particles: each particle has a share s_i of at least skin/2 (walls none), pairs closer than 2h + s_i + s_j are listed, and the list is rebuilt before any particle moves more than its share",
    ),
    doc(
        "numerics.max_neighbour_skin",
        "h",
        "largest skin of a pair: at each rebuild a fluid particle's share grows with its own speed, within [skin/2, max_skin/2], so that it lasts about 8 steps",
    ),
    doc(
        "numerics.max_steps",
        "-",
        "stop after this many steps (0: no limit), for smoke runs",
    ),
    doc(
        "numerics.max_density_error",
        "-",
        "the run is unstable once max |rho/rho0 - 1| exceeds this",
    ),
    doc(
        "numerics.min_dt_fraction",
        "-",
        "the run is unstable once dt falls below this fraction of CFL h/c, in (0, 1)",
    ),
    doc(
        "numerics.max_wall_s",
        "s",
        "a run ends as timeout after this much wall-clock time (0: no limit); a timed-out run is no longer a pure function of its configuration",
    ),
    doc(
        "numerics.max_particles",
        "-",
        "the most particles a case may build, checked from its geometry before anything is allocated (about 300 bytes each)",
    ),
    doc(
        "scoring.window_fraction",
        "-",
        "scores average over this last fraction of the simulated time, in (0, 1]",
    ),
    doc(
        "scoring.max_grid_noise",
        "-",
        "a run is noisy when grid_noise = div_rms h / v_rms over the window exceeds this (a resolved flow ~0.01, grid-scale noise ~1) ...",
    ),
    doc(
        "scoring.noise_floor",
        "U/h",
        "... and div_rms over the window exceeds this many U/h, U = sqrt(g H) (a fluid at rest with a negligible jitter is not noisy)",
    ),
    doc("output.interval", "s", "time between rows of timeseries.csv"),
    doc(
        "output.vtk_interval",
        "s",
        "time between VTK particle snapshots (vtk/*.vtu and particles.pvd); 0: none",
    ),
    doc(
        "output.vtk_format",
        "-",
        "how the VTK snapshots store their arrays: binary (raw bytes appended after the XML, as ParaView writes them: 94 bytes a particle) or ascii (text, about twice as large)",
    ),
];

const HYDROSTATIC: &[ParamDoc] = &[
    doc("case.height", "m", "fluid height H"),
    doc("case.width", "m", "periodic width of the column (along x)"),
    doc(
        "case.dimensions",
        "-",
        "2 (the paper's column: x across, y up) or 3 (x and y across, both periodic, z up; core/src/vector.rs: the vertical axis is the last)",
    ),
    doc(
        "case.depth",
        "m",
        "3D only: periodic depth of the column along y; 0 means case.width (a square section). Must stay 0 in 2D",
    ),
    doc("case.dp", "m", "particle spacing dp"),
    doc(
        "case.c_factor",
        "-",
        "speed of sound c = c_factor sqrt(g H)",
    ),
    doc(
        "case.sound_speed",
        "m/s",
        "absolute speed of sound; 0 means c_factor sqrt(g H)",
    ),
    doc(
        "case.gravity",
        "m/s^2",
        "gravitational acceleration, downwards",
    ),
    doc(
        "case.gravity_ramp",
        "s",
        "gravity ramps in as (1 - cos(pi t/T))/2 over this time; 0: at once",
    ),
    doc(
        "case.wall_layers",
        "-",
        "layers of dynamic-boundary wall particles under the fluid (case.bottom = walls)",
    ),
    doc(
        "case.bottom",
        "-",
        "what the column stands on: walls (case.wall_layers rows of dynamic boundary particles) or mirror (the paper's symmetric boundary: mirrored ghosts of the fluid, normal velocity reflected; core/src/forces.rs, `ghosts`)",
    ),
];

const DAMBREAK: &[ParamDoc] = &[
    doc("case.tank_length", "m", "inner length of the tank (open top)"),
    doc("case.tank_height", "m", "height of the tank walls"),
    doc(
        "case.dimensions",
        "-",
        "2 (the paper's dam break: x along the tank, y up) or 3 (x along, y across between side walls, z up); positions in the case's keys stay x along and y up, with `across` for the third axis (probes and gauges on the middle plane when it is absent)",
    ),
    doc(
        "case.tank_width",
        "m",
        "3D only: inner width of the tank across the flow (along y), the water column spanning it; must be set in 3D and stay 0 in 2D",
    ),
    doc("case.column_width", "m", "width a of the water column against the left wall"),
    doc("case.column_height", "m", "height of the water column"),
    doc("case.dp", "m", "particle spacing dp"),
    doc(
        "case.c_factor",
        "-",
        "speed of sound c = c_factor sqrt(g column_height)",
    ),
    doc(
        "case.sound_speed",
        "m/s",
        "absolute speed of sound; 0 means c_factor sqrt(g column_height)",
    ),
    doc("case.gravity", "m/s^2", "gravitational acceleration, downwards"),
    doc("case.wall_layers", "-", "layers of dynamic-boundary wall particles"),
    doc(
        "case.probes",
        "m",
        "pressure probes [{ name, x, y, across, face }] (across in 3D only, default the middle plane): the Shepard-normalised kernel interpolation of the fluid's pressure at the point (0 where no fluid is near), as DualSPHysics' MeasureTool; a probe on a wall's or box's face names the direction into the fluid (face = \"-x\", \"+x\", \"+y\", \"-y\", \"-across\" or \"+across\") and is sampled a smoothing length h that way, in the fluid the DBC wall holds about 1.5 dp off its face: the pressure the fluid exerts there (docs/spheric2.md); p1 sits 1.5 h off the right wall, 0.2 m up (move it with the tank); a probe outside the tank or inside a box is refused",
    ),
    doc(
        "case.gauges",
        "m",
        "water-height gauges [{ name, x, across }] (across in 3D only, default the middle plane): the free surface's height over the vertical line there, the highest point where the fluid's kernel sum sum_j V_j W_ij is at least 1/2 (column height_<name>; docs/spheric2.md); refused outside the tank or over a box",
    ),
    doc(
        "case.boxes",
        "m",
        "obstacles of wall particles [{ x = [from, to], y = [from, to], across = [from, to] }] (across required in 3D, absent in 2D), filled on a lattice of spacing dp from their lower corner; inside the tank (the top may rise above its walls), at least dp thick, clear of the water column",
    ),
    doc(
        "case.field_times",
        "s",
        "times at which particle fields are written (fields_<t>.csv)",
    ),
];

/// The documented parameters of a case (its own, then the common ones).
pub fn param_docs(case: &str) -> Vec<ParamDoc> {
    let own: &[ParamDoc] = match case {
        "hydrostatic" => HYDROSTATIC,
        "dambreak" | "lobovsky" | "spheric2" => DAMBREAK,
        _ => &[],
    };
    own.iter().chain(COMMON).copied().collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{leaf_paths, Config, CASE_NAMES};

    #[test]
    fn every_parameter_is_documented_and_every_doc_exists() {
        for case in CASE_NAMES {
            let table = Config::defaults(case).unwrap().to_table();
            let mut paths: Vec<String> = leaf_paths(&table)
                .into_iter()
                .map(|(p, _)| p)
                .filter(|p| p != "case.name")
                .collect();
            let mut documented: Vec<String> = param_docs(case)
                .iter()
                .map(|d| d.path.to_string())
                .collect();
            paths.sort();
            documented.sort();
            assert_eq!(paths, documented, "case {case}");
        }
    }
}
