//! `solver = "bayesian"`: constrained Bayesian optimisation (egobox's `Egor`, efficient global
//! optimisation). Gaussian-process surrogates of the objective and of each `[scoring]`
//! constraint, an expected improvement weighted by the predicted feasibility, and a surrogate
//! of the probability that a run finishes `ok` at all (egobox's viability failsafe): a run
//! that ends `unstable`, `noisy` or `failed` teaches the search where not to go, instead of
//! returning a huge penalty that a surrogate would smooth into its neighbours. The search
//! works in the unit cube of [`super::optimise`] (log-scaled parameters as there), starts from
//! a Latin hypercube and proposes a batch of points an iteration (one a worker), all from one
//! seed, so a killed search proposes the same points again and finds their runs in the table.
//! This file knows nothing of runs: it minimises whatever [`Evaluate`] returns.

use ndarray::{Array2, ArrayView2};
use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::input_error;

/// What the search learns of a point: the objective (lower is better) and each constraint's
/// margin (feasible at or below 0), or `None` where the run did not finish `ok`.
pub type Outcome = Option<(f64, Vec<f64>)>;

/// The evaluation of a batch of points of the unit cube, in order; an error ends the search.
pub type Evaluate<'a> = dyn Fn(&[Vec<f64>]) -> Result<Vec<Outcome>> + Sync + 'a;

/// The search's budget and shape.
#[derive(Debug, Clone, Copy)]
pub struct Plan {
    /// Parameters (the cube's dimension).
    pub dimensions: usize,
    /// Constraints of every outcome.
    pub constraints: usize,
    /// Most evaluations, the initial design included.
    pub evaluations: usize,
    /// Points a batch (the workers).
    pub batch: usize,
    pub seed: u64,
    pub strategy: Strategy,
}

/// How the search proposes: the two choices egobox leaves open that bear on a batch and on
/// runs that do not finish (docs/pruning.md, "The Bayesian search's two choices").
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Strategy {
    pub batch_belief: BatchBelief,
    pub unfinished: Unfinished,
}

/// What a batch's later points assume of its earlier ones, which are not run yet (egobox's
/// `QEiStrategy`, Ginsbourger et al. 2010).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BatchBelief {
    /// Each earlier point comes out at the surrogate's mean (the Kriging believer): where the
    /// mean is already the best, the next point is proposed beside it.
    #[default]
    Mean,
    /// Each earlier point comes out three standard deviations worse than the mean (the upper
    /// bound): the improvement expected near it falls, so the next point goes elsewhere.
    Pessimistic,
}

/// How the predicted probability that a run finishes `ok` (the viability surrogate, fitted to
/// the runs that did and did not) enters a proposal.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Unfinished {
    /// A floor: a proposal needs at least 25% (egobox's `MIN_PROBA_OF_VIABILITY`), and the log
    /// of the expected improvement is maximised above it.
    #[default]
    Floor,
    /// A weight: the expected improvement times that probability (egobox's EFI_P),
    /// on top of the floor. egobox offers it on the expected improvement itself, not its log,
    /// so this choice also changes the criterion from log EI to EI.
    Weighted,
}

impl Plan {
    /// The initial design: a Latin hypercube of `d + 1` points, at least 3 (a surrogate of a
    /// line needs two points and a third to learn its curvature), and as many more as make
    /// the rest of the budget whole batches, so that every evaluation is spent.
    pub fn initial_points(&self) -> usize {
        let least = (self.dimensions + 1).max(3);
        if self.evaluations <= least {
            return self.evaluations;
        }
        least + (self.evaluations - least) % self.batch.max(1)
    }

    /// The iterations the budget leaves after the initial design, a batch each.
    pub fn iterations(&self) -> usize {
        (self.evaluations - self.initial_points()) / self.batch.max(1)
    }

    /// The smallest budget that leaves the surrogate one batch to propose (its initial design
    /// the least one).
    pub fn least_evaluations(dimensions: usize, batch: usize) -> usize {
        (dimensions + 1).max(3) + batch.max(1)
    }
}

/// The fewest runs of the initial design that must finish `ok` for the surrogates to be fitted.
const LEAST_FINISHED: usize = 2;

/// How a search that did not fail ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ended {
    /// Its budget spent, or its initial design too unfinished to model (warned of).
    Budget,
    /// Early, after `evaluated` points: three batches running, every point egobox proposed lay
    /// too close to one already evaluated, which it takes for convergence (its
    /// `TerminationReason::SolverConverged`; its budget is an upper bound for that reason).
    Converged { evaluated: usize },
}

