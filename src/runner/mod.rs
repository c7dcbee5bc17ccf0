//! The job runner: plans, evaluates samples on a bounded pool of blocking worker threads,
//! stores each sample as soon as it is done, then fits, recommends and stores the results.
//! No HTTP and no SQL of its own: it talks to the store's methods.
//!
//! Crash safety: the plan is stored once, before any evaluation, and each sample's responses
//! are written in one transaction. A job found `running` or `fitting` at start-up is resumed:
//! pending samples are evaluated, stored ones are not, and the fit reads the stored responses,
//! so the results equal those of an uninterrupted run with the same seed.

pub mod bodies;
pub mod catalogue;
pub mod command;
pub mod csv;
pub mod data;
pub mod declare;
pub mod extend;
pub mod external;
mod job;
#[cfg(test)]
mod reliability_tests;
pub mod results;
pub mod sample_scores;
pub mod spec;
pub mod studies;

pub use job::{Outcome, RunError, job_spec, plan, planned_sample};

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, mpsc};
use std::thread::JoinHandle;

use serde_json::{Value, json};

use crate::store::{Db, JobRow, JobStatus, NewJob, PlannedSample, ResponseValue, StoreError};
use command::Simulators;
use spec::JobSpec;

/// Reports progress of the evaluation phase: `(samples stored, samples planned)`.
pub type ProgressFn<'a> = &'a (dyn Fn(i64, i64) + Sync);

/// Who submits a job and under which conditions (see [`create_job`]).
#[derive(Debug, Clone, Copy, Default)]
pub struct Submission<'a> {
    /// Owning team (`None`: open mode or `sprung run`).
    pub team_id: Option<i64>,
    /// `(Idempotency-Key, hash of the request body)`.
    pub idempotency: Option<(&'a str, &'a str)>,
    /// Refuse when the team has this many unfinished jobs.
    pub max_unfinished: Option<i64>,
}

/// Stores a validated job as queued (its spec is the stored request). Returns the job and
/// whether it was created (`false`: an idempotent replay of an earlier one).
/// An external job is stored with its plan and starts `running`: its samples are pending at
/// once, waiting for the client's results. A job created from data is stored with its data's
/// samples done and their measurements, in the same transaction.
pub fn create_job(
    db: &Db,
    spec: &JobSpec,
    sub: Submission<'_>,
) -> Result<(JobRow, bool), RunError> {
    let request = serde_json::to_value(spec).map_err(|e| RunError::BadSpec(e.to_string()))?;
    let (external_plan, measurements) = match &spec.imported {
        Some(samples) => {
            let (p, m) = imported_samples(spec, samples);
            (Some(p), Some(m))
        }
        None => (spec.is_external().then(|| plan(spec)), None),
    };
    Ok(db.create_job(&NewJob {
        team_id: sub.team_id,
        model: &spec.model,
        request: &request,
        seed: spec.seed as i64,
        samples_total: spec.samples as i64,
        idempotency: sub.idempotency,
        // External jobs cost nothing while they wait and are not counted.
        max_unfinished: if spec.is_external() {
            None
        } else {
            sub.max_unfinished
        },
        plan: external_plan.as_deref(),
        measurements: measurements.as_deref(),
    })?)
}

/// The samples read from a job's data as planned samples (real parameters and their unit-box
/// coordinates) and one measurement per row.
fn imported_samples(
    spec: &JobSpec,
    samples: &[spec::ImportedSample],
) -> (Vec<PlannedSample>, Vec<crate::store::external::Measurement>) {
    let space = spec.space();
    let declared = spec.responses();
    let mut plan = Vec::with_capacity(samples.len());
    let mut measurements = Vec::new();
    for (i, s) in samples.iter().enumerate() {
        let params: serde_json::Map<String, Value> = spec
            .parameters
            .iter()
            .zip(&s.params)
            .map(|(p, v)| (p.name.clone(), json!(v)))
            .collect();
        plan.push(PlannedSample {
            params: Value::Object(params),
            unit: space.to_unit(&s.params),
        });
        for m in &s.measurements {
            measurements.push(crate::store::external::Measurement {
                index: i as i64,
                responses: declared
                    .iter()
                    .zip(m)
                    .map(|(r, v)| ResponseValue {
                        name: r.name.clone(),
                        value: *v,
                        unit: r.unit.clone(),
                    })
                    .collect(),
            });
        }
    }
    (plan, measurements)
}

