//! `sprung worker`: pulls tasks of the models it can run from NATS JetStream, one at a time
//! per slot, evaluates them (a built-in model, or a simulator command of its own
//! configuration file), and publishes the responses or the failure reason before it
//! acknowledges the task. While a run goes on it sends in-progress acknowledgements, so a long
//! simulation is not delivered to a second worker; a worker that dies stops sending them, and
//! after the ack wait the task goes to another worker.

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::bail;
use async_nats::jetstream::{self, AckKind, consumer};
use futures_util::StreamExt;
use serde_json::{Value, json};

use super::{
    Heartbeat, NatsSection, ResultMessage, RunningTask, TASK_STREAM, TaskMessage, TaskOutcome,
};
use crate::runner::command::{RunOutcome, Simulators};

/// How long one pull request waits for a task before it is renewed.
const PULL_EXPIRES: Duration = Duration::from_secs(5);
/// How long cancels are remembered (tasks of a cancelled job still queued are dropped).
const CANCEL_MEMORY: Duration = Duration::from_secs(3600);
/// After SIGINT or SIGTERM: how long running tasks have to hand back their task (a simulator is
/// killed at once, a computed result gets this long to reach NATS) before the worker exits
/// anyway; whatever was not acknowledged is delivered again after the ack wait.
const SHUTDOWN_GRACE: Duration = Duration::from_secs(10);
/// How long the goodbye may take (NATS may be unreachable).
const GOODBYE_TIMEOUT: Duration = Duration::from_secs(1);
/// Pause between attempts to reach NATS or a sprung server's streams at start-up.
const START_RETRY: Duration = Duration::from_secs(1);

/// `sprung worker`'s options.
#[derive(Debug, Clone, clap::Args)]
pub struct WorkerArgs {
    /// NATS server URL, e.g. nats://10.0.0.5:4222 (also `[server] nats` in the configuration file).
    #[arg(long, env = "SPRUNG_NATS")]
    pub nats: Option<String>,
    /// Configuration file (TOML): its `[[simulator]]` commands are what this worker runs, its
    /// `[nats]` table the credentials and TLS.
    #[arg(long = "config", env = "SPRUNG_CONFIG")]
    pub config_file: Option<PathBuf>,
    /// Tasks of each model run at once (a simulator's own `concurrency` caps it).
    #[arg(long, env = "SPRUNG_WORKER_CONCURRENCY", default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=256))]
    pub concurrency: u64,
    /// Models to take tasks of, comma-separated, or `all` (default: the configuration file's
    /// simulators if it has any, else every built-in model).
    #[arg(long, value_delimiter = ',')]
    pub models: Vec<String>,
    /// This worker's id in `GET /v1/workers` (default: HOST:PID).
    #[arg(long, env = "SPRUNG_WORKER_NAME")]
    pub name: Option<String>,
}

/// State shared by the worker's tasks.
struct State {
    id: String,
    host: String,
    models: Vec<String>,
    concurrency: usize,
    started: Instant,
    running: Mutex<HashMap<(i64, i64), (String, Instant)>>,
    cancelled: Mutex<HashMap<i64, Instant>>,
    tasks_done: AtomicU64,
    stop: AtomicBool,
}

impl State {
    fn heartbeat(&self) -> Heartbeat {
        let running = self
            .running
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .iter()
            .map(|((job, sample), (model, t))| RunningTask {
                job: *job,
                sample: *sample,
                model: model.clone(),
                running_s: t.elapsed().as_secs_f64(),
            })
            .collect();
        Heartbeat {
            id: self.id.clone(),
            host: self.host.clone(),
            pid: std::process::id(),
            version: env!("CARGO_PKG_VERSION").into(),
            models: self.models.clone(),
            concurrency: self.concurrency,
            running,
            tasks_done: self.tasks_done.load(Ordering::Relaxed),
            uptime_s: self.started.elapsed().as_secs_f64(),
        }
    }

