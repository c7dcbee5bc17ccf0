//! The store: the only module with SQL. One SQLite connection in WAL mode behind a mutex, so
//! there is exactly one writer and "database is locked" cannot arise inside the process, and
//! beside it a few read-only connections (`readers.rs`) for the reads that need no transaction
//! with a write. Every method is blocking; async callers use `spawn_blocking`.

pub mod dist;
pub mod extend;
pub mod external;
pub mod maintenance;
pub mod migrations;
mod readers;
pub mod teams;

use std::ops::{Deref, DerefMut};
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};

use rusqlite::{Connection, OptionalExtension, params};
use serde::{Deserialize, Serialize};
use serde_json::Value;

pub use readers::MAX_READERS;

/// Store failures.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StoreError {
    /// SQLite reported an error.
    #[error("database error: {0}")]
    Sqlite(#[from] rusqlite::Error),
    /// The database was written by a newer sprung.
    #[error(
        "database schema version {found} is newer than this sprung knows ({known}); upgrade sprung or use another --db"
    )]
    NewerSchema {
        /// Version found.
        found: i64,
        /// Latest version known.
        known: i64,
    },
    /// A stored JSON column could not be read.
    #[error("stored data is corrupt: {0}")]
    Corrupt(String),
    /// The row does not exist.
    #[error("not found")]
    NotFound,
    /// The change conflicts with the row's state.
    #[error("{0}")]
    Conflict(String),
    /// The team already has the most unfinished jobs allowed.
    #[error("{0} jobs are already queued or running; wait for one to finish")]
    QueueFull(i64),
    /// An idempotency key was reused with a different request body.
    #[error("Idempotency-Key '{0}' was already used with a different request body")]
    IdempotencyMismatch(String),
}

/// A job's lifecycle state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum JobStatus {
    /// Waiting for the runner.
    Queued,
    /// Samples being evaluated.
    Running,
    /// Surrogates, recommendations and the front being computed.
    Fitting,
    /// Finished with results.
    Done,
    /// Stopped by an error.
    Failed,
    /// Cancelled by a client.
    Cancelled,
}

impl JobStatus {
    /// Stored name.
    pub fn as_str(self) -> &'static str {
        match self {
            JobStatus::Queued => "queued",
            JobStatus::Running => "running",
            JobStatus::Fitting => "fitting",
            JobStatus::Done => "done",
            JobStatus::Failed => "failed",
            JobStatus::Cancelled => "cancelled",
        }
    }

    /// Parses [`JobStatus::as_str`].
    pub fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "queued" => JobStatus::Queued,
            "running" => JobStatus::Running,
            "fitting" => JobStatus::Fitting,
            "done" => JobStatus::Done,
            "failed" => JobStatus::Failed,
            "cancelled" => JobStatus::Cancelled,
            _ => return None,
        })
    }

    /// Whether the job will not change any more.
    pub fn is_final(self) -> bool {
        matches!(
            self,
            JobStatus::Done | JobStatus::Failed | JobStatus::Cancelled
        )
    }
}

/// A stored job.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JobRow {
    /// Id.
    pub id: i64,
    /// Owning team (`None`: created in open mode).
    pub team_id: Option<i64>,
    /// State.
    pub status: JobStatus,
    /// Model name.
    pub model: String,
    /// Full normalised request.
    pub request: Value,
    /// Seed actually used.
    pub seed: i64,
    /// sprung version that created it.
    pub sprung_version: String,
    /// Planned samples.
    pub samples_total: i64,
    /// Samples evaluated.
    pub samples_done: i64,
    /// Samples failed.
    pub samples_failed: i64,
    /// Error message of a failed job.
    pub error: Option<String>,
    /// Whether a cancel was requested.
    pub cancel_requested: bool,
    /// Timestamps (RFC 3339, UTC).
    pub created_at: String,
    /// When evaluation started.
    pub started_at: Option<String>,
    /// When it reached a final state.
    pub finished_at: Option<String>,
    /// Last change.
    pub updated_at: String,
}

/// One raw response value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ResponseValue {
    /// Response name.
    pub name: String,
    /// Value in `unit`.
    pub value: f64,
    /// SI unit symbol.
    pub unit: String,
}

/// A planned sample and, once evaluated, its responses.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SampleRow {
    /// Index in the plan.
    pub index: i64,
    /// `pending`, `done` or `failed`.
    pub status: String,
    /// Parameters in real units, by name.
    pub params: Value,
    /// Unit-box coordinates as planned.
    pub unit: Vec<f64>,
    /// Raw responses (empty until done).
    pub responses: Vec<ResponseValue>,
    /// Failure reason.
    pub error: Option<String>,
    /// When the responses were stored.
    pub evaluated_at: Option<String>,
    /// Measurements posted for the sample (external jobs; the responses are their means).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub repeats: Option<i64>,
}

