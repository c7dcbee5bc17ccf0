//! Ask/tell storage for external jobs: measurements posted by clients (every repeat kept, the
//! mean in `responses`), failed samples, idempotent posts, and fits that know how many
//! measurements they used.

use rusqlite::{OptionalExtension, params};
use serde::Serialize;
use serde_json::Value;

use super::{Db, FitResults, NOW, ResponseValue, StoreError, json_col, replace_fit};

/// How a job's samples stand.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SampleCounts {
    /// Not evaluated yet.
    pub pending: i64,
    /// With responses.
    pub done: i64,
    /// Failed (left out of fits).
    pub failed: i64,
    /// Measurements posted (every repeat of every sample).
    pub measurements: i64,
}

/// An `Idempotency-Key` of a result post: `(team id or 0, key, hash of the request)`.
pub type PostKey<'a> = (i64, &'a str, &'a str);

/// One sample's posted responses.
#[derive(Debug, Clone, PartialEq)]
pub struct Measurement {
    /// Sample index.
    pub index: i64,
    /// One value per declared response.
    pub responses: Vec<ResponseValue>,
}

pub(super) fn replayed(
    tx: &rusqlite::Transaction<'_>,
    key: Option<PostKey<'_>>,
) -> Result<Option<Value>, StoreError> {
    let Some((team, key, hash)) = key else {
        return Ok(None);
    };
    let prev: Option<(String, String)> = tx
        .query_row(
            "SELECT request_hash, response_json FROM post_idempotency_keys WHERE team_id = ?1 AND key = ?2",
            params![team, key],
            |r| Ok((r.get(0)?, r.get(1)?)),
        )
        .optional()?;
    match prev {
        None => Ok(None),
        Some((h, _)) if h != hash => Err(StoreError::IdempotencyMismatch(key.to_string())),
        Some((_, body)) => Ok(Some(json_col(body)?)),
    }
}

pub(super) fn remember(
    tx: &rusqlite::Transaction<'_>,
    key: Option<PostKey<'_>>,
    job_id: i64,
    answer: &Value,
) -> Result<(), StoreError> {
    if let Some((team, key, hash)) = key {
        tx.execute(
            &format!("INSERT INTO post_idempotency_keys (team_id, key, request_hash, job_id, response_json, created_at) VALUES (?1, ?2, ?3, ?4, ?5, {NOW})"),
            params![team, key, hash, job_id, answer.to_string()],
        )?;
    }
    Ok(())
}

/// Stores one measurement as the next repeat of its (existing) sample, makes the sample's
/// responses the means of its repeats and marks it done. Returns the repeat number.
pub(super) fn add_measurement(
    tx: &rusqlite::Transaction<'_>,
    job_id: i64,
    m: &Measurement,
) -> Result<i64, StoreError> {
    let repeat: i64 = tx.query_row(
        "SELECT COALESCE(MAX(repeat), 0) + 1 FROM measurements WHERE job_id = ?1 AND sample_idx = ?2",
        params![job_id, m.index],
        |r| r.get(0),
    )?;
    {
        let mut ins = tx.prepare_cached(&format!("INSERT INTO measurements (job_id, sample_idx, repeat, name, value, unit, created_at) VALUES (?1, ?2, ?3, ?4, ?5, ?6, {NOW})"))?;
        for r in &m.responses {
            ins.execute(params![job_id, m.index, repeat, r.name, r.value, r.unit])?;
        }
    }
    tx.execute(
        "DELETE FROM responses WHERE job_id = ?1 AND sample_idx = ?2",
        params![job_id, m.index],
    )?;
    tx.execute(
        "INSERT INTO responses (job_id, sample_idx, name, value, unit)
         SELECT job_id, sample_idx, name, AVG(value), MIN(unit) FROM measurements
         WHERE job_id = ?1 AND sample_idx = ?2 GROUP BY name ORDER BY MIN(rowid)",
        params![job_id, m.index],
    )?;
    tx.execute(
        &format!("UPDATE samples SET status = 'done', error = NULL, evaluated_at = {NOW} WHERE job_id = ?1 AND idx = ?2"),
        params![job_id, m.index],
    )?;
    Ok(repeat)
}

fn require_waiting(tx: &rusqlite::Transaction<'_>, job_id: i64) -> Result<(), StoreError> {
    let row: Option<(String, bool)> = tx
        .query_row(
            "SELECT status, cancel_requested FROM jobs WHERE id = ?1",
            [job_id],
            |r| Ok((r.get(0)?, r.get(1)?)),
        )
        .optional()?;
    match row {
        None => Err(StoreError::NotFound),
        Some((s, false)) if s == "running" => Ok(()),
        Some((s, _)) => Err(StoreError::Conflict(format!(
            "job {job_id} is {s}; it takes no more results"
        ))),
    }
}

/// One stored measurement of a result post, as answered (`recorded`, one per stored row, in
/// order) and replayed for its Idempotency-Key.
#[derive(Debug, Clone, Copy, Serialize, schemars::JsonSchema)]
#[schemars(inline)]
pub struct Recorded {
    #[schemars(range(min = 0))]
    pub sample_index: i64,
    /// 1 for a sample's first measurement, 2 for its first repeat, ...
    #[schemars(range(min = 1))]
    pub repeat: i64,
}

