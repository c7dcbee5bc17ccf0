//! The API's response bodies as typed structs, made here from the store's rows and served by
//! `http`. Their JSON Schemas are derived from these types (schemars, doc comments as the
//! descriptions) and are openapi.yaml's `components/schemas` of the same names:
//! `tests/api/openapi.rs` fails when the committed document differs from [`component_schemas`]
//! (`UPDATE_OPENAPI=1` rewrites those schemas in it).
//!
//! Served bytes: every body is written through a `serde_json::Value` ([`to_json`], [`bytes`]),
//! whose object keys are sorted, as the `json!` bodies of earlier releases were; so a struct's
//! field order is its schema's, and the bytes clients receive do not depend on it.

use schemars::{JsonSchema, Schema, SchemaGenerator, generate::SchemaSettings, json_schema};
use serde::Serialize;
use serde_json::Value;

use super::spec::EXTERNAL_MODEL;
use crate::store::{JobRow, JobStatus};

/// The JSON value of a body (object keys sorted).
pub fn to_json<T: Serialize>(body: &T) -> Value {
    serde_json::to_value(body).expect("response bodies serialise: string keys only")
}

/// The served bytes of a body: those of [`to_json`].
pub fn bytes<T: Serialize>(body: &T) -> Vec<u8> {
    to_json(body).to_string().into_bytes()
}

/// The JSON Schemas of the bodies typed here (and of the types they name), by schema name,
/// with `$ref`s into `#/components/schemas/`: what openapi.yaml's schemas of those names are.
pub fn component_schemas() -> serde_json::Map<String, Value> {
    let mut generator = SchemaSettings::draft2020_12()
        .for_serialize()
        .with(|s| s.definitions_path = "/components/schemas".into())
        .into_generator();
    generator.subschema_for::<Job>();
    generator.subschema_for::<JobList>();
    let mut schemas = generator.take_definitions(true);
    schemas.values_mut().for_each(drop_number_formats);
    schemas
}

/// Removes the `format`s schemars gives Rust's number types (`uint64`, `double`, ...): the
/// JSON says nothing of them, and the ranges that matter are `minimum`/`maximum`.
fn drop_number_formats(schema: &mut Value) {
    const RUST_NUMBERS: [&str; 12] = [
        "int8", "int16", "int32", "int64", "int", "uint8", "uint16", "uint32", "uint64", "uint",
        "float", "double",
    ];
    match schema {
        Value::Object(map) => {
            if map
                .get("format")
                .and_then(Value::as_str)
                .is_some_and(|f| RUST_NUMBERS.contains(&f))
            {
                map.remove("format");
            }
            map.values_mut().for_each(drop_number_formats);
        }
        Value::Array(items) => items.iter_mut().for_each(drop_number_formats),
        _ => {}
    }
}

/// Removes `names` from a schema's `required`: fields that bodies stored or served by older
/// releases lack, or that are documented as optional although this release always writes them.
fn not_required(names: &'static [&'static str]) -> impl Fn(&mut Schema) {
    move |schema: &mut Schema| {
        if let Some(Value::Array(required)) = schema.get_mut("required") {
            required.retain(|r| !names.iter().any(|n| r == n));
        }
    }
}

impl JsonSchema for JobStatus {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "JobStatus".into()
    }

    fn json_schema(_: &mut SchemaGenerator) -> Schema {
        let names = [
            JobStatus::Queued,
            JobStatus::Running,
            JobStatus::Fitting,
            JobStatus::Done,
            JobStatus::Failed,
            JobStatus::Cancelled,
        ]
        .map(JobStatus::as_str);
        json_schema!({
            "type": "string",
            "description": "`queued` waiting for the runner; `running` samples being simulated, or for an\nexternal job, waiting for results to be posted (`awaiting_results`; its provisional\nsurrogates, recommendations and front are served once enough samples are done); `fitting`\nsurrogates, recommendations and front being computed; `done` results available;\n`failed` stopped by an error (see `error`); `cancelled` by a client.\n",
            "enum": names,
        })
    }
}