/// A job to insert.
#[derive(Debug, Clone, Copy)]
pub struct NewJob<'a> {
    /// Owning team, `None` in open mode.
    pub team_id: Option<i64>,
    /// Model name.
    pub model: &'a str,
    /// Normalised request.
    pub request: &'a Value,
    /// Seed used.
    pub seed: i64,
    /// Planned samples.
    pub samples_total: i64,
    /// `(Idempotency-Key, hash of the request body)`.
    pub idempotency: Option<(&'a str, &'a str)>,
    /// Refuse with [`StoreError::QueueFull`] when the team has this many unfinished jobs.
    pub max_unfinished: Option<i64>,
    /// A plan stored with the job, which then starts `running` (external jobs: their samples
    /// are pending from the start).
    pub plan: Option<&'a [PlannedSample]>,
    /// Measurements of the plan's samples stored with it (a job created from data): each
    /// sample measured becomes done, its responses the mean of its measurements.
    pub measurements: Option<&'a [external::Measurement]>,
}

/// A planned sample to insert.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedSample {
    /// Parameters by name in real units.
    pub params: Value,
    /// Unit-box coordinates.
    pub unit: Vec<f64>,
}

/// A stored body keyed by its `(handling, comfort)` ratio.
pub type RatioBody = ((f64, f64), Value);

/// Results of the fitting phase, written in one transaction with the final status.
#[derive(Debug, Clone, PartialEq)]
pub struct FitResults {
    /// (objective, kernel, n_samples, body).
    pub surrogates: Vec<(String, String, i64, Value)>,
    /// ((handling, comfort), body).
    pub recommendations: Vec<RatioBody>,
    /// Front body.
    pub front: Value,
}

const NOW: &str = "strftime('%Y-%m-%dT%H:%M:%fZ', 'now')";

/// The database handle; cheap to clone.
#[derive(Clone)]
pub struct Db {
    conn: Arc<Mutex<Connection>>,
    readers: Arc<readers::Readers>,
    generation: Arc<AtomicU64>,
}

/// The writer, held. Dropping it counts one more write generation, after any transaction
/// taken from it has ended (a transaction borrows it, so it ends first).
pub(crate) struct Writer<'a> {
    guard: MutexGuard<'a, Connection>,
    generation: &'a AtomicU64,
}

impl Deref for Writer<'_> {
    type Target = Connection;
    fn deref(&self) -> &Connection {
        &self.guard
    }
}

impl DerefMut for Writer<'_> {
    fn deref_mut(&mut self) -> &mut Connection {
        &mut self.guard
    }
}

impl Drop for Writer<'_> {
    fn drop(&mut self) {
        self.generation.fetch_add(1, Ordering::Release);
    }
}

/// A connection for reading: a pooled read-only one, or the writer for an in-memory database.
pub(crate) enum ReadConn<'a> {
    Reader(readers::Reader<'a>),
    Writer(Writer<'a>),
}

impl Deref for ReadConn<'_> {
    type Target = Connection;
    fn deref(&self) -> &Connection {
        match self {
            ReadConn::Reader(r) => r,
            ReadConn::Writer(w) => w,
        }
    }
}

impl DerefMut for ReadConn<'_> {
    fn deref_mut(&mut self) -> &mut Connection {
        match self {
            ReadConn::Reader(r) => r,
            ReadConn::Writer(w) => w,
        }
    }
}

/// Which stored result bodies [`Db::job_with_bodies`] reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ResultPart {
    /// One body per process, in the order they were stored.
    Surrogates,
    /// One body per ratio, by handling weight.
    Recommendations,
    /// The front: at most one body.
    Front,
}

impl std::fmt::Debug for Db {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Db")
    }
}

impl StoreError {
    /// Whether the database or its disk is full (SQLite's `SQLITE_FULL`, also past
    /// `--max-db-bytes`).
    pub fn is_full(&self) -> bool {
        matches!(self, StoreError::Sqlite(e) if e.sqlite_error_code() == Some(rusqlite::ErrorCode::DiskFull))
    }

    /// Whether the failure is the storage's (full, read-only, I/O) rather than the request's:
    /// such writes may succeed later and are retried.
    pub fn is_storage(&self) -> bool {
        use rusqlite::ErrorCode as C;
        matches!(self, StoreError::Sqlite(e) if matches!(e.sqlite_error_code(), Some(C::DiskFull | C::ReadOnly | C::SystemIoFailure | C::CannotOpen | C::DatabaseBusy | C::DatabaseLocked)))
    }
}

/// [`StoreError::QueueFull`] when the team already has `max` unfinished (queued, running or
/// fitting) built-in jobs; external jobs wait for their results at no cost and are not counted.
fn check_queue(tx: &Connection, team_id: Option<i64>, max: i64) -> Result<(), StoreError> {
    let n: i64 = tx.query_row(
        "SELECT COUNT(*) FROM jobs WHERE team_id IS ?1 AND status IN ('queued', 'running', 'fitting') AND model <> 'external'",
        [team_id],
        |r| r.get(0),
    )?;
    if n >= max {
        return Err(StoreError::QueueFull(n));
    }
    Ok(())
}

