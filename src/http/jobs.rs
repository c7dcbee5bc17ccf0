//! `/v1/jobs...`: submit, list, inspect, cancel, delete, and read results.

use std::collections::HashMap;

use axum::Extension;
use axum::Json;
use axum::body::Bytes;
use axum::extract::{Path, Query, State};
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde_json::Value;

use super::cache::Cached;
use super::etag::{etag_of, json_with_etag, tagged_as};
use super::{ApiError, AppState, Caller, RawBody, blocking, check_query, from_value, parse_value};
use crate::auth::sha256_hex;
use crate::runner::bodies;
use crate::runner::spec::{
    EXTERNAL_MODEL, JobRequest, check_shapes, min_fit_samples, parse_ratio_list,
};
use crate::runner::{Submission, recommend_more};
use crate::store::{JobRow, JobStatus, ResultPart, StoreError};

/// Largest page of `GET /v1/jobs`.
pub const MAX_PAGE: i64 = 100;

fn parse_id(s: &str) -> Result<i64, ApiError> {
    s.parse::<i64>()
        .ok()
        .filter(|v| *v > 0)
        .ok_or_else(|| ApiError::NotFound(format!("no job with id '{s}'")))
}

/// A job's body (`runner::bodies::Job`) as JSON.
pub fn job_json(j: &JobRow) -> Value {
    bodies::to_json(&bodies::Job::new(j))
}

/// Longest accepted `Idempotency-Key`.
pub const MAX_IDEMPOTENCY_KEY: usize = 255;

/// The request's `Idempotency-Key` (400 when malformed).
pub fn idempotency_key(headers: &axum::http::HeaderMap) -> Result<Option<String>, ApiError> {
    Ok(match headers.get("idempotency-key") {
        None => None,
        Some(v) => Some(
            v.to_str()
                .ok()
                .filter(|k| !k.is_empty() && k.len() <= MAX_IDEMPOTENCY_KEY && k.chars().all(|c| c.is_ascii_graphic()))
                .ok_or_else(|| ApiError::BadRequest { detail: format!("Idempotency-Key must be 1 to {MAX_IDEMPOTENCY_KEY} visible ASCII characters"), field: Some("Idempotency-Key".into()) })?
                .to_string(),
        ),
    })
}

/// The query parameters `GET /v1/jobs` accepts (the documented ones: `openapi`'s test).
pub(super) const LIST_QUERY: &[&str] = &["status", "limit", "offset"];
/// The page size of `GET /v1/jobs` without `limit`.
pub(super) const DEFAULT_PAGE: i64 = 20;
/// The largest `offset` of `GET /v1/jobs`.
pub(super) const MAX_OFFSET: i64 = i64::MAX / 2;
/// The query parameters `GET .../samples` accepts.
pub(super) const SAMPLES_QUERY: &[&str] = &["status", "format"];
/// The query parameters `GET .../recommendations` accepts.
pub(super) const RECOMMENDATIONS_QUERY: &[&str] = &["ratios", "format"];
/// The query parameters `GET .../surrogates` and `GET .../pareto` accept.
pub(super) const FORMAT_QUERY: &[&str] = &["format"];