/// Runs one job to its end (or to the next sample boundary after `stop` is set), on the
/// calling thread plus `workers` scoped worker threads. No simulator commands are configured
/// (see [`execute_job_with`]).
pub fn execute_job(
    db: &Db,
    id: i64,
    workers: usize,
    stop: &AtomicBool,
    progress: ProgressFn<'_>,
) -> Result<Outcome, RunError> {
    execute_job_with(db, id, workers, stop, progress, &Simulators::default())
}

/// How one sample's evaluation ended.
enum Evaluation {
    Responses(Vec<f64>),
    Failed(String),
    /// Cancelled or stopped while a simulator command ran: the sample stays pending.
    Aborted,
}

/// How a [`RemoteEvaluator`] ended a job's evaluation phase.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RemoteEnd {
    /// No sample is pending any more.
    Evaluated,
    /// A client cancelled the job.
    Cancelled,
    /// `stop` was set; the samples still pending resume at the next start.
    Interrupted,
}

/// Evaluates a started job's pending samples somewhere else (workers pulling from NATS:
/// `dist::dispatch`), storing each result; the runner then fits as usual.
pub trait RemoteEvaluator: Send + Sync {
    /// Evaluates until no sample of job `id` is pending, a cancel, or `stop`. `resumed`: the
    /// job was already running before this call (its tasks may have been published).
    fn evaluate(
        &self,
        db: &Db,
        id: i64,
        spec: &JobSpec,
        resumed: bool,
        stop: &AtomicBool,
        progress: ProgressFn<'_>,
    ) -> Result<RemoteEnd, RunError>;
}

/// [`execute_job`] on a server with these simulator commands: a job on one of them runs the
/// command once per sample, at most its `concurrency` processes at once across all jobs; a
/// cancel or shutdown kills the running processes and leaves their samples pending.
pub fn execute_job_with(
    db: &Db,
    id: i64,
    workers: usize,
    stop: &AtomicBool,
    progress: ProgressFn<'_>,
    simulators: &Simulators,
) -> Result<Outcome, RunError> {
    execute_job_on(db, id, workers, stop, progress, simulators, None)
}