fn json_col(s: String) -> Result<Value, StoreError> {
    serde_json::from_str(&s).map_err(|e| StoreError::Corrupt(e.to_string()))
}

impl Db {
    /// Opens (creating if needed) and migrates the database at `path`; `:memory:` for a
    /// private in-memory database.
    pub fn open(path: &Path) -> Result<Self, StoreError> {
        Self::open_with_limit(path, None)
    }

    /// Like [`Db::open`], refusing to grow the file beyond `max_bytes` (SQLite's
    /// `max_page_count`): writes beyond it fail as on a full disk, and nothing else changes.
    pub fn open_with_limit(path: &Path, max_bytes: Option<u64>) -> Result<Self, StoreError> {
        let mut conn = Connection::open(path)?;
        conn.busy_timeout(std::time::Duration::from_secs(10))?;
        // journal_mode returns a row; in-memory databases answer "memory".
        let _: String = conn.query_row("PRAGMA journal_mode = WAL", [], |r| r.get(0))?;
        conn.execute_batch("PRAGMA foreign_keys = ON; PRAGMA synchronous = NORMAL;")?;
        migrations::migrate(&mut conn)?;
        if let Some(max) = max_bytes {
            let page: i64 = conn.query_row("PRAGMA page_size", [], |r| r.get(0))?;
            let pages = (max as i64 / page).max(1);
            let _: i64 = conn.query_row(&format!("PRAGMA max_page_count = {pages}"), [], |r| {
                r.get(0)
            })?;
        }
        Ok(Self {
            conn: Arc::new(Mutex::new(conn)),
            readers: Arc::new(readers::Readers::new(path)),
            generation: Arc::new(AtomicU64::new(0)),
        })
    }

