//! SPHERIC validation test 2 (Kleefsman et al. 2005): the MARIN 3D dam break on a box, as a
//! dam break of [`super::dambreak`] with a box (`case.boxes`), the pressure probe P1 on the
//! box's front face and the water-height gauge H2 upstream of it (the shipped configuration
//! `spheric2`, whose geometry is the one place its numbers live). This file holds the
//! measurement, recognises a case as this experiment, and scores a run's P1 and H2 against it
//! (docs/spheric2.md).

use super::measured::reference_rows;
use crate::config::{CaseConfig, Config, DambreakCase};
use crate::scores::series::{against_measurement, span_mean_error, MeasuredScores};
use crate::scores::Scores;

/// The measured pressure at P1 (t in s, p in Pa).
const P1: &str = include_str!("../../data/reference/spheric2/P1.csv");
/// The measured water height at H2 (t in s, height in m).
const H2: &str = include_str!("../../data/reference/spheric2/H2.csv");

/// The moving mean's width of the scores against the measurement (s): 20 ms, ten periods of
/// the grid-scale ringing a probe shows at dp = 0.02 m (`c / h` about 700 Hz), while it lowers
/// the measured impact peak at P1 by 12% (11.2 to 9.9 kPa; 5% at 5 ms, 16% at 40 ms) and
/// departs from the measured series by 92 Pa RMS, 0.017 `rho g H` (docs/spheric2.md).
pub const WINDOW: f64 = 0.02;

/// The pressure (in `rho g H`) at which the flow counts as arrived at P1, in the measurement
/// and a run alike: 270 Pa, above the measured series' scatter before the impact (-46 to
/// 25 Pa) and far below the impact's rise (to 11.2 kPa).
pub const PRESSURE_ARRIVAL: f64 = 0.05;

/// The water height (in H) at which the flow counts as arrived at H2: 0.055 m, above what a
/// gauge of this kernel can see at dp = 0.02 m (a layer thinner than about h = 0.035 m fills
/// less than half the support) and below the measured height a tenth of a second after it
/// rises (0.074 m mean from 0.4 to 0.5 s).
pub const HEIGHT_ARRIVAL: f64 = 0.1;

/// P1's first peak is the impact on the box: the largest moving mean before 1 s (measured
/// 9.9 kPa at 0.41 s; the next high, the returning wave, is 2.6 kPa at 4.8 s).
pub const PRESSURE_PEAK_UNTIL: f64 = 1.0;

/// H2's first crest is the wave back from the box and the wall behind it: the largest moving
/// mean before 2 s (measured 0.339 m at 1.78 s).
pub const HEIGHT_PEAK_UNTIL: f64 = 2.0;

/// The measured series (SI units).
#[derive(Debug, Clone)]
pub struct Measurement {
    pub pressure: Vec<(f64, f64)>,
    pub height: Vec<(f64, f64)>,
}

impl Measurement {
    pub fn load() -> Self {
        let series = |text: &str| {
            reference_rows(text)
                .into_iter()
                .map(|r| (r[0], r[1]))
                .collect()
        };
        Self {
            pressure: series(P1),
            height: series(H2),
        }
    }
}

/// The probes of a case that are the experiment's P1 and H2, each when present.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Instruments {
    /// The index of P1 among `case.probes`.
    pub p1: Option<usize>,
    /// The index of H2 among `case.gauges`.
    pub h2: Option<usize>,
}

