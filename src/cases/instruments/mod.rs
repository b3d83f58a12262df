//! The instruments of a dam break, one kind a file: the surge front along the floor
//! (`front.rs`, column `front_x`), pressure probes (`probe.rs`, `probe_<name>`) and wave gauges
//! (`gauge.rs`, `height_<name>` and `wetted_<name>`). Each kind is an [`Instrument`]: its
//! columns of the time series and one reading of each at a sample. [`of_dambreak`] is the one
//! list of kinds a dam break carries; a new kind is its file and its line there
//! (docs/extending.md). The experiments (`spheric2.rs`, `lobovsky.rs`) read the readings they
//! are compared with by column name.

use crate::config::{Config, DambreakCase};
use crate::sph::Simulation;

pub mod front;
pub mod gauge;
pub mod probe;

/// One kind of instrument of a case, configured.
pub trait Instrument<const D: usize>: Send {
    /// Its columns of the time series, in the order [`Instrument::sample`] reads them.
    fn columns(&self) -> Vec<String>;

    /// Appends one reading of each of its columns for the state of `sim`.
    fn sample(&mut self, sim: &Simulation<D>, row: &mut Vec<f64>);
}

/// The instruments of a dam break from its configuration, in the order of their columns.
pub fn of_dambreak<const D: usize>(
    config: &Config,
    case: &DambreakCase,
) -> Vec<Box<dyn Instrument<D>>> {
    vec![
        Box::new(front::SurgeFront::of(case)),
        Box::new(probe::Probes::of(config, case)),
        Box::new(gauge::Gauges::of(config, case)),
    ]
}

/// The middle plane across the tank (m, 3D), where probes and gauges stand unless given
/// ([`DambreakCase::middle_across`]; 0 in 2D, where nothing is across).
pub fn middle_across(config: &Config, case: &DambreakCase) -> f64 {
    if config.case.dimensions() == 3 {
        case.middle_across()
    } else {
        0.0
    }
}
