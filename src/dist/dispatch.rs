//! The server side of NATS dispatch: it sets up the streams and one durable pull consumer per
//! model, publishes each pending sample of a running job as a task, stores results from the
//! result stream (the server stays the only SQLite writer), fails samples whose task
//! exhausted its deliveries, and keeps the registry of connected workers.
//!
//! Blocking callers (the runner thread) reach the async client through the runtime handle
//! captured at start-up; nothing here blocks the runtime (storage runs in `spawn_blocking`).

use std::collections::{HashMap, HashSet};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

use async_nats::jetstream::{self, consumer, stream};
use futures_util::StreamExt;
use serde_json::{Value, json};

use super::{
    DEAD_STREAM, Heartbeat, NatsSection, RESULT_STREAM, ResultMessage, SERVER_CONSUMER,
    TASK_STREAM, TaskMessage, TaskOutcome, WORKER_GONE_AFTER,
};
use crate::runner::bodies;
use crate::runner::spec::JobSpec;
use crate::runner::{ProgressFn, RemoteEnd, RemoteEvaluator, RunError};
use crate::store::{Db, JobStatus, ResponseValue, StoreError};

/// How often the runner re-reads a job's progress and cancel flag while workers evaluate it.
const POLL: Duration = Duration::from_millis(200);
/// How often the tasks of a running job are checked against the stream, republishing any
/// pending sample that has no task (e.g. a stream deleted by an operator).
const RECONCILE_EVERY: Duration = Duration::from_secs(30);
/// Publishes awaited together (their acknowledgements are pipelined).
const PUBLISH_CHUNK: usize = 256;
/// Publish-to-stored latencies kept for `GET /v1/workers`.
const LATENCY_WINDOW: usize = 10_000;

/// What the dispatcher keeps in memory.
#[derive(Default)]
struct Shared {
    /// Workers by id: last heartbeat and when it came.
    workers: Mutex<HashMap<String, (Instant, Heartbeat)>>,
    /// Samples a worker said it started, by (job, sample): the worker.
    started: Mutex<HashMap<(i64, i64), String>>,
    /// Bumped on every stored result; the runner waits on it.
    stored: Mutex<u64>,
    stored_cv: Condvar,
    /// Recent publish-to-stored latencies (ms) and worker evaluation times (ms).
    latency: Mutex<std::collections::VecDeque<(f64, f64)>>,
    results_stored: AtomicU64,
    duplicates_dropped: AtomicU64,
}

/// The NATS side of a server started with `--nats`.
pub struct Dispatcher {
    rt: tokio::runtime::Handle,
    js: jetstream::Context,
    client: async_nats::Client,
    tasks: stream::Stream,
    results: consumer::PullConsumer,
    ack_wait: Duration,
    max_deliver: i64,
    models: Vec<String>,
    shared: Arc<Shared>,
}

impl std::fmt::Debug for Dispatcher {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Dispatcher")
            .field("models", &self.models)
            .finish()
    }
}

/// The task stream's consumer of one model.
fn model_consumer_config(
    model: &str,
    ack_wait: Duration,
    max_deliver: i64,
) -> consumer::pull::Config {
    let (name, filter) = super::model_consumer(model);
    consumer::pull::Config {
        durable_name: Some(name),
        description: Some(format!("tasks of model '{model}' for sprung workers")),
        filter_subject: filter,
        ack_policy: consumer::AckPolicy::Explicit,
        deliver_policy: consumer::DeliverPolicy::All,
        ack_wait,
        max_deliver,
        max_ack_pending: 10_000,
        ..Default::default()
    }
}

fn work_queue(name: &str, subjects: Vec<String>, description: &str) -> stream::Config {
    stream::Config {
        name: name.into(),
        subjects,
        description: Some(description.into()),
        retention: stream::RetentionPolicy::WorkQueue,
        storage: stream::StorageType::File,
        ..Default::default()
    }
}