    fn is_cancelled(&self, job: i64) -> bool {
        self.cancelled
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .contains_key(&job)
    }
}

fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|s| s.trim().to_string())
        .ok()
        .filter(|s| !s.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok())
        .unwrap_or_else(|| "unknown".into())
}

/// Runs `sprung worker` until SIGINT or SIGTERM.
pub fn run(args: WorkerArgs) -> anyhow::Result<()> {
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()?;
    let outcome = rt.block_on(run_async(args));
    // Do not wait on a blocking evaluation still running (a simulator is aborted already).
    rt.shutdown_timeout(Duration::from_secs(1));
    outcome
}

/// The models a worker serves: `--models`, or its simulators, or every built-in model.
pub fn choose_models(requested: &[String], sims: &Simulators) -> anyhow::Result<Vec<String>> {
    let builtin: Vec<String> = crate::core::sim::models()
        .iter()
        .map(|m| m.info().name.to_string())
        .collect();
    let configured: Vec<String> = sims.defs().iter().map(|d| d.name.clone()).collect();
    if requested.is_empty() {
        return Ok(if configured.is_empty() {
            builtin
        } else {
            configured
        });
    }
    if requested.iter().any(|m| m == "all") {
        return Ok(builtin.into_iter().chain(configured).collect());
    }
    for m in requested {
        if !builtin.contains(m) && !configured.contains(m) {
            bail!(
                "--models: '{m}' is neither a built-in model ({}) nor a simulator of this worker's configuration file",
                builtin.join(", ")
            );
        }
    }
    Ok(requested.to_vec())
}

/// Set once by the first SIGINT or SIGTERM; a second one exits at once.
#[derive(Clone)]
struct Stop(tokio::sync::watch::Receiver<bool>);

impl Stop {
    /// Listens for the signals from now on (before anything can wait on NATS).
    fn on_signals(state: Arc<State>) -> Self {
        let (tx, rx) = tokio::sync::watch::channel(false);
        tokio::spawn(async move {
            crate::app::shutdown_signal().await;
            state.stop.store(true, Ordering::Relaxed);
            let _ = tx.send(true);
            crate::app::shutdown_signal().await;
            // Unacknowledged tasks are delivered again after the ack wait.
            tracing::warn!("second signal: exiting now");
            std::process::exit(130);
        });
        Stop(rx)
    }

    /// Resolves once stopping.
    async fn stopped(&self) {
        let mut rx = self.0.clone();
        let _ = rx.wait_for(|s| *s).await;
    }

    /// `f`'s output, or `None` when a signal came first.
    async fn unless<T>(&self, f: impl std::future::Future<Output = T>) -> Option<T> {
        tokio::select! {
            v = f => Some(v),
            () = self.stopped() => None,
        }
    }
}

