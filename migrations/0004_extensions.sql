-- Sequential sampling (POST /v1/jobs/{id}/extend): each extension of a job is one round that
-- appended `k` samples with the next indices (first_idx .. first_idx + k - 1) and raised
-- jobs.samples_total by k. The served answer is kept in body_json.

CREATE TABLE extensions (
    job_id         INTEGER NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
    round          INTEGER NOT NULL CHECK (round >= 1),
    method         TEXT    NOT NULL CHECK (method IN ('space_filling', 'max_variance', 'expected_improvement')),
    -- the ratio of expected_improvement, NULL for the other methods
    ratio_handling REAL,
    ratio_comfort  REAL,
    k              INTEGER NOT NULL CHECK (k >= 1),
    seed           INTEGER NOT NULL,
    first_idx      INTEGER NOT NULL CHECK (first_idx >= 0),
    body_json      TEXT    NOT NULL,
    created_at     TEXT    NOT NULL,
    PRIMARY KEY (job_id, round)
);