    /// A connection to read with, outside any write transaction: it sees the last committed
    /// state.
    pub(crate) fn read(&self) -> Result<ReadConn<'_>, StoreError> {
        Ok(if self.readers.enabled() {
            ReadConn::Reader(self.readers.get()?)
        } else {
            ReadConn::Writer(self.lock())
        })
    }

    fn lock(&self) -> Writer<'_> {
        // A panic while holding the lock cannot leave a half-applied transaction behind
        // (rusqlite rolls back on drop), so the connection is still usable.
        Writer {
            guard: self.conn.lock().unwrap_or_else(|e| e.into_inner()),
            generation: &self.generation,
        }
    }

    /// The write generation: it grows each time the writer is released, after its changes
    /// are committed. Read before a read and found unchanged later, it proves this process
    /// wrote nothing since, so the read is still current for everything only this process
    /// writes (jobs, samples and results; other processes write only teams, with `sprung
    /// team`).
    pub fn write_generation(&self) -> u64 {
        self.generation.load(Ordering::Acquire)
    }

    /// Whether the database answers.
    pub fn ping(&self) -> Result<(), StoreError> {
        self.lock().query_row("SELECT 1", [], |_| Ok(()))?;
        Ok(())
    }

    /// Inserts a queued job and returns it with `true`; or, when the idempotency key was used
    /// before with the same request hash, returns that first job with `false`.
    pub fn create_job(&self, new: &NewJob<'_>) -> Result<(JobRow, bool), StoreError> {
        let team_key = new.team_id.unwrap_or(0);
        let (id, created) = {
            let mut conn = self.lock();
            let tx = conn.transaction()?;
            let previous: Option<(String, i64)> = match new.idempotency {
                Some((key, _)) => tx
                    .query_row("SELECT request_hash, job_id FROM idempotency_keys WHERE team_id = ?1 AND key = ?2", params![team_key, key], |r| Ok((r.get(0)?, r.get(1)?)))
                    .optional()?,
                None => None,
            };
            match (previous, new.idempotency) {
                (Some((hash, job_id)), Some((key, new_hash))) => {
                    if hash != new_hash {
                        return Err(StoreError::IdempotencyMismatch(key.to_string()));
                    }
                    (job_id, false)
                }
                _ => {
                    if let Some(max) = new.max_unfinished {
                        check_queue(&tx, new.team_id, max)?;
                    }
                    tx.execute(
                        &format!(
                            "INSERT INTO jobs (status, team_id, model, request_json, seed, sprung_version, samples_total, created_at, updated_at)
                             VALUES ('queued', ?1, ?2, ?3, ?4, ?5, ?6, {NOW}, {NOW})"
                        ),
                        params![new.team_id, new.model, new.request.to_string(), new.seed, env!("CARGO_PKG_VERSION"), new.samples_total],
                    )?;
                    let id = tx.last_insert_rowid();
                    if let Some(plan) = new.plan {
                        insert_plan(&tx, id, plan)?;
                        for m in new.measurements.unwrap_or_default() {
                            external::add_measurement(&tx, id, m)?;
                        }
                        tx.execute(&format!("UPDATE jobs SET status = 'running', started_at = {NOW} WHERE id = ?1"), [id])?;
                    }
                    if let Some((key, hash)) = new.idempotency {
                        tx.execute(&format!("INSERT INTO idempotency_keys (team_id, key, request_hash, job_id, created_at) VALUES (?1, ?2, ?3, ?4, {NOW})"), params![team_key, key, hash, id])?;
                    }
                    tx.commit()?;
                    (id, true)
                }
            }
        };
        Ok((self.job(id)?, created))
    }

    /// One job.
    pub fn job(&self, id: i64) -> Result<JobRow, StoreError> {
        let conn = self.read()?;
        let mut stmt = conn.prepare_cached(&format!("{JOB_SELECT} WHERE j.id = ?1"))?;
        let row = stmt.query_row([id], job_from_row).optional()?;
        row.ok_or(StoreError::NotFound)?
    }

    /// A page of one team's jobs (`None`: open mode's), newest first, optionally with one
    /// status; and the total count.
    pub fn list_jobs(
        &self,
        team: Option<i64>,
        status: Option<JobStatus>,
        limit: i64,
        offset: i64,
    ) -> Result<(Vec<JobRow>, i64), StoreError> {
        let conn = self.read()?;
        let st = status.map(JobStatus::as_str);
        let total: i64 = conn.query_row(
            "SELECT COUNT(*) FROM jobs WHERE team_id IS ?1 AND (?2 IS NULL OR status = ?2)",
            params![team, st],
            |r| r.get(0),
        )?;
        let mut stmt = conn.prepare_cached(&format!("{JOB_SELECT} WHERE j.team_id IS ?1 AND (?2 IS NULL OR j.status = ?2) ORDER BY j.id DESC LIMIT ?3 OFFSET ?4"))?;
        let rows = stmt.query_map(params![team, st, limit, offset], job_from_row)?;
        let mut out = Vec::new();
        for r in rows {
            out.push(r??);
        }
        Ok((out, total))
    }

    /// Jobs the runner must (re)start: queued, running or fitting, oldest first.
    pub fn unfinished_jobs(&self) -> Result<Vec<i64>, StoreError> {
        let conn = self.lock();
        let mut stmt = conn.prepare(
            "SELECT id FROM jobs WHERE status IN ('queued', 'running', 'fitting') ORDER BY id",
        )?;
        let ids = stmt
            .query_map([], |r| r.get(0))?
            .collect::<Result<Vec<i64>, _>>()?;
        Ok(ids)
    }

    /// Stores the plan (if not stored yet) and marks the job running, in one transaction.
    /// A plan already stored is kept as it is: a resumed job evaluates the same points.
    pub fn start_job(&self, id: i64, plan: &[PlannedSample]) -> Result<(), StoreError> {
        let mut conn = self.lock();
        let tx = conn.transaction()?;
        let existing: i64 = tx.query_row(
            "SELECT COUNT(*) FROM samples WHERE job_id = ?1",
            [id],
            |r| r.get(0),
        )?;
        if existing == 0 {
            insert_plan(&tx, id, plan)?;
        }
        tx.execute(
            &format!("UPDATE jobs SET status = 'running', started_at = COALESCE(started_at, {NOW}), updated_at = {NOW} WHERE id = ?1 AND status IN ('queued', 'running')"),
            [id],
        )?;
        tx.commit()?;
        Ok(())
    }

    /// Stores a sample's responses and marks it done, in one transaction. A sample that is not
    /// pending (already stored) is refused, so no sample is ever stored twice.
    pub fn store_sample(
        &self,
        job_id: i64,
        idx: i64,
        responses: &[ResponseValue],
    ) -> Result<(), StoreError> {
        let mut conn = self.lock();
        let tx = conn.transaction()?;
        let changed = tx.execute(
            &format!("UPDATE samples SET status = 'done', evaluated_at = {NOW}, error = NULL WHERE job_id = ?1 AND idx = ?2 AND status = 'pending'"),
            params![job_id, idx],
        )?;
        if changed != 1 {
            return Err(StoreError::Conflict(format!(
                "sample {idx} of job {job_id} is not pending"
            )));
        }
        {
            let mut ins = tx.prepare_cached("INSERT INTO responses (job_id, sample_idx, name, value, unit) VALUES (?1, ?2, ?3, ?4, ?5)")?;
            for r in responses {
                ins.execute(params![job_id, idx, r.name, r.value, r.unit])?;
            }
        }
        tx.execute(
            &format!("UPDATE jobs SET updated_at = {NOW} WHERE id = ?1"),
            [job_id],
        )?;
        tx.commit()?;
        Ok(())
    }

    /// Marks a pending sample failed with a reason.
    pub fn fail_sample(&self, job_id: i64, idx: i64, reason: &str) -> Result<(), StoreError> {
        let conn = self.lock();
        conn.execute(
            &format!("UPDATE samples SET status = 'failed', error = ?3, evaluated_at = {NOW} WHERE job_id = ?1 AND idx = ?2 AND status = 'pending'"),
            params![job_id, idx, reason],
        )?;
        Ok(())
    }

    /// All samples of a job with their responses, by index; optionally only one status.
    pub fn samples(&self, job_id: i64, status: Option<&str>) -> Result<Vec<SampleRow>, StoreError> {
        let conn = self.read()?;
        let mut stmt = conn.prepare_cached(
            "SELECT idx, status, params_json, unit_json, error, evaluated_at FROM samples WHERE job_id = ?1 AND (?2 IS NULL OR status = ?2) ORDER BY idx",
        )?;
        let rows = stmt.query_map(params![job_id, status], |r| {
            Ok((
                r.get::<_, i64>(0)?,
                r.get::<_, String>(1)?,
                r.get::<_, String>(2)?,
                r.get::<_, String>(3)?,
                r.get::<_, Option<String>>(4)?,
                r.get::<_, Option<String>>(5)?,
            ))
        })?;
        let mut out = Vec::new();
        for row in rows {
            let (index, status, params, unit, error, evaluated_at) = row?;
            out.push(SampleRow {
                index,
                status,
                params: json_col(params)?,
                unit: serde_json::from_str(&unit)
                    .map_err(|e| StoreError::Corrupt(e.to_string()))?,
                responses: Vec::new(),
                error,
                evaluated_at,
                repeats: None,
            });
        }
        let mut stmt = conn.prepare_cached("SELECT sample_idx, COUNT(DISTINCT repeat) FROM measurements WHERE job_id = ?1 GROUP BY sample_idx")?;
        let rows = stmt.query_map([job_id], |r| Ok((r.get::<_, i64>(0)?, r.get::<_, i64>(1)?)))?;
        for row in rows {
            let (idx, n) = row?;
            if let Ok(pos) = out.binary_search_by_key(&idx, |s| s.index) {
                out[pos].repeats = Some(n);
            }
        }
        let mut stmt = conn.prepare_cached("SELECT sample_idx, name, value, unit FROM responses WHERE job_id = ?1 ORDER BY sample_idx, rowid")?;
        let rows = stmt.query_map([job_id], |r| {
            Ok((
                r.get::<_, i64>(0)?,
                ResponseValue {
                    name: r.get(1)?,
                    value: r.get(2)?,
                    unit: r.get(3)?,
                },
            ))
        })?;
        for row in rows {
            let (idx, rv) = row?;
            if let Ok(pos) = out.binary_search_by_key(&idx, |s| s.index) {
                out[pos].responses.push(rv);
            }
        }
        Ok(out)
    }

    /// Sets a job's status (and error); final states also set `finished_at`.
    pub fn set_status(
        &self,
        id: i64,
        status: JobStatus,
        error: Option<&str>,
    ) -> Result<(), StoreError> {
        let conn = self.lock();
        let finished = if status.is_final() { NOW } else { "NULL" };
        conn.execute(
            &format!("UPDATE jobs SET status = ?2, error = ?3, updated_at = {NOW}, finished_at = {finished} WHERE id = ?1"),
            params![id, status.as_str(), error],
        )?;
        Ok(())
    }

    /// Replaces the job's surrogates, recommendations and front and marks it done, atomically.
    pub fn save_fit(&self, id: i64, fit: &FitResults) -> Result<(), StoreError> {
        let mut conn = self.lock();
        let tx = conn.transaction()?;
        replace_fit(&tx, id, fit, None)?;
        tx.execute(&format!("UPDATE jobs SET status = 'done', error = NULL, finished_at = {NOW}, updated_at = {NOW} WHERE id = ?1"), [id])?;
        tx.commit()?;
        Ok(())
    }

    /// Adds recommendations for further ratios (an existing ratio keeps its first answer).
    pub fn add_recommendations(&self, id: i64, recs: &[RatioBody]) -> Result<(), StoreError> {
        let mut conn = self.lock();
        let tx = conn.transaction()?;
        insert_recommendations(&tx, id, recs)?;
        tx.commit()?;
        Ok(())
    }

    /// The job's surrogates: (objective, body).
    pub fn surrogates(&self, id: i64) -> Result<Vec<(String, Value)>, StoreError> {
        let conn = self.read()?;
        let mut stmt = conn.prepare_cached(
            "SELECT objective, body_json FROM surrogates WHERE job_id = ?1 ORDER BY id",
        )?;
        let rows = stmt.query_map([id], |r| {
            Ok((r.get::<_, String>(0)?, r.get::<_, String>(1)?))
        })?;
        rows.map(|r| {
            let (o, b) = r?;
            Ok((o, json_col(b)?))
        })
        .collect()
    }

    /// The job's recommendations, by handling weight.
    pub fn recommendations(&self, id: i64) -> Result<Vec<Value>, StoreError> {
        let conn = self.read()?;
        let mut stmt = conn.prepare_cached(
            "SELECT body_json FROM recommendations WHERE job_id = ?1 ORDER BY ratio_handling, id",
        )?;
        let rows = stmt.query_map([id], |r| r.get::<_, String>(0))?;
        rows.map(|r| json_col(r?)).collect()
    }

    /// The job's front.
    pub fn front(&self, id: i64) -> Result<Option<Value>, StoreError> {
        let conn = self.read()?;
        let body: Option<String> = conn
            .query_row(
                "SELECT body_json FROM fronts WHERE job_id = ?1",
                [id],
                |r| r.get(0),
            )
            .optional()?;
        body.map(json_col).transpose()
    }

    /// A job and its stored result bodies of one kind, exactly as stored (JSON text), read in
    /// one snapshot: the bodies belong to the fit the job's status describes.
    pub fn job_with_bodies(
        &self,
        id: i64,
        part: ResultPart,
    ) -> Result<(JobRow, Vec<String>), StoreError> {
        let mut conn = self.read()?;
        let tx = conn.transaction()?;
        let job = tx
            .prepare_cached(&format!("{JOB_SELECT} WHERE j.id = ?1"))?
            .query_row([id], job_from_row)
            .optional()?
            .ok_or(StoreError::NotFound)??;
        let sql = match part {
            ResultPart::Surrogates => {
                "SELECT body_json FROM surrogates WHERE job_id = ?1 ORDER BY id"
            }
            ResultPart::Recommendations => {
                "SELECT body_json FROM recommendations WHERE job_id = ?1 ORDER BY ratio_handling, id"
            }
            ResultPart::Front => "SELECT body_json FROM fronts WHERE job_id = ?1",
        };
        let bodies = tx
            .prepare_cached(sql)?
            .query_map([id], |r| r.get::<_, String>(0))?
            .collect::<Result<Vec<_>, _>>()?;
        tx.commit()?;
        Ok((job, bodies))
    }

    /// Asks a running job to stop at the next sample boundary; a queued one is cancelled now.
    /// Returns the job after the change; a final job is a conflict.
    pub fn request_cancel(&self, id: i64) -> Result<JobRow, StoreError> {
        {
            let conn = self.lock();
            let status: Option<String> = conn
                .query_row("SELECT status FROM jobs WHERE id = ?1", [id], |r| r.get(0))
                .optional()?;
            let status = status
                .and_then(|s| JobStatus::parse(&s))
                .ok_or(StoreError::NotFound)?;
            if status.is_final() {
                return Err(StoreError::Conflict(format!(
                    "job {id} is already {}",
                    status.as_str()
                )));
            }
            conn.execute(
                &format!("UPDATE jobs SET cancel_requested = 1, updated_at = {NOW} WHERE id = ?1"),
                [id],
            )?;
            let external: bool = conn.query_row(
                "SELECT model = 'external' FROM jobs WHERE id = ?1",
                [id],
                |r| r.get(0),
            )?;
            // Nothing runs for a queued job or an external one waiting for results.
            if status == JobStatus::Queued || external {
                conn.execute(
                    &format!(
                        "UPDATE jobs SET status = 'cancelled', finished_at = {NOW} WHERE id = ?1"
                    ),
                    [id],
                )?;
            }
        }
        self.job(id)
    }

    /// Whether a cancel was requested.
    pub fn cancel_requested(&self, id: i64) -> Result<bool, StoreError> {
        let conn = self.lock();
        let v: Option<bool> = conn
            .query_row(
                "SELECT cancel_requested FROM jobs WHERE id = ?1",
                [id],
                |r| r.get(0),
            )
            .optional()?;
        Ok(v.unwrap_or(true))
    }

    /// Deletes a job and everything stored for it. Returns false when there was none.
    pub fn delete_job(&self, id: i64) -> Result<bool, StoreError> {
        let conn = self.lock();
        Ok(conn.execute("DELETE FROM jobs WHERE id = ?1", [id])? == 1)
    }

    /// Names of the user tables and their columns, for the schema test.
    pub fn schema(&self) -> Result<Vec<(String, Vec<String>)>, StoreError> {
        let conn = self.lock();
        let mut stmt = conn.prepare("SELECT name FROM sqlite_master WHERE type = 'table' AND name NOT LIKE 'sqlite_%' ORDER BY name")?;
        let tables = stmt
            .query_map([], |r| r.get::<_, String>(0))?
            .collect::<Result<Vec<_>, _>>()?;
        let mut out = Vec::new();
        for t in tables {
            let mut s = conn.prepare(&format!(
                "SELECT name FROM pragma_table_info('{t}') ORDER BY cid"
            ))?;
            let cols = s
                .query_map([], |r| r.get::<_, String>(0))?
                .collect::<Result<Vec<_>, _>>()?;
            out.push((t, cols));
        }
        Ok(out)
    }
}