impl Dispatcher {
    /// Connects, creates the streams and the consumers of `models` (built-in and configured
    /// simulators), and starts the result, dead-letter and worker listeners.
    pub async fn start(
        url: &str,
        settings: &NatsSection,
        db: Db,
        models: Vec<String>,
    ) -> anyhow::Result<Arc<Self>> {
        use anyhow::Context;
        let client = super::connect(url, settings, "sprung-server").await?;
        let js = jetstream::new(client.clone());
        let tasks = js
            .get_or_create_stream(work_queue(
                TASK_STREAM,
                vec!["sprung.task.>".into()],
                "sprung: one message per sample to evaluate",
            ))
            .await
            .context("creating the task stream (is JetStream enabled: nats-server -js?)")?;
        let results = js
            .get_or_create_stream(work_queue(
                RESULT_STREAM,
                vec!["sprung.result.>".into()],
                "sprung: workers' results, read by the server",
            ))
            .await
            .context("creating the result stream")?;
        let dead = js
            .get_or_create_stream(work_queue(
                DEAD_STREAM,
                vec![format!(
                    "$JS.EVENT.ADVISORY.CONSUMER.MAX_DELIVERIES.{TASK_STREAM}.*"
                )],
                "sprung: tasks that exhausted their deliveries",
            ))
            .await
            .context("creating the dead-letter stream")?;
        let ack_wait = settings.ack_wait();
        let max_deliver = settings.max_deliver();
        for m in &models {
            ensure_consumer(&tasks, model_consumer_config(m, ack_wait, max_deliver))
                .await
                .with_context(|| format!("creating the task consumer of model '{m}'"))?;
        }
        let server_consumer = |what: &str| consumer::pull::Config {
            durable_name: Some(SERVER_CONSUMER.into()),
            description: Some(format!("the sprung server reading {what}")),
            ack_policy: consumer::AckPolicy::Explicit,
            ack_wait: Duration::from_secs(30),
            ..Default::default()
        };
        let result_consumer = ensure_consumer(&results, server_consumer("results")).await?;
        let dead_consumer = ensure_consumer(&dead, server_consumer("dead letters")).await?;
        let d = Arc::new(Self {
            rt: tokio::runtime::Handle::current(),
            js,
            client: client.clone(),
            tasks,
            results: result_consumer.clone(),
            ack_wait,
            max_deliver,
            models,
            shared: Arc::new(Shared::default()),
        });
        tokio::spawn(consume_results(d.clone(), db.clone(), result_consumer));
        tokio::spawn(consume_dead_letters(d.clone(), db, dead_consumer));
        tokio::spawn(listen_workers(d.shared.clone(), client).await?);
        tracing::info!(url = %super::redact(url), ack_wait_s = ack_wait.as_secs_f64(), max_deliver, "samples are evaluated by workers over NATS");
        Ok(d)
    }

    /// Samples of job `id` a worker has started and not yet reported.
    pub fn in_flight(&self, id: i64) -> usize {
        let live = self.live_workers();
        self.shared
            .started
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .iter()
            .filter(|((j, _), w)| *j == id && live.contains(*w))
            .count()
    }

    fn live_workers(&self) -> HashSet<String> {
        self.shared
            .workers
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .iter()
            .filter(|(_, (seen, _))| seen.elapsed() < WORKER_GONE_AFTER)
            .map(|(id, _)| id.clone())
            .collect()
    }

