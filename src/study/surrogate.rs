//! What an optimisation learnt, as maps (`surrogate.csv`, drawn as the report's surrogate
//! figures): Gaussian-process models (egobox-gp's ordinary kriging, the kind the Bayesian
//! search fits) of the evaluations the search ran, refitted on its history, then predicted over
//! each pair of parameters with the others held at the best evaluation's values:
//! - the objective, modelled in `log10` (the costs span decades) over the runs that finished
//!   `ok`;
//! - the feasibility: the probability that a run finishes `ok` (a model of 1 for `ok`, 0 for
//!   the others, clamped to [0, 1], as the search's viability failsafe) times, for each
//!   `[scoring]` constraint, the probability that its margin is not positive, `Phi(-mu / sigma)`
//!   of a model of `asinh(margin)` (a compression that keeps the sign, so that the margins'
//!   decades do not swamp the model).
//!
//! The points live in the unit cube of [`super::optimise`] (log-scaled parameters as there).
//! This file knows nothing of runs or figures: it maps whatever samples it is given.

use egobox_gp::correlation_models::SquaredExponentialCorr;
use egobox_gp::mean_models::ConstantMean;
use egobox_gp::GaussianProcess;
use linfa::prelude::{Dataset, Fit};
use ndarray::{Array1, Array2};

use super::bayesian::Outcome;

/// Cells a side of each pair's map.
pub const GRID: usize = 21;

/// One evaluation the search ran: its point of the unit cube and what it learnt there.
#[derive(Debug, Clone)]
pub struct Sample {
    pub unit: Vec<f64>,
    pub outcome: Outcome,
}

type Gp = GaussianProcess<f64, ConstantMean, SquaredExponentialCorr>;

/// What a sample that finished `ok` learnt: its objective and its constraints' margins.
type Finished = (f64, Vec<f64>);

/// The models of an optimisation's samples.
pub struct Surrogate {
    /// `log10` of the objective, over the samples that finished `ok`.
    log_objective: Gp,
    /// `asinh` of each constraint's margin, over the same samples.
    margins: Vec<Gp>,
    /// Whether a run finishes `ok` (1) or not (0), over every sample; none when all did.
    ok: Option<Gp>,
}

/// What the models predict at one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prediction {
    /// The predicted objective (its model's mean, back from `log10`).
    pub objective: f64,
    /// The probability that a run there finishes `ok` within every bound.
    pub feasibility: f64,
}

/// An ordinary kriging model of `y` at the rows of `x`, with `nugget` the noise it allows
/// (relative to the process variance): a little for margins and outcomes, which jump between
/// near neighbours (a run that is `ok` beside one that is not), so that the model smooths them
/// rather than bending between them.
fn fit(x: &Array2<f64>, y: Array1<f64>, nugget: f64) -> Option<Gp> {
    Gp::params(ConstantMean::default(), SquaredExponentialCorr::default())
        .nugget(nugget)
        .fit(&Dataset::new(x.clone(), y))
        .ok()
}

/// The nugget of the objective's model (an interpolation but for round-off).
const OBJECTIVE_NUGGET: f64 = 1e-6;
/// The nugget of the margins' and the outcome's models.
const JUMPY_NUGGET: f64 = 1e-2;

