//! Job requests: the wire form a client sends (`wire.rs`), the validated, fully defaulted
//! form that is stored with the job and executed (`stored.rs`), and the validation between
//! them (`validate.rs` in steps, `model.rs` the model's part, `checks.rs` the shared checks),
//! plus single runs (`simulate.rs`) and the options' serde (`names.rs`). Validation lives here
//! so that the server and `sprung run` accept exactly the same jobs.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::core::doe::{LhsCriterion, ScaleKind, Space};
use crate::core::gp::{Kernel, MeanFunction, ModelChoice, Noise};
use crate::core::names::Auto;
use crate::core::score::{Constraint, Objectives, Term};
use crate::core::sim::{
    Model, ModelInfo, ScenarioInfo, ScenarioRun, Series, SettingKind, SettingValue, find_model,
    models,
};
use crate::core::study::{Ratio, Scalarisation, SurrogateMode, paper_ratios};

use super::command::{SimulatorDef, Simulators};
pub use super::data::ImportedSample;
pub use super::declare::{
    EXTERNAL_MODEL, ExternalParamRequest, ExternalResponseRequest, FieldError,
    MAX_EXTERNAL_RESPONSES, MAX_EXTERNAL_VALUE, MAX_NAME_LEN, MAX_UNIT_LEN, ObjectivesSpec,
    ParamRequest, ParamSpec, ResponseSpec, TermSpec, check_objectives, declared_parameters,
    declared_responses,
};
use super::declare::{check_range, declared_parameter, err, param_spec};

mod checks;
mod model;
mod names;
mod simulate;
mod stored;
mod validate;
mod wire;
pub use checks::{parse_ratio_list, validate_ratios};
pub use names::{DATA_CRITERION, PlanCriterion};
pub use simulate::{SimulateInput, SimulateRequest};
pub use stored::{DataSummary, ExternalSpec, JobSpec, SimulatorSpec};
pub use wire::{
    ConstraintSpec, ExternalRequest, JobRequest, PlanRequest, RatioSpec, ScoresSpec, Sent,
    SeriesSpec, SettingSpec, SurrogateRequest, check_fields, check_shapes, read_body,
    read_job_request, required,
};
#[cfg(test)]
mod stored_tests;

/// Default most samples a job may plan (`--max-samples`). The GP fit is O(n³) per likelihood
/// evaluation; at 200 points a job still fits in seconds on two cores.
pub const MAX_SAMPLES: u64 = 200;

/// The most samples `--max-samples` may allow.
pub const MAX_SAMPLES_CEILING: u64 = 1000;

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

/// Fewest successful samples before surrogates are fitted: three, and one more than the number
/// of varied parameters (a constant mean and one length scale per parameter need that much).
pub fn min_fit_samples(parameters: usize) -> usize {
    (MIN_SAMPLES as usize).max(parameters + 1)
}

/// Largest magnitude of an aspiration score: scores are O(1) (1 = best sample on every term),
/// so anything beyond this is a mistake rather than an aspiration.
pub const MAX_REFERENCE_SCORE: f64 = 1e3;