pub async fn create(
    State(st): State<AppState>,
    Extension(caller): Extension<Caller>,
    headers: axum::http::HeaderMap,
    RawBody(body): RawBody,
) -> Result<Response, ApiError> {
    let key = idempotency_key(&headers)?;
    let value = parse_value(&body)?;
    check_shapes(&value).map_err(ApiError::field)?;
    let req: JobRequest = from_value(value)?;
    let seed = st.fresh_seed.clone();
    let spec = req
        .validate_with(&st.limits, &st.simulators, || seed())
        .map_err(ApiError::field)?;
    let body_hash = sha256_hex(&body);
    let db = st.db.clone();
    let max_unfinished = st.max_queued_jobs;
    let runner = st.runner.clone();
    // Create and queue in one blocking task: it runs to the end even when the client hangs up
    // and this handler is dropped, so a stored job is always queued (found by the load test).
    let (job, created) = blocking(move || {
        let (job, created) = crate::runner::create_job(
            &db,
            &spec,
            Submission {
                team_id: caller.team(),
                idempotency: key.as_deref().map(|k| (k, body_hash.as_str())),
                max_unfinished: Some(max_unfinished),
            },
        )?;
        if created {
            runner.submit(job.id);
        }
        Ok((job, created))
    })
    .await?;
    let mut resp = (StatusCode::ACCEPTED, Json(job_json(&job))).into_response();
    resp.headers_mut().insert(
        header::LOCATION,
        format!("/v1/jobs/{}", job.id).parse().expect("ascii"),
    );
    if !created {
        resp.headers_mut().insert(
            "idempotent-replayed",
            axum::http::HeaderValue::from_static("true"),
        );
    }
    Ok(resp)
}

fn parse_int(
    q: &HashMap<String, String>,
    name: &str,
    default: i64,
    min: i64,
    max: i64,
) -> Result<i64, ApiError> {
    match q.get(name) {
        None => Ok(default),
        Some(s) => s
            .parse::<i64>()
            .ok()
            .filter(|v| (min..=max).contains(v))
            .ok_or_else(|| ApiError::BadRequest {
                detail: format!("'{s}' is not an integer in [{min}, {max}]"),
                field: Some(name.into()),
            }),
    }
}

pub async fn list(
    State(st): State<AppState>,
    Extension(caller): Extension<Caller>,
    Query(q): Query<HashMap<String, String>>,
) -> Result<Json<Value>, ApiError> {
    check_query(&q, LIST_QUERY)?;
    let status = match q.get("status") {
        None => None,
        Some(s) => Some(JobStatus::parse(s).ok_or_else(|| ApiError::BadRequest {
            detail: format!(
                "'{s}' is not one of: queued, running, fitting, done, failed, cancelled"
            ),
            field: Some("status".into()),
        })?),
    };
    let limit = parse_int(&q, "limit", DEFAULT_PAGE, 1, MAX_PAGE)?;
    let offset = parse_int(&q, "offset", 0, 0, MAX_OFFSET)?;
    let db = st.db.clone();
    let (jobs, total) =
        blocking(move || Ok(db.list_jobs(caller.team(), status, limit, offset)?)).await?;
    Ok(Json(bodies::to_json(&bodies::JobList {
        jobs: jobs.iter().map(bodies::Job::new).collect(),
        total,
        limit,
        offset,
    })))
}

/// The caller's job: another team's job answers exactly like a missing one.
pub async fn load_job(st: &AppState, caller: Caller, id: &str) -> Result<JobRow, ApiError> {
    let id = parse_id(id)?;
    let db = st.db.clone();
    let not_found = move || ApiError::NotFound(format!("no job with id '{id}'"));
    let job = blocking(move || {
        db.job(id).map_err(|e| match e {
            StoreError::NotFound => not_found(),
            e => e.into(),
        })
    })
    .await?;
    if job.team_id == caller.team() {
        Ok(job)
    } else {
        Err(not_found())
    }
}

pub async fn get_one(
    State(st): State<AppState>,
    Extension(caller): Extension<Caller>,
    Path(id): Path<String>,
    headers: axum::http::HeaderMap,
) -> Result<Response, ApiError> {
    let job = load_job(&st, caller, &id).await?;
    let mut body = bodies::Job::new(&job);
    // With --nats: the samples a worker is evaluating now.
    body.progress.samples_in_flight = st.dist.as_ref().map(|d| d.in_flight(job.id) as u64);
    Ok(json_with_etag(&headers, bodies::bytes(&body)))
}

