//! The service's own bodies: problem details, the probes and the workers' report.

use schemars::{JsonSchema, Schema, SchemaGenerator, json_schema};
use serde::Serialize;

/// RFC 9457 problem details.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct Problem {
    /// Always `about:blank`.
    #[serde(rename = "type")]
    #[schemars(extend("example" = "about:blank"))]
    pub type_: &'static str,
    /// Short summary of the status, e.g. `Invalid request`.
    pub title: &'static str,
    /// The HTTP status code.
    pub status: u16,
    /// What is wrong and what is allowed.
    pub detail: String,
    /// Path of the offending field or query parameter, e.g. `parameters[1].low`, `ratios[0]`, `limit`. Absent when the error concerns no single field.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(with = "String")]
    pub field: Option<String>,
}

impl Problem {
    /// A problem of `status` (its code), titled `title`.
    pub fn new(status: u16, title: &'static str, detail: String, field: Option<String>) -> Self {
        Problem {
            type_: "about:blank",
            title,
            status,
            detail,
            field,
        }
    }
}

/// `GET /healthz`: the process answers.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct Health {
    #[schemars(schema_with = "ok")]
    pub status: &'static str,
}

fn ok(_: &mut SchemaGenerator) -> Schema {
    json_schema!({"type": "string", "const": "ok"})
}

impl Health {
    /// The only answer.
    pub const OK: Health = Health { status: "ok" };
}

/// `GET /readyz` (200 when both are true, 503 otherwise).
#[derive(Debug, Clone, Copy, Serialize, JsonSchema)]
pub struct Readiness {
    /// Whether the database answers.
    pub database: bool,
    /// Whether the job runner thread is alive.
    pub runner: bool,
}

/// `GET /v1/workers`: the workers connected over NATS, the queue of tasks and recent latency.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct Workers {
    /// Whether samples are sent to workers over NATS.
    pub nats: bool,
    pub workers: Vec<Worker>,
    pub queue: TaskQueue,
    /// Results stored since the server started.
    pub results_stored: u64,
    /// Results dropped since the server started (a duplicate of a stored sample, a cancelled or deleted job).
    pub duplicates_dropped: u64,
    pub publish_to_stored: PublishToStored,
}

impl Workers {
    /// The report of a server without `--nats`: nothing queued (samples are evaluated
    /// in-process).
    pub fn in_process() -> Workers {
        Workers {
            nats: false,
            workers: Vec::new(),
            queue: TaskQueue {
                pending: 0,
                in_flight: 0,
                by_model: Vec::new(),
            },
            results_stored: 0,
            duplicates_dropped: 0,
            publish_to_stored: PublishToStored {
                results: 0,
                p50_ms: None,
                p99_ms: None,
                overhead_p50_ms: None,
                overhead_p99_ms: None,
            },
        }
    }
}

/// A connected worker, from its last heartbeat.
#[derive(Debug, Clone, Serialize, JsonSchema)]
#[schemars(inline)]
pub struct Worker {
    /// `--name`, default HOST:PID.
    pub id: String,
    pub host: String,
    pub pid: u32,
    /// sprung version of the worker.
    pub version: String,
    /// Models it takes tasks of.
    pub models: Vec<String>,
    /// Tasks of each model it runs at once.
    pub concurrency: usize,
    pub running: Vec<RunningTask>,
    /// Tasks it reported (responses or failure) since it started.
    pub tasks_done: u64,
    pub uptime_s: f64,
    /// Seconds since its last heartbeat.
    pub last_seen_s: f64,
}

/// A task a worker is running.
#[derive(Debug, Clone, Serialize, JsonSchema)]
#[schemars(inline)]
pub struct RunningTask {
    pub job: i64,
    pub sample: i64,
    pub model: String,
    pub running_s: f64,
}

/// The tasks queued in JetStream.
#[derive(Debug, Clone, Serialize, JsonSchema)]
#[schemars(inline)]
pub struct TaskQueue {
    /// Tasks not yet delivered to a worker.
    pub pending: u64,
    /// Tasks delivered and not yet acknowledged.
    pub in_flight: u64,
    pub by_model: Vec<ModelQueue>,
}

/// One model's task consumer.
#[derive(Debug, Clone, Serialize, JsonSchema)]
#[schemars(inline)]
pub struct ModelQueue {
    pub model: String,
    pub pending: u64,
    pub in_flight: usize,
    /// In-flight tasks delivered more than once.
    pub redelivered: usize,
    /// Workers' pull requests waiting for a task.
    pub waiting_pulls: usize,
}

/// Time from publishing a task to storing its result, over the last 10 000 results; `overhead` excludes the worker's evaluation time. Null without results.
#[derive(Debug, Clone, Serialize, JsonSchema)]
#[schemars(inline)]
pub struct PublishToStored {
    pub results: usize,
    pub p50_ms: Option<f64>,
    pub p99_ms: Option<f64>,
    pub overhead_p50_ms: Option<f64>,
    pub overhead_p99_ms: Option<f64>,
}
