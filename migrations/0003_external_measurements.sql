-- Ask/tell jobs (model 'external'): measured responses posted by clients, every repeat kept.
-- The `responses` row of such a sample holds the mean of its repeats (what the fit uses).
-- An external job waiting for results keeps the status 'running' (jobs' CHECK is unchanged).

CREATE TABLE measurements (
    job_id     INTEGER NOT NULL,
    sample_idx INTEGER NOT NULL,
    -- 1 for the first measurement of the sample, 2 for the first repeat, ...
    repeat     INTEGER NOT NULL CHECK (repeat >= 1),
    name       TEXT    NOT NULL,
    value      REAL    NOT NULL,
    unit       TEXT    NOT NULL,
    created_at TEXT    NOT NULL,
    PRIMARY KEY (job_id, sample_idx, repeat, name),
    FOREIGN KEY (job_id, sample_idx) REFERENCES samples (job_id, idx) ON DELETE CASCADE
);

-- Idempotency-Key of the result posts: the answer of the first post is replayed.
CREATE TABLE post_idempotency_keys (
    -- team id, or 0 for open mode
    team_id       INTEGER NOT NULL,
    key           TEXT    NOT NULL,
    -- SHA-256 of the method, path, content type and body
    request_hash  TEXT    NOT NULL,
    job_id        INTEGER NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
    response_json TEXT    NOT NULL,
    created_at    TEXT    NOT NULL,
    PRIMARY KEY (team_id, key)
);

-- How many measurements the stored fit used (external jobs), to know when to refit.
ALTER TABLE fronts ADD COLUMN n_measurements INTEGER;