/// A job: its state, progress, stored request and links (`GET /v1/jobs/{id}`, and the job
/// in the answers of `POST /v1/jobs`, cancel, extend and result posts).
#[derive(Debug, Clone, Serialize, JsonSchema)]
#[schemars(transform = not_required(&["awaiting_results"]))]
// `request` is a JobSpec unless this sprung cannot read it (`request_error`).
#[schemars(extend(
    "if" = {"properties": {"request_error": {"type": "string"}}, "required": ["request_error"]},
    "then" = {"properties": {"request": {"type": "object", "description": "The request as stored by the sprung that created the job."}}},
    "else" = {"properties": {"request": {"$ref": "#/components/schemas/JobSpec"}}},
))]
pub struct Job {
    #[schemars(range(min = 1))]
    pub id: i64,
    pub status: JobStatus,
    pub model: String,
    pub progress: Progress,
    /// An external job that is running, i.e. waiting for results to be posted.
    pub awaiting_results: bool,
    /// Seed actually used (also `request.seed`).
    #[schemars(range(min = 0, max = 9_007_199_254_740_991u64))]
    pub seed: i64,
    /// The stored, fully defaulted request (schema `JobSpec`); a job stored by a sprung whose options this one does not know (see `request_error`) is served as stored.
    #[schemars(schema_with = "any_object")]
    pub request: Value,
    /// Null when this sprung reads the stored `request`. Otherwise why not, naming the job and the field (e.g. a kernel or noise name of another version), as the 409 of the job's extensions and extra ratios says; such a job is still served with its samples and stored results, and a queued one fails with this reason.
    pub request_error: Option<String>,
    /// Version of sprung that created the job.
    pub sprung_version: String,
    /// Why the job failed; null otherwise.
    pub error: Option<String>,
    pub cancel_requested: bool,
    /// RFC 3339, UTC.
    #[schemars(extend("format" = "date-time"))]
    pub created_at: String,
    /// When evaluation started; null while queued.
    #[schemars(extend("format" = "date-time"))]
    pub started_at: Option<String>,
    /// When the job reached a final state; null before.
    #[schemars(extend("format" = "date-time"))]
    pub finished_at: Option<String>,
    #[schemars(extend("format" = "date-time"))]
    pub updated_at: String,
    pub links: JobLinks,
}

fn any_object(_: &mut SchemaGenerator) -> Schema {
    json_schema!({"type": "object"})
}

/// How far a job's samples are.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct Progress {
    /// With `--nats`, in `GET /v1/jobs/{id}` only: pending samples a worker is evaluating now.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(with = "u64")]
    pub samples_in_flight: Option<u64>,
    /// Samples not evaluated (simulated or measured) yet.
    pub samples_pending: u64,
    /// Samples simulated successfully.
    pub samples_done: u64,
    /// Samples whose simulation failed.
    pub samples_failed: u64,
    /// Samples planned.
    pub samples_total: u64,
    /// (done + failed) / total; 0 when nothing is planned.
    #[schemars(range(min = 0, max = 1))]
    pub fraction: f64,
}

/// Where a job's parts are.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct JobLinks {
    #[serde(rename = "self")]
    #[schemars(extend("format" = "uri-reference", "example" = "/v1/jobs/1"))]
    pub self_: String,
    #[schemars(extend("format" = "uri-reference"))]
    pub samples: String,
    #[schemars(extend("format" = "uri-reference"))]
    pub surrogates: String,
    #[schemars(extend("format" = "uri-reference"))]
    pub recommendations: String,
    #[schemars(extend("format" = "uri-reference"))]
    pub pareto: String,
    /// External jobs only; the samples to run next.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(with = "String", extend("format" = "uri-reference"))]
    pub pending_samples: Option<String>,
    /// External jobs only; where to post results.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(with = "String", extend("format" = "uri-reference"))]
    pub responses: Option<String>,
}

impl Job {
    /// The body of a stored job.
    pub fn new(j: &JobRow) -> Job {
        let count = |n: i64| u64::try_from(n).unwrap_or(0);
        let fraction = if j.samples_total > 0 {
            (j.samples_done + j.samples_failed) as f64 / j.samples_total as f64
        } else {
            0.0
        };
        let base = format!("/v1/jobs/{}", j.id);
        let pending = (j.samples_total - j.samples_done - j.samples_failed).max(0);
        let external = j.model == EXTERNAL_MODEL;
        Job {
            id: j.id,
            status: j.status,
            model: j.model.clone(),
            progress: Progress {
                samples_in_flight: None,
                samples_pending: count(pending),
                samples_done: count(j.samples_done),
                samples_failed: count(j.samples_failed),
                samples_total: count(j.samples_total),
                fraction,
            },
            awaiting_results: external && j.status == JobStatus::Running && pending > 0,
            seed: j.seed,
            request: j.request.clone(),
            // A job stored by a sprung whose options this one does not know is served as
            // stored, saying why (the 409 of its queries, or the runner's reason for failing it).
            request_error: super::job_spec(j.id, &j.request)
                .err()
                .map(|e| e.to_string()),
            sprung_version: j.sprung_version.clone(),
            error: j.error.clone(),
            cancel_requested: j.cancel_requested,
            created_at: j.created_at.clone(),
            started_at: j.started_at.clone(),
            finished_at: j.finished_at.clone(),
            updated_at: j.updated_at.clone(),
            links: JobLinks {
                self_: base.clone(),
                samples: format!("{base}/samples"),
                surrogates: format!("{base}/surrogates"),
                recommendations: format!("{base}/recommendations"),
                pareto: format!("{base}/pareto"),
                pending_samples: external.then(|| format!("{base}/samples?status=pending")),
                responses: external.then(|| format!("{base}/responses")),
            },
        }
    }
}

/// A page of the caller's jobs (`GET /v1/jobs`).
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct JobList {
    /// Newest first.
    pub jobs: Vec<Job>,
    /// Number of jobs matching the filter.
    #[schemars(range(min = 0))]
    pub total: i64,
    #[schemars(range(min = 1, max = 100))]
    pub limit: i64,
    #[schemars(range(min = 0))]
    pub offset: i64,
}