/// [`execute_job_with`], evaluating the samples of built-in and command models on `remote`
/// when given (`sprung serve --nats`).
#[tracing::instrument(skip_all, fields(job_id = id))]
pub fn execute_job_on(
    db: &Db,
    id: i64,
    workers: usize,
    stop: &AtomicBool,
    progress: ProgressFn<'_>,
    simulators: &Simulators,
    remote: Option<&dyn RemoteEvaluator>,
) -> Result<Outcome, RunError> {
    let job = match db.job(id) {
        Ok(j) => j,
        // Deleted while queued.
        Err(StoreError::NotFound) => return Ok(Outcome::Skipped),
        Err(e) => return Err(e.into()),
    };
    if job.status.is_final() {
        return Ok(Outcome::Skipped);
    }
    let spec = match job_spec(id, &job.request) {
        Ok(s) => s,
        Err(e) => {
            tracing::error!(job_id = id, error = %e, "stored job cannot be run");
            db.set_status(id, JobStatus::Failed, Some(&e.to_string()))?;
            return Ok(Outcome::Failed(e.to_string()));
        }
    };
    if job.cancel_requested {
        db.set_status(id, JobStatus::Cancelled, None)?;
        return Ok(Outcome::Cancelled);
    }
    if spec.is_external() {
        return external::step(db, id, &spec, workers);
    }
    let simulator = match spec.is_command() {
        false => None,
        true => match simulators.find(&spec.model) {
            Some(s) => Some(s),
            None => {
                let msg = format!(
                    "simulator '{}' is not in this server's configuration file any more",
                    spec.model
                );
                db.set_status(id, JobStatus::Failed, Some(&msg))?;
                return Ok(Outcome::Failed(msg));
            }
        },
    };
    if let Some(remote) = remote
        && matches!(job.status, JobStatus::Queued | JobStatus::Running)
    {
        db.start_job(id, &plan(&spec))?;
        let resumed = job.status == JobStatus::Running;
        match remote.evaluate(db, id, &spec, resumed, stop, progress)? {
            RemoteEnd::Evaluated => db.set_status(id, JobStatus::Fitting, None)?,
            RemoteEnd::Cancelled => {
                db.set_status(id, JobStatus::Cancelled, None)?;
                return Ok(Outcome::Cancelled);
            }
            RemoteEnd::Interrupted => return Ok(Outcome::Interrupted),
        }
    } else if matches!(job.status, JobStatus::Queued | JobStatus::Running) {
        db.start_job(id, &plan(&spec))?;
        let pending = db.samples(id, Some("pending"))?;
        let total = job.samples_total;
        let done = AtomicUsize::new((total as usize).saturating_sub(pending.len()));
        progress(done.load(Ordering::Relaxed) as i64, total);
        let next = AtomicUsize::new(0);
        let cancelled = AtomicBool::new(false);
        let failure: std::sync::Mutex<Option<StoreError>> = std::sync::Mutex::new(None);
        let names = spec.responses();
        std::thread::scope(|s| {
            for _ in 0..workers.max(1) {
                s.spawn(|| {
                    loop {
                        if stop.load(Ordering::Relaxed) || cancelled.load(Ordering::Relaxed) {
                            return;
                        }
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        let Some(sample) = pending.get(i) else { return };
                        match db.cancel_requested(id) {
                            Ok(true) => {
                                cancelled.store(true, Ordering::Relaxed);
                                return;
                            }
                            Ok(false) => {}
                            Err(e) => {
                                *failure.lock().unwrap_or_else(|p| p.into_inner()) = Some(e);
                                cancelled.store(true, Ordering::Relaxed);
                                return;
                            }
                        }
                        let varied: Vec<f64> = spec
                            .parameters
                            .iter()
                            .map(|p| sample.params[&p.name].as_f64().unwrap_or(f64::NAN))
                            .collect();
                        let evaluation = match simulator {
                            None => match spec.evaluate(&varied) {
                                Ok(v) => Evaluation::Responses(v),
                                Err(e) => Evaluation::Failed(e.to_string()),
                            },
                            Some(sim) => {
                                let input = sim.input_json(id, sample.index, &spec.all_params(&varied));
                                // Polled while the process runs: shutdown or a cancel kills it.
                                let abort = || {
                                    if stop.load(Ordering::Relaxed)
                                        || cancelled.load(Ordering::Relaxed)
                                    {
                                        return true;
                                    }
                                    let c = db.cancel_requested(id).unwrap_or(false);
                                    if c {
                                        cancelled.store(true, Ordering::Relaxed);
                                    }
                                    c
                                };
                                match sim.run(&input, &abort) {
                                    command::RunOutcome::Responses(v) => Evaluation::Responses(v),
                                    command::RunOutcome::Failed(r) => Evaluation::Failed(r),
                                    command::RunOutcome::Aborted => Evaluation::Aborted,
                                }
                            }
                        };
                        let stored = match evaluation {
                            Evaluation::Responses(values) => {
                                let rv: Vec<ResponseValue> = names
                                    .iter()
                                    .zip(values)
                                    .map(|(r, v)| ResponseValue {
                                        name: r.name.clone(),
                                        value: v,
                                        unit: r.unit.clone(),
                                    })
                                    .collect();
                                db.store_sample(id, sample.index, &rv)
                            }
                            Evaluation::Failed(reason) => {
                                tracing::warn!(job_id = id, sample = sample.index, %reason, "sample failed");
                                db.fail_sample(id, sample.index, &reason)
                            }
                            Evaluation::Aborted => return,
                        };
                        if let Err(e) = stored {
                            *failure.lock().unwrap_or_else(|p| p.into_inner()) = Some(e);
                            cancelled.store(true, Ordering::Relaxed);
                            return;
                        }
                        let d = done.fetch_add(1, Ordering::Relaxed) + 1;
                        progress(d as i64, total);
                    }
                });
            }
        });
        if let Some(e) = failure.into_inner().unwrap_or_else(|p| p.into_inner()) {
            return Err(e.into());
        }
        if cancelled.load(Ordering::Relaxed) {
            db.set_status(id, JobStatus::Cancelled, None)?;
            return Ok(Outcome::Cancelled);
        }
        if stop.load(Ordering::Relaxed) && db.samples(id, Some("pending"))?.iter().any(|_| true) {
            return Ok(Outcome::Interrupted);
        }
        db.set_status(id, JobStatus::Fitting, None)?;
    }
    match results::fit_and_recommend(db, id, &spec, workers) {
        // A cancel that arrived while fitting wins: the results are not stored.
        Ok(_) if db.cancel_requested(id)? => {
            db.set_status(id, JobStatus::Cancelled, None)?;
            Ok(Outcome::Cancelled)
        }
        Ok(fit) => {
            db.save_fit(id, &fit)?;
            Ok(Outcome::Done)
        }
        Err(RunError::NotReady(msg)) => {
            db.set_status(id, JobStatus::Failed, Some(&msg))?;
            Ok(Outcome::Failed(msg))
        }
        Err(e) => Err(e),
    }
}

