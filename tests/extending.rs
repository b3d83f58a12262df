//! A model added from outside the crates, through their public interface (docs/extending.md):
//! an equation of state written here, the linear law `p = c^2 (rho - rho0)` (Tait's eq. 9 to
//! first order), runs the hydrostatic column with every instrument and score of the shipped
//! models, and the physics the scores read is its own: the column's mean compression is
//! `g H / (2 c^2)`, the linear law's exact equilibrium, and halving the law's stiffness doubles
//! it.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use pidsph::config::{Config, Setting};
use pidsph::run::run_with_equation_of_state;
use pidsph::scores::Status;
use pidsph::sph::eos::{EquationOfState, Local};

/// `p = stiffness c^2 (rho - rho0)`: no integral, no derivative term. Counts its evaluations,
/// so the test sees that the run used it.
#[derive(Debug)]
struct Linear {
    rho0: f64,
    c2: f64,
    calls: Arc<AtomicU64>,
}

impl EquationOfState for Linear {
    fn uses_density_rate(&self) -> bool {
        false
    }

    fn pressure(&self, local: Local) -> f64 {
        self.calls.fetch_add(1, Ordering::Relaxed);
        self.c2 * (local.rho - self.rho0)
    }

    fn proportional_pressure(&self, rho: f64) -> f64 {
        self.c2 * (rho - self.rho0)
    }

    fn integral_rate(&self, _local: Local) -> f64 {
        0.0
    }
}

/// The column (H = 1 m, 0.5 m wide, dp = 0.05 m, walls under it) settled for 3 s under the linear law at
/// `stiffness` times c^2: its scores and the law's evaluations.
fn column(stiffness: f64) -> (pidsph::scores::Scores, u64, f64) {
    let config = Config::resolve(
        "hydrostatic",
        &[
            Setting::new("case.dp", 0.05),
            Setting::new("case.width", 0.5),
            Setting::new("numerics.end_time", 3.0),
            Setting::new("eos.model", "tait"),
        ],
    )
    .expect("valid configuration");
    let calls = Arc::new(AtomicU64::new(0));
    let rho0 = config.eos.rho0;
    let factory = |c: f64, _h: f64| -> Box<dyn EquationOfState> {
        Box::new(Linear {
            rho0,
            c2: stiffness * c * c,
            calls: calls.clone(),
        })
    };
    let scores = run_with_equation_of_state(&config, None, &factory).expect("the run completes");
    (
        scores,
        calls.load(Ordering::Relaxed),
        config.case.sound_speed(),
    )
}

#[test]
fn an_equation_of_state_written_outside_runs_a_column() {
    let (scores, calls, c) = column(1.0);
    assert_eq!(scores.status, Status::Ok, "{}", scores.status_reason);
    assert!(calls > 0, "the run never called the model");
    // The linear law's hydrostatic column: rho - rho0 = rho0 g (H - y) / c^2, whose mean over
    // the depth is rho0 g H / (2 c^2).
    let expected = 9.81 * 1.0 / (2.0 * c * c);
    let offset = scores.mean_density_offset.expect("a density offset");
    assert!(
        (offset / expected - 1.0).abs() < 0.15,
        "mean compression {offset:.3e}, linear equilibrium {expected:.3e}"
    );
    let error = scores.pressure_error.expect("a pressure profile");
    assert!(error < 0.05, "pressure against rho0 g (H - y): {error}");
    // Half the stiffness, twice the compression: the scores read this model's physics.
    let (soft, _, _) = column(0.5);
    let ratio = soft.mean_density_offset.expect("an offset") / offset;
    assert!((ratio - 2.0).abs() < 0.2, "compression ratio {ratio}");
}
