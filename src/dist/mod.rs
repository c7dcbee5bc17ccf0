//! Samples evaluated on many machines: the sprung server publishes each pending sample as a
//! task on NATS JetStream, `sprung worker` processes pull and run them, and the server stores
//! their results (docs/SCALING.md).
//!
//! - [`dispatch`]: the server side (streams and consumers, publishing, the result and
//!   dead-letter consumers, the registry of connected workers). The server stays the only
//!   SQLite writer.
//! - [`worker`]: `sprung worker`.
//! - this module: the connection settings, subjects, and the messages exchanged.
//!
//! Delivery is at least once (JetStream redelivers a task whose worker did not acknowledge it
//! within the ack wait); storing is idempotent (a result is stored only for a pending sample
//! whose planned point has the task's digest), so each sample is stored exactly once.
//!
//! Server compatibility: nats-server 2.9 (Debian 12). The client is built without its
//! `server_2_10`.. features, so nothing 2.9 lacks (multiple filter subjects, metadata,
//! compression) can be used by mistake. Each model has its own durable pull consumer filtered
//! on its subject prefix: a worker pulls only the models it can run.

pub mod dispatch;
pub mod worker;

use std::path::PathBuf;
use std::time::Duration;

use serde::{Deserialize, Serialize};
use serde_json::Value;
use sha2::{Digest, Sha256};

/// Stream of task messages (work queue: a task is removed once acknowledged).
pub const TASK_STREAM: &str = "SPRUNG_TASKS";
/// Stream of result messages, read by the server's durable consumer.
pub const RESULT_STREAM: &str = "SPRUNG_RESULTS";
/// Stream capturing JetStream's max-deliveries advisories for the task stream, so a task that
/// exhausted its deliveries while the server was down is still failed when it comes back.
pub const DEAD_STREAM: &str = "SPRUNG_DEAD";
/// Durable consumer name of the server on the result and dead-letter streams.
pub const SERVER_CONSUMER: &str = "server";
/// Workers' heartbeats (core NATS, not stored): the connected workers and their running tasks.
pub const HEARTBEAT_SUBJECT: &str = "sprung.worker.heartbeat";
/// A worker's goodbye on a clean exit.
pub const BYE_SUBJECT: &str = "sprung.worker.bye";
/// How often a worker sends its heartbeat.
pub const HEARTBEAT_EVERY: Duration = Duration::from_secs(2);
/// A worker not heard from for this long is no longer listed.
pub const WORKER_GONE_AFTER: Duration = Duration::from_secs(7);
/// Default time a worker has to acknowledge (or report progress on) a task before it is
/// delivered to another.
pub const DEFAULT_ACK_WAIT_S: f64 = 60.0;
/// Default number of deliveries of one task before its sample fails.
pub const DEFAULT_MAX_DELIVER: i64 = 5;

/// The subject token of a model name. Names are letters, digits, `_`, `-` and `.`; a subject
/// token may not contain `.`, so `_` becomes `__` and `.` becomes `_d` (one-to-one).
pub fn model_token(model: &str) -> String {
    let mut out = String::with_capacity(model.len() + 4);
    for c in model.chars() {
        match c {
            '_' => out.push_str("__"),
            '.' => out.push_str("_d"),
            c => out.push(c),
        }
    }
    out
}

/// The subject of one sample's task: `sprung.task.<model>.<job>.<sample>`.
pub fn task_subject(model: &str, job: i64, sample: i64) -> String {
    format!("sprung.task.{}.{job}.{sample}", model_token(model))
}

/// The subjects of one job's tasks (for purging them on a cancel).
pub fn job_task_filter(model: &str, job: i64) -> String {
    format!("sprung.task.{}.{job}.*", model_token(model))
}

/// The durable consumer serving one model's tasks, and its filter subject.
pub fn model_consumer(model: &str) -> (String, String) {
    let t = model_token(model);
    (format!("model-{t}"), format!("sprung.task.{t}.>"))
}

/// The subject a result is published on.
pub fn result_subject(job: i64) -> String {
    format!("sprung.result.{job}")
}