/// Replaces a job's surrogates, recommendations and front inside a transaction.
fn replace_fit(
    tx: &rusqlite::Transaction<'_>,
    id: i64,
    fit: &FitResults,
    n_measurements: Option<i64>,
) -> Result<(), StoreError> {
    tx.execute("DELETE FROM surrogates WHERE job_id = ?1", [id])?;
    tx.execute("DELETE FROM recommendations WHERE job_id = ?1", [id])?;
    tx.execute("DELETE FROM fronts WHERE job_id = ?1", [id])?;
    for (objective, kernel, n, body) in &fit.surrogates {
        tx.execute(
                &format!("INSERT INTO surrogates (job_id, objective, kernel, n_samples, body_json, created_at) VALUES (?1, ?2, ?3, ?4, ?5, {NOW})"),
                params![id, objective, kernel, n, body.to_string()],
            )?;
    }
    insert_recommendations(tx, id, &fit.recommendations)?;
    tx.execute(
            &format!("INSERT INTO fronts (job_id, body_json, created_at, n_measurements) VALUES (?1, ?2, {NOW}, ?3)"),
            params![id, fit.front.to_string(), n_measurements],
        )?;
    Ok(())
}

fn insert_plan(
    tx: &rusqlite::Transaction<'_>,
    id: i64,
    plan: &[PlannedSample],
) -> Result<(), StoreError> {
    let mut ins = tx.prepare("INSERT INTO samples (job_id, idx, params_json, unit_json, status) VALUES (?1, ?2, ?3, ?4, 'pending')")?;
    for (i, s) in plan.iter().enumerate() {
        ins.execute(params![
            id,
            i as i64,
            s.params.to_string(),
            serde_json::to_string(&s.unit).expect("floats serialise")
        ])?;
    }
    Ok(())
}

