-- Teams with API keys (only a SHA-256 hash of each key is stored), job ownership, and
-- idempotency keys for POST /v1/jobs.

CREATE TABLE teams (
    id         INTEGER PRIMARY KEY AUTOINCREMENT,
    name       TEXT    NOT NULL UNIQUE,
    key_hash   TEXT    NOT NULL UNIQUE,
    created_at TEXT    NOT NULL,
    rotated_at TEXT,
    revoked_at TEXT
);

-- NULL: created in open mode (no team defined, loopback only).
ALTER TABLE jobs ADD COLUMN team_id INTEGER REFERENCES teams (id);
CREATE INDEX jobs_team_status ON jobs (team_id, status);

CREATE TABLE idempotency_keys (
    -- team id, or 0 for open mode
    team_id      INTEGER NOT NULL,
    key          TEXT    NOT NULL,
    request_hash TEXT    NOT NULL,
    job_id       INTEGER NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
    created_at   TEXT    NOT NULL,
    PRIMARY KEY (team_id, key)
);
