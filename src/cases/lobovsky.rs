//! The dam break of Lobovsky et al. (2014, J. Fluids Struct. 48, 407-434) as measured: sensor
//! 1's pressure band over the repeated runs and the surge front, Froude-scaled; the recognition
//! of a dam break as this experiment's tank (the shipped configuration `lobovsky`) and the
//! scores of a run against it (`exp_*`, docs/validation.md).

use super::measured::reference_rows;
use crate::config::{lobovsky_tank as tank, DambreakCase};
use crate::scores::series::{against_band, against_measurement, front_error, Band};
use crate::scores::Scores;

/// Lobovsky et al. (2014), H = 0.3 m: sensor 1's percentile curves over the repeated runs,
/// `t_star, p_star` at 2.5 %, median and 97.5 % (data/reference/lobovsky2014/).
const LOBOVSKY_SENSOR1: &str = include_str!("../../data/reference/lobovsky2014/sensor1.csv");
/// Lobovsky et al. (2014): the surge front, `t_star, x / H` from the gate, on its own clock.
const LOBOVSKY_FRONT: &str = include_str!("../../data/reference/lobovsky2014/front.csv");

/// The pressure (in `rho g H`) at which the flow counts as arrived at a sensor, in the
/// measurement and in a run alike: above the measured curves' scatter before the impact
/// (|p_star| < 0.01) and far below the impact's rise (the median reaches 2.66).
pub const ARRIVAL_THRESHOLD: f64 = 0.05;

/// The moving mean's width (in `sqrt(H / g)`) of the scores against the Lobovsky experiment:
/// 4 ms in its tank. The widest of 1, 2, 4, 8, 16 and 40 ms that blurs the measured median less
/// than a third of the experiment's own scatter over the 50 ms after the impact (the median
/// against its own moving mean: 0.12 `rho g H` RMS at 4 ms, 0.20 at 8 ms, 0.50 at 40 ms,
/// against a mean half-band of 0.38; docs/validation.md), and four samples of a run's 1 ms
/// history, enough to average its grid-scale spikes.
pub const EXPERIMENT_WINDOW: f64 = 0.0229;

/// The dam break of Lobovsky et al. (2014) as measured, Froude-scaled: time in `sqrt(H / g)`,
/// lengths in H, pressure in `rho g H`.
#[derive(Debug, Clone)]
pub struct Lobovsky {
    /// Sensor 1's pressure band.
    pub sensor1: Band,
    /// The surge front `(t, x)` from the gate, on the pressure's clock ([`Lobovsky::front_clock_lead`]).
    pub front: Vec<(f64, f64)>,
}

impl Lobovsky {
    /// The tank's length from the upstream wall to the downstream one over H
    /// ([`crate::config::lobovsky_tank`]: 1.61 m over 0.3 m).
    pub const TANK_LENGTH: f64 = tank::LENGTH / tank::COLUMN_HEIGHT;
    /// The column's width over H (0.6 m over 0.3 m).
    pub const COLUMN_WIDTH: f64 = tank::COLUMN_WIDTH / tank::COLUMN_HEIGHT;
    /// Sensor 1's centre above the floor on the downstream wall over H (3 mm over 0.3 m).
    pub const SENSOR1_HEIGHT: f64 = tank::SENSORS[0].1 / tank::COLUMN_HEIGHT;

    /// The measured series, the front moved onto the pressure's clock.
    pub fn load() -> Self {
        let rows = reference_rows(LOBOVSKY_SENSOR1);
        let curve = |k: usize| rows.iter().map(|r| (r[0], r[k])).collect::<Vec<_>>();
        let sensor1 = Band {
            low: curve(1),
            median: curve(2),
            high: curve(3),
        };
        let lead = Self::front_clock_lead(&sensor1);
        let front = reference_rows(LOBOVSKY_FRONT)
            .into_iter()
            .map(|r| (r[0] - lead, r[1]))
            .filter(|(t, _)| *t >= 0.0)
            .collect();
        Self { sensor1, front }
    }

    /// How far the front's clock runs ahead of the pressure's (in `sqrt(H / g)`): the measured
    /// front reaches the downstream wall (within 0.01 H) 0.127 after the median pressure at
    /// sensor 1, 3 mm up that wall, reaches [`ARRIVAL_THRESHOLD`]. The two files come from
    /// different records; the flow wets the sensor as its front reaches the wall, so the two
    /// events are one (docs/validation.md).
    pub fn front_clock_lead(sensor1: &Band) -> f64 {
        let wall = Self::TANK_LENGTH - Self::COLUMN_WIDTH - 0.01;
        let front = reference_rows(LOBOVSKY_FRONT);
        let at_wall = front.iter().find(|r| r[1] >= wall).map_or(0.0, |r| r[0]);
        let arrival = crate::scores::series::arrival(&sensor1.median, ARRIVAL_THRESHOLD);
        at_wall - arrival.unwrap_or(at_wall)
    }

    /// Whether a dam break is this experiment's tank (lengths over the column height within
    /// 1%), and if so which of its probes is sensor 1 (within `dp` of the sensor's centre).
    pub fn sensor1_probe(case: &DambreakCase) -> Option<usize> {
        let h = case.column_height;
        let near = |a: f64, b: f64| (a - b).abs() <= 0.01 * b;
        if !(near(case.tank_length / h, Self::TANK_LENGTH)
            && near(case.column_width / h, Self::COLUMN_WIDTH))
        {
            return None;
        }
        case.probes.iter().position(|p| {
            (p.x - case.tank_length).abs() <= case.dp
                && (p.y - Self::SENSOR1_HEIGHT * h).abs() <= case.dp
        })
    }