/// A cheap, clonable handle for queueing jobs on the runner.
#[derive(Clone)]
pub struct RunnerHandle {
    tx: mpsc::Sender<i64>,
    thread_alive: Arc<AtomicBool>,
}

impl RunnerHandle {
    /// Queues a job.
    pub fn submit(&self, id: i64) {
        let _ = self.tx.send(id);
    }

    /// Whether the runner thread is alive.
    pub fn is_running(&self) -> bool {
        self.thread_alive.load(Ordering::Relaxed)
    }
}

/// The background runner: one thread that takes job ids from a queue and executes them one at
/// a time, each on `workers` worker threads. Nothing runs on the async runtime.
pub struct Runner {
    handle: RunnerHandle,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

/// Delay before a job whose storage failed is tried again.
pub const STORAGE_RETRY: std::time::Duration = std::time::Duration::from_secs(10);

/// Queue entry that only wakes the thread (ids are positive).
const WAKE: i64 = -1;

/// How much nicer than the server (in nice steps, Linux `setpriority`) the runner thread
/// runs: the sample evaluations and fits it starts inherit it, so while big jobs fit on every
/// core the HTTP threads (nice unchanged) still get a core when a request arrives. 10 steps
/// give the runner's threads about a tenth of a normal thread's CPU share under contention
/// (CFS weights 110 against 1024) and all of it when the server is otherwise idle.
pub const RUNNER_NICE_STEPS: i32 = 10;

/// Lowers the calling thread's priority by [`RUNNER_NICE_STEPS`] (capped at nice 19); threads
/// it starts afterwards inherit the new value. Returns the nice value now in force, or `None`
/// where threads have no priority of their own (non-Linux) or the call failed (logged).
pub fn lower_thread_priority() -> Option<i32> {
    #[cfg(target_os = "linux")]
    {
        // Linux keeps the nice value per thread (setpriority(2), NOTES), so the thread id
        // addresses this thread only, not the server's HTTP threads.
        let tid = rustix::thread::gettid();
        let now = rustix::process::getpriority_process(Some(tid)).ok()?;
        let nice = (now + RUNNER_NICE_STEPS).min(19);
        match rustix::process::setpriority_process(Some(tid), nice) {
            Ok(()) => Some(nice),
            Err(e) => {
                tracing::warn!(error = %e, "could not lower the runner's priority; it competes with HTTP at the same priority");
                None
            }
        }
    }
    #[cfg(not(target_os = "linux"))]
    None
}

impl Runner {
    /// Starts the runner and enqueues every unfinished job found in the store (resume).
    pub fn start(db: Db, workers: usize) -> Result<Self, StoreError> {
        Self::start_with(db, workers, Simulators::default())
    }

    /// [`Runner::start`] with the simulator commands of the configuration file.
    pub fn start_with(db: Db, workers: usize, simulators: Simulators) -> Result<Self, StoreError> {
        Self::start_on(db, workers, simulators, None)
    }

