//! Sequential sampling: an extension appends samples to a job with the next indices, records
//! the round, raises the planned count and re-queues the job, all in one transaction.

use rusqlite::{OptionalExtension, params};
use schemars::JsonSchema;
use serde::Serialize;
use serde_json::Value;

use super::external::{PostKey, remember, replayed};
use super::{Db, NOW, PlannedSample, StoreError};

/// One extension of a job, as its `POST .../extend` answered it and `GET .../extensions` lists it.
// Stored as JSON (`body_json`) and served as stored.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct Extension {
    /// 1 for the job's first extension, 2 for the next, ...
    #[schemars(range(min = 1))]
    pub round: i64,
    // The acquisition methods' name table (`core::acquire::Method`; a test holds every
    // `method` enum of openapi.yaml to one of the name tables).
    #[schemars(extend("enum" = ["space_filling", "max_variance", "expected_improvement"]))]
    pub method: String,
    #[schemars(schema_with = "ratio_or_null")]
    pub ratio: Option<Weights>,
    #[schemars(range(min = 1))]
    pub samples: i64,
    #[schemars(range(min = 0))]
    pub seed: i64,
    #[schemars(with = "Vec<u64>")]
    pub sample_indices: Vec<i64>,
    #[schemars(extend("format" = "date-time"))]
    pub created_at: String,
}

/// The handling and comfort weights of expected improvement.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Weights {
    pub handling: f64,
    pub comfort: f64,
}

/// The schema of `ratio`: a `Ratio` (the response bodies' weight pair) or null.
fn ratio_or_null(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
    schemars::json_schema!({"anyOf": [{"$ref": "#/components/schemas/Ratio"}, {"type": "null"}]})
}

/// An extension to store.
#[derive(Debug, Clone, Copy)]
pub struct NewExtension<'a> {
    /// `space_filling`, `max_variance` or `expected_improvement`.
    pub method: &'a str,
    /// `(handling, comfort)` of expected improvement.
    pub ratio: Option<(f64, f64)>,
    /// Seed the points were chosen with.
    pub seed: i64,
    /// The round this extension is (the job's extensions so far + 1), as read when the
    /// points were chosen.
    pub round: i64,
    /// The job's sample count when the points were chosen: the first new index.
    pub first_idx: i64,
    /// The new samples.
    pub samples: &'a [PlannedSample],
    /// Whether the job is external (it then waits `running` for results instead of being
    /// queued for evaluation).
    pub external: bool,
    /// The most unfinished built-in jobs the job's team may have (`--max-queued-jobs`): a
    /// built-in job queued again by its extension counts as a new one. `None`: no limit.
    pub max_unfinished: Option<i64>,
}

impl Db {
    /// `(extensions so far, samples stored)` of a job.
    pub fn extension_state(&self, job_id: i64) -> Result<(i64, i64), StoreError> {
        let conn = self.lock();
        let rounds: i64 = conn.query_row(
            "SELECT COUNT(*) FROM extensions WHERE job_id = ?1",
            [job_id],
            |r| r.get(0),
        )?;
        let samples: i64 = conn.query_row(
            "SELECT COUNT(*) FROM samples WHERE job_id = ?1",
            [job_id],
            |r| r.get(0),
        )?;
        Ok((rounds, samples))
    }

    /// The answer of an earlier extension posted with this key and request hash.
    pub fn extension_replay(&self, key: PostKey<'_>) -> Result<Option<Value>, StoreError> {
        let mut conn = self.lock();
        let tx = conn.transaction()?;
        replayed(&tx, Some(key))
    }