/// Whether a dam break is SPHERIC test 2's tank (3D, the tank's length and width, the column
/// and the box of the shipped `spheric2` within 1% of its lengths or `dp`), and which of its
/// probe and gauge stand where P1 and H2 do (within `dp`). `None` for any other case.
pub fn instruments(case: &DambreakCase) -> Option<Instruments> {
    let Ok(Config {
        case: CaseConfig::Dambreak(shipped),
        ..
    }) = Config::defaults("spheric2")
    else {
        return None;
    };
    let near = |a: f64, b: f64| (a - b).abs() <= 0.01 * b.abs().max(case.dp);
    let within_dp = |a: f64, b: f64| (a - b).abs() <= case.dp;
    let same_box = |a: &crate::config::Obstacle, b: &crate::config::Obstacle| {
        (0..3).all(|axis| {
            let (ea, eb) = (a.extent(axis), b.extent(axis));
            within_dp(ea[0], eb[0]) && within_dp(ea[1], eb[1])
        })
    };
    let tank = case.dimensions == 3
        && near(case.tank_length, shipped.tank_length)
        && near(case.tank_width, shipped.tank_width)
        && near(case.column_width, shipped.column_width)
        && near(case.column_height, shipped.column_height)
        && shipped
            .boxes
            .iter()
            .all(|b| case.boxes.iter().any(|c| same_box(b, c)));
    if !tank {
        return None;
    }
    let middle = 0.5 * case.tank_width;
    let (p1, h2) = (&shipped.probes[0], &shipped.gauges[0]);
    let across =
        |a: Option<f64>, b: Option<f64>| within_dp(a.unwrap_or(middle), b.unwrap_or(middle));
    Some(Instruments {
        p1: case.probes.iter().position(|p| {
            within_dp(p.x, p1.x) && within_dp(p.y, p1.y) && across(p.across, p1.across)
        }),
        h2: case
            .gauges
            .iter()
            .position(|g| within_dp(g.x, h2.x) && across(g.across, h2.across)),
    })
}

/// The span of P1's quasi-static load after the impact (s): from the impact's end to before
/// the wave back from the far wall, where the measured P1 holds 2.6 to 3.6 kPa (mean 3.02 kPa)
/// and a controller's integral that wound down in the collapse shows as a load read low.
pub const LOAD_SPAN: [f64; 2] = [0.7, 1.7];

/// A run's histories at P1 and H2 and the measurement they are scored against.
pub struct Record {
    /// The time series' columns of P1's pressure and H2's height and wetted length.
    p1_column: Option<usize>,
    h2_columns: Option<[usize; 2]>,
    measurement: Measurement,
    pressure: Vec<(f64, f64)>,
    height: Vec<(f64, f64)>,
    wetted: Vec<(f64, f64)>,
}

impl Record {
    /// The record of a case that is the experiment with P1 or H2 among its instruments, whose
    /// readings are the time series' `columns`.
    pub fn of(case: &DambreakCase, columns: &[String]) -> Option<Self> {
        let instruments = instruments(case)?;
        let column = |name: String| columns.iter().position(|c| *c == name);
        let p1_column = instruments
            .p1
            .and_then(|k| column(format!("probe_{}", case.probes[k].name)));
        let h2_columns = instruments.h2.and_then(|k| {
            let name = &case.gauges[k].name;
            Some([
                column(format!("height_{name}"))?,
                column(format!("wetted_{name}"))?,
            ])
        });
        (p1_column.is_some() || h2_columns.is_some()).then(|| Self {
            p1_column,
            h2_columns,
            measurement: Measurement::load(),
            pressure: Vec::new(),
            height: Vec::new(),
            wetted: Vec::new(),
        })
    }

    /// Keeps a sample of P1's pressure and H2's height and wetted length at time `t` from the
    /// instruments' `readings` (one a column).
    pub fn sample(&mut self, t: f64, readings: &[f64]) {
        if let Some(k) = self.p1_column {
            self.pressure.push((t, readings[k]));
        }
        if let Some([height, wetted]) = self.h2_columns {
            self.height.push((t, readings[height]));
            self.wetted.push((t, readings[wetted]));
        }
    }

