//! Job requests: the wire form a client sends (`wire.rs`), the validated, fully defaulted
//! form that is stored with the job and executed (`stored.rs`), and the validation between
//! them (`validate.rs` in steps, `model.rs` the model's part, `checks.rs` the shared checks),
//! plus single runs (`simulate.rs`) and the options' serde (`names.rs`). Validation lives here
//! so that the server and `sprung run` accept exactly the same jobs.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::core::doe::{Dimension, LhsCriterion, MAX_LEVELS, Scale, ScaleKind, Space};
use crate::core::gp::{Kernel, MeanFunction, ModelChoice, Noise};
use crate::core::names::Auto;
use crate::core::score::{Constraint, Objectives, Sense, Term};
use crate::core::sim::{
    Model, ModelInfo, ScenarioInfo, ScenarioRun, Series, SettingKind, SettingValue, find_model,
    models,
};
use crate::core::study::{Ratio, Scalarisation, SurrogateMode, paper_ratios};

use super::command::{SimulatorDef, Simulators};
pub use super::data::ImportedSample;

mod checks;
mod model;
mod names;
mod simulate;
mod stored;
mod validate;
mod wire;
pub(crate) use checks::check_name;
pub use checks::{
    check_objectives, declared_parameters, declared_responses, parse_ratio_list, validate_ratios,
};
pub use names::{DATA_CRITERION, PlanCriterion};
pub use simulate::{SimulateInput, SimulateRequest};
pub use stored::{DataSummary, ExternalSpec, JobSpec, ParamSpec, ResponseSpec, SimulatorSpec};
pub use wire::{
    ConstraintSpec, ExternalParamRequest, ExternalRequest, ExternalResponseRequest, JobRequest,
    ObjectivesSpec, ParamRequest, PlanRequest, RatioSpec, ScoresSpec, SeriesSpec, SettingSpec,
    SurrogateRequest, TermSpec, check_shapes, read_body, read_job_request,
};
#[cfg(test)]
mod reliability_tests;
#[cfg(test)]
mod stored_tests;

/// Default most samples a job may plan (`--max-samples`). The GP fit is O(n³) per likelihood
/// evaluation; at 200 points a job still fits in seconds on two cores.
pub const MAX_SAMPLES: u64 = 200;

/// Configurable limits on a job.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Most samples.
    pub max_samples: u64,
    /// Most varied parameters.
    pub max_parameters: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_samples: MAX_SAMPLES,
            max_parameters: 16,
        }
    }
}

/// Fewest samples: a surrogate needs three points.
pub const MIN_SAMPLES: u64 = 3;

/// Most optimiser iterations of the plan.
pub const MAX_PLAN_ITERATIONS: u64 = 1_000_000;

/// Most ratios per job or query.
pub const MAX_RATIOS: usize = 101;

/// Most GP optimiser starts.
pub const MAX_STARTS: u64 = 64;

/// Largest seed: 2^53 - 1, exactly representable in JSON numbers everywhere.
pub const MAX_SEED: u64 = (1 << 53) - 1;

/// Tolerance on `handling + comfort = 1`.
pub const RATIO_SUM_TOLERANCE: f64 = 1e-9;

/// Largest magnitude of a constraint bound.
pub const MAX_CONSTRAINT_BOUND: f64 = 1e12;

/// Smallest constraint confidence: 0.5 bounds the surrogate mean.
pub const MIN_CONSTRAINT_CONFIDENCE: f64 = 0.5;

/// Largest constraint confidence: Φ⁻¹(0.999) = 3.09 sd; beyond it the bound rests on the
/// Gaussian tail of a surrogate fitted to tens of points.
pub const MAX_CONSTRAINT_CONFIDENCE: f64 = 0.999;

/// Most constraints a job may state.
pub const MAX_CONSTRAINTS: usize = 8;

/// The `surrogate.kernel` and `surrogate.mean` value that lets the fit choose (the default of
/// new jobs).
pub const AUTO: &str = crate::core::names::AUTO;

/// The model name of a job whose samples are evaluated outside sprung (ask/tell).
pub const EXTERNAL_MODEL: &str = "external";

/// Most responses an external model may declare.
pub const MAX_EXTERNAL_RESPONSES: usize = 32;

/// Longest name of an external parameter or response.
pub const MAX_NAME_LEN: usize = 64;

/// Longest unit of an external parameter or response.
pub const MAX_UNIT_LEN: usize = 32;

/// Largest magnitude of an external parameter's bound or level.
pub const MAX_EXTERNAL_VALUE: f64 = 1e12;

/// Fewest successful samples before surrogates are fitted: three, and one more than the number
/// of varied parameters (a constant mean and one length scale per parameter need that much).
pub fn min_fit_samples(parameters: usize) -> usize {
    (MIN_SAMPLES as usize).max(parameters + 1)
}

/// Largest magnitude of an aspiration score: scores are O(1) (1 = best sample on every term),
/// so anything beyond this is a mistake rather than an aspiration.
pub const MAX_REFERENCE_SCORE: f64 = 1e3;

/// A request field that is not acceptable, and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {message}")]
pub struct FieldError {
    /// Path of the field, e.g. `parameters[1].low`.
    pub field: String,
    /// What is wrong and what is allowed.
    pub message: String,
}

fn err<T>(field: impl Into<String>, message: impl Into<String>) -> Result<T, FieldError> {
    Err(FieldError {
        field: field.into(),
        message: message.into(),
    })
}

fn check_range(field: &str, v: f64, min: f64, max: f64) -> Result<(), FieldError> {
    if !v.is_finite() {
        return err(field, "must be a finite number");
    }
    if v < min || v > max {
        return err(
            field,
            format!("{v} is outside the allowed range [{min}, {max}]"),
        );
    }
    Ok(())
}
