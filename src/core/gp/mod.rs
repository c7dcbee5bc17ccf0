//! Gaussian-process regression on nalgebra: kernels, maximum-likelihood fitting, prediction and
//! closed-form leave-one-out diagnostics.

pub mod fit;
pub mod kernel;

pub use fit::{Diagnostics, Gp, GpError, GpSettings, Prediction};
pub use kernel::Kernel;
