//! # pidsph
//!
//! A workbench for weakly compressible SPH with a PID-controlled equation of state
//! (B. Havasi-Tóth, "Improving the incompressibility condition of the explicit SPH method using
//! the control theory"; errata in `shared/paper/NOTES.md`).
//!
//! Data flow: a [`config::Config`] (case defaults plus `path = value` settings) is run by
//! [`run::run`], which builds the case ([`cases`]), steps the SPH core ([`sph`]) and scores the
//! run ([`scores`]), writing tables through [`output`].
//!
//! - [`sph`]: the embedded 2D core (kernel, particles, neighbour search, EOS, viscosity,
//!   integrators). It knows nothing of files or studies.
//! - [`cases`]: the hydrostatic column (and, later, the dam break) as parameterised data.
//! - [`config`]: the run configuration, its parameter paths, defaults, docs and validation.
//! - [`scores`]: metrics over the scoring window and the stability verdict.
//! - [`run`]: one run, its observers and output files.
//! - [`output`]: CSV writing that never leaves a half-written table looking complete.
//! - [`study`]: study files, their expansion into runs, the parallel resumable orchestrator.
//! - [`bench`]: the benchmark of the core.

pub mod bench;
pub mod cases;
pub mod config;
pub mod error;
pub mod output;
pub mod plot;
pub mod report;
pub mod roofline;
pub mod run;
pub mod scores;
/// The SPH core, its own crate (core/): `pidsph::sph` is `pidsph_core`.
pub use pidsph_core as sph;
pub mod stability;
pub mod study;
pub mod trace;

pub use error::{Error, Result};
