//! sprung: design-of-experiments jobs, Gaussian-process surrogates and handling/comfort
//! recommendations for suspension tuning, served over REST and stored in SQLite.
//!
//! Layers (see ARCHITECTURE.md): [`core`] (numerics, no I/O) ← [`runner`] (executes jobs) ←
//! [`http`] (REST); [`store`] is the only module with SQL.
//!
//! The numerical core works on its own, for example paper 003's plan and one simulation:
//!
//! ```
//! use sprung::core::doe::{LhsCriterion, LhsSettings, latin_hypercube};
//! use sprung::core::sim::find_model;
//!
//! let plan = latin_hypercube(&LhsSettings {
//!     samples: 20, dims: 4, criterion: LhsCriterion::Maximin, iterations: 10_000, seed: 2025,
//! });
//! assert_eq!(plan.len(), 20);
//!
//! let model = find_model("ev-cornering").unwrap();
//! let vehicle: Vec<f64> = model.info().vehicle.iter().map(|v| v.default).collect();
//! let responses = model.evaluate(&[35_000.0, 35_000.0, 1_500.0, 1_500.0], &vehicle).unwrap();
//! assert_eq!(responses.len(), model.info().default_scenario().responses.len());
//! ```

/// mimalloc keeps freed pages for reuse: the sensitivity analyses' megabyte buffers (a 600-point
/// covariance and its factor per surrogate) then cost no page faults per job, where glibc's
/// malloc returns them to the kernel and takes fresh zeroed pages each time
/// (docs/BENCHMARKS.md, 2026-12-18).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

pub mod app;
pub mod auth;
pub mod cli;
pub mod config;
pub mod core;
pub mod dist;
pub mod http;
pub mod runner;
pub mod store;