/// The standard normal distribution function (Abramowitz and Stegun 7.1.26 for `erf`, within
/// 1.5e-7).
fn normal_cdf(z: f64) -> f64 {
    let x = z.abs() / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.327_591_1 * x);
    let poly = t
        * (0.254_829_592
            + t * (-0.284_496_736
                + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
    let erf = 1.0 - poly * (-x * x).exp();
    if z >= 0.0 {
        0.5 * (1.0 + erf)
    } else {
        0.5 * (1.0 - erf)
    }
}

impl Surrogate {
    /// The models of `samples`; `None` with fewer than `d + 2` samples that finished `ok` with
    /// a positive objective (too few to learn a surface of `d` parameters), or when a model
    /// cannot be fitted.
    pub fn fit(samples: &[Sample]) -> Option<Self> {
        let dimensions = samples.first()?.unit.len();
        let ok: Vec<(&Vec<f64>, &Finished)> = samples
            .iter()
            .filter_map(|s| s.outcome.as_ref().map(|o| (&s.unit, o)))
            .filter(|(_, (objective, _))| *objective > 0.0 && objective.is_finite())
            .collect();
        if ok.len() < dimensions + 2 {
            return None;
        }
        let points = |rows: &[&Vec<f64>]| {
            Array2::from_shape_fn((rows.len(), dimensions), |(i, j)| rows[i][j])
        };
        let ok_points = points(&ok.iter().map(|(x, _)| *x).collect::<Vec<_>>());
        let log_objective = fit(
            &ok_points,
            ok.iter()
                .map(|(_, (objective, _))| objective.log10())
                .collect(),
            OBJECTIVE_NUGGET,
        )?;
        let constraints = ok[0].1 .1.len();
        let margins = (0..constraints)
            .map(|k| {
                fit(
                    &ok_points,
                    ok.iter().map(|(_, (_, m))| m[k].asinh()).collect(),
                    JUMPY_NUGGET,
                )
            })
            .collect::<Option<Vec<_>>>()?;
        let ok_model = if ok.len() < samples.len() {
            let all = points(&samples.iter().map(|s| &s.unit).collect::<Vec<_>>());
            let finished = samples
                .iter()
                .map(|s| if s.outcome.is_some() { 1.0 } else { 0.0 })
                .collect();
            Some(fit(&all, finished, JUMPY_NUGGET)?)
        } else {
            None
        };
        Some(Self {
            log_objective,
            margins,
            ok: ok_model,
        })
    }

    /// The predictions at `points` (rows of the unit cube).
    pub fn predict(&self, points: &Array2<f64>) -> Option<Vec<Prediction>> {
        let objective = self.log_objective.predict(points).ok()?;
        let mut feasibility = vec![1.0; points.nrows()];
        for model in &self.margins {
            let mean = model.predict(points).ok()?;
            let variance = model.predict_var(points).ok()?;
            for ((f, &mu), &var) in feasibility.iter_mut().zip(&mean).zip(&variance) {
                let sigma = var.max(0.0).sqrt();
                *f *= if sigma > 1e-12 {
                    normal_cdf(-mu / sigma)
                } else if mu <= 0.0 {
                    1.0
                } else {
                    0.0
                };
            }
        }
        if let Some(model) = &self.ok {
            for (f, p) in feasibility.iter_mut().zip(model.predict(points).ok()?) {
                *f *= p.clamp(0.0, 1.0);
            }
        }
        Some(
            objective
                .iter()
                .zip(feasibility)
                .map(|(&log, feasibility)| Prediction {
                    objective: 10f64.powf(log),
                    feasibility,
                })
                .collect(),
        )
    }

    /// The map over parameters `x` and `y` (indices into the cube's axes), the others at
    /// `through`: [`GRID`] by [`GRID`] cell centres `(u_x, u_y)` of the unit square, row by row
    /// from the lowest `u_y`, with their predictions.
    pub fn map(
        &self,
        x: usize,
        y: usize,
        through: &[f64],
    ) -> Option<Vec<((f64, f64), Prediction)>> {
        let centre = |k: usize| (k as f64 + 0.5) / GRID as f64;
        let cells: Vec<(f64, f64)> = (0..GRID * GRID)
            .map(|k| (centre(k % GRID), centre(k / GRID)))
            .collect();
        let points = Array2::from_shape_fn((cells.len(), through.len()), |(i, j)| {
            if j == x {
                cells[i].0
            } else if j == y {
                cells[i].1
            } else {
                through[j]
            }
        });
        Some(cells.into_iter().zip(self.predict(&points)?).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A bowl `10^(1 + (x0 - 0.3)^2 + (x1 - 0.3)^2)` sampled on a 7 by 7 lattice, feasible
    /// where `x0 + x1 >= 1` (margin `1 - x0 - x1`), and a corner `x0, x1 > 0.85` that never
    /// finishes: the map reads the objective back within 5% at cells between the samples, calls
    /// the feasible side feasible and the infeasible side not (away from the boundary), and
    /// marks the failing corner unlikely.
    #[test]
    fn maps_read_back_the_objective_and_the_feasible_side() {
        let truth = |x: f64, y: f64| 10f64.powf(1.0 + (x - 0.3).powi(2) + (y - 0.3).powi(2));
        let mut samples = Vec::new();
        for i in 0..7 {
            for j in 0..7 {
                let (x, y) = (i as f64 / 6.0, j as f64 / 6.0);
                let outcome = (!(x > 0.85 && y > 0.85)).then(|| (truth(x, y), vec![1.0 - x - y]));
                samples.push(Sample {
                    unit: vec![x, y],
                    outcome,
                });
            }
        }
        let surrogate = Surrogate::fit(&samples).expect("the models fit");
        let map = surrogate.map(0, 1, &[0.5, 0.5]).expect("the map predicts");
        assert_eq!(map.len(), GRID * GRID);
        for &((x, y), p) in &map {
            if x + y < 1.6 {
                let t = truth(x, y);
                assert!(
                    (p.objective / t - 1.0).abs() < 0.05,
                    "objective at ({x}, {y}): {} against {t}",
                    p.objective
                );
            }
            if x + y > 1.25 && (x < 0.8 || y < 0.8) {
                assert!(p.feasibility > 0.8, "feasible side at ({x}, {y}): {p:?}");
            }
            if x + y < 0.75 {
                assert!(p.feasibility < 0.2, "infeasible side at ({x}, {y}): {p:?}");
            }
            if x > 0.95 && y > 0.95 {
                assert!(p.feasibility < 0.5, "failing corner at ({x}, {y}): {p:?}");
            }
        }
        // Too few finished samples for two parameters: no model.
        assert!(Surrogate::fit(&samples[..3]).is_none());
    }

    /// The distribution function against values of the standard normal table.
    #[test]
    fn normal_cdf_matches_the_table() {
        for (z, p) in [
            (0.0, 0.5),
            (1.0, 0.841_344_7),
            (-1.96, 0.024_997_9),
            (3.0, 0.998_650_1),
        ] {
            assert!(
                (normal_cdf(z) - p).abs() < 2e-7,
                "Phi({z}) = {}",
                normal_cdf(z)
            );
        }
    }
}
