//! The study engine: study files (`definition`), their expansion into fully resolved runs
//! (`expand`), the parallel, resumable orchestrator (`orchestrate`), the optimiser (`optimise`)
//! and the linear stability prediction of every run (`predict`).

pub mod definition;
pub mod expand;
pub mod optimise;
pub mod orchestrate;
pub mod predict;
pub mod progress;

pub use definition::{load, Study};
pub use expand::{expand, RunSpec};