fn insert_recommendations(
    tx: &rusqlite::Transaction<'_>,
    id: i64,
    recs: &[RatioBody],
) -> Result<(), StoreError> {
    let mut ins = tx.prepare_cached(&format!(
        "INSERT OR IGNORE INTO recommendations (job_id, ratio_handling, ratio_comfort, body_json, created_at) VALUES (?1, ?2, ?3, ?4, {NOW})"
    ))?;
    for ((h, c), body) in recs {
        ins.execute(params![id, h, c, body.to_string()])?;
    }
    Ok(())
}

const JOB_SELECT: &str = "SELECT j.id, j.status, j.model, j.request_json, j.seed, j.sprung_version, j.samples_total,
    (SELECT COUNT(*) FROM samples s WHERE s.job_id = j.id AND s.status = 'done'),
    (SELECT COUNT(*) FROM samples s WHERE s.job_id = j.id AND s.status = 'failed'),
    j.error, j.cancel_requested, j.created_at, j.started_at, j.finished_at, j.updated_at, j.team_id FROM jobs j";

fn job_from_row(r: &rusqlite::Row<'_>) -> rusqlite::Result<Result<JobRow, StoreError>> {
    let status: String = r.get(1)?;
    let request: String = r.get(3)?;
    let Some(status) = JobStatus::parse(&status) else {
        return Ok(Err(StoreError::Corrupt(format!("unknown status {status}"))));
    };
    let request = match json_col(request) {
        Ok(v) => v,
        Err(e) => return Ok(Err(e)),
    };
    Ok(Ok(JobRow {
        id: r.get(0)?,
        team_id: r.get(15)?,
        status,
        model: r.get(2)?,
        request,
        seed: r.get(4)?,
        sprung_version: r.get(5)?,
        samples_total: r.get(6)?,
        samples_done: r.get(7)?,
        samples_failed: r.get(8)?,
        error: r.get(9)?,
        cancel_requested: r.get(10)?,
        created_at: r.get(11)?,
        started_at: r.get(12)?,
        finished_at: r.get(13)?,
        updated_at: r.get(14)?,
    }))
}