/// Minimises over the unit cube with `plan`'s budget, calling `evaluate` for the initial design
/// and for each batch; stops early on an error of `evaluate` (returned as it is) or when egobox
/// finds nothing new to propose ([`Ended::Converged`]).
pub fn minimise(plan: Plan, evaluate: &Evaluate<'_>) -> Result<Ended> {
    use egobox_ego::{EgorBuilder, FailsafeStrategy, FeasibleInfillStrategy, QEiStrategy};
    if plan.iterations() == 0 {
        return Err(input_error!(
            "solver \"bayesian\": max_evaluations = {} leaves no batch after the initial design of {} points (need at least {})",
            plan.evaluations,
            plan.initial_points(),
            Plan::least_evaluations(plan.dimensions, plan.batch)
        ));
    }
    use std::sync::atomic::{AtomicUsize, Ordering::SeqCst};
    // The first error of `evaluate` (egobox only sees its message).
    let failure: std::sync::Mutex<Option<crate::error::Error>> = std::sync::Mutex::new(None);
    // The points evaluated and those that finished `ok`: egobox cannot model an initial
    // design with fewer than [`LEAST_FINISHED`] of them (a smoke run's truncated runs, bounds
    // that are unstable throughout; with one it panics inside its Gaussian process), so the
    // search then ends after the design.
    let (evaluated, finished) = (AtomicUsize::new(0), AtomicUsize::new(0));
    let objective = |x: &ArrayView2<f64>| -> std::result::Result<Array2<f64>, String> {
        let points: Vec<Vec<f64>> = x.rows().into_iter().map(|r| r.to_vec()).collect();
        let outcomes = evaluate(&points).map_err(|e| {
            let message = e.to_string();
            failure
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .get_or_insert(e);
            message
        })?;
        let ok = outcomes.iter().filter(|o| o.is_some()).count();
        finished.fetch_add(ok, SeqCst);
        let designed = evaluated.fetch_add(points.len(), SeqCst) + points.len();
        if designed >= plan.initial_points() && finished.load(SeqCst) < LEAST_FINISHED {
            return Err("too few runs of the initial design finished `ok`".into());
        }
        let mut y = Array2::from_elem((points.len(), 1 + plan.constraints), f64::NAN);
        for (mut row, outcome) in y.rows_mut().into_iter().zip(outcomes) {
            if let Some((objective, margins)) = outcome {
                row[0] = objective;
                for (k, m) in margins.into_iter().enumerate().take(plan.constraints) {
                    row[1 + k] = m;
                }
            }
        }
        Ok(y)
    };
    let cube = Array2::from_shape_fn((plan.dimensions, 2), |(_, j)| j as f64);
    let belief = match plan.strategy.batch_belief {
        BatchBelief::Mean => QEiStrategy::KrigingBeliever,
        BatchBelief::Pessimistic => QEiStrategy::KrigingBelieverUpperBound,
    };
    let result = EgorBuilder::optimize(objective)
        .configure(|c| {
            let c = c
                .n_doe(plan.initial_points())
                .max_iters(plan.iterations())
                .n_cstr(plan.constraints)
                .configure_qei(|q| q.batch(plan.batch.max(1)).strategy(belief))
                .failsafe_strategy(FailsafeStrategy::Viability)
                .stop_on_error(true)
                .seed(plan.seed);
            match plan.strategy.unfinished {
                Unfinished::Floor => c,
                Unfinished::Weighted => c
                    .infill_criterion(Box::new(egobox_ego::criteria::EI))
                    .feasible_infill_strategy(FeasibleInfillStrategy::EfiP),
            }
        })
        .min_within(&cube)
        .and_then(|egor| egor.run());
    if let Some(e) = failure.into_inner().unwrap_or_else(|p| p.into_inner()) {
        return Err(e);
    }
    let finished = finished.into_inner();
    if result.is_err() && finished < LEAST_FINISHED {
        eprintln!(
            "warning: solver \"bayesian\": {finished} of the {} runs of the initial design finished `ok`, too few to model (at least {LEAST_FINISHED}): the search ends after it (its runs are in the history)",
            plan.initial_points()
        );
        return Ok(Ended::Budget);
    }
    let result = result.map_err(|e| input_error!("solver \"bayesian\" stopped: {e}"))?;
    let evaluated = evaluated.into_inner();
    let converged = matches!(
        result.state.get_termination_reason(),
        Some(egobox_ego::TerminationReason::SolverConverged)
    );
    Ok(if converged && evaluated < plan.evaluations {
        Ended::Converged { evaluated }
    } else {
        Ended::Budget
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// On a smooth bowl with a constraint that cuts off its bottom, the search spends its
    /// budget, finds a feasible point near the constrained optimum (on the constraint's
    /// boundary: x0 + x1 >= 1 around a bowl centred at (0.3, 0.3), optimum (0.5, 0.5), value
    /// 0.08), learns from points that fail (None) without stopping, and proposes the same
    /// points again from the same seed.
    #[test]
    fn finds_the_constrained_optimum_and_repeats_itself() {
        let plan = Plan {
            dimensions: 2,
            constraints: 1,
            evaluations: 23,
            batch: 2,
            seed: 7,
            strategy: Strategy::default(),
        };
        let search = || {
            let seen = std::sync::Mutex::new(Vec::<(Vec<f64>, Outcome)>::new());
            let evaluate = |points: &[Vec<f64>]| -> Result<Vec<Outcome>> {
                let out: Vec<Outcome> = points
                    .iter()
                    .map(|x| {
                        // A corner that never finishes.
                        if x[0] > 0.9 && x[1] > 0.9 {
                            return None;
                        }
                        let f = (x[0] - 0.3).powi(2) + (x[1] - 0.3).powi(2);
                        Some((f, vec![1.0 - x[0] - x[1]]))
                    })
                    .collect();
                let mut s = seen.lock().unwrap();
                s.extend(points.iter().cloned().zip(out.iter().cloned()));
                Ok(out)
            };
            minimise(plan, &evaluate).expect("the search runs");
            seen.into_inner().unwrap()
        };
        let first = search();
        assert_eq!(first.len(), plan.evaluations, "the budget is spent exactly");
        let best = first
            .iter()
            .filter_map(|(_, o)| o.as_ref())
            .filter(|(_, m)| m[0] <= 1e-3)
            .map(|(f, _)| *f)
            .fold(f64::INFINITY, f64::min);
        assert!((best - 0.08).abs() < 0.02, "best feasible {best}");
        let again = search();
        let points =
            |s: &[(Vec<f64>, Outcome)]| s.iter().map(|(x, _)| x.clone()).collect::<Vec<_>>();
        assert_eq!(
            points(&first),
            points(&again),
            "the same seed, the same points"
        );
    }

    /// On a smooth bowl with a budget far larger than it needs, the search runs out of new
    /// points: egobox rejects proposals too close to evaluated ones and, three batches
    /// running, ends; `minimise` says so with the count of the points it evaluated.
    #[test]
    fn a_search_with_nothing_new_to_propose_says_it_converged() {
        let plan = Plan {
            dimensions: 2,
            constraints: 0,
            evaluations: 200,
            batch: 2,
            seed: 7,
            strategy: Strategy::default(),
        };
        let count = std::sync::atomic::AtomicUsize::new(0);
        let evaluate = |points: &[Vec<f64>]| -> Result<Vec<Outcome>> {
            count.fetch_add(points.len(), std::sync::atomic::Ordering::SeqCst);
            Ok(points
                .iter()
                .map(|x| Some(((x[0] - 0.3).powi(2) + (x[1] - 0.6).powi(2), vec![])))
                .collect())
        };
        let ended = minimise(plan, &evaluate).expect("the search runs");
        let evaluated = count.into_inner();
        assert!(evaluated < plan.evaluations, "{evaluated} evaluated");
        assert_eq!(ended, Ended::Converged { evaluated });
    }

    /// An initial design that fails everywhere, or but for one run (where egobox's Gaussian
    /// process panics), ends the search after it, without an error: its evaluations are spent
    /// and recorded, and nothing more is asked. With two runs that finish, the search goes on
    /// and spends its budget.
    #[test]
    fn an_initial_design_that_fails_all_but_once_ends_the_search() {
        let plan = Plan {
            dimensions: 4,
            constraints: 4,
            evaluations: 16,
            batch: 2,
            seed: 46,
            strategy: Strategy::default(),
        };
        let calls = |finishing: usize| {
            let calls = std::sync::Mutex::new(0);
            let evaluate = |points: &[Vec<f64>]| -> Result<Vec<Outcome>> {
                let mut n = calls.lock().unwrap();
                Ok(points
                    .iter()
                    .map(|x| {
                        *n += 1;
                        (*n <= finishing).then(|| (x[0], vec![1.0 - x[1], 0.5 - x[2], x[3], 1.0]))
                    })
                    .collect())
            };
            minimise(plan, &evaluate).expect("no error");
            calls.into_inner().unwrap()
        };
        assert_eq!(calls(0), plan.initial_points());
        assert_eq!(calls(1), plan.initial_points());
        assert_eq!(calls(2), plan.evaluations);
    }

    /// The batches a search of `plan` proposes after its initial design on `outcome`, each as
    /// its points.
    fn batches(plan: Plan, outcome: impl Fn(&[f64]) -> Outcome + Sync) -> Vec<Vec<Vec<f64>>> {
        let calls = std::sync::Mutex::new(Vec::new());
        let evaluate = |points: &[Vec<f64>]| -> Result<Vec<Outcome>> {
            calls.lock().unwrap().push(points.to_vec());
            Ok(points.iter().map(|x| outcome(x)).collect())
        };
        minimise(plan, &evaluate).expect("the search runs");
        let mut calls = calls.into_inner().unwrap();
        calls.remove(0);
        calls
    }

    /// On the constrained bowl, believing each batch's first point at its upper bound instead
    /// of the surrogate's mean reaches egobox (the same seed proposes other points) and still
    /// finds the constrained optimum. Whether it spreads a batch is a question for a real
    /// search: on this bowl both beliefs converge on the optimum and propose twins there
    /// (docs/pruning.md).
    #[test]
    fn a_pessimistic_belief_proposes_otherwise_and_still_converges() {
        let plan = |batch_belief| Plan {
            dimensions: 2,
            constraints: 1,
            evaluations: 19,
            batch: 2,
            seed: 7,
            strategy: Strategy {
                batch_belief,
                ..Strategy::default()
            },
        };
        let bowl = |x: &[f64]| -> Outcome {
            let f = (x[0] - 0.3).powi(2) + (x[1] - 0.3).powi(2);
            Some((f, vec![1.0 - x[0] - x[1]]))
        };
        let (mean, pessimistic) = (
            batches(plan(BatchBelief::Mean), bowl),
            batches(plan(BatchBelief::Pessimistic), bowl),
        );
        assert_ne!(mean, pessimistic);
        let best = pessimistic
            .iter()
            .flatten()
            .filter_map(|x| bowl(x).filter(|(_, m)| m[0] <= 1e-3))
            .map(|(f, _)| f)
            .fold(f64::INFINITY, f64::min);
        assert!((best - 0.08).abs() < 0.02, "best feasible {best}");
    }

    /// A cost that falls towards a corner where no run finishes: weighting the expected
    /// improvement by the probability of finishing proposes fewer points inside the corner
    /// than the floor alone.
    #[test]
    fn a_weighted_search_spends_less_on_runs_that_do_not_finish() {
        let plan = |unfinished| Plan {
            dimensions: 2,
            constraints: 0,
            evaluations: 24,
            batch: 2,
            seed: 11,
            strategy: Strategy {
                unfinished,
                ..Strategy::default()
            },
        };
        let corner = |x: &[f64]| x[0] > 0.75 && x[1] > 0.75;
        let falling = |x: &[f64]| -> Outcome { (!corner(x)).then(|| (2.0 - x[0] - x[1], vec![])) };
        let in_corner = |unfinished| {
            batches(plan(unfinished), falling)
                .iter()
                .flatten()
                .filter(|x| corner(x))
                .count()
        };
        let (floor, weighted) = (
            in_corner(Unfinished::Floor),
            in_corner(Unfinished::Weighted),
        );
        assert!(weighted < floor, "floor {floor}, weighted {weighted}");
    }

    /// A budget that leaves no batch after the initial design is refused, naming the least.
    #[test]
    fn a_budget_without_room_is_refused() {
        let plan = Plan {
            dimensions: 4,
            constraints: 0,
            evaluations: 6,
            batch: 2,
            seed: 1,
            strategy: Strategy::default(),
        };
        let e = minimise(plan, &|_: &[Vec<f64>]| Ok(vec![])).expect_err("refused");
        assert!(e.to_string().contains("at least 7"), "{e}");
    }
}