    /// The body of `GET /v1/workers`: connected workers, the queue of each model, and the
    /// publish-to-stored latency of recent results.
    pub async fn workers_view(&self) -> bodies::Workers {
        let workers: Vec<bodies::Worker> = {
            let w = self
                .shared
                .workers
                .lock()
                .unwrap_or_else(|p| p.into_inner());
            let mut list: Vec<&(Instant, Heartbeat)> = w
                .values()
                .filter(|(seen, _)| seen.elapsed() < WORKER_GONE_AFTER)
                .collect();
            list.sort_by(|a, b| a.1.id.cmp(&b.1.id));
            list.iter()
                .map(|(seen, h)| bodies::Worker {
                    id: h.id.clone(),
                    host: h.host.clone(),
                    pid: h.pid,
                    version: h.version.clone(),
                    models: h.models.clone(),
                    concurrency: h.concurrency,
                    running: h
                        .running
                        .iter()
                        .map(|r| bodies::RunningTask {
                            job: r.job,
                            sample: r.sample,
                            model: r.model.clone(),
                            running_s: r.running_s,
                        })
                        .collect(),
                    tasks_done: h.tasks_done,
                    uptime_s: h.uptime_s,
                    last_seen_s: seen.elapsed().as_secs_f64(),
                })
                .collect()
        };
        let mut by_model = Vec::new();
        let (mut pending, mut in_flight) = (0u64, 0u64);
        for m in &self.models {
            let (name, _) = super::model_consumer(m);
            match self.tasks.consumer_info(&name).await {
                Ok(info) => {
                    pending += info.num_pending;
                    in_flight += info.num_ack_pending as u64;
                    by_model.push(bodies::ModelQueue {
                        model: m.clone(),
                        pending: info.num_pending,
                        in_flight: info.num_ack_pending,
                        redelivered: info.num_redelivered,
                        waiting_pulls: info.num_waiting,
                    });
                }
                Err(e) => {
                    tracing::warn!(model = %m, error = %e, "reading the task consumer failed")
                }
            }
        }
        let publish_to_stored = {
            let l = self
                .shared
                .latency
                .lock()
                .unwrap_or_else(|p| p.into_inner());
            let mut total: Vec<f64> = l.iter().map(|x| x.0).collect();
            let mut net: Vec<f64> = l.iter().map(|x| (x.0 - x.1).max(0.0)).collect();
            bodies::PublishToStored {
                results: total.len(),
                p50_ms: quantile(&mut total, 0.5),
                p99_ms: quantile(&mut total, 0.99),
                overhead_p50_ms: quantile(&mut net, 0.5),
                overhead_p99_ms: quantile(&mut net, 0.99),
            }
        };
        bodies::Workers {
            nats: true,
            workers,
            queue: bodies::TaskQueue {
                pending,
                in_flight,
                by_model,
            },
            results_stored: self.shared.results_stored.load(Ordering::Relaxed),
            duplicates_dropped: self.shared.duplicates_dropped.load(Ordering::Relaxed),
            publish_to_stored,
        }
    }

