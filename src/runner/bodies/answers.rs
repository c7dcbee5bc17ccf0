//! The answers of extensions and result posts, around the store's answers (served as stored,
//! so an Idempotency-Key replays the bytes first answered).

use schemars::JsonSchema;
use serde::Serialize;
use serde_json::Value;

use super::Job;
use crate::store::extend::Extension;
use crate::store::external::{FailedSample, Recorded};

/// `GET /v1/jobs/{id}/extensions`: the job's extensions, oldest first.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct ExtensionList {
    pub job_id: i64,
    /// Samples of the job before its first extension.
    #[schemars(range(min = 0))]
    pub samples_planned_first: i64,
    // As stored.
    #[schemars(with = "Vec<Extension>")]
    pub extensions: Vec<Value>,
}

impl ExtensionList {
    /// The list of a job with `samples_total` samples now.
    pub fn new(job_id: i64, samples_total: i64, extensions: Vec<Value>) -> ExtensionList {
        let added: i64 = extensions
            .iter()
            .map(|e| e["samples"].as_i64().unwrap_or(0))
            .sum();
        ExtensionList {
            job_id,
            samples_planned_first: samples_total - added,
            extensions,
        }
    }
}

/// `POST /v1/jobs/{id}/extend` (202): the extension and the job it re-queued.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct ExtensionCreated {
    pub job_id: i64,
    #[schemars(with = "Extension")]
    pub extension: Value,
    pub job: Job,
}

/// The answer of results posted for samples (`POST .../responses`).
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct ResultsRecorded {
    pub job_id: i64,
    /// One entry per stored row, in order.
    #[schemars(with = "Vec<Recorded>")]
    pub recorded: Value,
    pub job: Job,
}

/// The answer of `POST .../samples/{idx}/fail`.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct SampleFailed {
    pub job_id: i64,
    #[schemars(with = "FailedSample")]
    pub recorded: Value,
    pub job: Job,
}