/// The subject a job's cancel is announced on (core NATS).
pub fn cancel_subject(job: i64) -> String {
    format!("sprung.cancel.{job}")
}

/// The plan digest of one sample: SHA-256 (hex) of the job id, the sample index and the planned
/// point exactly as stored (parameters and unit-box coordinates, as JSON text). A result is
/// stored only when its digest matches, so a result can never land on a different point.
/// Per sample rather than per plan: an extension adds samples without changing the old ones,
/// and their tasks stay valid.
pub fn plan_digest(job: i64, sample: i64, params_json: &str, unit_json: &str) -> String {
    let mut h = Sha256::new();
    h.update(format!("{job}\n{sample}\n{params_json}\n{unit_json}"));
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// Milliseconds since the Unix epoch (for the publish-to-stored latency).
pub fn now_ms() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64() * 1e3)
}

/// One task: everything a worker needs to evaluate one sample, and nothing secret. The job's
/// stored spec (model, scenario, vehicle data, parameter ranges, fixed values, declared
/// responses) is what every API client of the job can already read; a simulator's command
/// line, working directory and environment are never in it (they live in each worker's own
/// configuration file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TaskMessage {
    /// Message format version.
    pub v: u32,
    /// Job id.
    pub job: i64,
    /// Sample index.
    pub sample: i64,
    /// [`plan_digest`] of the sample.
    pub digest: String,
    /// Model or simulator name (also in the subject).
    pub model: String,
    /// The job's stored spec (the normalised request).
    pub spec: Value,
    /// The varied parameters' values in real units, by name.
    pub parameters: serde_json::Map<String, Value>,
    /// The same values as IEEE-754 bit patterns (`f64::to_bits`), which the worker uses: a
    /// decimal number read back by serde_json's default parser may be one ulp off, and the
    /// point evaluated must be exactly the stored one.
    pub parameter_bits: serde_json::Map<String, Value>,
    /// When the server published it (ms since the epoch).
    pub published_ms: f64,
}

/// How a worker's evaluation ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TaskOutcome {
    /// Response values by name, as IEEE-754 bit patterns (`f64::to_bits`): stored exactly as
    /// computed, as in-process.
    Responses(serde_json::Map<String, Value>),
    /// The sample failed, with the reason.
    Failed(String),
}

/// One result, published by a worker on [`result_subject`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ResultMessage {
    /// Message format version.
    pub v: u32,
    /// Job id.
    pub job: i64,
    /// Sample index.
    pub sample: i64,
    /// The task's digest, echoed.
    pub digest: String,
    /// The worker's id.
    pub worker: String,
    /// The outcome.
    pub outcome: TaskOutcome,
    /// Seconds the evaluation took on the worker.
    pub elapsed_s: f64,
    /// The task's `published_ms`, echoed (for the latency).
    pub published_ms: f64,
}

/// A task being run, as listed in a worker's heartbeat.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunningTask {
    /// Job id.
    pub job: i64,
    /// Sample index.
    pub sample: i64,
    /// Model name.
    pub model: String,
    /// Seconds since it started.
    pub running_s: f64,
}

/// A worker's heartbeat: every [`HEARTBEAT_EVERY`], and whenever a task starts or ends.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Heartbeat {
    /// Worker id (`--name`, default host:pid).
    pub id: String,
    /// Host name.
    pub host: String,
    /// Process id.
    pub pid: u32,
    /// sprung version of the worker.
    pub version: String,
    /// Models it takes tasks of.
    pub models: Vec<String>,
    /// Tasks of each model it runs at once.
    pub concurrency: usize,
    /// The tasks running now.
    pub running: Vec<RunningTask>,
    /// Tasks finished (responses or failure reported) since it started.
    pub tasks_done: u64,
    /// Seconds since it started.
    pub uptime_s: f64,
}

