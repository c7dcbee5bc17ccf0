//! Online backup and consistency checks (`sprung backup`, `sprung check`).

use std::path::Path;

use super::{Db, StoreError};

/// What `check` found.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CheckReport {
    /// Lines of SQLite's `integrity_check` other than "ok".
    pub integrity: Vec<String>,
    /// Foreign-key violations.
    pub foreign_keys: Vec<String>,
    /// sprung's own invariants that do not hold.
    pub consistency: Vec<String>,
    /// Counts: (jobs, samples, responses).
    pub counts: (i64, i64, i64),
}

impl CheckReport {
    /// Whether nothing is wrong.
    pub fn is_clean(&self) -> bool {
        self.integrity.is_empty() && self.foreign_keys.is_empty() && self.consistency.is_empty()
    }
}

impl Db {
    /// Writes a consistent copy of the database to `dest` (which must not exist) while others
    /// keep reading and writing: `VACUUM INTO` reads one snapshot of the WAL database.
    pub fn backup_to(&self, dest: &Path) -> Result<(), StoreError> {
        if dest.exists() {
            return Err(StoreError::Conflict(format!(
                "{} exists already; choose a new file",
                dest.display()
            )));
        }
        let conn = self.lock();
        conn.execute("VACUUM INTO ?1", [dest.to_string_lossy()])?;
        Ok(())
    }

    /// SQLite's integrity and foreign-key checks plus sprung's invariants: every started job
    /// has exactly its planned samples, numbered 0..n; every done sample has responses and
    /// every pending one none; every done job has two surrogates (per score) or at least one (per response) and a front.
    pub fn check(&self) -> Result<CheckReport, StoreError> {
        let conn = self.lock();
        let mut r = CheckReport::default();
        let mut stmt = conn.prepare("PRAGMA integrity_check")?;
        r.integrity = stmt
            .query_map([], |row| row.get::<_, String>(0))?
            .collect::<Result<Vec<_>, _>>()?
            .into_iter()
            .filter(|l| l != "ok")
            .collect();
        let mut stmt = conn.prepare("PRAGMA foreign_key_check")?;
        r.foreign_keys = stmt
            .query_map([], |row| {
                Ok(format!(
                    "{} row {} references missing {}",
                    row.get::<_, String>(0)?,
                    row.get::<_, Option<i64>>(1)?.unwrap_or(-1),
                    row.get::<_, String>(2)?
                ))
            })?
            .collect::<Result<Vec<_>, _>>()?;
        let queries: &[(&str, &str)] = &[
            (
                "SELECT 'job ' || j.id || ' has ' || COUNT(s.idx) || ' samples, planned ' || j.samples_total FROM jobs j LEFT JOIN samples s ON s.job_id = j.id
                 WHERE j.status NOT IN ('queued') GROUP BY j.id HAVING COUNT(s.idx) NOT IN (0, j.samples_total) OR (COUNT(s.idx) = 0 AND j.status IN ('running', 'fitting', 'done'))",
                "sample count",
            ),
            ("SELECT 'job ' || job_id || ' sample indices are not 0..n-1' FROM samples GROUP BY job_id HAVING MIN(idx) <> 0 OR MAX(idx) <> COUNT(*) - 1", "sample numbering"),
            (
                "SELECT 'job ' || s.job_id || ' sample ' || s.idx || ' is done without responses' FROM samples s WHERE s.status = 'done'
                 AND NOT EXISTS (SELECT 1 FROM responses r WHERE r.job_id = s.job_id AND r.sample_idx = s.idx)",
                "done without responses",
            ),
            (
                "SELECT 'job ' || s.job_id || ' sample ' || s.idx || ' is ' || s.status || ' but has responses' FROM samples s WHERE s.status <> 'done'
                 AND EXISTS (SELECT 1 FROM responses r WHERE r.job_id = s.job_id AND r.sample_idx = s.idx)",
                "responses on unfinished sample",
            ),
            (
                "SELECT 'job ' || j.id || ' is done but has ' || (SELECT COUNT(*) FROM surrogates s WHERE s.job_id = j.id) || ' surrogates and '
                 || (SELECT COUNT(*) FROM fronts f WHERE f.job_id = j.id) || ' fronts' FROM jobs j WHERE j.status = 'done'
                 AND (NOT (CASE WHEN json_extract(j.request_json, '$.surrogate_mode') = 'per_response'
                                THEN (SELECT COUNT(*) FROM surrogates s WHERE s.job_id = j.id) >= 1
                                ELSE (SELECT COUNT(*) FROM surrogates s WHERE s.job_id = j.id) = 2 END)
                      OR (SELECT COUNT(*) FROM fronts f WHERE f.job_id = j.id) <> 1)",
                "results of done jobs",
            ),
        ];
        for (sql, _) in queries {
            let mut stmt = conn.prepare(sql)?;
            r.consistency.extend(
                stmt.query_map([], |row| row.get::<_, String>(0))?
                    .collect::<Result<Vec<_>, _>>()?,
            );
        }
        r.counts = conn.query_row("SELECT (SELECT COUNT(*) FROM jobs), (SELECT COUNT(*) FROM samples), (SELECT COUNT(*) FROM responses)", [], |row| Ok((row.get(0)?, row.get(1)?, row.get(2)?)))?;
        Ok(r)
    }
}

#[cfg(test)]
mod tests {
    use super::super::*;

    #[test]
    fn check_finds_a_sample_marked_done_without_responses_and_backup_copies_everything() {
        let dir = tempfile::tempdir().unwrap();
        let db = Db::open(&dir.path().join("a.db")).unwrap();
        let req = serde_json::json!({});
        let (job, _) = db
            .create_job(&NewJob {
                team_id: None,
                model: "m",
                request: &req,
                seed: 1,
                samples_total: 2,
                idempotency: None,
                max_unfinished: None,
                plan: None,
                measurements: None,
            })
            .unwrap();
        let plan = vec![
            PlannedSample {
                params: serde_json::json!({}),
                unit: vec![0.1],
            },
            PlannedSample {
                params: serde_json::json!({}),
                unit: vec![0.6],
            },
        ];
        db.start_job(job.id, &plan).unwrap();
        db.store_sample(
            job.id,
            0,
            &[ResponseValue {
                name: "r".into(),
                value: 1.0,
                unit: "m".into(),
            }],
        )
        .unwrap();
        assert!(db.check().unwrap().is_clean(), "{:?}", db.check());
        let copy = dir.path().join("copy.db");
        db.backup_to(&copy).unwrap();
        assert!(db.backup_to(&copy).is_err(), "refuses to overwrite");
        let restored = Db::open(&copy).unwrap();
        assert_eq!(
            restored.samples(job.id, None).unwrap(),
            db.samples(job.id, None).unwrap()
        );
        // Corrupt the invariant behind the store's back.
        db.lock()
            .execute("UPDATE samples SET status = 'done' WHERE idx = 1", [])
            .unwrap();
        let report = db.check().unwrap();
        assert_eq!(report.consistency.len(), 1, "{report:?}");
        assert!(report.consistency[0].contains("done without responses"));
    }
}
