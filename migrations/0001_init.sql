-- sprung schema, version 1. Forward-only: never edit this file once released; add 0002_... instead.

CREATE TABLE jobs (
    id               INTEGER PRIMARY KEY AUTOINCREMENT,
    status           TEXT    NOT NULL CHECK (status IN ('queued', 'running', 'fitting', 'done', 'failed', 'cancelled')),
    model            TEXT    NOT NULL,
    -- The full normalised request: model, parameters with bounds, vehicle overrides, plan with
    -- the seed actually used, objectives, ratios, surrogate settings.
    request_json     TEXT    NOT NULL,
    seed             INTEGER NOT NULL,
    sprung_version   TEXT    NOT NULL,
    samples_total    INTEGER NOT NULL CHECK (samples_total > 0),
    error            TEXT,
    cancel_requested INTEGER NOT NULL DEFAULT 0,
    created_at       TEXT    NOT NULL,
    started_at       TEXT,
    finished_at      TEXT,
    updated_at       TEXT    NOT NULL
);
CREATE INDEX jobs_status ON jobs (status, id);

CREATE TABLE samples (
    job_id       INTEGER NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
    idx          INTEGER NOT NULL CHECK (idx >= 0),
    -- {"parameter_name": value in its unit, ...} for the varied parameters
    params_json  TEXT    NOT NULL,
    -- the same point in unit-box coordinates, as planned
    unit_json    TEXT    NOT NULL,
    status       TEXT    NOT NULL CHECK (status IN ('pending', 'done', 'failed')),
    error        TEXT,
    evaluated_at TEXT,
    PRIMARY KEY (job_id, idx)
);

CREATE TABLE responses (
    job_id     INTEGER NOT NULL,
    sample_idx INTEGER NOT NULL,
    name       TEXT    NOT NULL,
    value      REAL    NOT NULL,
    unit       TEXT    NOT NULL,
    PRIMARY KEY (job_id, sample_idx, name),
    FOREIGN KEY (job_id, sample_idx) REFERENCES samples (job_id, idx) ON DELETE CASCADE
);

CREATE TABLE surrogates (
    id          INTEGER PRIMARY KEY AUTOINCREMENT,
    job_id      INTEGER NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
    objective   TEXT    NOT NULL,
    kernel      TEXT    NOT NULL,
    n_samples   INTEGER NOT NULL,
    -- hyperparameters and diagnostics as served
    body_json   TEXT    NOT NULL,
    created_at  TEXT    NOT NULL,
    UNIQUE (job_id, objective)
);

CREATE TABLE recommendations (
    id             INTEGER PRIMARY KEY AUTOINCREMENT,
    job_id         INTEGER NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
    ratio_handling REAL    NOT NULL,
    ratio_comfort  REAL    NOT NULL,
    body_json      TEXT    NOT NULL,
    created_at     TEXT    NOT NULL,
    UNIQUE (job_id, ratio_handling, ratio_comfort)
);

CREATE TABLE fronts (
    id         INTEGER PRIMARY KEY AUTOINCREMENT,
    job_id     INTEGER NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
    body_json  TEXT    NOT NULL,
    created_at TEXT    NOT NULL,
    UNIQUE (job_id)
);