    /// [`Runner::start_with`], evaluating samples on `remote` when given.
    pub fn start_on(
        db: Db,
        workers: usize,
        simulators: Simulators,
        remote: Option<Arc<dyn RemoteEvaluator>>,
    ) -> Result<Self, StoreError> {
        let (tx, rx) = mpsc::channel::<i64>();
        let stop = Arc::new(AtomicBool::new(false));
        let alive = Arc::new(AtomicBool::new(true));
        for id in db.unfinished_jobs()? {
            tracing::info!(job_id = id, "resuming unfinished job");
            let _ = tx.send(id);
        }
        let (stop2, alive2, retry_tx) = (stop.clone(), alive.clone(), tx.clone());
        let thread = std::thread::Builder::new()
            .name("sprung-runner".into())
            .spawn(move || {
                lower_thread_priority();
                while let Ok(id) = rx.recv() {
                    if stop2.load(Ordering::Relaxed) {
                        break;
                    }
                    if id == WAKE {
                        continue;
                    }
                    // A panic in one job (a bug) must not take the runner down with it.
                    let run = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| execute_job_on(&db, id, workers, &stop2, &|_, _| {}, &simulators, remote.as_deref())));
                    let run = run.unwrap_or_else(|p| {
                        let msg = p.downcast_ref::<&str>().map(|s| s.to_string()).or_else(|| p.downcast_ref::<String>().cloned()).unwrap_or_default();
                        Err(RunError::BadSpec(format!("internal error while running the job: {msg}")))
                    });
                    match run {
                        Ok(outcome) => tracing::info!(job_id = id, ?outcome, "job ended"),
                        // The storage failed (full, read-only, I/O): everything written so far is
                        // consistent, so retry the job later instead of failing it.
                        Err(RunError::Store(e)) if e.is_storage() => {
                            tracing::error!(job_id = id, error = %e, retry_in_s = STORAGE_RETRY.as_secs(), "storage error; the job will be retried");
                            let tx = retry_tx.clone();
                            std::thread::spawn(move || {
                                std::thread::sleep(STORAGE_RETRY);
                                let _ = tx.send(id);
                            });
                        }
                        Err(e) => {
                            tracing::error!(job_id = id, error = %e, "job failed");
                            let _ = db.set_status(id, JobStatus::Failed, Some(&e.to_string()));
                        }
                    }
                }
                alive2.store(false, Ordering::Relaxed);
            })
            .expect("spawn runner thread");
        Ok(Self {
            handle: RunnerHandle {
                tx,
                thread_alive: alive,
            },
            stop,
            thread: Some(thread),
        })
    }

    /// A handle for queueing jobs.
    pub fn handle(&self) -> RunnerHandle {
        self.handle.clone()
    }

    /// Stops at the next sample boundary and waits for the runner thread. Jobs still queued or
    /// interrupted stay unfinished in the store and resume at the next start.
    pub fn shutdown(mut self) {
        self.stop.store(true, Ordering::Relaxed);
        let _ = self.handle.tx.send(WAKE);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// Computes (and stores) recommendations for further ratios from the stored surrogates.
pub fn recommend_more(
    db: &Db,
    id: i64,
    ratios: &[spec::RatioSpec],
) -> Result<Vec<Value>, RunError> {
    let job = db.job(id)?;
    let external_fitted = job.status == JobStatus::Running && db.fit_measurements(id)?.is_some();
    if job.status != JobStatus::Done && !external_fitted {
        return Err(RunError::NotReady(format!(
            "job {id} is {}; recommendations exist once it is done",
            job.status.as_str()
        )));
    }
    let spec = job_spec(id, &job.request)?;
    let recs = results::recommend_from_stored(db, id, &spec, ratios)?;
    db.add_recommendations(id, &recs)?;
    let stored = db.recommendations(id)?;
    Ok(ratios
        .iter()
        .filter_map(|r| {
            stored
                .iter()
                .find(|b| {
                    b["ratio"]["handling"].as_f64() == Some(r.handling)
                        && b["ratio"]["comfort"].as_f64() == Some(r.comfort)
                })
                .cloned()
        })
        .collect())
}

#[cfg(test)]
mod stored_spec_tests {
    use super::*;

    /// Job 3 of the fixture database spells out every option (README of tests/fixtures).
    fn stored_request() -> Value {
        let job: Value =
            serde_json::from_str(include_str!("../../tests/fixtures/v0-sprung/job-3.json"))
                .unwrap();
        job["request"].clone()
    }

    #[test]
    fn a_stored_option_that_no_longer_parses_fails_naming_the_job_and_the_field_instead_of_a_default()
     {
        assert!(job_spec(3, &stored_request()).is_ok());
        for (pointer, field, allowed) in [
            ("/noise", "noise", "fixed, estimated"),
            ("/mean_function", "mean_function", "auto, constant, linear"),
            (
                "/kernel",
                "kernel",
                "auto, matern52, matern32, se, matern52_product, matern32_product",
            ),
            (
                "/surrogate_mode",
                "surrogate_mode",
                "per_score, per_response",
            ),
            (
                "/recommendation_method",
                "recommendation_method",
                "weighted_sum, tchebycheff, achievement",
            ),
            (
                "/criterion",
                "criterion",
                "maximin, correlation, discrepancy, random, centered, data",
            ),
            (
                "/parameters/0/scale",
                "parameters[0].scale",
                "linear, log, integer, levels",
            ),
            (
                "/objectives/comfort/0/sense",
                "objectives.comfort[0].sense",
                "maximize, minimize",
            ),
        ] {
            let mut r = stored_request();
            *r.pointer_mut(pointer).unwrap() = json!("white");
            let e = job_spec(3, &r).unwrap_err();
            assert!(
                matches!(e, RunError::StoredSpec { job_id: 3, .. }),
                "{pointer}: {e:?}"
            );
            assert_eq!(
                e.to_string(),
                format!(
                    "job 3's stored request cannot be read by this sprung: {field}: 'white' is not one of: {allowed}"
                ),
                "{pointer}"
            );
        }
    }
}

#[cfg(all(test, target_os = "linux"))]
mod priority_tests {
    use super::*;

    /// A thread's nice value, field 19 of /proc/self/task/TID/stat (proc(5)), read after the
    /// parenthesised command name, which may hold spaces.
    fn nice_of(task: &std::path::Path) -> i32 {
        let stat = std::fs::read_to_string(task.join("stat")).unwrap();
        let after_name = &stat[stat.rfind(')').unwrap() + 2..];
        // Fields from the 3rd (state) on: the nice value is the 19th field, the 17th here.
        after_name.split(' ').nth(16).unwrap().parse().unwrap()
    }

    #[test]
    fn the_runner_thread_runs_ten_nice_steps_below_the_threads_serving_http() {
        let db = crate::store::in_memory().unwrap();
        let own = nice_of(&std::path::PathBuf::from(format!(
            "/proc/self/task/{}",
            rustix::thread::gettid().as_raw_nonzero()
        )));
        if (own + RUNNER_NICE_STEPS).min(19) == own {
            eprintln!("the test process already runs at nice {own}: nothing to lower");
            return;
        }
        let runner = Runner::start(db, 1).unwrap();
        let mut seen = None;
        // The thread sets its priority first thing; give it a moment to start.
        for _ in 0..200 {
            for task in std::fs::read_dir("/proc/self/task").unwrap() {
                let task = task.unwrap().path();
                let comm = std::fs::read_to_string(task.join("comm")).unwrap_or_default();
                if comm.trim() == "sprung-runner" && nice_of(&task) != own {
                    seen = Some(nice_of(&task));
                }
            }
            if seen.is_some() {
                break;
            }
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        runner.shutdown();
        assert_eq!(seen, Some((own + RUNNER_NICE_STEPS).min(19)));
        // This (calling) thread, like the HTTP threads, kept its priority.
        assert_eq!(
            nice_of(&std::path::PathBuf::from(format!(
                "/proc/self/task/{}",
                rustix::thread::gettid().as_raw_nonzero()
            ))),
            own
        );
    }
}