    fn stored_generation(&self) -> u64 {
        *self.shared.stored.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn wait_stored(&self, seen: u64, timeout: Duration) {
        let g = self.shared.stored.lock().unwrap_or_else(|p| p.into_inner());
        let _ = self
            .shared
            .stored_cv
            .wait_timeout_while(g, timeout, |g| *g == seen);
    }

    /// Publishes a task for every pending sample of the job. With `check`, a sample whose
    /// subject already holds a task in the stream (queued, running or past its deliveries) is
    /// not published again: a resumed server adds only what is missing.
    async fn publish_pending(
        &self,
        db: &Db,
        id: i64,
        spec: &JobSpec,
        check: bool,
    ) -> Result<usize, PublishError> {
        let db2 = db.clone();
        let points = tokio::task::spawn_blocking(move || db2.stored_points(id, None))
            .await
            .map_err(|e| PublishError::Other(e.to_string()))??;
        let spec_json =
            serde_json::to_value(spec).map_err(|e| PublishError::Other(e.to_string()))?;
        let mut published = 0;
        let pending: Vec<_> = points
            .into_iter()
            .filter(|p| p.status == "pending")
            .collect();
        if check && !pending.is_empty() {
            self.drain_results().await?;
        }
        for chunk in pending.chunks(PUBLISH_CHUNK) {
            let mut acks = Vec::with_capacity(chunk.len());
            for p in chunk {
                let subject = super::task_subject(&spec.model, id, p.index);
                if check {
                    match self.tasks.get_last_raw_message_by_subject(&subject).await {
                        Ok(_) => continue,
                        Err(e) if e.kind() == stream::LastRawMessageErrorKind::NoMessageFound => {}
                        Err(e) => return Err(PublishError::Nats(e.to_string())),
                    }
                    // No task: it may have been acknowledged since the samples were read,
                    // its result stored meanwhile.
                    let db2 = db.clone();
                    let idx = p.index;
                    let now = tokio::task::spawn_blocking(move || db2.stored_points(id, Some(idx)))
                        .await
                        .map_err(|e| PublishError::Other(e.to_string()))??;
                    if now.first().is_none_or(|q| q.status != "pending") {
                        continue;
                    }
                }
                let digest = super::plan_digest(id, p.index, &p.params_json, &p.unit_json);
                let parameters = match serde_json::from_str::<Value>(&p.params_json) {
                    Ok(Value::Object(m)) => m,
                    _ => {
                        return Err(PublishError::Other(format!(
                            "sample {} has unreadable parameters",
                            p.index
                        )));
                    }
                };
                let parameter_bits = parameters
                    .iter()
                    .filter_map(|(k, v)| Some((k.clone(), json!(v.as_f64()?.to_bits()))))
                    .collect();
                let task = TaskMessage {
                    v: 1,
                    job: id,
                    sample: p.index,
                    digest: digest.clone(),
                    model: spec.model.clone(),
                    spec: spec_json.clone(),
                    parameters,
                    parameter_bits,
                    published_ms: super::now_ms(),
                };
                let body =
                    serde_json::to_vec(&task).map_err(|e| PublishError::Other(e.to_string()))?;
                let msg = jetstream::message::PublishMessage::build()
                    .payload(body.into())
                    .message_id(format!("t.{id}.{}.{}", p.index, &digest[..16]));
                let ack = self
                    .js
                    .send_publish(subject, msg)
                    .await
                    .map_err(|e| PublishError::Nats(e.to_string()))?;
                acks.push(ack);
            }
            for a in acks {
                a.await.map_err(|e| PublishError::Nats(e.to_string()))?;
                published += 1;
            }
        }
        Ok(published)
    }

    /// Waits (up to a minute) until the server has read every result in the result stream, so
    /// that a resumed job does not republish a sample whose result is already waiting there.
    async fn drain_results(&self) -> Result<(), PublishError> {
        let t = Instant::now();
        loop {
            let info = self
                .results
                .get_info()
                .await
                .map_err(|e| PublishError::Nats(e.to_string()))?;
            if (info.num_pending == 0 && info.num_ack_pending == 0)
                || t.elapsed() > Duration::from_secs(60)
            {
                return Ok(());
            }
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    }

    /// Ends a cancelled job on the workers: its queued tasks are purged and the workers
    /// running its samples are told (they kill their process groups).
    async fn cancel_job(&self, model: &str, id: i64) {
        if let Err(e) = self
            .tasks
            .purge()
            .filter(super::job_task_filter(model, id))
            .await
        {
            tracing::warn!(job_id = id, error = %e, "purging the cancelled job's tasks failed; workers drop them when they see the cancel");
        }
        if let Err(e) = self
            .client
            .publish(super::cancel_subject(id), "cancel".into())
            .await
        {
            tracing::warn!(job_id = id, error = %e, "announcing the cancel failed");
        }
        let _ = self.client.flush().await;
        self.shared
            .started
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .retain(|(j, _), _| *j != id);
    }
}

#[derive(Debug)]
enum PublishError {
    Store(StoreError),
    Nats(String),
    Other(String),
}

impl From<StoreError> for PublishError {
    fn from(e: StoreError) -> Self {
        PublishError::Store(e)
    }
}

impl RemoteEvaluator for Dispatcher {
    fn evaluate(
        &self,
        db: &Db,
        id: i64,
        spec: &JobSpec,
        resumed: bool,
        stop: &AtomicBool,
        progress: ProgressFn<'_>,
    ) -> Result<RemoteEnd, RunError> {
        let mut check = resumed;
        let mut published_at: Option<Instant> = None;
        let mut backoff = Duration::from_millis(200);
        loop {
            let seen = self.stored_generation();
            match db.job_state(id)? {
                None => return Ok(RemoteEnd::Cancelled),
                Some((_, true)) => {
                    self.rt.block_on(self.cancel_job(&spec.model, id));
                    return Ok(RemoteEnd::Cancelled);
                }
                Some((s, false)) if s.is_final() => return Ok(RemoteEnd::Cancelled),
                Some(_) => {}
            }
            if stop.load(Ordering::Relaxed) {
                return Ok(RemoteEnd::Interrupted);
            }
            let job = db.job(id)?;
            let finished = job.samples_done + job.samples_failed;
            progress(finished, job.samples_total);
            if finished >= job.samples_total {
                return Ok(RemoteEnd::Evaluated);
            }
            if published_at.is_none_or(|t| t.elapsed() >= RECONCILE_EVERY) {
                match self.rt.block_on(self.publish_pending(db, id, spec, check)) {
                    Ok(n) => {
                        if n > 0 {
                            tracing::info!(job_id = id, tasks = n, "tasks published");
                        }
                        published_at = Some(Instant::now());
                        check = true;
                        backoff = Duration::from_millis(200);
                    }
                    Err(PublishError::Store(e)) => return Err(e.into()),
                    Err(PublishError::Other(e)) => return Err(RunError::BadSpec(e)),
                    Err(PublishError::Nats(e)) => {
                        // NATS is down or restarting: what was published is kept, so try
                        // again (checking the stream) until it answers.
                        tracing::warn!(job_id = id, error = %e, retry_in_ms = backoff.as_millis() as u64, "publishing tasks failed");
                        check = true;
                        std::thread::sleep(backoff);
                        backoff = (backoff * 2).min(Duration::from_secs(5));
                        continue;
                    }
                }
            }
            self.wait_stored(seen, POLL);
        }
    }
}

/// Creates a durable consumer, or replaces one whose settings changed (its messages stay in
/// the work-queue stream and are delivered again by the new consumer).
async fn ensure_consumer(
    s: &stream::Stream,
    config: consumer::pull::Config,
) -> anyhow::Result<consumer::PullConsumer> {
    let name = config.durable_name.clone().unwrap_or_default();
    match s.create_consumer(config.clone()).await {
        Ok(c) => Ok(c),
        Err(first) => {
            tracing::warn!(consumer = %name, error = %first, "consumer exists with other settings; recreating it");
            s.delete_consumer(&name).await?;
            Ok(s.create_consumer(config).await?)
        }
    }
}

fn quantile(v: &mut [f64], q: f64) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let i = ((v.len() as f64 - 1.0) * q).round() as usize;
    Some(v[i])
}

/// What became of one result.
#[derive(Debug, Clone, PartialEq)]
pub enum Stored {
    /// Stored: the sample is done or failed now.
    Stored,
    /// Dropped, with the reason (a duplicate, a job no longer running, a wrong digest).
    Dropped(String),
}

/// Stores one result idempotently: only for an existing pending sample of a running job whose
/// planned point has the result's digest. Blocking.
pub fn store_result(db: &Db, r: &ResultMessage) -> Result<Stored, StoreError> {
    let Some(point) = db.stored_points(r.job, Some(r.sample))?.pop() else {
        return Ok(Stored::Dropped(
            "no such sample (the job was deleted?)".into(),
        ));
    };
    if super::plan_digest(r.job, r.sample, &point.params_json, &point.unit_json) != r.digest {
        return Ok(Stored::Dropped(
            "its plan digest does not match the stored sample".into(),
        ));
    }
    if point.status != "pending" {
        return Ok(Stored::Dropped(format!(
            "duplicate: the sample is already {}",
            point.status
        )));
    }
    match db.job_state(r.job)? {
        Some((JobStatus::Running, false)) => {}
        Some((s, c)) => {
            return Ok(Stored::Dropped(format!(
                "the job is {}{}",
                s.as_str(),
                if c { " (cancel requested)" } else { "" }
            )));
        }
        None => return Ok(Stored::Dropped("the job was deleted".into())),
    }
    let reason = match &r.outcome {
        TaskOutcome::Failed(reason) => format!("worker {}: {reason}", r.worker),
        TaskOutcome::Responses(map) => {
            let job = db.job(r.job)?;
            let spec = match crate::runner::job_spec(job.id, &job.request) {
                Ok(s) => s,
                Err(e) => {
                    return Ok(Stored::Dropped(format!(
                        "the job's spec is unreadable: {e}"
                    )));
                }
            };
            let mut values = Vec::new();
            let mut missing = None;
            for resp in spec.responses() {
                match map
                    .get(&resp.name)
                    .and_then(Value::as_u64)
                    .map(f64::from_bits)
                {
                    Some(v) if v.is_finite() => values.push(ResponseValue {
                        name: resp.name.clone(),
                        value: v,
                        unit: resp.unit.clone(),
                    }),
                    _ => {
                        missing = Some(resp.name.clone());
                        break;
                    }
                }
            }
            match missing {
                None => {
                    return match db.store_sample(r.job, r.sample, &values) {
                        Ok(()) => Ok(Stored::Stored),
                        Err(StoreError::Conflict(m)) => {
                            Ok(Stored::Dropped(format!("duplicate: {m}")))
                        }
                        Err(e) => Err(e),
                    };
                }
                Some(name) => format!(
                    "worker {} sent no finite value for response '{name}'",
                    r.worker
                ),
            }
        }
    };
    Ok(if db.fail_remote_sample(r.job, r.sample, &reason)? {
        tracing::warn!(job_id = r.job, sample = r.sample, %reason, "sample failed");
        Stored::Stored
    } else {
        Stored::Dropped("duplicate: the sample is no longer pending".into())
    })
}

/// Reads the result stream for as long as the server runs (re-subscribing after errors).
async fn consume_results(d: Arc<Dispatcher>, db: Db, c: consumer::PullConsumer) {
    loop {
        let mut messages = match c.messages().await {
            Ok(m) => m,
            Err(e) => {
                tracing::warn!(error = %e, "reading results failed; retrying");
                tokio::time::sleep(Duration::from_millis(500)).await;
                continue;
            }
        };
        while let Some(m) = messages.next().await {
            let m = match m {
                Ok(m) => m,
                Err(e) => {
                    tracing::warn!(error = %e, "result stream interrupted; re-subscribing");
                    break;
                }
            };
            let r: ResultMessage = match serde_json::from_slice(&m.payload) {
                Ok(r) => r,
                Err(e) => {
                    let start: String = String::from_utf8_lossy(&m.payload)
                        .chars()
                        .take(120)
                        .collect();
                    tracing::warn!(subject = %m.subject, error = %e, %start, "unreadable result message dropped");
                    let _ = m.ack().await;
                    continue;
                }
            };
            let db2 = db.clone();
            let r2 = r.clone();
            let outcome = tokio::task::spawn_blocking(move || store_result(&db2, &r2)).await;
            match outcome {
                Ok(Ok(Stored::Stored)) => {
                    let s = &d.shared;
                    s.results_stored.fetch_add(1, Ordering::Relaxed);
                    s.started
                        .lock()
                        .unwrap_or_else(|p| p.into_inner())
                        .remove(&(r.job, r.sample));
                    {
                        let mut l = s.latency.lock().unwrap_or_else(|p| p.into_inner());
                        if l.len() == LATENCY_WINDOW {
                            l.pop_front();
                        }
                        l.push_back((super::now_ms() - r.published_ms, r.elapsed_s * 1e3));
                    }
                    *s.stored.lock().unwrap_or_else(|p| p.into_inner()) += 1;
                    s.stored_cv.notify_all();
                    let _ = m.ack().await;
                }
                Ok(Ok(Stored::Dropped(why))) => {
                    d.shared.duplicates_dropped.fetch_add(1, Ordering::Relaxed);
                    tracing::info!(job_id = r.job, sample = r.sample, worker = %r.worker, reason = %why, "result dropped");
                    let _ = m.ack().await;
                }
                Ok(Err(e)) => {
                    // Storage failed (full, read-only): keep the result in the stream.
                    tracing::error!(job_id = r.job, sample = r.sample, error = %e, "storing a result failed; it will be retried");
                    let _ = m
                        .ack_with(jetstream::AckKind::Nak(Some(Duration::from_secs(5))))
                        .await;
                }
                Err(e) => {
                    tracing::error!(error = %e, "storing a result panicked");
                    let _ = m
                        .ack_with(jetstream::AckKind::Nak(Some(Duration::from_secs(5))))
                        .await;
                }
            }
        }
    }
}

/// Fails the sample of each task that exhausted its deliveries, and deletes the task.
async fn consume_dead_letters(d: Arc<Dispatcher>, db: Db, c: consumer::PullConsumer) {
    #[derive(serde::Deserialize)]
    struct Advisory {
        stream_seq: u64,
        deliveries: u64,
    }
    loop {
        let mut messages = match c.messages().await {
            Ok(m) => m,
            Err(e) => {
                tracing::warn!(error = %e, "reading dead letters failed; retrying");
                tokio::time::sleep(Duration::from_millis(500)).await;
                continue;
            }
        };
        while let Some(m) = messages.next().await {
            let Ok(m) = m else { break };
            let Ok(a) = serde_json::from_slice::<Advisory>(&m.payload) else {
                let _ = m.ack().await;
                continue;
            };
            let task = match d.tasks.get_raw_message(a.stream_seq).await {
                Ok(raw) => serde_json::from_slice::<TaskMessage>(&raw.payload).ok(),
                Err(e) if e.kind() == stream::RawMessageErrorKind::NoMessageFound => None,
                Err(e) => {
                    tracing::warn!(error = %e, "reading a dead task failed; retrying");
                    let _ = m
                        .ack_with(jetstream::AckKind::Nak(Some(Duration::from_secs(1))))
                        .await;
                    continue;
                }
            };
            if let Some(t) = task {
                let last = d
                    .shared
                    .started
                    .lock()
                    .unwrap_or_else(|p| p.into_inner())
                    .remove(&(t.job, t.sample))
                    .map(|w| format!("; the last worker to take it was {w}"))
                    .unwrap_or_default();
                let reason = format!(
                    "no worker finished this sample: it was delivered {} times (nats.max_deliver is {}) and each worker that took it stopped answering within the ack wait of {} s (killed, crashed or disconnected){last}",
                    a.deliveries,
                    d.max_deliver,
                    d.ack_wait.as_secs_f64()
                );
                let db2 = db.clone();
                let (job, sample) = (t.job, t.sample);
                let r = reason.clone();
                match tokio::task::spawn_blocking(move || db2.fail_remote_sample(job, sample, &r))
                    .await
                {
                    Ok(Ok(true)) => {
                        tracing::warn!(job_id = job, sample, %reason, "sample failed");
                        let s = &d.shared;
                        *s.stored.lock().unwrap_or_else(|p| p.into_inner()) += 1;
                        s.stored_cv.notify_all();
                    }
                    Ok(Ok(false)) => {}
                    _ => {
                        let _ = m
                            .ack_with(jetstream::AckKind::Nak(Some(Duration::from_secs(5))))
                            .await;
                        continue;
                    }
                }
            }
            let _ = d.tasks.delete_message(a.stream_seq).await;
            let _ = m.ack().await;
        }
    }
}

/// Subscribes to the workers' heartbeats (sent every few seconds and whenever a task starts or
/// ends) and goodbyes; returns the task that reads them.
async fn listen_workers(
    shared: Arc<Shared>,
    client: async_nats::Client,
) -> anyhow::Result<impl std::future::Future<Output = ()>> {
    let mut beats = client.subscribe(super::HEARTBEAT_SUBJECT).await?;
    let mut byes = client.subscribe(super::BYE_SUBJECT).await?;
    Ok(async move {
        loop {
            tokio::select! {
                Some(m) = beats.next() => {
                    if let Ok(h) = serde_json::from_slice::<Heartbeat>(&m.payload) {
                        let mut s = shared.started.lock().unwrap_or_else(|p| p.into_inner());
                        s.retain(|_, w| *w != h.id);
                        for r in &h.running {
                            s.insert((r.job, r.sample), h.id.clone());
                        }
                        drop(s);
                        shared.workers.lock().unwrap_or_else(|p| p.into_inner()).insert(h.id.clone(), (Instant::now(), h));
                    }
                }
                Some(m) = byes.next() => {
                    let id = String::from_utf8_lossy(&m.payload).to_string();
                    shared.workers.lock().unwrap_or_else(|p| p.into_inner()).remove(&id);
                    shared.started.lock().unwrap_or_else(|p| p.into_inner()).retain(|_, w| *w != id);
                }
                else => break,
            }
        }
    })
}
