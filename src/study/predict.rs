//! The linear stability prediction (`crate::stability`) of every run of a sweep, written as
//! `stability.csv` next to the study's `runs.csv`, so that prediction and simulation can be set
//! side by side run by run (same `run_id`).

use std::path::Path;

use crate::error::Result;
use crate::output::{num, write_csv_atomic};
use crate::stability::predict;

use super::orchestrate::varied_values;
use super::RunSpec;

/// Columns after `run_id` and the varied parameters.
pub const PREDICTION_COLUMNS: &[&str] = &[
    "k",
    "sound_speed",
    "h",
    "height_over_h",
    "ki",
    "kd",
    "margin",
    "growth_rate",
    "predicted_stable",
    "ki_factor_critical",
    "settling_rate",
];

/// Writes `<out>/stability.csv`: one row per run, in study order.
pub fn write_predictions(out: &Path, varied_columns: &[String], runs: &[RunSpec]) -> Result<()> {
    debug_assert!(runs.iter().all(|r| r.varied.len() == varied_columns.len()));
    let mut header = vec!["run_id".to_string()];
    header.extend(varied_columns.iter().cloned());
    header.extend(PREDICTION_COLUMNS.iter().map(|c| c.to_string()));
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
                num(p.ki),
                num(p.kd),
                num(p.margin),
                num(p.growth_rate),
                u8::from(p.stable()).to_string(),
                num(p.ki_factor_critical()),
                num(p.settling_rate),
            ]);
            row
        })
        .collect();
    write_csv_atomic(&out.join("stability.csv"), &header, &rows)
}