/// The caller's job and its stored result bodies of one kind, read together.
async fn load_with_bodies(
    st: &AppState,
    caller: Caller,
    id: &str,
    part: ResultPart,
) -> Result<(JobRow, Vec<String>), ApiError> {
    let id = parse_id(id)?;
    let db = st.db.clone();
    let not_found = move || ApiError::NotFound(format!("no job with id '{id}'"));
    let (job, bodies) = blocking(move || {
        db.job_with_bodies(id, part).map_err(|e| match e {
            StoreError::NotFound => not_found(),
            e => e.into(),
        })
    })
    .await?;
    if job.team_id == caller.team() {
        Ok((job, bodies))
    } else {
        Err(not_found())
    }
}

/// `{"job_id":N,"<key>":[row,row,...]}` with the stored rows as they are: the bytes serde
/// would write for the parsed rows, since the rows were written by serde (keys in order).
fn list_body(job_id: i64, key: &str, rows: &[String]) -> Vec<u8> {
    let mut out = Vec::with_capacity(rows.iter().map(|r| r.len() + 1).sum::<usize>() + 64);
    out.extend_from_slice(format!("{{\"job_id\":{job_id},\"{key}\":[").as_bytes());
    for (i, r) in rows.iter().enumerate() {
        if i > 0 {
            out.push(b',');
        }
        out.extend_from_slice(r.as_bytes());
    }
    out.extend_from_slice(b"]}");
    out
}

/// The stored object with `"job_id":N` as its first key (where serde's sorted keys put it
/// too for the front: `job_id` sorts before all of the front's keys).
fn object_body(job_id: i64, stored: &str) -> Result<Vec<u8>, ApiError> {
    let rest = stored
        .strip_prefix('{')
        .ok_or_else(|| ApiError::Internal(format!("job {job_id}: stored body is not an object")))?;
    let sep: &[u8] = if rest.trim_start().starts_with('}') {
        b""
    } else {
        b","
    };
    let mut out = Vec::with_capacity(rest.len() + 32);
    out.extend_from_slice(format!("{{\"job_id\":{job_id}").as_bytes());
    out.extend_from_slice(sep);
    out.extend_from_slice(rest.as_bytes());
    Ok(out)
}

/// Parses stored rows for the CSV exports.
fn parse_rows(rows: &[String]) -> Result<Vec<Value>, ApiError> {
    rows.iter()
        .map(|r| {
            serde_json::from_str(r)
                .map_err(|e| ApiError::Internal(format!("stored body is corrupt: {e}")))
        })
        .collect()
}

pub async fn cancel(
    State(st): State<AppState>,
    Extension(caller): Extension<Caller>,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    let job = load_job(&st, caller, &id).await?;
    let db = st.db.clone();
    let job = blocking(move || Ok(db.request_cancel(job.id)?)).await?;
    Ok((StatusCode::ACCEPTED, Json(job_json(&job))).into_response())
}

pub async fn delete(
    State(st): State<AppState>,
    Extension(caller): Extension<Caller>,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    let job = load_job(&st, caller, &id).await?;
    if matches!(job.status, JobStatus::Running | JobStatus::Fitting) {
        return Err(ApiError::Conflict(format!(
            "job {} is {}; cancel it first (POST /v1/jobs/{}/cancel)",
            job.id,
            job.status.as_str(),
            job.id
        )));
    }
    let db = st.db.clone();
    blocking(move || Ok(db.delete_job(job.id)?)).await?;
    Ok(StatusCode::NO_CONTENT.into_response())
}

