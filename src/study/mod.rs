//! The study engine: study files (`definition`), their expansion into fully resolved runs
//! (`expand`), the parallel, resumable orchestrator (`orchestrate`), the optimiser (`optimise`, with argmin's solvers and
//! the constrained Bayesian search of `bayesian`, and the maps of what a search learnt,
//! `surrogate`),
//! the linear stability prediction of every run (`predict`), the results table and the folder's lock (`table`), a dam-break study's reference run
//! (`reference`), and cluster runs: SLURM array scripts
//! (`slurm`) whose shards `merge` combines.

pub mod bayesian;
pub mod definition;
pub mod expand;
pub mod merge;
pub mod optimise;
pub mod orchestrate;
pub mod predict;
pub mod progress;
pub mod reference;
pub mod slurm;
pub mod surrogate;
pub mod table;

pub use definition::{load, Study};
pub use expand::{expand, RunSpec};
