//! The HTTP layer: routes, JSON shapes and status codes. Handlers validate, then call the
//! store or the runner on blocking threads; nothing here computes.

pub mod error;
mod jobs;
mod models;

use std::collections::HashMap;
use std::sync::Arc;
use std::time::Duration;

use axum::Router;
use axum::body::Bytes;
use axum::extract::{DefaultBodyLimit, FromRequest, Request};
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use serde::de::DeserializeOwned;
use tower_http::timeout::TimeoutLayer;
use tower_http::trace::TraceLayer;

pub use error::ApiError;

use crate::runner::RunnerHandle;
use crate::store::Db;

/// Largest accepted request body.
pub const MAX_BODY_BYTES: usize = 256 * 1024;
/// Requests taking longer are answered 408 (and cannot hold up shutdown).
pub const REQUEST_TIMEOUT: Duration = Duration::from_secs(60);

/// Shared state of the handlers.
#[derive(Clone)]
pub struct AppState {
    /// The store.
    pub db: Db,
    /// Queue of the job runner.
    pub runner: RunnerHandle,
    /// Seed source for jobs that give none.
    pub fresh_seed: Arc<dyn Fn() -> u64 + Send + Sync>,
}

/// Every routed (method, path), in openapi.yaml's path syntax; the contract test checks that
/// this list, the router and openapi.yaml agree.
pub const ROUTES: &[(&str, &str)] = &[
    ("get", "/healthz"),
    ("get", "/readyz"),
    ("get", "/v1/models"),
    ("get", "/v1/models/{name}"),
    ("get", "/v1/jobs"),
    ("post", "/v1/jobs"),
    ("get", "/v1/jobs/{id}"),
    ("delete", "/v1/jobs/{id}"),
    ("post", "/v1/jobs/{id}/cancel"),
    ("get", "/v1/jobs/{id}/samples"),
    ("get", "/v1/jobs/{id}/surrogates"),
    ("get", "/v1/jobs/{id}/recommendations"),
    ("get", "/v1/jobs/{id}/pareto"),
];

/// The router with all middleware.
pub fn router(state: AppState) -> Router {
    Router::new()
        .route(
            "/healthz",
            get(|| async { axum::Json(serde_json::json!({"status": "ok"})) }),
        )
        .route("/readyz", get(models::readyz))
        .route("/v1/models", get(models::list))
        .route("/v1/models/{name}", get(models::one))
        .route("/v1/jobs", get(jobs::list).post(jobs::create))
        .route("/v1/jobs/{id}", get(jobs::get_one).delete(jobs::delete))
        .route("/v1/jobs/{id}/cancel", post(jobs::cancel))
        .route("/v1/jobs/{id}/samples", get(jobs::samples))
        .route("/v1/jobs/{id}/surrogates", get(jobs::surrogates))
        .route("/v1/jobs/{id}/recommendations", get(jobs::recommendations))
        .route("/v1/jobs/{id}/pareto", get(jobs::pareto))
        .fallback(|| async { ApiError::NotFound("no such route; see openapi.yaml".into()) })
        .method_not_allowed_fallback(|| async { method_not_allowed() })
        .layer(DefaultBodyLimit::max(MAX_BODY_BYTES))
        .layer(TimeoutLayer::with_status_code(
            StatusCode::REQUEST_TIMEOUT,
            REQUEST_TIMEOUT,
        ))
        .layer(TraceLayer::new_for_http())
        .with_state(state)
}

fn method_not_allowed() -> Response {
    let mut r = ApiError::BadRequest {
        detail: "method not allowed on this path; see openapi.yaml".into(),
        field: None,
    }
    .into_response();
    *r.status_mut() = StatusCode::METHOD_NOT_ALLOWED;
    if let Ok(v) = serde_json::to_string(
        &serde_json::json!({"type": "about:blank", "title": "Method not allowed", "status": 405, "detail": "method not allowed on this path; see openapi.yaml"}),
    ) {
        *r.body_mut() = axum::body::Body::from(v);
    }
    r
}

/// A JSON body parsed with the path of the failing field in the error.
pub struct AppJson<T>(pub T);

impl<S: Send + Sync, T: DeserializeOwned> FromRequest<S> for AppJson<T> {
    type Rejection = ApiError;

    async fn from_request(req: Request, state: &S) -> Result<Self, Self::Rejection> {
        let bytes = Bytes::from_request(req, state).await.map_err(|e| {
            if e.status() == StatusCode::PAYLOAD_TOO_LARGE {
                ApiError::PayloadTooLarge(format!(
                    "request bodies are limited to {MAX_BODY_BYTES} bytes"
                ))
            } else {
                ApiError::BadRequest {
                    detail: e.body_text(),
                    field: None,
                }
            }
        })?;
        let de = &mut serde_json::Deserializer::from_slice(&bytes);
        match serde_path_to_error::deserialize(&mut *de) {
            Ok(v) => match de.end() {
                Ok(()) => Ok(AppJson(v)),
                Err(e) => Err(ApiError::BadRequest {
                    detail: format!("malformed JSON: {e}"),
                    field: None,
                }),
            },
            Err(e) => {
                let path = e.path().to_string();
                let inner = e.into_inner();
                let field = if path == "." { None } else { Some(path) };
                if inner.is_data() {
                    Err(ApiError::Unprocessable {
                        detail: inner.to_string(),
                        field,
                    })
                } else {
                    Err(ApiError::BadRequest {
                        detail: format!("malformed JSON: {inner}"),
                        field,
                    })
                }
            }
        }
    }
}

/// Rejects query parameters other than `allowed`.
pub fn check_query(q: &HashMap<String, String>, allowed: &[&str]) -> Result<(), ApiError> {
    for k in q.keys() {
        if !allowed.contains(&k.as_str()) {
            return Err(ApiError::BadRequest {
                detail: format!(
                    "unknown query parameter '{k}'; allowed: {}",
                    allowed.join(", ")
                ),
                field: Some(k.clone()),
            });
        }
    }
    Ok(())
}

/// Runs blocking store or runner work off the async runtime.
pub async fn blocking<T, F>(f: F) -> Result<T, ApiError>
where
    F: FnOnce() -> Result<T, ApiError> + Send + 'static,
    T: Send + 'static,
{
    tokio::task::spawn_blocking(f)
        .await
        .map_err(|e| ApiError::Internal(format!("blocking task failed: {e}")))?
}

/// A `201/202`-style JSON response.
pub fn json_status(status: StatusCode, v: serde_json::Value) -> Response {
    (status, axum::Json(v)).into_response()
}
