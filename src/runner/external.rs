//! Ask/tell for external jobs (model `external`): checking posted results against the declared
//! responses (JSON or CSV), storing them, and refitting as results arrive. The job is never
//! evaluated here; it waits `running` until every sample is done or failed, then ends `done`
//! after a final fit.

use std::collections::BTreeMap;

use serde::Deserialize;
use serde_json::Value;

use super::job::{Outcome, RunError, job_spec, plan};
use super::results;
use super::spec::{
    JobSpec, ResponseSpec, Sent, check_fields, min_fit_samples, read_body, required,
};
use crate::store::external::{Measurement, PostKey};
use crate::store::{Db, JobRow, JobStatus, ResponseValue};

/// Longest reason of a failed sample.
pub const MAX_REASON_LEN: usize = 1000;

// `POST /v1/jobs/{id}/samples/{idx}/responses` body. The schemas of the result posts in openapi.yaml are derived from these types, doc comments
// as the descriptions; their fields are read as sent ([`Sent`]) and checked against the
// job's declared responses in the order and words the checks below give.
#[derive(Debug, Clone, PartialEq, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(
    transform = required(&["responses"]),
    extend("example" = serde_json::json!({"responses": {"lap_time_s": 12.31, "body_accel_rms": 0.82}}))
)]
pub struct SampleResponsesRequest {
    /// One finite value per declared response, by name, in the declared unit.
    #[serde(default)]
    pub responses: Sent<BTreeMap<String, Sent<f64>>>,
}

// `POST /v1/jobs/{id}/responses` body (JSON; the same rows may come as CSV).
#[derive(Debug, Clone, PartialEq, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(transform = required(&["results"]))]
pub struct ResultsBatchRequest {
    // Each row is checked to be an object of its fields before it is read as a `ResultRow`
    // (serde would read one from an array).
    #[serde(default)]
    #[schemars(with = "Vec<ResultRow>", length(min = 1))]
    pub results: Sent<Vec<Value>>,
}

// One row of `ResultsBatchRequest`: a measurement of one sample.
#[derive(Debug, Clone, PartialEq, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(inline, transform = required(&["sample_index", "responses"]))]
pub struct ResultRow {
    #[serde(default)]
    pub sample_index: Sent<u64>,
    #[serde(default)]
    pub responses: Sent<BTreeMap<String, Sent<f64>>>,
}

const ROW_FIELDS: &[&str] = &["sample_index", "responses"];

// `POST /v1/jobs/{id}/samples/{idx}/fail` body.
#[derive(Debug, Clone, PartialEq, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(
    transform = required(&["reason"]),
    extend("example" = serde_json::json!({"reason": "test aborted: red flag"}))
)]
pub struct FailSampleRequest {
    #[serde(default)]
    #[schemars(length(min = 1, max = MAX_REASON_LEN))]
    pub reason: Sent<String>,
}

/// The reason of a `fail` post.
pub fn fail_reason(v: Value) -> Result<String, RunError> {
    check_fields(
        &v,
        "body",
        &["reason"],
        "must be a JSON object with 'reason'",
        "unknown field; expected only 'reason'",
    )?;
    match read_body::<FailSampleRequest>(v)?.reason {
        Sent::Is(reason) => Ok(reason),
        Sent::Absent | Sent::Not(_) => Err(field_err("reason", "give the reason as a string")),
    }
}

/// One posted row and the request field it came from (`results[2]`, `line[4]`, ...).
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Field path of the row, for errors.
    pub field: String,
    /// The values.
    pub measurement: Measurement,
}

fn field_err(field: impl Into<String>, message: impl Into<String>) -> RunError {
    RunError::Field(super::spec::FieldError {
        field: field.into(),
        message: message.into(),
    })
}

