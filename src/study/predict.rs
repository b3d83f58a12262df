//! The linear stability prediction (`crate::stability`) of every run of a sweep, written as
//! `stability.csv` next to the study's `runs.csv`, so that prediction and simulation can be set
//! side by side run by run (same `run_id`).

use std::path::Path;

use crate::error::Result;
use crate::output::{num, write_csv_atomic};
use crate::stability::{predict, prediction_cells, PREDICTION_COLUMNS};

use super::expand::{varied_values, RunSpec};

/// Columns after `run_id` and the varied parameters, before the prediction's own
/// (`stability::PREDICTION_COLUMNS`): the lowest mode's wave number k (1/m), c (m/s), h (m) and
/// `length_over_h`, the body's length `pi / (2k)` over h (H/h for the hydrostatic column).
pub const SCALE_COLUMNS: &[&str] = &["k", "sound_speed", "h", "length_over_h"];

/// Writes `<out>/stability.csv`: one row per run, in study order.
pub fn write_predictions(out: &Path, varied_columns: &[String], runs: &[RunSpec]) -> Result<()> {
    debug_assert!(runs.iter().all(|r| r.varied.len() == varied_columns.len()));
    let mut header = vec!["run_id".to_string()];
    header.extend(varied_columns.iter().cloned());
    header.extend(
        SCALE_COLUMNS
            .iter()
            .chain(PREDICTION_COLUMNS)
            .map(|c| c.to_string()),
    );
    let rows: Vec<Vec<String>> = runs
        .iter()
        .map(|r| {
            let p = predict(&r.config);
            let mut row = vec![r.run_id.clone()];
            row.extend(varied_values(r));
            row.extend([
                num(p.k),
                num(p.c),
                num(p.h),
                num(std::f64::consts::FRAC_PI_2 / (p.k * p.h)),
            ]);
            row.extend(prediction_cells(&p));
            row
        })
        .collect();
    write_csv_atomic(&out.join("stability.csv"), &header, &rows)
}