async fn run_async(args: WorkerArgs) -> anyhow::Result<()> {
    let file = match &args.config_file {
        Some(p) => Some(crate::config::load_file(p)?),
        None => None,
    };
    let (sims, nats, file_url) = match file {
        Some(f) => (Simulators::new(f.simulators), f.nats, f.server.nats),
        None => (Simulators::default(), NatsSection::default(), None),
    };
    let Some(url) = args.nats.clone().or(file_url) else {
        bail!(
            "give the NATS server: --nats URL, SPRUNG_NATS, or `nats` in the configuration file's [server] table"
        );
    };
    let models = choose_models(&args.models, &sims)?;
    let host = host_name();
    let id = args
        .name
        .clone()
        .unwrap_or_else(|| format!("{host}:{}", std::process::id()));
    let state = Arc::new(State {
        id: id.clone(),
        host,
        models: models.clone(),
        concurrency: args.concurrency as usize,
        started: Instant::now(),
        running: Mutex::new(HashMap::new()),
        cancelled: Mutex::new(HashMap::new()),
        tasks_done: AtomicU64::new(0),
        stop: AtomicBool::new(false),
    });
    // Signals are heard from here on: every wait on NATS below gives way to them (issue 13: the
    // worker used to ignore SIGTERM while NATS was unreachable).
    let stop = Stop::on_signals(state.clone());
    let Some(client) = stop
        .unless(async {
            loop {
                match super::connect(&url, &nats, &format!("sprung-worker {id}")).await {
                    Ok(c) => break c,
                    Err(e) => {
                        tracing::warn!(error = %format!("{e:#}"), "NATS unreachable; retrying");
                        tokio::time::sleep(START_RETRY).await;
                    }
                }
            }
        })
        .await
    else {
        tracing::info!(worker = %id, "stopped before NATS was reached");
        return Ok(());
    };
    let js = jetstream::new(client.clone());
    let Some(tasks) = stop
        .unless(async {
            loop {
                match js.get_stream(TASK_STREAM).await {
                    Ok(s) => break s,
                    Err(e) => {
                        tracing::warn!(error = %e, "waiting for a sprung server to create the task stream");
                        tokio::time::sleep(START_RETRY).await;
                    }
                }
            }
        })
        .await
    else {
        tracing::info!(worker = %id, "stopped before the task stream was found");
        return Ok(());
    };
    let sims = Arc::new(sims);
    // Cancels: remember the job, so its running samples abort and queued ones are dropped.
    let mut cancels = client.subscribe("sprung.cancel.*").await?;
    {
        let state = state.clone();
        tokio::spawn(async move {
            while let Some(m) = cancels.next().await {
                if let Some(job) = m
                    .subject
                    .rsplit('.')
                    .next()
                    .and_then(|s| s.parse::<i64>().ok())
                {
                    tracing::info!(job_id = job, "job cancelled");
                    let mut c = state.cancelled.lock().unwrap_or_else(|p| p.into_inner());
                    c.retain(|_, t| t.elapsed() < CANCEL_MEMORY);
                    c.insert(job, Instant::now());
                }
            }
        });
    }
    {
        let (state, client) = (state.clone(), client.clone());
        tokio::spawn(async move {
            loop {
                send_heartbeat(&client, &state).await;
                tokio::time::sleep(super::HEARTBEAT_EVERY).await;
            }
        });
    }
    let mut loops = Vec::new();
    for m in &models {
        let (name, _) = super::model_consumer(m);
        let Some(consumer) = stop
            .unless(async {
                loop {
                    match tasks.get_consumer::<consumer::pull::Config>(&name).await {
                        Ok(c) => break c,
                        Err(e) => {
                            tracing::warn!(model = %m, error = %e, "waiting for a sprung server to create this model's consumer");
                            tokio::time::sleep(START_RETRY).await;
                        }
                    }
                }
            })
            .await
        else {
            break;
        };
        let ack_wait = consumer.cached_info().config.ack_wait;
        let slots = match sims.find(m) {
            Some(s) => state.concurrency.min(s.def.concurrency),
            None => state.concurrency,
        };
        for _ in 0..slots {
            loops.push(tokio::spawn(pull_loop(
                consumer.clone(),
                ack_wait,
                state.clone(),
                sims.clone(),
                js.clone(),
                client.clone(),
                stop.clone(),
            )));
        }
    }
    tracing::info!(worker = %id, models = ?models, concurrency = state.concurrency, url = %super::redact(&url), "sprung worker pulling tasks");
    stop.stopped().await;
    let finished = tokio::time::timeout(SHUTDOWN_GRACE, async {
        for l in loops {
            let _ = l.await;
        }
    })
    .await;
    if finished.is_err() {
        tracing::warn!(worker = %id, grace_s = SHUTDOWN_GRACE.as_secs_f64(), "tasks still handing back after the grace period (NATS unreachable?); they are delivered again after the ack wait");
    }
    // Without NATS the goodbye cannot go out; the server stops listing the worker when its
    // heartbeats stop.
    let _ = tokio::time::timeout(GOODBYE_TIMEOUT, async {
        let _ = client.publish(super::BYE_SUBJECT, id.clone().into()).await;
        let _ = client.flush().await;
    })
    .await;
    tracing::info!(worker = %id, "sprung worker stopped");
    Ok(())
}