pub async fn samples(
    State(st): State<AppState>,
    Extension(caller): Extension<Caller>,
    Path(id): Path<String>,
    Query(q): Query<HashMap<String, String>>,
    headers: axum::http::HeaderMap,
) -> Result<Response, ApiError> {
    check_query(&q, SAMPLES_QUERY)?;
    let csv = wants_csv(&q, &headers)?;
    let status = match q.get("status").map(String::as_str) {
        None => None,
        Some(s @ ("pending" | "done" | "failed")) => Some(s.to_string()),
        Some(s) => {
            return Err(ApiError::BadRequest {
                detail: format!("'{s}' is not one of: pending, done, failed"),
                field: Some("status".into()),
            });
        }
    };
    let job = load_job(&st, caller, &id).await?;
    let db = st.db.clone();
    let filter = status.clone();
    let rows = blocking(move || Ok(db.samples(job.id, filter.as_deref())?)).await?;
    if csv {
        let responses = match crate::runner::job_spec(job.id, &job.request) {
            Ok(spec) => spec.responses(),
            // A job this sprung cannot read keeps its columns: the responses its samples
            // stored, in their order.
            Err(_) => stored_responses(&rows),
        };
        let warnings = crate::runner::sample_scores::sample_warnings(&job.request, &rows);
        let body = samples_csv(&job.request, &responses, &rows, &warnings);
        return Ok(csv_response(&headers, job.id, "samples", body));
    }
    // Scores are normalised over the done samples, so only when all of them are listed.
    let all_done = matches!(status.as_deref(), None | Some("done"));
    let body = bodies::SampleList::new(&job, rows, all_done);
    Ok(json_with_etag(&headers, bodies::bytes(&body)))
}

use crate::runner::csv::quote as csv_cell;

/// Whether a result is asked for as CSV: `format=csv` (or `json`), else an `Accept` header
/// that names text/csv and not JSON.
fn wants_csv(
    q: &HashMap<String, String>,
    headers: &axum::http::HeaderMap,
) -> Result<bool, ApiError> {
    match q.get("format").map(String::as_str) {
        Some("csv") => Ok(true),
        Some("json") => Ok(false),
        Some(f) => Err(ApiError::BadRequest {
            detail: format!("'{f}' is not one of: json, csv"),
            field: Some("format".into()),
        }),
        None => Ok(headers
            .get(header::ACCEPT)
            .and_then(|v| v.to_str().ok())
            .is_some_and(|a| a.contains("text/csv") && !a.contains("application/json"))),
    }
}

fn csv_response(
    headers: &axum::http::HeaderMap,
    job_id: i64,
    what: &str,
    body: String,
) -> Response {
    let mut resp = super::etag::tagged(
        headers,
        axum::http::HeaderValue::from_static("text/csv; charset=utf-8"),
        body.into_bytes(),
    );
    if resp.status() == StatusCode::OK {
        resp.headers_mut().insert(
            header::CONTENT_DISPOSITION,
            format!("attachment; filename=\"job-{job_id}-{what}.csv\"")
                .parse()
                .expect("ascii"),
        );
    }
    resp
}

/// A JSON value as a CSV cell: numbers as JSON writes them (shortest round-trip form), text
/// quoted where needed, lists joined by "; ", null and missing values empty.
fn json_cell(v: Option<&Value>) -> String {
    match v {
        None | Some(Value::Null) => String::new(),
        Some(Value::String(s)) => csv_cell(s),
        Some(Value::Array(items)) => csv_cell(
            &items
                .iter()
                .map(|x| x.as_str().map_or_else(|| x.to_string(), str::to_string))
                .collect::<Vec<_>>()
                .join("; "),
        ),
        Some(other) => other.to_string(),
    }
}

/// One CSV column of a JSON result: its header (`name [unit]`) and the JSON pointer of its
/// value in each row.
pub type CsvColumn = (String, String);

/// Rows of JSON values as CSV with the given columns.
fn json_csv(columns: &[CsvColumn], rows: &[Value]) -> String {
    let mut out = columns
        .iter()
        .map(|(h, _)| csv_cell(h))
        .collect::<Vec<_>>()
        .join(",");
    out.push('\n');
    for row in rows {
        out.push_str(
            &columns
                .iter()
                .map(|(_, p)| json_cell(row.pointer(p)))
                .collect::<Vec<_>>()
                .join(","),
        );
        out.push('\n');
    }
    out
}

