//! sprung: design-of-experiments jobs, Gaussian-process surrogates and handling/comfort
//! recommendations for suspension tuning, served over REST and stored in SQLite.
//!
//! Layers (see ARCHITECTURE.md): [`core`] (numerics, no I/O) ← [`runner`] (executes jobs) ←
//! [`http`] (REST); [`store`] is the only module with SQL.

pub mod app;
pub mod cli;
pub mod config;
pub mod core;
pub mod http;
pub mod runner;
pub mod store;
