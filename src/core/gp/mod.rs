//! Gaussian-process regression: kernels, maximum-likelihood fitting (fixed jitter or estimated
//! noise, constant or linear mean), prediction and closed-form leave-one-out diagnostics.
//! Small matrices go through nalgebra, large ones through faer (see `linalg`).

pub mod fit;
pub mod kernel;
pub mod linalg;
pub mod sensitivity;
#[cfg(test)]
mod test_functions;

pub use fit::{
    CandidateScore, Diagnostics, GUARD_CV_FOLDS, GUARD_CV_RMS_LIMIT, Gp, GpError, GpSettings,
    Hyperparameters, MeanFunction, ModelChoice, ModelSelection, Noise, Prediction,
    SELECTION_CRITERION, SELECTION_GUARD, VarianceCalibration, guard_threshold, lml_with_gradient,
};
pub use kernel::Kernel;
pub use sensitivity::{
    MainEffect, Sensitivity, SensitivityDesign, SensitivitySettings, sensitivity, sensitivity_with,
};