use crate::runner::bodies::request_params;

fn col(header: &str, pointer: &str) -> CsvColumn {
    (header.to_string(), pointer.to_string())
}

/// Columns of the recommendations' CSV: one row per ratio. Scores, ratios and probabilities
/// are dimensionless (`[1]`); parameters carry their units.
pub fn recommendation_columns(request: &Value) -> Vec<CsvColumn> {
    let mut c = vec![
        col("ratio_handling [1]", "/ratio/handling"),
        col("ratio_comfort [1]", "/ratio/comfort"),
        col("method", "/method"),
        col("surrogate_mode", "/surrogate_mode"),
    ];
    for (i, (name, unit)) in request_params(request).iter().enumerate() {
        c.push((format!("{name} [{unit}]"), format!("/parameters/{i}/value")));
    }
    for score in ["handling", "comfort", "total"] {
        c.push((
            format!("predicted_{score} [1]"),
            format!("/predicted/{score}/mean"),
        ));
        c.push((
            format!("predicted_{score}_sd [1]"),
            format!("/predicted/{score}/sd"),
        ));
    }
    c.push(col("best_sample_index", "/best_sample/sample_index"));
    for score in ["handling", "comfort", "total"] {
        c.push((
            format!("best_sample_{score} [1]"),
            format!("/best_sample/{score}"),
        ));
    }
    for score in ["handling", "comfort", "total"] {
        c.push((
            format!("verified_{score} [1]"),
            format!("/verification/{score}"),
        ));
    }
    for score in ["handling", "comfort", "total"] {
        c.push((
            format!("baseline_{score} [1]"),
            format!("/baseline/{score}"),
        ));
    }
    c.extend([
        col(
            "improvement_predicted_total [%]",
            "/improvement_over_baseline/predicted_total_percent",
        ),
        col(
            "improvement_verified_total [%]",
            "/improvement_over_baseline/verified_total_percent",
        ),
        col(
            "probability_better_than_baseline [1]",
            "/probability_better_than_baseline",
        ),
        col("n_samples", "/n_samples"),
    ]);
    c
}

/// Columns of the front's CSV: one row per point (`n_samples` is the fit's, on every row).
pub fn front_columns(request: &Value) -> Vec<CsvColumn> {
    let mut c = vec![
        col("source", "/source"),
        col("sample_index", "/sample_index"),
        col("ratio_handling [1]", "/ratio_handling"),
        col("method", "/method"),
    ];
    for (i, (name, unit)) in request_params(request).iter().enumerate() {
        c.push((format!("{name} [{unit}]"), format!("/parameters/{i}/value")));
    }
    c.extend([
        col("handling [1]", "/handling"),
        col("comfort [1]", "/comfort"),
        col("n_samples", "/n_samples"),
    ]);
    c
}