/// A sample marked failed, as answered and replayed.
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
#[schemars(inline)]
pub struct FailedSample {
    #[schemars(range(min = 0))]
    pub sample_index: i64,
    #[schemars(extend("enum" = ["failed"]))]
    pub status: &'static str,
    pub error: String,
}

impl Db {
    /// Counts of a job's samples by status, and of its measurements.
    pub fn sample_counts(&self, job_id: i64) -> Result<SampleCounts, StoreError> {
        let conn = self.lock();
        let mut c = SampleCounts::default();
        let mut stmt = conn.prepare_cached(
            "SELECT status, COUNT(*) FROM samples WHERE job_id = ?1 GROUP BY status",
        )?;
        let rows = stmt.query_map([job_id], |r| {
            Ok((r.get::<_, String>(0)?, r.get::<_, i64>(1)?))
        })?;
        for row in rows {
            let (s, n) = row?;
            match s.as_str() {
                "pending" => c.pending = n,
                "done" => c.done = n,
                _ => c.failed += n,
            }
        }
        c.measurements = conn.query_row(
            "SELECT COUNT(DISTINCT sample_idx || ':' || repeat) FROM measurements WHERE job_id = ?1",
            [job_id],
            |r| r.get(0),
        )?;
        Ok(c)
    }

    /// Stores measurements of a running job's samples in one transaction: each becomes the
    /// next repeat of its sample, the sample is done, and its responses are the means of its
    /// repeats. A failed or unknown sample, or a job that is not running, stores nothing.
    /// Returns the answer (`[{sample_index, repeat}]`) and whether it was stored now
    /// (`false`: replayed for an Idempotency-Key used before with the same request).
    pub fn record_measurements(
        &self,
        job_id: i64,
        rows: &[Measurement],
        key: Option<PostKey<'_>>,
    ) -> Result<(Value, bool), StoreError> {
        let mut conn = self.lock();
        let tx = conn.transaction()?;
        if let Some(v) = replayed(&tx, key)? {
            return Ok((v, false));
        }
        require_waiting(&tx, job_id)?;
        let mut recorded = Vec::new();
        for m in rows {
            let status: Option<String> = tx
                .query_row(
                    "SELECT status FROM samples WHERE job_id = ?1 AND idx = ?2",
                    params![job_id, m.index],
                    |r| r.get(0),
                )
                .optional()?;
            match status.as_deref() {
                None => {
                    return Err(StoreError::Conflict(format!(
                        "job {job_id} has no sample {}",
                        m.index
                    )));
                }
                Some("failed") => {
                    return Err(StoreError::Conflict(format!(
                        "sample {} of job {job_id} was marked failed",
                        m.index
                    )));
                }
                Some(_) => {}
            }
            let repeat = add_measurement(&tx, job_id, m)?;
            recorded.push(Recorded {
                sample_index: m.index,
                repeat,
            });
        }
        let answer = serde_json::to_value(recorded).expect("rows serialise");
        remember(&tx, key, job_id, &answer)?;
        tx.execute(
            &format!("UPDATE jobs SET updated_at = {NOW} WHERE id = ?1"),
            [job_id],
        )?;
        tx.commit()?;
        Ok((answer, true))
    }

    /// Marks a pending sample of a running job failed with a reason (kept, left out of fits).
    /// Returns the answer and whether it was stored now (see [`Db::record_measurements`]).
    pub fn fail_pending_sample(
        &self,
        job_id: i64,
        idx: i64,
        reason: &str,
        key: Option<PostKey<'_>>,
    ) -> Result<(Value, bool), StoreError> {
        let mut conn = self.lock();
        let tx = conn.transaction()?;
        if let Some(v) = replayed(&tx, key)? {
            return Ok((v, false));
        }
        require_waiting(&tx, job_id)?;
        let changed = tx.execute(
            &format!("UPDATE samples SET status = 'failed', error = ?3, evaluated_at = {NOW} WHERE job_id = ?1 AND idx = ?2 AND status = 'pending'"),
            params![job_id, idx, reason],
        )?;
        if changed != 1 {
            return Err(StoreError::Conflict(format!(
                "sample {idx} of job {job_id} is not pending"
            )));
        }
        let answer = serde_json::to_value(FailedSample {
            sample_index: idx,
            status: "failed",
            error: reason.to_string(),
        })
        .expect("an answer serialises");
        remember(&tx, key, job_id, &answer)?;
        tx.execute(
            &format!("UPDATE jobs SET updated_at = {NOW} WHERE id = ?1"),
            [job_id],
        )?;
        tx.commit()?;
        Ok((answer, true))
    }

    /// How many measurements the stored fit used (`None`: no fit stored, or not an external one).
    pub fn fit_measurements(&self, job_id: i64) -> Result<Option<i64>, StoreError> {
        let conn = self.read()?;
        Ok(conn
            .query_row(
                "SELECT n_measurements FROM fronts WHERE job_id = ?1",
                [job_id],
                |r| r.get::<_, Option<i64>>(0),
            )
            .optional()?
            .flatten())
    }

