//! Teams, API-key hashes, job ownership and idempotency keys.

use rusqlite::{OptionalExtension, params};
use serde::Serialize;

use super::{Db, NOW, StoreError};

/// A team (never its key).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TeamRow {
    /// Id.
    pub id: i64,
    /// Unique name.
    pub name: String,
    /// Creation time.
    pub created_at: String,
    /// Last key rotation.
    pub rotated_at: Option<String>,
    /// Revocation time; a revoked team's key no longer works.
    pub revoked_at: Option<String>,
}

fn team_from_row(r: &rusqlite::Row<'_>) -> rusqlite::Result<TeamRow> {
    Ok(TeamRow {
        id: r.get(0)?,
        name: r.get(1)?,
        created_at: r.get(2)?,
        rotated_at: r.get(3)?,
        revoked_at: r.get(4)?,
    })
}

fn is_unique_violation(e: &rusqlite::Error) -> bool {
    matches!(e, rusqlite::Error::SqliteFailure(f, _) if f.code == rusqlite::ErrorCode::ConstraintViolation)
}

impl Db {
    /// Adds a team with the hash of its key.
    pub fn add_team(&self, name: &str, key_hash: &str) -> Result<TeamRow, StoreError> {
        {
            let conn = self.lock();
            conn.execute(
                &format!("INSERT INTO teams (name, key_hash, created_at) VALUES (?1, ?2, {NOW})"),
                params![name, key_hash],
            )
            .map_err(|e| {
                if is_unique_violation(&e) {
                    StoreError::Conflict(format!("a team named '{name}' exists already"))
                } else {
                    e.into()
                }
            })?;
        }
        self.team(name)
    }

    /// One team by name.
    pub fn team(&self, name: &str) -> Result<TeamRow, StoreError> {
        let conn = self.lock();
        conn.query_row(
            "SELECT id, name, created_at, rotated_at, revoked_at FROM teams WHERE name = ?1",
            [name],
            team_from_row,
        )
        .optional()?
        .ok_or(StoreError::NotFound)
    }

    /// All teams, by name.
    pub fn teams(&self) -> Result<Vec<TeamRow>, StoreError> {
        let conn = self.lock();
        let mut stmt = conn.prepare(
            "SELECT id, name, created_at, rotated_at, revoked_at FROM teams ORDER BY name",
        )?;
        let rows = stmt.query_map([], team_from_row)?;
        Ok(rows.collect::<Result<Vec<_>, _>>()?)
    }

    /// Revokes a team's key; its jobs stay stored.
    pub fn revoke_team(&self, name: &str) -> Result<(), StoreError> {
        let conn = self.lock();
        let n = conn.execute(
            &format!("UPDATE teams SET revoked_at = {NOW} WHERE name = ?1 AND revoked_at IS NULL"),
            [name],
        )?;
        if n == 1 {
            Ok(())
        } else {
            Err(StoreError::NotFound)
        }
    }

    /// Replaces a team's key hash (the old key stops working at once).
    pub fn rotate_team(&self, name: &str, key_hash: &str) -> Result<(), StoreError> {
        let conn = self.lock();
        let n = conn.execute(&format!("UPDATE teams SET key_hash = ?2, rotated_at = {NOW} WHERE name = ?1 AND revoked_at IS NULL"), params![name, key_hash])?;
        if n == 1 {
            Ok(())
        } else {
            Err(StoreError::NotFound)
        }
    }

    /// The active team whose key has this hash.
    pub fn team_by_key_hash(&self, key_hash: &str) -> Result<Option<i64>, StoreError> {
        let conn = self.read()?;
        Ok(conn
            .query_row(
                "SELECT id FROM teams WHERE key_hash = ?1 AND revoked_at IS NULL",
                [key_hash],
                |r| r.get(0),
            )
            .optional()?)
    }

    /// Number of teams whose keys work.
    pub fn active_teams(&self) -> Result<i64, StoreError> {
        let conn = self.read()?;
        Ok(conn.query_row(
            "SELECT COUNT(*) FROM teams WHERE revoked_at IS NULL",
            [],
            |r| r.get(0),
        )?)
    }

    /// Jobs of a team (or of open mode) waiting for or being evaluated.
    pub fn unfinished_jobs_of(&self, team: Option<i64>) -> Result<i64, StoreError> {
        let conn = self.lock();
        Ok(conn.query_row("SELECT COUNT(*) FROM jobs WHERE team_id IS ?1 AND status IN ('queued', 'running', 'fitting')", [team], |r| r.get(0))?)
    }
}