fn known(declared: &[ResponseSpec]) -> String {
    declared
        .iter()
        .map(|r| r.name.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

/// Checks a `{"name": value, ...}` object against the declared responses: every declared name
/// once, nothing else, finite numbers. `field` is the object's path.
pub fn responses_from_json(
    field: &str,
    v: &Sent<BTreeMap<String, Sent<f64>>>,
    declared: &[ResponseSpec],
) -> Result<Vec<ResponseValue>, RunError> {
    let Sent::Is(map) = v else {
        return Err(field_err(field, "must be a JSON object of response values"));
    };
    for name in map.keys() {
        if !declared.iter().any(|r| &r.name == name) {
            return Err(field_err(
                format!("{field}.{name}"),
                format!("unknown response '{name}'; declared: {}", known(declared)),
            ));
        }
    }
    declared
        .iter()
        .map(|r| {
            let f = format!("{field}.{}", r.name);
            match map.get(&r.name) {
                None | Some(Sent::Absent) => Err(field_err(
                    f,
                    "missing: every declared response needs a value",
                )),
                Some(Sent::Is(value)) if value.is_finite() => Ok(ResponseValue {
                    name: r.name.clone(),
                    value: *value,
                    unit: r.unit.clone(),
                }),
                Some(Sent::Is(x)) => Err(field_err(f, format!("must be a finite number, got {x}"))),
                Some(Sent::Not(x)) => {
                    Err(field_err(f, format!("must be a finite number, got {x}")))
                }
            }
        })
        .collect()
}

fn sample_index(field: &str, v: &Sent<u64>) -> Result<i64, RunError> {
    let bad = |x: &dyn std::fmt::Display| {
        Err(field_err(
            field,
            format!("must be a sample index (a non-negative whole number), got {x}"),
        ))
    };
    match v {
        Sent::Absent => Err(field_err(field, "missing")),
        Sent::Is(i) if *i <= i64::MAX as u64 => Ok(*i as i64),
        Sent::Is(i) => bad(i),
        Sent::Not(x) => bad(x),
    }
}

/// Reads `{"results": [{"sample_index": i, "responses": {...}}, ...]}`.
pub fn rows_from_json(v: Value, declared: &[ResponseSpec]) -> Result<Vec<Row>, RunError> {
    check_fields(
        &v,
        "body",
        &["results"],
        "must be a JSON object with 'results'",
        "unknown field; expected only 'results'",
    )?;
    let Sent::Is(list) = read_body::<ResultsBatchRequest>(v)?.results else {
        return Err(field_err("results", "must be an array of results"));
    };
    if list.is_empty() {
        return Err(field_err("results", "give at least one result"));
    }
    list.iter()
        .enumerate()
        .map(|(i, item)| {
            let f = format!("results[{i}]");
            check_fields(
                item,
                &f,
                ROW_FIELDS,
                "must be a JSON object",
                "unknown field; expected sample_index and responses",
            )?;
            let row = read_body::<ResultRow>(item.clone())?;
            let index = sample_index(&format!("{f}.sample_index"), &row.sample_index)?;
            let responses =
                responses_from_json(&format!("{f}.responses"), &row.responses, declared)?;
            Ok(Row {
                field: f,
                measurement: Measurement { index, responses },
            })
        })
        .collect()
}

/// Reads a single sample's `{"responses": {...}}`.
pub fn row_from_json(index: i64, v: Value, declared: &[ResponseSpec]) -> Result<Row, RunError> {
    check_fields(
        &v,
        "body",
        &["responses"],
        "must be a JSON object with 'responses'",
        "unknown field; expected only 'responses'",
    )?;
    let body = read_body::<SampleResponsesRequest>(v)?;
    let responses = responses_from_json("responses", &body.responses, declared)?;
    Ok(Row {
        field: "sample_index".into(),
        measurement: Measurement { index, responses },
    })
}

/// Reads CSV: a header `sample_index,<response names>` (each name optionally `name [unit]`, the
/// unit matching the declared one), then one row per measurement. Columns may come in any
/// order; every declared response needs one. Errors name `header[k]` or `line[n].column`, with
/// `n` the 1-based line of the file.
pub fn rows_from_csv(text: &str, declared: &[ResponseSpec]) -> Result<Vec<Row>, RunError> {
    let table = super::csv::read(text, "", "body")?;
    let mut columns: Vec<Option<usize>> = Vec::new(); // declared index per column, None = sample_index
    let mut seen = vec![false; declared.len()];
    let mut has_index = false;
    for (k, c) in table.columns.iter().enumerate() {
        let f = format!("header[{k}]");
        let name = &c.name;
        if name == "sample_index" {
            if has_index {
                return Err(field_err(f, "sample_index appears twice"));
            }
            has_index = true;
            columns.push(None);
            continue;
        }
        let Some(j) = declared.iter().position(|r| &r.name == name) else {
            return Err(field_err(
                f,
                format!("unknown response '{name}'; declared: {}", known(declared)),
            ));
        };
        if seen[j] {
            return Err(field_err(f, format!("response '{name}' appears twice")));
        }
        if let Some(u) = &c.unit
            && u != &declared[j].unit
        {
            return Err(field_err(
                f,
                format!(
                    "unit '{u}' of '{name}' does not match the declared '{}'",
                    declared[j].unit
                ),
            ));
        }
        seen[j] = true;
        columns.push(Some(j));
    }
    if !has_index {
        return Err(field_err("header", "needs a sample_index column"));
    }
    if let Some(j) = seen.iter().position(|s| !s) {
        return Err(field_err(
            "header",
            format!("missing a column for response '{}'", declared[j].name),
        ));
    }
    let mut rows = Vec::new();
    for (n, cells) in &table.rows {
        let f = format!("line[{n}]");
        let mut index = None;
        let mut values: Vec<Option<f64>> = vec![None; declared.len()];
        for (c, col) in cells.iter().zip(&columns) {
            match col {
                None => {
                    index = Some(c.parse::<i64>().ok().filter(|i| *i >= 0).ok_or_else(|| {
                        field_err(
                            format!("{f}.sample_index"),
                            format!("'{c}' is not a sample index"),
                        )
                    })?)
                }
                Some(j) => {
                    values[*j] = Some(super::csv::number(format!("{f}.{}", declared[*j].name), c)?);
                }
            }
        }
        rows.push(Row {
            field: f,
            measurement: Measurement {
                index: index.expect("sample_index column checked"),
                responses: declared
                    .iter()
                    .zip(values)
                    .map(|(r, v)| ResponseValue {
                        name: r.name.clone(),
                        value: v.expect("every column checked"),
                        unit: r.unit.clone(),
                    })
                    .collect(),
            },
        });
    }
    Ok(rows)
}

/// The spec of a job that takes results, or why it takes none.
pub fn waiting_spec(job: &JobRow) -> Result<JobSpec, RunError> {
    let spec = job_spec(job.id, &job.request)?;
    if !spec.is_external() {
        return Err(RunError::Conflict {
            detail: format!(
                "job {} runs the built-in model '{}'; only jobs of model 'external' take results",
                job.id, job.model
            ),
            field: None,
        });
    }
    // Its data is the whole study until it is extended: the job is fitted once and done, and
    // takes results again only for the samples an extension adds (it then waits `running`).
    if spec.data.is_some() && job.status == JobStatus::Done {
        return Err(RunError::Conflict {
            detail: format!(
                "job {} was created from data and is done; to measure new settings, extend it (POST /v1/jobs/{}/extend) and post their results, or create a new job from all of the data",
                job.id, job.id
            ),
            field: None,
        });
    }
    if job.status != JobStatus::Running || job.cancel_requested {
        return Err(RunError::Conflict {
            detail: format!(
                "job {} is {}; it takes no more results",
                job.id,
                if job.cancel_requested && !job.status.is_final() {
                    "being cancelled"
                } else {
                    job.status.as_str()
                }
            ),
            field: None,
        });
    }
    Ok(spec)
}

/// Stores posted rows atomically after checking that their samples exist and are not failed.
/// `single` (a sample addressed by the path): an unknown sample is 404; in a batch it is the
/// row's field (422). Returns the stored `[{sample_index, repeat}]` and whether it was stored
/// now (`false`: an idempotent replay).
pub fn record(
    db: &Db,
    job: &JobRow,
    rows: &[Row],
    single: bool,
    key: Option<PostKey<'_>>,
) -> Result<(Value, bool), RunError> {
    let samples = db.samples(job.id, None)?;
    for row in rows {
        let i = row.measurement.index;
        let f = if single {
            None
        } else {
            Some(format!("{}.sample_index", row.field))
        };
        match samples.iter().find(|s| s.index == i) {
            None if single => {
                return Err(RunError::NotFound(format!(
                    "job {} has no sample {i}",
                    job.id
                )));
            }
            None => {
                return Err(field_err(
                    f.unwrap_or_default(),
                    format!(
                        "job {} has no sample {i}; its samples are 0 to {}",
                        job.id,
                        samples.len().saturating_sub(1)
                    ),
                ));
            }
            Some(s) if s.status == "failed" => {
                return Err(RunError::Conflict {
                    detail: format!(
                        "sample {i} was marked failed ({}); it takes no results",
                        s.error.as_deref().unwrap_or("no reason")
                    ),
                    field: f,
                });
            }
            Some(_) => {}
        }
    }
    let measurements: Vec<Measurement> = rows.iter().map(|r| r.measurement.clone()).collect();
    Ok(db.record_measurements(job.id, &measurements, key)?)
}

/// Marks a pending sample failed with a reason.
pub fn fail(
    db: &Db,
    job: &JobRow,
    index: i64,
    reason: &str,
    key: Option<PostKey<'_>>,
) -> Result<(Value, bool), RunError> {
    if reason.trim().is_empty() || reason.chars().count() > MAX_REASON_LEN {
        return Err(field_err(
            "reason",
            format!("give a reason of 1 to {MAX_REASON_LEN} characters"),
        ));
    }
    let samples = db.samples(job.id, None)?;
    match samples.iter().find(|s| s.index == index) {
        None => Err(RunError::NotFound(format!(
            "job {} has no sample {index}",
            job.id
        ))),
        Some(s) if s.status != "pending" => Err(RunError::Conflict {
            detail: format!(
                "sample {index} is {}; only a pending sample can be marked failed",
                s.status
            ),
            field: None,
        }),
        Some(_) => Ok(db.fail_pending_sample(job.id, index, reason, key)?),
    }
}

/// The runner's step for an external job: store the plan if it is missing, fit when enough
/// samples are done and the stored fit is older than the measurements, and end the job `done`
/// (or `failed`, with too few samples) once no sample is pending. The fit uses `workers`
/// threads.
pub fn step(db: &Db, id: i64, spec: &JobSpec, workers: usize) -> Result<Outcome, RunError> {
    // A job created from data was stored with its samples; there is no plan to draw.
    if spec.data.is_none() {
        db.start_job(id, &plan(spec))?;
    }
    let min = min_fit_samples(spec.parameters.len()) as i64;
    loop {
        let c = db.sample_counts(id)?;
        let last = c.pending == 0;
        if c.done < min {
            if last {
                let msg = format!(
                    "every sample is done or failed, but only {} are done; surrogates over {} parameters need at least {min}",
                    c.done,
                    spec.parameters.len()
                );
                db.set_status(id, JobStatus::Failed, Some(&msg))?;
                return Ok(Outcome::Failed(msg));
            }
            return Ok(Outcome::Waiting);
        }
        if !last && db.fit_measurements(id)? == Some(c.measurements) {
            return Ok(Outcome::Waiting);
        }
        let fit = match results::fit_and_recommend(db, id, spec, workers) {
            Ok(f) => f,
            Err(RunError::NotReady(msg)) if !last => {
                tracing::warn!(job_id = id, error = %msg, "fit failed; waiting for more results");
                return Ok(Outcome::Waiting);
            }
            Err(RunError::NotReady(msg)) => {
                db.set_status(id, JobStatus::Failed, Some(&msg))?;
                return Ok(Outcome::Failed(msg));
            }
            Err(e) => return Err(e),
        };
        if db.save_external_fit(id, &fit, c.measurements, last)? {
            return Ok(if last {
                Outcome::Done
            } else {
                Outcome::Waiting
            });
        }
        // Results arrived (or the job was cancelled) while fitting: look again.
        if db.job(id)?.status != JobStatus::Running {
            return Ok(Outcome::Skipped);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn declared() -> Vec<ResponseSpec> {
        vec![
            ResponseSpec {
                name: "lap_time_s".into(),
                unit: "s".into(),
            },
            ResponseSpec {
                name: "accel_rms".into(),
                unit: "m/s^2".into(),
            },
        ]
    }

    fn field_of(e: RunError) -> String {
        match e {
            RunError::Field(f) => f.field,
            other => panic!("expected a field error, got {other}"),
        }
    }

    #[test]
    fn csv_columns_may_come_in_any_order_with_units_and_crlf() {
        let rows = rows_from_csv(
            "\u{feff}accel_rms [m/s^2],sample_index,lap_time_s\r\n0.5,3,12.25\r\n\r\n0.75, 1 ,12.5\n",
            &declared(),
        )
        .unwrap();
        assert_eq!(rows.len(), 2);
        assert_eq!(rows[0].field, "line[2]");
        assert_eq!(rows[0].measurement.index, 3);
        assert_eq!(rows[0].measurement.responses[0].value, 12.25);
        assert_eq!(rows[0].measurement.responses[1].value, 0.5);
        assert_eq!(rows[1].field, "line[4]");
        assert_eq!(rows[1].measurement.index, 1);
    }

    #[test]
    fn csv_errors_name_the_header_cell_or_the_line_and_column() {
        let d = declared();
        for (text, field) in [
            ("sample_index,lap_time_s [ms],accel_rms\n0,1,2", "header[1]"),
            (
                "sample_index,lap_time_s,accel_rms,fuel\n0,1,2,3",
                "header[3]",
            ),
            ("sample_index,lap_time_s\n0,1", "header"),
            ("lap_time_s,accel_rms\n1,2", "header"),
            (
                "sample_index,lap_time_s,accel_rms\n0,1,2\n1,inf,2",
                "line[3].lap_time_s",
            ),
            (
                "sample_index,lap_time_s,accel_rms\n-1,1,2",
                "line[2].sample_index",
            ),
            ("sample_index,lap_time_s,accel_rms\n0,1", "line[2]"),
            ("sample_index,lap_time_s,accel_rms\n", "body"),
        ] {
            assert_eq!(
                field_of(rows_from_csv(text, &d).unwrap_err()),
                field,
                "{text}"
            );
        }
    }

    #[test]
    fn json_results_need_every_declared_response_and_nothing_else() {
        let d = declared();
        for (body, field) in [
            (
                serde_json::json!({"results": [{"sample_index": 0, "responses": {"lap_time_s": 1}}]}),
                "results[0].responses.accel_rms",
            ),
            (
                serde_json::json!({"results": [{"sample_index": 0, "responses": {"lap_time_s": 1, "accel_rms": 2, "x": 3}}]}),
                "results[0].responses.x",
            ),
            (
                serde_json::json!({"results": [{"sample_index": 1.5, "responses": {}}]}),
                "results[0].sample_index",
            ),
            (
                serde_json::json!({"results": [{"sample_index": 0, "responses": {"lap_time_s": "1", "accel_rms": 2}}]}),
                "results[0].responses.lap_time_s",
            ),
            (serde_json::json!({"results": []}), "results"),
            (serde_json::json!({"rows": []}), "rows"),
        ] {
            assert_eq!(
                field_of(rows_from_json(body.clone(), &d).unwrap_err()),
                field,
                "{body}"
            );
        }
    }

    /// The field and the words of each refusal of a JSON result post, as the field-by-field
    /// readers before the typed bodies gave them, their order included (the first row at
    /// fault; in a row its index before its responses; unknown response names before missing
    /// or non-numeric values).
    #[test]
    fn json_result_refusals_keep_their_fields_words_and_order() {
        let d = declared();
        let ok = serde_json::json!({"lap_time_s": 1, "accel_rms": 2});
        let one: Vec<(Value, &str, &str)> = vec![
            (
                serde_json::json!([]),
                "body",
                "must be a JSON object with 'responses'",
            ),
            (
                serde_json::json!({"responses": ok, "x": 1}),
                "x",
                "unknown field; expected only 'responses'",
            ),
            (
                serde_json::json!({}),
                "responses",
                "must be a JSON object of response values",
            ),
            (
                serde_json::json!({"responses": null}),
                "responses",
                "must be a JSON object of response values",
            ),
            (
                serde_json::json!({"responses": [1]}),
                "responses",
                "must be a JSON object of response values",
            ),
            (
                serde_json::json!({"responses": {"lap_time_s": "1", "zz": 1}}),
                "responses.zz",
                "unknown response 'zz'; declared: lap_time_s, accel_rms",
            ),
            (
                serde_json::json!({"responses": {"lap_time_s": "1", "accel_rms": 2}}),
                "responses.lap_time_s",
                "must be a finite number, got \"1\"",
            ),
            (
                serde_json::json!({"responses": {"lap_time_s": 1, "accel_rms": null}}),
                "responses.accel_rms",
                "must be a finite number, got null",
            ),
            (
                serde_json::json!({"responses": {"accel_rms": 2}}),
                "responses.lap_time_s",
                "missing: every declared response needs a value",
            ),
        ];
        for (body, field, message) in one {
            let Err(RunError::Field(e)) = row_from_json(0, body.clone(), &d) else {
                panic!("{body} was not refused for a field");
            };
            assert_eq!(
                (e.field.as_str(), e.message.as_str()),
                (field, message),
                "{body}"
            );
        }
        let many: Vec<(Value, &str, &str)> = vec![
            (
                serde_json::json!("x"),
                "body",
                "must be a JSON object with 'results'",
            ),
            (
                serde_json::json!({"rows": []}),
                "rows",
                "unknown field; expected only 'results'",
            ),
            (
                serde_json::json!({}),
                "results",
                "must be an array of results",
            ),
            (
                serde_json::json!({"results": {"a": 1}}),
                "results",
                "must be an array of results",
            ),
            (
                serde_json::json!({"results": []}),
                "results",
                "give at least one result",
            ),
            (
                serde_json::json!({"results": [1]}),
                "results[0]",
                "must be a JSON object",
            ),
            (
                serde_json::json!({"results": [{"sample_index": 0, "responses": ok, "x": 1}]}),
                "results[0].x",
                "unknown field; expected sample_index and responses",
            ),
            (
                serde_json::json!({"results": [{"responses": ok}]}),
                "results[0].sample_index",
                "missing",
            ),
            (
                serde_json::json!({"results": [{"sample_index": null, "responses": {}}]}),
                "results[0].sample_index",
                "must be a sample index (a non-negative whole number), got null",
            ),
            (
                serde_json::json!({"results": [{"sample_index": -1, "responses": ok}]}),
                "results[0].sample_index",
                "must be a sample index (a non-negative whole number), got -1",
            ),
            (
                serde_json::json!({"results": [{"sample_index": 18446744073709551615u64, "responses": ok}]}),
                "results[0].sample_index",
                "must be a sample index (a non-negative whole number), got 18446744073709551615",
            ),
            (
                serde_json::json!({"results": [{"sample_index": 0, "responses": {"lap_time_s": 1}}, {"sample_index": "x", "y": 2}]}),
                "results[0].responses.accel_rms",
                "missing: every declared response needs a value",
            ),
            (
                serde_json::json!({"results": [[0, ok]]}),
                "results[0]",
                "must be a JSON object",
            ),
            (
                serde_json::json!({"results": [{"sample_index": 0, "responses": ok}, 7]}),
                "results[1]",
                "must be a JSON object",
            ),
        ];
        for (body, field, message) in many {
            let Err(RunError::Field(e)) = rows_from_json(body.clone(), &d) else {
                panic!("{body} was not refused for a field");
            };
            assert_eq!(
                (e.field.as_str(), e.message.as_str()),
                (field, message),
                "{body}"
            );
        }
        let rows = rows_from_json(
            serde_json::json!({"results": [{"sample_index": 2, "responses": {"accel_rms": 0.5, "lap_time_s": 61}}]}),
            &d,
        )
        .unwrap();
        assert_eq!(
            (rows[0].field.as_str(), rows[0].measurement.index),
            ("results[0]", 2)
        );
        let values: Vec<(&str, f64)> = rows[0]
            .measurement
            .responses
            .iter()
            .map(|r| (r.name.as_str(), r.value))
            .collect();
        assert_eq!(values, [("lap_time_s", 61.0), ("accel_rms", 0.5)]);
    }
}
