//! Queries of the NATS dispatcher (`dist::dispatch`): the planned points as stored (their text
//! is what the plan digest covers), and failing a sample once.

use rusqlite::{OptionalExtension, params};

use super::{Db, JobStatus, NOW, StoreError};

/// One sample's planned point exactly as stored.
#[derive(Debug, Clone, PartialEq)]
pub struct StoredPoint {
    /// Sample index.
    pub index: i64,
    /// `pending`, `done` or `failed`.
    pub status: String,
    /// The parameters' JSON text.
    pub params_json: String,
    /// The unit-box coordinates' JSON text.
    pub unit_json: String,
}

impl Db {
    /// A job's status and whether a cancel was requested; `None` when it does not exist.
    pub fn job_state(&self, id: i64) -> Result<Option<(JobStatus, bool)>, StoreError> {
        let conn = self.lock();
        let row: Option<(String, bool)> = conn
            .query_row(
                "SELECT status, cancel_requested FROM jobs WHERE id = ?1",
                [id],
                |r| Ok((r.get(0)?, r.get(1)?)),
            )
            .optional()?;
        row.map(|(s, c)| {
            JobStatus::parse(&s)
                .map(|s| (s, c))
                .ok_or_else(|| StoreError::Corrupt(format!("unknown status {s}")))
        })
        .transpose()
    }

    /// The stored points of a job's samples, by index; `only` one sample, or all of them.
    pub fn stored_points(
        &self,
        job_id: i64,
        only: Option<i64>,
    ) -> Result<Vec<StoredPoint>, StoreError> {
        let conn = self.lock();
        let mut stmt = conn.prepare_cached(
            "SELECT idx, status, params_json, unit_json FROM samples WHERE job_id = ?1 AND (?2 IS NULL OR idx = ?2) ORDER BY idx",
        )?;
        let rows = stmt.query_map(params![job_id, only], |r| {
            Ok(StoredPoint {
                index: r.get(0)?,
                status: r.get(1)?,
                params_json: r.get(2)?,
                unit_json: r.get(3)?,
            })
        })?;
        Ok(rows.collect::<Result<Vec<_>, _>>()?)
    }

    /// Marks a pending sample failed with a reason; `false` when it was not pending (a
    /// duplicate or late report), which changes nothing.
    pub fn fail_remote_sample(
        &self,
        job_id: i64,
        idx: i64,
        reason: &str,
    ) -> Result<bool, StoreError> {
        let conn = self.lock();
        let n = conn.execute(
            &format!("UPDATE samples SET status = 'failed', error = ?3, evaluated_at = {NOW} WHERE job_id = ?1 AND idx = ?2 AND status = 'pending'"),
            params![job_id, idx, reason],
        )?;
        if n == 1 {
            conn.execute(
                &format!("UPDATE jobs SET updated_at = {NOW} WHERE id = ?1"),
                [job_id],
            )?;
        }
        Ok(n == 1)
    }
}