    /// The scores against the experiment (`exp_*`), Froude-scaled: sensor 1's history
    /// (`sensor1`, t in s and p in Pa) against its band over [`EXPERIMENT_WINDOW`], the run's
    /// front (`front`, t and x in s and m) against the measured one until it reaches the
    /// downstream wall at `tank_length` (within `dp`, where a front parks).
    pub fn score(
        &self,
        case: &DambreakCase,
        pressure_scale: f64,
        tank_length: f64,
        sensor1: &[(f64, f64)],
        front: &[(f64, f64)],
        scores: &mut Scores,
    ) {
        let height = case.column_height;
        let time_scale = (height / case.gravity).sqrt();
        let pressure: Vec<_> = sensor1
            .iter()
            .map(|(t, p)| (t / time_scale, p / pressure_scale))
            .collect();
        let band = against_band(
            &pressure,
            &self.sensor1,
            EXPERIMENT_WINDOW,
            ARRIVAL_THRESHOLD,
        );
        scores.exp_arrival_error = band.arrival_error.map(|e| e * time_scale);
        scores.exp_probe_rms = band.rms;
        scores.exp_peak_error = against_measurement(
            &pressure,
            &self.sensor1.median,
            EXPERIMENT_WINDOW,
            ARRIVAL_THRESHOLD,
            f64::INFINITY,
        )
        .peak_error;
        scores.exp_band_share = band.share_in_band;
        let gate = case.column_width;
        let front: Vec<_> = front
            .iter()
            .map(|(t, x)| (t / time_scale, (x - gate) / height))
            .collect();
        let wall = (tank_length - gate - case.dp) / height;
        scores.exp_front_rms = front_error(&front, &self.front, 1.0, wall);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{CaseConfig, Config, Setting};

    /// The Lobovsky series load Froude-scaled: 25,001 pressure samples to t = 1.25 s
    /// (7.15 sqrt(H/g)), the median's impact peak 2.66 rho g H between its percentiles, and the
    /// front moved onto the pressure's clock by the 0.1275 between the front's wall arrival
    /// (2.573) and the median's (2.446), so the moved front reaches the wall as the pressure
    /// rises.
    #[test]
    fn the_lobovsky_series_share_one_clock() {
        let lobovsky = Lobovsky::load();
        let band = &lobovsky.sensor1;
        assert_eq!(band.median.len(), 25_001);
        let end = band.median.last().expect("samples").0;
        assert!((end * (0.3f64 / 9.81).sqrt() - 1.25).abs() < 1e-3, "{end}");
        let peak = band.median.iter().map(|s| s.1).fold(f64::MIN, f64::max);
        assert!((peak - 2.66).abs() < 0.01, "{peak}");
        for ((lo, m), hi) in band.low.iter().zip(&band.median).zip(&band.high) {
            assert!(lo.1 <= m.1 && m.1 <= hi.1, "at t* {}", m.0);
        }
        let lead = Lobovsky::front_clock_lead(band);
        assert!((lead - 0.1275).abs() < 1e-3, "{lead}");
        let wall = Lobovsky::TANK_LENGTH - Lobovsky::COLUMN_WIDTH - 0.01;
        let at_wall = lobovsky
            .front
            .iter()
            .find(|p| p.1 >= wall)
            .expect("reaches")
            .0;
        let arrival = crate::scores::series::arrival(&band.median, ARRIVAL_THRESHOLD).unwrap();
        assert!((at_wall - arrival).abs() < 1e-9);
    }

    /// The scores against the experiment apply to its tank alone, and find sensor 1 among the
    /// probes by position: the shipped configuration's `s1` at any resolution; none in the
    /// paper's tank or with the probe moved up.
    #[test]
    fn sensor_one_is_found_by_position_in_the_experiments_tank_only() {
        let case_of = |name: &str, settings: &[Setting]| match Config::resolve(name, settings)
            .expect("valid")
            .case
        {
            CaseConfig::Dambreak(c) => c,
            CaseConfig::Hydrostatic(_) => unreachable!(),
        };
        for dp in [0.002, 0.003, 0.004] {
            let case = case_of("lobovsky", &[Setting::new("case.dp", dp)]);
            assert_eq!(Lobovsky::sensor1_probe(&case), Some(0), "dp {dp}");
        }
        assert_eq!(Lobovsky::sensor1_probe(&case_of("dambreak", &[])), None);
        let mut moved = case_of("lobovsky", &[]);
        moved.probes[0].y = 0.01;
        assert_eq!(Lobovsky::sensor1_probe(&moved), None);
        moved.probes[0].y = 0.003;
        moved.column_width = 0.5;
        assert_eq!(Lobovsky::sensor1_probe(&moved), None);
    }

    /// The shipped copies of the measurement carry a header of their source; their numbers are
    /// `shared/reference/`'s where it is present.
    #[test]
    fn embedded_measurements_equal_the_shared_ones() {
        let shared = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/reference");
        for (name, embedded) in [
            ("lobovsky2014/sensor1.csv", LOBOVSKY_SENSOR1),
            ("lobovsky2014/front.csv", LOBOVSKY_FRONT),
        ] {
            if let Ok(text) = std::fs::read_to_string(shared.join(name)) {
                let data: Vec<&str> = embedded.lines().filter(|l| !l.starts_with('#')).collect();
                assert_eq!(data, text.lines().collect::<Vec<_>>(), "{name}");
            }
        }
    }
}