/// Used by tests and `sprung run`: a private in-memory database.
pub fn in_memory() -> Result<Db, StoreError> {
    Db::open(Path::new(":memory:"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn new_job(
        db: &Db,
        team: Option<i64>,
        key: Option<(&str, &str)>,
    ) -> Result<(JobRow, bool), StoreError> {
        let req = serde_json::json!({"a": 1});
        db.create_job(&NewJob {
            team_id: team,
            model: "ev-cornering",
            request: &req,
            seed: 7,
            samples_total: 1,
            idempotency: key,
            max_unfinished: Some(3),
            plan: None,
            measurements: None,
        })
    }

    #[test]
    fn an_idempotency_key_returns_the_first_job_and_refuses_another_body() {
        let db = in_memory().unwrap();
        let (a, created) = new_job(&db, None, Some(("k1", "h1"))).unwrap();
        assert!(created);
        let (b, created) = new_job(&db, None, Some(("k1", "h1"))).unwrap();
        assert!(!created);
        assert_eq!(a.id, b.id);
        assert!(matches!(
            new_job(&db, None, Some(("k1", "h2"))),
            Err(StoreError::IdempotencyMismatch(_))
        ));
        // Keys are per team.
        let t = db.add_team("a", "hash-a").unwrap();
        assert!(new_job(&db, Some(t.id), Some(("k1", "h2"))).unwrap().1);
        assert_eq!(db.list_jobs(None, None, 10, 0).unwrap().1, 1);
        assert_eq!(db.list_jobs(Some(t.id), None, 10, 0).unwrap().1, 1);
        // Three unfinished jobs of open mode: the fourth is refused, other teams are not.
        new_job(&db, None, None).unwrap();
        new_job(&db, None, None).unwrap();
        assert!(matches!(
            new_job(&db, None, None),
            Err(StoreError::QueueFull(3))
        ));
        assert!(new_job(&db, Some(t.id), None).is_ok());
    }

    #[test]
    fn migrations_build_the_expected_schema_on_an_empty_database() {
        let db = in_memory().unwrap();
        let schema = db.schema().unwrap();
        let names: Vec<&str> = schema.iter().map(|(t, _)| t.as_str()).collect();
        assert_eq!(
            names,
            [
                "extensions",
                "fronts",
                "idempotency_keys",
                "jobs",
                "measurements",
                "post_idempotency_keys",
                "recommendations",
                "responses",
                "samples",
                "schema_migrations",
                "surrogates",
                "teams"
            ]
        );
        let samples = &schema.iter().find(|(t, _)| t == "samples").unwrap().1;
        assert_eq!(
            samples,
            &[
                "job_id",
                "idx",
                "params_json",
                "unit_json",
                "status",
                "error",
                "evaluated_at"
            ]
        );
        // Insert a row in each table through the public API.
        let job = new_job(&db, None, None).unwrap().0;
        db.start_job(
            job.id,
            &[PlannedSample {
                params: serde_json::json!({"k": 1.0}),
                unit: vec![0.5],
            }],
        )
        .unwrap();
        db.store_sample(
            job.id,
            0,
            &[ResponseValue {
                name: "r".into(),
                value: 1.5,
                unit: "m".into(),
            }],
        )
        .unwrap();
        db.save_fit(
            job.id,
            &FitResults {
                surrogates: vec![(
                    "handling".into(),
                    "matern52".into(),
                    1,
                    serde_json::json!({}),
                )],
                recommendations: vec![((0.5, 0.5), serde_json::json!({"x": 1}))],
                front: serde_json::json!([]),
            },
        )
        .unwrap();
        let job = db.job(job.id).unwrap();
        assert_eq!((job.status, job.samples_done), (JobStatus::Done, 1));
        assert_eq!(db.recommendations(job.id).unwrap().len(), 1);
    }

    #[test]
    fn a_sample_is_never_stored_twice() {
        let db = in_memory().unwrap();
        let job = new_job(&db, None, None).unwrap().0;
        db.start_job(
            job.id,
            &[PlannedSample {
                params: serde_json::json!({}),
                unit: vec![0.1],
            }],
        )
        .unwrap();
        let r = [ResponseValue {
            name: "r".into(),
            value: 1.0,
            unit: "m".into(),
        }];
        db.store_sample(job.id, 0, &r).unwrap();
        assert!(matches!(
            db.store_sample(job.id, 0, &r),
            Err(StoreError::Conflict(_))
        ));
        assert_eq!(db.samples(job.id, None).unwrap()[0].responses.len(), 1);
    }

    #[test]
    fn a_database_from_a_newer_version_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("x.db");
        drop(Db::open(&path).unwrap());
        let conn = Connection::open(&path).unwrap();
        conn.execute(
            "INSERT INTO schema_migrations VALUES (999, 'future', 'now')",
            [],
        )
        .unwrap();
        drop(conn);
        let err = Db::open(&path).unwrap_err();
        assert!(
            matches!(err, StoreError::NewerSchema { found: 999, .. }),
            "{err}"
        );
        // Reopening an up-to-date database applies nothing and works.
        let dir2 = tempfile::tempdir().unwrap();
        let p2 = dir2.path().join("y.db");
        drop(Db::open(&p2).unwrap());
        assert!(Db::open(&p2).is_ok());
    }
}