/// Columns of the surrogates' CSV: one row per process. Units that differ between rows (a
/// per-response process is in its response's unit) are named by the row's `output_unit`.
pub fn surrogate_columns(request: &Value) -> Vec<CsvColumn> {
    let mut c = vec![
        col("objective", "/objective"),
        col("target", "/target"),
        col("kernel", "/kernel"),
        col("mean_function", "/mean_function"),
        col("noise", "/noise"),
        col("output_unit", "/output_unit"),
        col("n_samples", "/n_samples"),
    ];
    for (i, (name, _)) in request_params(request).iter().enumerate() {
        c.push((
            format!("length_scale_{name} [1]"),
            format!("/length_scales_unit_box/{i}"),
        ));
    }
    c.extend([
        col("nugget [1]", "/nugget"),
        col("process_variance [output_unit^2]", "/process_variance"),
        col("noise_variance [output_unit^2]", "/noise_variance"),
        col("mean_constant [output_unit]", "/mean_constant"),
        col("loo_q2 [1]", "/diagnostics/loo_q2"),
        col("loo_rmse [output_unit]", "/diagnostics/loo_rmse"),
        col(
            "loo_max_abs_error [output_unit]",
            "/diagnostics/loo_max_abs_error",
        ),
        col("loo_coverage_95 [1]", "/diagnostics/loo_coverage_95"),
        col("variance_adequacy [1]", "/diagnostics/variance_adequacy"),
        col(
            "log_marginal_likelihood [1]",
            "/diagnostics/log_marginal_likelihood",
        ),
        col("supported", "/diagnostics/supported"),
        col("warnings", "/diagnostics/warnings"),
    ]);
    // Sensitivity (empty cells for fits stored before it existed).
    for (i, (name, _)) in request_params(request).iter().enumerate() {
        for (key, label) in [
            ("first_order", "sobol_first_order"),
            ("first_order_sd", "sobol_first_order_sd"),
            ("total", "sobol_total"),
            ("total_sd", "sobol_total_sd"),
        ] {
            c.push((
                format!("{label}_{name} [1]"),
                format!("/sensitivity/{key}/{i}"),
            ));
        }
    }
    // Last, so that the columns before keep their places (empty for a named kernel and mean,
    // and for fits stored before the calibration existed).
    c.push(col(
        "variance_factor [1]",
        "/variance_calibration/variance_factor",
    ));
    c
}

/// The responses the samples stored, by name in the order first seen, with their units.
fn stored_responses(rows: &[crate::store::SampleRow]) -> Vec<crate::runner::spec::ResponseSpec> {
    let mut out: Vec<crate::runner::spec::ResponseSpec> = Vec::new();
    for r in rows.iter().flat_map(|s| &s.responses) {
        if !out.iter().any(|o| o.name == r.name) {
            out.push(crate::runner::spec::ResponseSpec {
                name: r.name.clone(),
                unit: r.unit.clone(),
            });
        }
    }
    out
}