async fn send_heartbeat(client: &async_nats::Client, state: &State) {
    if let Ok(body) = serde_json::to_vec(&state.heartbeat()) {
        let _ = client.publish(super::HEARTBEAT_SUBJECT, body.into()).await;
    }
}

/// One slot: pulls one task at a time (never a batch: the others would wait on this worker
/// while their ack wait runs out) and runs it.
async fn pull_loop(
    consumer: consumer::PullConsumer,
    ack_wait: Duration,
    state: Arc<State>,
    sims: Arc<Simulators>,
    js: jetstream::Context,
    client: async_nats::Client,
    stop: Stop,
) {
    while !state.stop.load(Ordering::Relaxed) {
        let pulled = stop
            .unless(
                consumer
                    .batch()
                    .max_messages(1)
                    .expires(PULL_EXPIRES)
                    .messages(),
            )
            .await;
        let mut batch = match pulled {
            None => return,
            Some(Ok(b)) => b,
            Some(Err(e)) => {
                tracing::warn!(error = %e, "pulling a task failed; retrying");
                stop.unless(tokio::time::sleep(Duration::from_millis(500)))
                    .await;
                continue;
            }
        };
        // A signal ends the wait at once; a task delivered meanwhile and not read is delivered
        // again after the ack wait (one read is handed back by `handle` at once).
        while let Some(Some(m)) = stop.unless(batch.next()).await {
            match m {
                Ok(m) => handle(m, ack_wait, &state, &sims, &js, &client).await,
                Err(e) => {
                    tracing::warn!(error = %e, "pulling a task failed");
                    tokio::time::sleep(Duration::from_millis(200)).await;
                    break;
                }
            }
        }
    }
}

/// How one evaluation ended on this worker.
enum Evaluated {
    Outcome(TaskOutcome),
    /// Cancelled or stopped while a simulator ran.
    Aborted,
}

/// Evaluates one task (blocking); `None` when `abort` stopped a simulator run.
pub fn evaluate(
    task: &TaskMessage,
    sims: &Simulators,
    abort: &dyn Fn() -> bool,
) -> Option<TaskOutcome> {
    let spec = match crate::runner::job_spec(task.job, &task.spec) {
        Ok(s) => s,
        Err(e) => {
            return Some(TaskOutcome::Failed(format!(
                "this worker cannot read the job: {e}"
            )));
        }
    };
    let mut varied = Vec::with_capacity(spec.parameters.len());
    for p in &spec.parameters {
        match task
            .parameter_bits
            .get(&p.name)
            .and_then(Value::as_u64)
            .map(f64::from_bits)
        {
            Some(v) => varied.push(v),
            None => {
                return Some(TaskOutcome::Failed(format!(
                    "the task has no value for parameter '{}'",
                    p.name
                )));
            }
        }
    }
    let responses = spec.responses();
    let values = if spec.is_command() {
        let Some(sim) = sims.find(&spec.model) else {
            return Some(TaskOutcome::Failed(format!(
                "simulator '{}' is not in this worker's configuration file",
                spec.model
            )));
        };
        let theirs: Vec<(&str, &str)> = sim
            .def
            .responses
            .iter()
            .map(|r| (r.name.as_str(), r.unit.as_str()))
            .collect();
        let ours: Vec<(&str, &str)> = responses
            .iter()
            .map(|r| (r.name.as_str(), r.unit.as_str()))
            .collect();
        if theirs != ours {
            return Some(TaskOutcome::Failed(format!(
                "this worker's simulator '{}' declares responses {theirs:?}, the job expects {ours:?}",
                spec.model
            )));
        }
        let input = sim.input_json(task.job, task.sample, &spec.all_params(&varied));
        match sim.run(&input, abort) {
            RunOutcome::Responses(v) => v,
            RunOutcome::Failed(r) => return Some(TaskOutcome::Failed(r)),
            RunOutcome::Aborted => return None,
        }
    } else {
        match spec.evaluate(&varied) {
            Ok(v) => v,
            Err(e) => return Some(TaskOutcome::Failed(e.to_string())),
        }
    };
    Some(TaskOutcome::Responses(
        responses
            .iter()
            .zip(values)
            .map(|(r, v)| (r.name.clone(), json!(v.to_bits())))
            .collect(),
    ))
}

