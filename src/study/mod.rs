//! The study engine: study files (`definition`), their expansion into fully resolved runs
//! (`expand`) and the parallel, resumable orchestrator (`orchestrate`).

pub mod definition;
pub mod expand;
pub mod optimise;
pub mod orchestrate;
pub mod progress;

pub use definition::{load, Study};
pub use expand::{expand, RunSpec};
