//! What the runner and its children share, below all of them: why a job could not run
//! ([`RunError`]), how an execution ended ([`Outcome`]), a stored job's spec read back
//! ([`job_spec`]) and a spec's plan ([`plan`], [`planned_sample`]). `results`, `extend`,
//! `external` and `sample_scores` import these from here, not from `runner/mod.rs`, so no
//! child imports its parent.

use serde_json::{Value, json};

use super::spec::{self, JobSpec};
use crate::core::doe::{LhsSettings, latin_hypercube};
use crate::store::{PlannedSample, StoreError};

/// Why a job could not be run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RunError {
    /// Storage failed.
    #[error(transparent)]
    Store(#[from] StoreError),
    /// The stored request could not be read.
    #[error("stored job request is invalid: {0}")]
    BadSpec(String),
    /// A stored job's request does not read as a job of this sprung (an option or model it
    /// does not know, bounds that do not hold): the job is never run with other settings.
    #[error("job {job_id}'s stored request cannot be read by this sprung: {reason}")]
    StoredSpec {
        /// The job.
        job_id: i64,
        /// What does not read, naming the field.
        reason: String,
    },
    /// The job is not in a state that allows this.
    #[error("{0}")]
    NotReady(String),
    /// A request field is invalid.
    #[error(transparent)]
    Field(#[from] spec::FieldError),
    /// What the request addresses does not exist.
    #[error("{0}")]
    NotFound(String),
    /// The request conflicts with the state of what it addresses.
    #[error("{detail}")]
    Conflict {
        /// What is wrong.
        detail: String,
        /// The request field that addresses it.
        field: Option<String>,
    },
}

/// How a job execution ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Outcome {
    /// Results stored.
    Done,
    /// Cancelled by a client.
    Cancelled,
    /// Failed, with the reason stored.
    Failed(String),
    /// Stopped for shutdown at a sample boundary; resumes at the next start.
    Interrupted,
    /// Nothing to do (already final).
    Skipped,
    /// An external job waiting for more results (fitted if enough are in).
    Waiting,
}

/// Reads job `id`'s stored spec, checking that every option is one this sprung knows (serde,
/// through the options' name tables), its model still exists and its bounds still hold, so
/// that the rest of the runner may rely on them. A stored job that does not read fails with
/// [`RunError::StoredSpec`] naming the job and the field, never runs with a default.
pub fn job_spec(id: i64, request: &Value) -> Result<JobSpec, RunError> {
    stored_spec(request).map_err(|reason| RunError::StoredSpec { job_id: id, reason })
}

pub(crate) fn stored_spec(request: &Value) -> Result<JobSpec, String> {
    let spec: JobSpec = serde_path_to_error::deserialize(request).map_err(|e| {
        let path = e.path().to_string();
        format!("{path}: {}", e.into_inner())
    })?;
    if spec.is_external() != (spec.model == spec::EXTERNAL_MODEL) {
        return Err("only model 'external' has declared responses".into());
    }
    if !spec.is_external()
        && !spec.is_command()
        && crate::core::sim::find_model(&spec.model).is_none()
    {
        return Err(format!(
            "model: '{}' is not built into this sprung",
            spec.model
        ));
    }
    spec.checked_space().map_err(|e| e.to_string())?;
    Ok(spec)
}

/// The plan of a spec: unit-box points and their real-unit parameters.
pub fn plan(spec: &JobSpec) -> Vec<PlannedSample> {
    let space = spec.space();
    // Discrete parameters get level values, and their unit coordinates the level's centre,
    // so the surrogates train on the settings actually used.
    space
        .plan_points(latin_hypercube(&LhsSettings {
            samples: spec.samples as usize,
            dims: space.len(),
            criterion: spec.criterion(),
            iterations: spec.iterations as usize,
            seed: spec.seed,
        }))
        .into_iter()
        .map(|unit| planned_sample(spec, &space, unit))
        .collect()
}

/// A unit-box point of a spec's space as a sample to store, with its real-unit parameters.
pub fn planned_sample(
    spec: &JobSpec,
    space: &crate::core::doe::Space,
    unit: Vec<f64>,
) -> PlannedSample {
    let real = space.to_real(&unit);
    let params: serde_json::Map<String, Value> = spec
        .parameters
        .iter()
        .zip(&real)
        .map(|(p, v)| (p.name.clone(), json!(v)))
        .collect();
    PlannedSample {
        params: Value::Object(params),
        unit,
    }
}