    /// Stores an extension atomically: the new pending samples with the next indices, the
    /// round, `samples_total` raised, and the job `queued` (built-in) or `running` (external,
    /// awaiting results). Refused as a conflict when the job is not in a state to extend
    /// (built-in: done; external: waiting for results or done) or changed since the points
    /// were chosen. Returns the answer and whether it was stored now (`false`: replayed).
    pub fn extend_job(
        &self,
        job_id: i64,
        new: &NewExtension<'_>,
        key: Option<PostKey<'_>>,
    ) -> Result<(Value, bool), StoreError> {
        let mut conn = self.lock();
        let tx = conn.transaction()?;
        if let Some(v) = replayed(&tx, key)? {
            return Ok((v, false));
        }
        let row: Option<(String, bool, Option<i64>)> = tx
            .query_row(
                "SELECT status, cancel_requested, team_id FROM jobs WHERE id = ?1",
                [job_id],
                |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?)),
            )
            .optional()?;
        let (status, cancel, team_id) = row.ok_or(StoreError::NotFound)?;
        let ok = if new.external {
            !cancel && (status == "running" || status == "done")
        } else {
            status == "done"
        };
        if !ok {
            return Err(StoreError::Conflict(format!(
                "job {job_id} is {status}; it cannot be extended now"
            )));
        }
        let (rounds, samples): (i64, i64) = tx.query_row(
            "SELECT (SELECT COUNT(*) FROM extensions WHERE job_id = ?1), (SELECT COUNT(*) FROM samples WHERE job_id = ?1)",
            [job_id],
            |r| Ok((r.get(0)?, r.get(1)?)),
        )?;
        if let Some(max) = new.max_unfinished
            && !new.external
        {
            // Queued again, the job counts like a new one.
            super::check_queue(&tx, team_id, max)?;
        }
        if rounds + 1 != new.round || samples != new.first_idx {
            return Err(StoreError::Conflict(format!(
                "job {job_id} changed while the new samples were chosen (another extension?); try again"
            )));
        }
        {
            let mut ins = tx.prepare_cached("INSERT INTO samples (job_id, idx, params_json, unit_json, status) VALUES (?1, ?2, ?3, ?4, 'pending')")?;
            for (i, s) in new.samples.iter().enumerate() {
                ins.execute(params![
                    job_id,
                    new.first_idx + i as i64,
                    s.params.to_string(),
                    serde_json::to_string(&s.unit).expect("floats serialise")
                ])?;
            }
        }
        let k = new.samples.len() as i64;
        let created_at: String = tx.query_row(&format!("SELECT {NOW}"), [], |r| r.get(0))?;
        let answer = serde_json::to_value(Extension {
            round: new.round,
            method: new.method.to_string(),
            ratio: new
                .ratio
                .map(|(handling, comfort)| Weights { handling, comfort }),
            samples: k,
            seed: new.seed,
            sample_indices: (new.first_idx..new.first_idx + k).collect(),
            created_at: created_at.clone(),
        })
        .expect("an extension serialises");
        tx.execute(
            "INSERT INTO extensions (job_id, round, method, ratio_handling, ratio_comfort, k, seed, first_idx, body_json, created_at) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10)",
            params![job_id, new.round, new.method, new.ratio.map(|r| r.0), new.ratio.map(|r| r.1), k, new.seed, new.first_idx, answer.to_string(), created_at],
        )?;
        let next = if new.external { "running" } else { "queued" };
        tx.execute(
            &format!("UPDATE jobs SET samples_total = samples_total + ?2, status = ?3, error = NULL, finished_at = NULL, updated_at = {NOW} WHERE id = ?1"),
            params![job_id, k, next],
        )?;
        remember(&tx, key, job_id, &answer)?;
        tx.commit()?;
        Ok((answer, true))
    }

    /// A job's extensions, oldest first (their stored answers).
    pub fn extensions(&self, job_id: i64) -> Result<Vec<Value>, StoreError> {
        let conn = self.read()?;
        let mut stmt = conn
            .prepare_cached("SELECT body_json FROM extensions WHERE job_id = ?1 ORDER BY round")?;
        let rows = stmt.query_map([job_id], |r| r.get::<_, String>(0))?;
        rows.map(|r| super::json_col(r?)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::store::{JobStatus, NewJob, in_memory};
    use serde_json::json;

    fn done_job(db: &Db, team_id: Option<i64>) -> i64 {
        let req = json!({});
        let job = db
            .create_job(&NewJob {
                team_id,
                model: "ev-cornering",
                request: &req,
                seed: 1,
                samples_total: 1,
                idempotency: None,
                max_unfinished: None,
                plan: None,
                measurements: None,
            })
            .unwrap()
            .0;
        db.set_status(job.id, JobStatus::Done, None).unwrap();
        job.id
    }

    fn extension<'a>(samples: &'a [PlannedSample], max: Option<i64>) -> NewExtension<'a> {
        NewExtension {
            method: "space_filling",
            ratio: None,
            seed: 3,
            round: 1,
            first_idx: 0,
            samples,
            external: false,
            max_unfinished: max,
        }
    }

    #[test]
    fn an_extension_that_requeues_a_built_in_job_counts_against_the_unfinished_limit() {
        let db = in_memory().unwrap();
        let samples = [PlannedSample {
            params: json!({"k": 1.0}),
            unit: vec![0.5],
        }];
        let (a, b) = (done_job(&db, None), done_job(&db, None));
        let other_team = db.add_team("t", "hash-t").unwrap().id;
        let c = done_job(&db, Some(other_team));
        // Limit 1: the first re-queue fits, the second would make two unfinished jobs.
        let (_, created) = db
            .extend_job(a, &extension(&samples, Some(1)), None)
            .unwrap();
        assert!(created);
        assert_eq!(db.job(a).unwrap().status, JobStatus::Queued);
        assert!(matches!(
            db.extend_job(b, &extension(&samples, Some(1)), None),
            Err(StoreError::QueueFull(1))
        ));
        // The refusal stored nothing; another team has its own count; no limit, no refusal.
        assert!(db.extensions(b).unwrap().is_empty());
        assert_eq!(db.job(b).unwrap().status, JobStatus::Done);
        assert!(
            db.extend_job(c, &extension(&samples, Some(1)), None)
                .is_ok()
        );
        assert!(db.extend_job(b, &extension(&samples, None), None).is_ok());
        assert_eq!(db.extensions(b).unwrap().len(), 1);
    }
}