/// The samples as CSV: `sample_index,status`, each varied parameter and each response as
/// `name [unit]`, then `repeats`, `error` and `warnings` (the state warnings' names, `;`
/// between them); empty cells where a value does not exist yet.
fn samples_csv(
    request: &Value,
    responses: &[crate::runner::spec::ResponseSpec],
    rows: &[crate::store::SampleRow],
    warnings: &[Vec<crate::runner::sample_scores::SampleWarning>],
) -> String {
    let params: Vec<(String, String)> = request["parameters"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|p| {
            (
                p["name"].as_str().unwrap_or_default().to_string(),
                p["unit"].as_str().unwrap_or_default().to_string(),
            )
        })
        .collect();
    let mut header = vec!["sample_index".to_string(), "status".to_string()];
    header.extend(params.iter().map(|(n, u)| format!("{n} [{u}]")));
    header.extend(responses.iter().map(|r| format!("{} [{}]", r.name, r.unit)));
    header.extend([
        "repeats".to_string(),
        "error".to_string(),
        "warnings".to_string(),
    ]);
    let mut out = header
        .iter()
        .map(|h| csv_cell(h))
        .collect::<Vec<_>>()
        .join(",");
    out.push('\n');
    for (s, w) in rows.iter().zip(warnings) {
        let mut cells = vec![s.index.to_string(), s.status.clone()];
        cells.extend(params.iter().map(|(n, _)| {
            s.params[n.as_str()]
                .as_f64()
                .map_or(String::new(), |v| v.to_string())
        }));
        cells.extend(responses.iter().map(|r| {
            s.responses
                .iter()
                .find(|v| v.name == r.name)
                .map_or(String::new(), |v| v.value.to_string())
        }));
        cells.push(s.repeats.map_or(String::new(), |r| r.to_string()));
        cells.push(s.error.as_deref().map_or(String::new(), csv_cell));
        let names: Vec<&str> = w.iter().map(|w| w.name.as_str()).collect();
        cells.push(csv_cell(&names.join(";")));
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    out
}

/// Results exist once a job is done, and for an external job still waiting for results as
/// soon as its first fit is stored.
async fn require_results(st: &AppState, job: &JobRow, what: &str) -> Result<(), ApiError> {
    if job.status == JobStatus::Done {
        return Ok(());
    }
    if job.model == EXTERNAL_MODEL && job.status == JobStatus::Running {
        let db = st.db.clone();
        let id = job.id;
        if blocking(move || Ok(db.fit_measurements(id)?))
            .await?
            .is_some()
        {
            return Ok(());
        }
        if job.samples_done + job.samples_failed >= job.samples_total {
            return Err(ApiError::Conflict(format!(
                "job {} has all its samples and its {what} are being fitted; retry in a moment",
                job.id
            )));
        }
        let d = job.request["parameters"].as_array().map_or(0, Vec::len);
        return Err(ApiError::Conflict(format!(
            "job {} has {} samples done; {what} are fitted once {} are done",
            job.id,
            job.samples_done,
            min_fit_samples(d)
        )));
    }
    Err(ApiError::Conflict(format!(
        "job {} is {}; {what} exist once it is done",
        job.id,
        job.status.as_str()
    )))
}

pub async fn surrogates(
    State(st): State<AppState>,
    Extension(caller): Extension<Caller>,
    Path(id): Path<String>,
    Query(q): Query<HashMap<String, String>>,
    headers: axum::http::HeaderMap,
) -> Result<Response, ApiError> {
    check_query(&q, FORMAT_QUERY)?;
    if !wants_csv(&q, &headers)? {
        return stored_json(&st, caller, &id, ResultPart::Surrogates, &headers).await;
    }
    let (job, rows) = load_with_bodies(&st, caller, &id, ResultPart::Surrogates).await?;
    require_results(&st, &job, "surrogates").await?;
    let body = json_csv(&surrogate_columns(&job.request), &parse_rows(&rows)?);
    Ok(csv_response(&headers, job.id, "surrogates", body))
}

pub async fn recommendations(
    State(st): State<AppState>,
    Extension(caller): Extension<Caller>,
    Path(id): Path<String>,
    Query(q): Query<HashMap<String, String>>,
    headers: axum::http::HeaderMap,
) -> Result<Response, ApiError> {
    check_query(&q, RECOMMENDATIONS_QUERY)?;
    let csv = wants_csv(&q, &headers)?;
    let ratios = match q.get("ratios") {
        None => None,
        Some(s) => Some(
            parse_ratio_list("ratios", s).map_err(|e| ApiError::BadRequest {
                detail: e.message,
                field: Some(e.field),
            })?,
        ),
    };
    if ratios.is_none() && !csv {
        return stored_json(&st, caller, &id, ResultPart::Recommendations, &headers).await;
    }
    let (job, stored) = load_with_bodies(&st, caller, &id, ResultPart::Recommendations).await?;
    require_results(&st, &job, "recommendations").await?;
    let recs = match ratios {
        None => parse_rows(&stored)?,
        Some(ratios) => {
            let db = st.db.clone();
            let id = job.id;
            blocking(move || Ok(recommend_more(&db, id, &ratios)?)).await?
        }
    };
    if csv {
        let body = json_csv(&recommendation_columns(&job.request), &recs);
        return Ok(csv_response(&headers, job.id, "recommendations", body));
    }
    let body = bodies::RecommendationList {
        job_id: job.id,
        recommendations: recs,
    };
    Ok(json_with_etag(&headers, bodies::bytes(&body)))
}

pub async fn pareto(
    State(st): State<AppState>,
    Extension(caller): Extension<Caller>,
    Path(id): Path<String>,
    Query(q): Query<HashMap<String, String>>,
    headers: axum::http::HeaderMap,
) -> Result<Response, ApiError> {
    check_query(&q, FORMAT_QUERY)?;
    if !wants_csv(&q, &headers)? {
        return stored_json(&st, caller, &id, ResultPart::Front, &headers).await;
    }
    let (job, stored) = load_with_bodies(&st, caller, &id, ResultPart::Front).await?;
    require_results(&st, &job, "the Pareto front").await?;
    let front = parse_rows(&stored)?.pop().ok_or_else(|| no_front(job.id))?;
    let points: Vec<Value> = front["points"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|p| {
            let mut p = p.clone();
            p["n_samples"] = front["n_samples"].clone();
            p
        })
        .collect();
    let body = json_csv(&front_columns(&job.request), &points);
    Ok(csv_response(&headers, job.id, "pareto", body))
}

fn no_front(job_id: i64) -> ApiError {
    ApiError::Internal(format!("job {job_id} has results but no stored front"))
}

/// A stored result as JSON, as stored: from the cache while nothing was written since it was
/// read, else read (the job and its bodies in one snapshot), checked and wrapped, and kept
/// for a done job.
async fn stored_json(
    st: &AppState,
    caller: Caller,
    id: &str,
    part: ResultPart,
    headers: &axum::http::HeaderMap,
) -> Result<Response, ApiError> {
    let json = || axum::http::HeaderValue::from_static("application/json");
    let job_id = parse_id(id)?;
    // Read before the store is read: an entry is only as current as this generation.
    let generation = st.db.write_generation();
    if let Some(hit) = st.results.get(job_id, part, generation) {
        if hit.team_id != caller.team() {
            return Err(ApiError::NotFound(format!("no job with id '{job_id}'")));
        }
        return Ok(tagged_as(headers, json(), hit.etag, hit.body));
    }
    let (job, rows) = load_with_bodies(st, caller, id, part).await?;
    let body = match part {
        ResultPart::Surrogates => {
            require_results(st, &job, "surrogates").await?;
            list_body(job.id, "surrogates", &rows)
        }
        ResultPart::Recommendations => {
            require_results(st, &job, "recommendations").await?;
            list_body(job.id, "recommendations", &rows)
        }
        ResultPart::Front => {
            require_results(st, &job, "the Pareto front").await?;
            object_body(job.id, rows.first().ok_or_else(|| no_front(job.id))?)?
        }
    };
    let etag = axum::http::HeaderValue::from_str(&etag_of(&body)).expect("hex in quotes");
    let body = Bytes::from(body);
    if job.status == JobStatus::Done {
        st.results.put(
            job.id,
            part,
            Cached {
                generation,
                team_id: job.team_id,
                body: body.clone(),
                etag: etag.clone(),
            },
        );
    }
    Ok(tagged_as(headers, json(), etag, body))
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn stored_rows_are_served_as_serde_would_write_them_parsed() {
        let rows = [
            json!({"b": 1.5e-7, "a": [1, 2], "c": {"z": null, "y": "ü\"x"}}),
            json!({"a": 0.1}),
        ];
        let stored: Vec<String> = rows.iter().map(Value::to_string).collect();
        assert_eq!(
            list_body(7, "recommendations", &stored),
            json!({"job_id": 7, "recommendations": rows})
                .to_string()
                .into_bytes()
        );
        assert_eq!(
            list_body(7, "surrogates", &[]),
            json!({"job_id": 7, "surrogates": []})
                .to_string()
                .into_bytes()
        );
        let front = json!({"n_samples": 20, "points": [{"handling": 0.5}], "score_unit": "1"});
        let mut expected = front.clone();
        expected["job_id"] = json!(3);
        assert_eq!(
            object_body(3, &front.to_string()).unwrap(),
            expected.to_string().into_bytes()
        );
        assert_eq!(object_body(3, "{}").unwrap(), b"{\"job_id\":3}");
        assert!(object_body(3, "[]").is_err());
    }
}