    /// Stores an external job's fit made from `n_measurements` measurements, and marks the job
    /// done when `last`. Stores nothing and returns `false` when measurements arrived since
    /// (the caller fits again) or the job is no longer running (cancelled).
    pub fn save_external_fit(
        &self,
        job_id: i64,
        fit: &FitResults,
        n_measurements: i64,
        last: bool,
    ) -> Result<bool, StoreError> {
        let mut conn = self.lock();
        let tx = conn.transaction()?;
        if require_waiting(&tx, job_id).is_err() {
            return Ok(false);
        }
        let now: i64 = tx.query_row(
            "SELECT COUNT(DISTINCT sample_idx || ':' || repeat) FROM measurements WHERE job_id = ?1",
            [job_id],
            |r| r.get(0),
        )?;
        let pending: i64 = tx.query_row(
            "SELECT COUNT(*) FROM samples WHERE job_id = ?1 AND status = 'pending'",
            [job_id],
            |r| r.get(0),
        )?;
        if now != n_measurements || (last && pending > 0) {
            return Ok(false);
        }
        replace_fit(&tx, job_id, fit, Some(n_measurements))?;
        if last {
            tx.execute(&format!("UPDATE jobs SET status = 'done', error = NULL, finished_at = {NOW}, updated_at = {NOW} WHERE id = ?1"), [job_id])?;
        } else {
            tx.execute(
                &format!("UPDATE jobs SET updated_at = {NOW} WHERE id = ?1"),
                [job_id],
            )?;
        }
        tx.commit()?;
        Ok(true)
    }
}

impl Db {
    /// The stored answer of an earlier result post with this key and request hash; a mismatch
    /// of the hash is [`StoreError::IdempotencyMismatch`].
    pub fn post_replay(&self, key: PostKey<'_>) -> Result<Option<Value>, StoreError> {
        let mut conn = self.lock();
        let tx = conn.transaction()?;
        replayed(&tx, Some(key))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::store::{NewJob, PlannedSample, in_memory};

    fn rv(name: &str, value: f64) -> ResponseValue {
        ResponseValue {
            name: name.into(),
            value,
            unit: "s".into(),
        }
    }

    fn external_job(db: &Db) -> i64 {
        let plan = vec![
            PlannedSample {
                params: serde_json::json!({"k": 1.0}),
                unit: vec![0.25],
            },
            PlannedSample {
                params: serde_json::json!({"k": 2.0}),
                unit: vec![0.75],
            },
        ];
        let req = serde_json::json!({});
        db.create_job(&NewJob {
            team_id: None,
            model: "external",
            request: &req,
            seed: 1,
            samples_total: 2,
            idempotency: None,
            max_unfinished: None,
            plan: Some(&plan),
            measurements: None,
        })
        .unwrap()
        .0
        .id
    }

    #[test]
    fn repeats_are_kept_and_the_responses_are_their_mean() {
        let db = in_memory().unwrap();
        let id = external_job(&db);
        let m = |v| Measurement {
            index: 0,
            responses: vec![rv("t", v)],
        };
        let (a, created) = db
            .record_measurements(id, &[m(10.0), m(13.0)], None)
            .unwrap();
        assert!(created);
        assert_eq!(a[1]["repeat"], 2);
        db.record_measurements(id, &[m(14.0)], None).unwrap();
        let s = &db.samples(id, None).unwrap()[0];
        assert_eq!((s.status.as_str(), s.repeats), ("done", Some(3)));
        assert_eq!(s.responses[0].value, 37.0 / 3.0);
        let c = db.sample_counts(id).unwrap();
        assert_eq!((c.pending, c.done, c.failed, c.measurements), (1, 1, 0, 3));
    }

    #[test]
    fn a_batch_with_a_failed_sample_stores_nothing_and_a_key_replays() {
        let db = in_memory().unwrap();
        let id = external_job(&db);
        db.fail_pending_sample(id, 1, "aborted", None).unwrap();
        let rows = [
            Measurement {
                index: 0,
                responses: vec![rv("t", 1.0)],
            },
            Measurement {
                index: 1,
                responses: vec![rv("t", 2.0)],
            },
        ];
        assert!(matches!(
            db.record_measurements(id, &rows, None),
            Err(StoreError::Conflict(_))
        ));
        assert_eq!(db.sample_counts(id).unwrap().measurements, 0);
        let key = Some((0, "k", "h1"));
        let (first, created) = db.record_measurements(id, &rows[..1], key).unwrap();
        assert!(created);
        let (again, created) = db.record_measurements(id, &rows[..1], key).unwrap();
        assert!(!created);
        assert_eq!(first, again);
        assert_eq!(db.sample_counts(id).unwrap().measurements, 1);
        assert!(matches!(
            db.record_measurements(id, &rows[..1], Some((0, "k", "h2"))),
            Err(StoreError::IdempotencyMismatch(_))
        ));
    }
}
