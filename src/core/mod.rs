//! The numerical core: no I/O, no async runtime, no SQL, no HTTP.

pub mod acquire;
pub mod doe;
pub mod gp;
pub mod names;
pub mod optim;
pub mod score;
pub mod sim;
pub mod study;