/// The `[nats]` table of the configuration file: credentials, TLS and delivery settings,
/// shared by `sprung serve --nats` and `sprung worker`. The URL itself is `--nats`,
/// `SPRUNG_NATS` or `[server] nats`.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NatsSection {
    /// User name (with `password` or `password_file`).
    pub user: Option<String>,
    /// Password (prefer `password_file`: the configuration file may be world-readable).
    pub password: Option<String>,
    /// File holding the password (trailing newline ignored).
    pub password_file: Option<PathBuf>,
    /// File holding an NKey seed (`SU...`).
    pub nkey_seed_file: Option<PathBuf>,
    /// A `.creds` file (JWT and NKey seed) for operator mode.
    pub credentials_file: Option<PathBuf>,
    /// CA certificate (PEM) to verify the server with.
    pub tls_ca_file: Option<PathBuf>,
    /// Client certificate (PEM), with `tls_key_file`, for mutual TLS.
    pub tls_cert_file: Option<PathBuf>,
    /// Client key (PEM).
    pub tls_key_file: Option<PathBuf>,
    /// Refuse a connection without TLS.
    pub require_tls: Option<bool>,
    /// Seconds a worker has to acknowledge or report progress before the task goes to
    /// another worker (server only; default 60).
    pub ack_wait_s: Option<f64>,
    /// Deliveries of one task before its sample fails (server only; default 5).
    pub max_deliver: Option<i64>,
}

impl NatsSection {
    /// Checks the values and that the named files exist; `base` resolves relative paths.
    pub fn validated(mut self, base: &std::path::Path) -> Result<Self, String> {
        for (name, f) in [
            ("password_file", &mut self.password_file),
            ("nkey_seed_file", &mut self.nkey_seed_file),
            ("credentials_file", &mut self.credentials_file),
            ("tls_ca_file", &mut self.tls_ca_file),
            ("tls_cert_file", &mut self.tls_cert_file),
            ("tls_key_file", &mut self.tls_key_file),
        ] {
            if let Some(p) = f {
                if p.is_relative() {
                    *p = base.join(&*p);
                }
                if !p.is_file() {
                    return Err(format!("nats.{name}: {} is not a file", p.display()));
                }
            }
        }
        if self.password.is_some() && self.password_file.is_some() {
            return Err("nats.password: give password or password_file, not both".into());
        }
        if self.user.is_some() != (self.password.is_some() || self.password_file.is_some()) {
            return Err("nats.user: a user needs a password (password or password_file)".into());
        }
        if self.tls_cert_file.is_some() != self.tls_key_file.is_some() {
            return Err("nats.tls_cert_file: give both tls_cert_file and tls_key_file".into());
        }
        if let Some(s) = self.ack_wait_s
            && !(s.is_finite() && (0.5..=86_400.0).contains(&s))
        {
            return Err(format!(
                "nats.ack_wait_s: {s} is outside the allowed range [0.5, 86400]"
            ));
        }
        if let Some(n) = self.max_deliver
            && !(1..=1000).contains(&n)
        {
            return Err(format!(
                "nats.max_deliver: {n} is outside the allowed range [1, 1000]"
            ));
        }
        Ok(self)
    }

    /// The ack wait.
    pub fn ack_wait(&self) -> Duration {
        Duration::from_secs_f64(self.ack_wait_s.unwrap_or(DEFAULT_ACK_WAIT_S))
    }

    /// The delivery limit.
    pub fn max_deliver(&self) -> i64 {
        self.max_deliver.unwrap_or(DEFAULT_MAX_DELIVER)
    }
}

