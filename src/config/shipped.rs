//! The shipped configurations of the cases: the tanks of Lobovsky et al. (2014) and SPHERIC
//! test 2, as settings of the dam break's defaults (`Config::defaults`).

use super::types::{CaseConfig, Config, Gauge, Inward, Obstacle, Probe};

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
pub(super) fn lobovsky(mut config: Config) -> Config {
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
pub(super) fn spheric2(mut config: Config) -> Config {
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