async fn handle(
    m: jetstream::Message,
    ack_wait: Duration,
    state: &Arc<State>,
    sims: &Arc<Simulators>,
    js: &jetstream::Context,
    client: &async_nats::Client,
) {
    let task: TaskMessage = match serde_json::from_slice(&m.payload) {
        Ok(t) => t,
        Err(e) => {
            // Not a task sprung wrote: nobody can run it.
            tracing::error!(subject = %m.subject, error = %e, "unreadable task dropped");
            let _ = m.ack_with(AckKind::Term).await;
            return;
        }
    };
    if state.is_cancelled(task.job) {
        let _ = m.ack_with(AckKind::Term).await;
        return;
    }
    if state.stop.load(Ordering::Relaxed) {
        let _ = m.ack_with(AckKind::Nak(None)).await;
        return;
    }
    let key = (task.job, task.sample);
    state
        .running
        .lock()
        .unwrap_or_else(|p| p.into_inner())
        .insert(key, (task.model.clone(), Instant::now()));
    send_heartbeat(client, state).await;
    let m = Arc::new(m);
    // In-progress acknowledgements restart the ack wait while the run goes on.
    let ticker = {
        let m = m.clone();
        tokio::spawn(async move {
            let every = (ack_wait / 3).max(Duration::from_millis(100));
            loop {
                tokio::time::sleep(every).await;
                if let Err(e) = m.ack_with(AckKind::Progress).await {
                    tracing::warn!(error = %e, "in-progress acknowledgement failed");
                }
            }
        })
    };
    let started = Instant::now();
    let outcome = {
        let (state, sims, task) = (state.clone(), sims.clone(), task.clone());
        tokio::task::spawn_blocking(move || {
            let abort = || state.stop.load(Ordering::Relaxed) || state.is_cancelled(task.job);
            match evaluate(&task, &sims, &abort) {
                Some(o) => Evaluated::Outcome(o),
                None => Evaluated::Aborted,
            }
        })
        .await
        .unwrap_or_else(|e| {
            Evaluated::Outcome(TaskOutcome::Failed(format!("the evaluation panicked: {e}")))
        })
    };
    let elapsed_s = started.elapsed().as_secs_f64();
    let outcome = match outcome {
        Evaluated::Aborted => {
            ticker.abort();
            state
                .running
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .remove(&key);
            // A cancel removes the task; a shutdown hands it to another worker at once.
            let kind = if state.is_cancelled(task.job) {
                AckKind::Term
            } else {
                AckKind::Nak(None)
            };
            let _ = m.ack_with(kind).await;
            send_heartbeat(client, state).await;
            return;
        }
        Evaluated::Outcome(o) => o,
    };
    if let TaskOutcome::Failed(reason) = &outcome {
        tracing::warn!(job_id = task.job, sample = task.sample, %reason, "sample failed");
    }
    let result = ResultMessage {
        v: 1,
        job: task.job,
        sample: task.sample,
        digest: task.digest.clone(),
        worker: state.id.clone(),
        outcome,
        elapsed_s,
        published_ms: task.published_ms,
    };
    let body = serde_json::to_vec(&result).expect("a result serialises");
    // The result must be stored in the result stream before the task is acknowledged; retry
    // while NATS is away (the ticker keeps the task ours meanwhile).
    let mut backoff = Duration::from_millis(100);
    let published = loop {
        let msg = jetstream::message::PublishMessage::build()
            .payload(body.clone().into())
            .message_id(format!(
                "r.{}.{}.{}",
                task.job,
                task.sample,
                &task.digest[..16.min(task.digest.len())]
            ));
        match js.send_publish(super::result_subject(task.job), msg).await {
            Ok(ack) => match ack.await {
                Ok(_) => break true,
                Err(e) => {
                    tracing::warn!(error = %e, "publishing a result was not acknowledged; retrying")
                }
            },
            Err(e) => tracing::warn!(error = %e, "publishing a result failed; retrying"),
        }
        if state.stop.load(Ordering::Relaxed) && backoff >= Duration::from_secs(2) {
            break false;
        }
        tokio::time::sleep(backoff).await;
        backoff = (backoff * 2).min(Duration::from_secs(2));
    };
    ticker.abort();
    if published {
        if let Err(e) = m.double_ack().await {
            // The task is delivered again after the ack wait; its second result is dropped.
            tracing::warn!(job_id = task.job, sample = task.sample, error = %e, "acknowledging a task failed");
        }
        state.tasks_done.fetch_add(1, Ordering::Relaxed);
    } else {
        let _ = m.ack_with(AckKind::Nak(None)).await;
    }
    state
        .running
        .lock()
        .unwrap_or_else(|p| p.into_inner())
        .remove(&key);
    send_heartbeat(client, state).await;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_worker_serves_its_simulators_or_the_built_in_models_or_what_it_is_told() {
        let none = Simulators::default();
        let builtin = choose_models(&[], &none).unwrap();
        assert!(builtin.contains(&"ev-cornering".to_string()), "{builtin:?}");
        assert_eq!(
            choose_models(&["ev-cornering".into()], &none).unwrap(),
            ["ev-cornering"]
        );
        let e = choose_models(&["nope".into()], &none)
            .unwrap_err()
            .to_string();
        assert!(e.contains("'nope' is neither a built-in model"), "{e}");
    }

    #[test]
    fn a_built_in_task_is_evaluated_like_the_in_process_runner() {
        let req: crate::runner::spec::JobRequest = serde_json::from_value(json!({
            "model": "ev-cornering", "plan": {"samples": 3, "seed": 1, "iterations": 10}
        }))
        .unwrap();
        let spec = req
            .validate(
                &crate::runner::spec::Limits {
                    max_samples: 200,
                    max_parameters: 16,
                },
                || 1,
            )
            .unwrap();
        let plan = crate::runner::plan(&spec);
        let varied: Vec<f64> = spec
            .parameters
            .iter()
            .map(|p| plan[0].params[&p.name].as_f64().unwrap())
            .collect();
        let task = TaskMessage {
            v: 1,
            job: 1,
            sample: 0,
            digest: "d".into(),
            model: spec.model.clone(),
            spec: serde_json::to_value(&spec).unwrap(),
            parameters: plan[0].params.as_object().unwrap().clone(),
            parameter_bits: plan[0]
                .params
                .as_object()
                .unwrap()
                .iter()
                .map(|(k, v)| (k.clone(), json!(v.as_f64().unwrap().to_bits())))
                .collect(),
            published_ms: 0.0,
        };
        let Some(TaskOutcome::Responses(map)) = evaluate(&task, &Simulators::default(), &|| false)
        else {
            panic!("expected responses");
        };
        let expected = spec.evaluate(&varied).unwrap();
        let got: Vec<f64> = spec
            .responses()
            .iter()
            .map(|r| f64::from_bits(map[&r.name].as_u64().unwrap()))
            .collect();
        assert_eq!(got, expected);
        // A task without one of the varied parameters fails with its name.
        let mut t2 = task.clone();
        let first = spec.parameters[0].name.clone();
        t2.parameter_bits.remove(&first);
        let Some(TaskOutcome::Failed(why)) = evaluate(&t2, &Simulators::default(), &|| false)
        else {
            panic!("expected a failure");
        };
        assert!(why.contains(&first), "{why}");
    }
}