    /// The scores against the measurement: P1 in `exp_arrival_error`, `exp_probe_rms` (over
    /// `pressure_scale = rho0 g H`) and `exp_peak_error`; H2 in the `exp_height_*` columns and
    /// its wetted length in `exp_wetted_rms` (over the column's height `height`).
    pub fn score(&self, pressure_scale: f64, height: f64, scores: &mut Scores) {
        if self.p1_column.is_some() {
            let MeasuredScores {
                arrival_error,
                peak_error,
                rms,
            } = against_measurement(
                &self.pressure,
                &self.measurement.pressure,
                WINDOW,
                PRESSURE_ARRIVAL * pressure_scale,
                PRESSURE_PEAK_UNTIL,
            );
            scores.exp_arrival_error = arrival_error;
            scores.exp_peak_error = peak_error;
            scores.exp_probe_rms = rms.map(|r| r / pressure_scale);
            scores.exp_load_error = span_mean_error(
                &self.pressure,
                &self.measurement.pressure,
                LOAD_SPAN[0],
                LOAD_SPAN[1],
            );
        }
        if self.h2_columns.is_some() {
            let s = against_measurement(
                &self.height,
                &self.measurement.height,
                WINDOW,
                HEIGHT_ARRIVAL * height,
                HEIGHT_PEAK_UNTIL,
            );
            scores.exp_height_arrival_error = s.arrival_error;
            scores.exp_height_peak_error = s.peak_error;
            scores.exp_height_rms = s.rms.map(|r| r / height);
            let wetted = against_measurement(
                &self.wetted,
                &self.measurement.height,
                WINDOW,
                HEIGHT_ARRIVAL * height,
                HEIGHT_PEAK_UNTIL,
            );
            scores.exp_wetted_rms = wetted.rms.map(|r| r / height);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Setting;

    fn case_of(settings: &[Setting]) -> DambreakCase {
        match Config::resolve("spheric2", settings).expect("valid").case {
            CaseConfig::Dambreak(c) => c,
            CaseConfig::Hydrostatic(_) => unreachable!(),
        }
    }

    /// The embedded measurement is the shared one, with its source header; 7,395 samples to
    /// 7.39 s, P1's impact of 11.2 kPa at 0.41 s and H2's crest of 0.341 m at 1.79 s.
    #[test]
    fn the_measurement_loads_as_shared() {
        let m = Measurement::load();
        assert_eq!((m.pressure.len(), m.height.len()), (7395, 7395));
        let shared = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/reference");
        for (name, embedded) in [("spheric2/P1.csv", P1), ("spheric2/H2.csv", H2)] {
            if let Ok(text) = std::fs::read_to_string(shared.join(name)) {
                let data: Vec<&str> = embedded.lines().filter(|l| !l.starts_with('#')).collect();
                assert_eq!(data, text.lines().collect::<Vec<_>>(), "{name}");
            }
        }
        let peak = |s: &[(f64, f64)], until: f64| {
            s.iter()
                .filter(|p| p.0 < until)
                .copied()
                .fold((0.0, f64::MIN), |a, p| if p.1 > a.1 { p } else { a })
        };
        let (t, p) = peak(&m.pressure, 1.0);
        assert!(
            (p - 11_240.0).abs() < 10.0 && (t - 0.415).abs() < 0.005,
            "{t} {p}"
        );
        let (t, h) = peak(&m.height, 2.0);
        assert!(
            (h - 0.3408).abs() < 1e-3 && (t - 1.787).abs() < 0.01,
            "{t} {h}"
        );
    }

    /// The shipped configuration is recognised at any resolution, with P1 and H2 found by
    /// position; moving the probe, the gauge or the box, or the case into 2D, is not the
    /// experiment (or not its instrument).
    #[test]
    fn the_experiment_is_recognised_by_its_geometry() {
        let both = Some(Instruments {
            p1: Some(0),
            h2: Some(0),
        });
        for dp in [0.01, 0.02, 0.04] {
            assert_eq!(instruments(&case_of(&[Setting::new("case.dp", dp)])), both);
        }
        let mut moved = case_of(&[]);
        moved.probes[0].y = 0.1;
        moved.gauges[0].x -= 0.1;
        assert_eq!(
            instruments(&moved),
            Some(Instruments { p1: None, h2: None })
        );
        let mut moved = case_of(&[]);
        moved.boxes[0].x = [moved.boxes[0].x[0] - 0.1, moved.boxes[0].x[1] - 0.1];
        assert_eq!(instruments(&moved), None);
        let mut moved = case_of(&[]);
        moved.tank_length = 3.0;
        assert_eq!(instruments(&moved), None);
        let dambreak = match Config::resolve("dambreak", &[]).expect("valid").case {
            CaseConfig::Dambreak(c) => c,
            CaseConfig::Hydrostatic(_) => unreachable!(),
        };
        assert_eq!(instruments(&dambreak), None);
    }

    /// The measurement scored against itself scores zero; a copy 50 ms late and 20% high
    /// scores an arrival error of 50 ms and a peak error of 0.2; the wetted length is scored
    /// apart from the height.
    #[test]
    fn the_scores_measure_lateness_and_height() {
        let case = case_of(&[]);
        let found = instruments(&case).expect("the experiment");
        let (p1, h2) = (found.p1.expect("P1"), found.h2.expect("H2"));
        // The time series' columns: P1's, then H2's height and wetted length.
        let columns = [
            format!("probe_{}", case.probes[p1].name),
            format!("height_{}", case.gauges[h2].name),
            format!("wetted_{}", case.gauges[h2].name),
        ];
        let mut record = Record::of(&case, &columns).expect("the experiment");
        let m = Measurement::load();
        for (p, h) in m.pressure.iter().zip(&m.height) {
            record.sample(p.0, &[p.1, h.1, h.1]);
        }
        let scale = 1000.0 * 9.81 * 0.55;
        let mut s = Scores::empty();
        record.score(scale, 0.55, &mut s);
        for v in [
            s.exp_arrival_error,
            s.exp_peak_error,
            s.exp_probe_rms,
            s.exp_load_error,
            s.exp_height_arrival_error,
            s.exp_height_peak_error,
            s.exp_height_rms,
            s.exp_wetted_rms,
        ] {
            assert_eq!(v, Some(0.0));
        }
        let mut record = Record::of(&case, &columns).expect("the experiment");
        for (p, h) in m.pressure.iter().zip(&m.height) {
            record.sample(p.0 + 0.05, &[1.2 * p.1, 1.2 * h.1, h.1]);
        }
        record.score(scale, 0.55, &mut s);
        let arrival = s.exp_arrival_error.expect("arrives");
        assert!((arrival - 0.05).abs() < 2e-3, "{arrival}");
        let height_arrival = s.exp_height_arrival_error.expect("arrives");
        assert!(height_arrival < 0.05, "{height_arrival}");
        assert!((s.exp_peak_error.expect("peak") - 0.2).abs() < 1e-9);
        assert!((s.exp_height_peak_error.expect("peak") - 0.2).abs() < 1e-9);
        assert!(s.exp_probe_rms.expect("rms") > 0.05);
        // The load is a mean over a second: a run 20% high reads it 20% high, and one that
        // ends inside the span has none.
        let mut record = Record::of(&case, &columns).expect("the experiment");
        for (p, h) in m.pressure.iter().zip(&m.height) {
            record.sample(p.0, &[1.2 * p.1, h.1, 1.2 * h.1]);
        }
        record.score(scale, 0.55, &mut s);
        assert!((s.exp_load_error.expect("load") - 0.2).abs() < 1e-9);
        // The wetted length is scored from its own series, apart from the height.
        assert_eq!(s.exp_height_rms, Some(0.0));
        assert!(s.exp_wetted_rms.expect("rms") > 0.01);
        let mut record = Record::of(&case, &columns).expect("the experiment");
        for (p, h) in m
            .pressure
            .iter()
            .zip(&m.height)
            .take_while(|(p, _)| p.0 < 1.5)
        {
            record.sample(p.0, &[p.1, h.1, h.1]);
        }
        record.score(scale, 0.55, &mut s);
        assert_eq!(s.exp_load_error, None);
    }

    /// The measured quasi-static load the score compares with: 3.02 kPa from 0.7 to 1.7 s, as
    /// docs/spheric2.md quotes it, summed here independently of `span_mean`.
    #[test]
    fn the_measured_load_after_the_impact_is_3_kpa() {
        let m = Measurement::load();
        let inside: Vec<f64> = m
            .pressure
            .iter()
            .filter(|(t, _)| (LOAD_SPAN[0]..=LOAD_SPAN[1]).contains(t))
            .map(|(_, p)| *p)
            .collect();
        assert!(inside.len() > 900, "{} samples", inside.len());
        let mean = inside.iter().sum::<f64>() / inside.len() as f64;
        assert!((mean - 3020.0).abs() < 10.0, "{mean}");
    }
}
