//! Ask/tell for external jobs: `POST .../samples/{idx}/responses`, `POST .../responses` (JSON
//! or CSV) and `POST .../samples/{idx}/fail`. Checking and storing is the runner's; this module
//! reads bodies and answers.

use axum::Extension;
use axum::Json;
use axum::extract::{Path, State};
use axum::http::{HeaderMap, StatusCode, header};
use axum::response::{IntoResponse, Response};

use super::jobs::{idempotency_key, load_job};
use super::{ApiError, AppState, Caller, RawBody, blocking, parse_value};
use crate::auth::sha256_hex;
use crate::runner::bodies;
use crate::runner::external::{self, Row};
use crate::store::JobRow;

fn parse_index(job: &JobRow, s: &str) -> Result<i64, ApiError> {
    s.parse::<i64>()
        .ok()
        .filter(|v| *v >= 0)
        .ok_or_else(|| ApiError::NotFound(format!("job {} has no sample '{s}'", job.id)))
}

/// How a result post's body is read.
#[derive(Clone, Copy, PartialEq)]
enum Format {
    Json,
    Csv,
}

fn format_of(headers: &HeaderMap, csv_allowed: bool) -> Result<Format, ApiError> {
    let Some(ct) = headers.get(header::CONTENT_TYPE) else {
        return Ok(Format::Json);
    };
    let ct = ct.to_str().unwrap_or("").to_ascii_lowercase();
    let essence = ct.split(';').next().unwrap_or("").trim().to_string();
    match essence.as_str() {
        "application/json" | "" => Ok(Format::Json),
        "text/csv" if csv_allowed => Ok(Format::Csv),
        other => Err(ApiError::UnsupportedMediaType(format!(
            "'{other}' is not read here; send application/json{}",
            if csv_allowed { " or text/csv" } else { "" }
        ))),
    }
}

/// What a post does once its body is read.
#[derive(Clone, Copy)]
enum Post {
    /// Rows of measurements; `single` when the path names the sample.
    Record { single: bool },
    /// Marks the sample failed.
    Fail,
}

#[allow(clippy::too_many_arguments)]
async fn handle(
    st: AppState,
    caller: Caller,
    id: String,
    headers: HeaderMap,
    path: String,
    body: axum::body::Bytes,
    post: Post,
    index: Option<String>,
) -> Result<Response, ApiError> {
    let key = idempotency_key(&headers)?;
    let format = format_of(&headers, matches!(post, Post::Record { single: false }))?;
    let job = load_job(&st, caller, &id).await?;
    let index = index.map(|s| parse_index(&job, &s)).transpose()?;
    let ct = headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .unwrap_or("");
    let mut hashed = format!("POST {path}\n{ct}\n").into_bytes();
    hashed.extend_from_slice(&body);
    let hash = sha256_hex(&hashed);
    let team = caller.team().unwrap_or(0);
    let db = st.db.clone();
    let runner = st.runner.clone();
    // One blocking task: it runs to the end even if the client hangs up, so stored results
    // are always followed by a fit request.
    let (answer, created, job) = blocking(move || {
        let k = key.as_deref().map(|k| (team, k, hash.as_str()));
        if let Some(k) = k
            && let Some(v) = db.post_replay(k)?
        {
            return Ok((v, false, db.job(job.id)?));
        }
        let spec = external::waiting_spec(&job)?;
        let declared = spec.responses();
        let (answer, created) = match post {
            Post::Record { single } => {
                let rows: Vec<Row> = match (format, index) {
                    (Format::Csv, _) => {
                        let text =
                            std::str::from_utf8(&body).map_err(|_| ApiError::BadRequest {
                                detail: "the CSV body is not UTF-8".into(),
                                field: None,
                            })?;
                        external::rows_from_csv(text, &declared)?
                    }
                    (Format::Json, Some(i)) => {
                        vec![external::row_from_json(i, parse_value(&body)?, &declared)?]
                    }
                    (Format::Json, None) => {
                        external::rows_from_json(parse_value(&body)?, &declared)?
                    }
                };
                external::record(&db, &job, &rows, single, k)?
            }
            Post::Fail => {
                let i = index.ok_or_else(|| ApiError::Internal("fail without a sample".into()))?;
                let reason = external::fail_reason(parse_value(&body)?)?;
                external::fail(&db, &job, i, &reason, k)?
            }
        };
        if created {
            runner.submit(job.id);
        }
        Ok((answer, created, db.job(job.id)?))
    })
    .await?;
    let mut resp = (
        StatusCode::OK,
        Json(match post {
            Post::Record { .. } => bodies::to_json(&bodies::ResultsRecorded {
                job_id: job.id,
                recorded: answer,
                job: bodies::Job::new(&job),
            }),
            Post::Fail => bodies::to_json(&bodies::SampleFailed {
                job_id: job.id,
                recorded: answer,
                job: bodies::Job::new(&job),
            }),
        }),
    )
        .into_response();
    if !created {
        resp.headers_mut().insert(
            "idempotent-replayed",
            axum::http::HeaderValue::from_static("true"),
        );
    }
    Ok(resp)
}

/// `POST /v1/jobs/{id}/samples/{idx}/responses`: one measurement of one sample.
pub async fn post_sample(
    State(st): State<AppState>,
    Extension(caller): Extension<Caller>,
    Path((id, idx)): Path<(String, String)>,
    headers: HeaderMap,
    RawBody(body): RawBody,
) -> Result<Response, ApiError> {
    let path = format!("/v1/jobs/{id}/samples/{idx}/responses");
    handle(
        st,
        caller,
        id,
        headers,
        path,
        body,
        Post::Record { single: true },
        Some(idx),
    )
    .await
}

/// `POST /v1/jobs/{id}/responses`: many measurements, JSON or CSV.
pub async fn post_many(
    State(st): State<AppState>,
    Extension(caller): Extension<Caller>,
    Path(id): Path<String>,
    headers: HeaderMap,
    RawBody(body): RawBody,
) -> Result<Response, ApiError> {
    let path = format!("/v1/jobs/{id}/responses");
    handle(
        st,
        caller,
        id,
        headers,
        path,
        body,
        Post::Record { single: false },
        None,
    )
    .await
}

/// `POST /v1/jobs/{id}/samples/{idx}/fail`: the test of a pending sample was aborted.
pub async fn fail_sample(
    State(st): State<AppState>,
    Extension(caller): Extension<Caller>,
    Path((id, idx)): Path<(String, String)>,
    headers: HeaderMap,
    RawBody(body): RawBody,
) -> Result<Response, ApiError> {
    let path = format!("/v1/jobs/{id}/samples/{idx}/fail");
    handle(st, caller, id, headers, path, body, Post::Fail, Some(idx)).await
}