/// Connects to NATS with the configured credentials and TLS, reconnecting quickly (at most
/// every 2 s) after the connection drops. `name` identifies the connection in the server's
/// monitoring.
pub async fn connect(url: &str, s: &NatsSection, name: &str) -> anyhow::Result<async_nats::Client> {
    use anyhow::Context;
    let mut o = async_nats::ConnectOptions::new()
        .name(name)
        .connection_timeout(Duration::from_secs(5))
        .reconnect_delay_callback(|attempts| {
            Duration::from_millis((attempts as u64 * 100).clamp(100, 2000))
        })
        .max_reconnects(None);
    let password = match (&s.password, &s.password_file) {
        (Some(p), _) => Some(p.clone()),
        (None, Some(f)) => Some(
            std::fs::read_to_string(f)
                .with_context(|| format!("reading nats.password_file {}", f.display()))?
                .trim_end_matches(['\n', '\r'])
                .to_string(),
        ),
        (None, None) => None,
    };
    if let (Some(u), Some(p)) = (&s.user, password) {
        o = o.user_and_password(u.clone(), p);
    }
    if let Some(f) = &s.nkey_seed_file {
        let seed = std::fs::read_to_string(f)
            .with_context(|| format!("reading nats.nkey_seed_file {}", f.display()))?;
        o = o.nkey(seed.trim().to_string());
    }
    if let Some(f) = &s.credentials_file {
        o = o
            .credentials_file(f)
            .await
            .with_context(|| format!("reading nats.credentials_file {}", f.display()))?;
    }
    if let Some(ca) = &s.tls_ca_file {
        o = o.add_root_certificates(ca.clone());
    }
    if let (Some(c), Some(k)) = (&s.tls_cert_file, &s.tls_key_file) {
        o = o.add_client_certificate(c.clone(), k.clone());
    }
    if s.require_tls.unwrap_or(false) {
        o = o.require_tls(true);
    }
    // The URL may carry a user and password (nats://u:p@host): never log it as given.
    let shown = redact(url);
    o.connect(url)
        .await
        .with_context(|| format!("connecting to NATS at {shown}"))
}

/// A NATS URL without the password it may carry.
pub fn redact(url: &str) -> String {
    match (url.find("://"), url.rfind('@')) {
        (Some(s), Some(at)) if at > s => format!("{}://***@{}", &url[..s], &url[at + 1..]),
        _ => url.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn model_tokens_are_one_subject_token_and_one_to_one() {
        let names = [
            "a.b",
            "a_db",
            "a__b",
            "a_b",
            "ev-cornering",
            "x.y.z",
            "x_d_d",
        ];
        let tokens: Vec<String> = names.iter().map(|n| model_token(n)).collect();
        for t in &tokens {
            assert!(
                !t.contains('.') && !t.contains('*') && !t.contains('>'),
                "{t}"
            );
        }
        let mut unique = tokens.clone();
        unique.sort();
        unique.dedup();
        assert_eq!(unique.len(), names.len(), "{tokens:?}");
        assert_eq!(task_subject("a.b", 3, 7), "sprung.task.a_db.3.7");
        assert_eq!(
            model_consumer("a.b"),
            ("model-a_db".into(), "sprung.task.a_db.>".into())
        );
    }

    #[test]
    fn the_digest_changes_with_every_part_of_the_planned_point() {
        let d = plan_digest(1, 2, r#"{"k":1.0}"#, "[0.5]");
        assert_eq!(d.len(), 64);
        assert_ne!(d, plan_digest(1, 3, r#"{"k":1.0}"#, "[0.5]"));
        assert_ne!(d, plan_digest(2, 2, r#"{"k":1.0}"#, "[0.5]"));
        assert_ne!(d, plan_digest(1, 2, r#"{"k":1.5}"#, "[0.5]"));
        assert_ne!(d, plan_digest(1, 2, r#"{"k":1.0}"#, "[0.25]"));
    }

    #[test]
    fn urls_are_shown_without_their_password() {
        assert_eq!(redact("nats://u:secret@host:4222"), "nats://***@host:4222");
        assert_eq!(redact("nats://host:4222"), "nats://host:4222");
    }

    #[test]
    fn nats_settings_are_checked_naming_the_key() {
        let base = std::path::Path::new(".");
        let s = |f: fn(&mut NatsSection)| {
            let mut n = NatsSection::default();
            f(&mut n);
            n.validated(base)
        };
        assert!(s(|_| {}).is_ok());
        assert!(
            s(|n| n.ack_wait_s = Some(0.1))
                .unwrap_err()
                .starts_with("nats.ack_wait_s: 0.1 is outside")
        );
        assert!(
            s(|n| n.max_deliver = Some(0))
                .unwrap_err()
                .starts_with("nats.max_deliver")
        );
        assert!(
            s(|n| n.user = Some("u".into()))
                .unwrap_err()
                .contains("needs a password")
        );
        assert!(
            s(|n| n.nkey_seed_file = Some("/no/such/seed".into()))
                .unwrap_err()
                .contains("nats.nkey_seed_file: /no/such/seed is not a file")
        );
    }
}
