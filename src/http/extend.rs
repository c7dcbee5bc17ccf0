//! `POST /v1/jobs/{id}/extend`: sequential sampling, and `GET /v1/jobs/{id}/extensions`: the
//! rounds so far. Checking, choosing and storing the new samples is the runner's; this module
//! reads the body and answers 202.

use axum::Extension;
use axum::Json;
use axum::extract::{Path, State};
use axum::http::{HeaderMap, StatusCode, header};
use axum::response::{IntoResponse, Response};

use super::jobs::{idempotency_key, load_job};
use super::{ApiError, AppState, Caller, RawBody, blocking, parse_value};
use crate::auth::sha256_hex;
use crate::runner::{bodies, extend};

/// `POST /v1/jobs/{id}/extend`: adds samples to a job (built-in: evaluated like the first
/// ones; external: pending until their results are posted).
pub async fn extend_job(
    State(st): State<AppState>,
    Extension(caller): Extension<Caller>,
    Path(id): Path<String>,
    headers: HeaderMap,
    RawBody(body): RawBody,
) -> Result<Response, ApiError> {
    let key = idempotency_key(&headers)?;
    let value = parse_value(&body)?;
    let job = load_job(&st, caller, &id).await?;
    let mut hashed = format!("POST /v1/jobs/{}/extend\n", job.id).into_bytes();
    hashed.extend_from_slice(&body);
    let hash = sha256_hex(&hashed);
    let team = caller.team().unwrap_or(0);
    let (db, runner, limits) = (st.db.clone(), st.runner.clone(), st.limits);
    let max_unfinished = st.max_queued_jobs;
    // One blocking task: it runs to the end even if the client hangs up, so stored samples
    // are always followed by the runner's evaluation or refit.
    let (extension, created, job) = blocking(move || {
        let k = key.as_deref().map(|k| (team, k, hash.as_str()));
        if let Some(k) = k
            && let Some(v) = db.extension_replay(k)?
        {
            return Ok((v, false, db.job(job.id)?));
        }
        let req =
            extend::parse_request(&value, &limits, job.samples_total).map_err(ApiError::field)?;
        let (extension, created) = extend::extend(&db, &job, &req, k, Some(max_unfinished))?;
        if created {
            runner.submit(job.id);
        }
        Ok((extension, created, db.job(job.id)?))
    })
    .await?;
    let mut resp = (
        StatusCode::ACCEPTED,
        Json(bodies::to_json(&bodies::ExtensionCreated {
            job_id: job.id,
            extension,
            job: bodies::Job::new(&job),
        })),
    )
        .into_response();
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

/// `GET /v1/jobs/{id}/extensions`: the job's extensions, oldest first, each as its `POST`
/// answered it (round, method, ratio, seed, sample indices, time).
pub async fn list_extensions(
    State(st): State<AppState>,
    Extension(caller): Extension<Caller>,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    let job = load_job(&st, caller, &id).await?;
    let db = st.db.clone();
    let extensions = blocking(move || Ok(db.extensions(job.id)?)).await?;
    let body = bodies::ExtensionList::new(job.id, job.samples_total, extensions);
    Ok(Json(bodies::to_json(&body)).into_response())
}
