//! `ApiError`: the only place that maps failures to status codes, as RFC 9457
//! `application/problem+json` bodies naming the offending field.

use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};

use crate::runner::RunError;
use crate::runner::spec::FieldError;
use crate::store::StoreError;

/// An error answered to the client.
#[derive(Debug)]
pub enum ApiError {
    /// 400: malformed request (bad JSON syntax, bad query).
    BadRequest {
        detail: String,
        field: Option<String>,
    },
    /// 401: missing, malformed, unknown or revoked API key.
    Unauthorized(String),
    /// 404.
    NotFound(String),
    /// 409: the resource is not in a state that allows this.
    Conflict(String),
    /// 409 naming the request field that addresses the resource.
    ConflictAt { detail: String, field: String },
    /// 413: body too large.
    PayloadTooLarge(String),
    /// 405: the path exists, the method does not.
    MethodNotAllowed,
    /// 415: a body in a format the route does not read.
    UnsupportedMediaType(String),
    /// 422: well-formed but invalid values.
    Unprocessable {
        detail: String,
        field: Option<String>,
    },
    /// 429 with `Retry-After` seconds.
    TooManyRequests { detail: String, retry_after_s: u64 },
    /// 503 from `/readyz`: which part is down, as the `Readiness` body (not problem+json:
    /// probes read the two flags).
    NotReady { database: bool, runner: bool },
    /// 503 with `Retry-After`: the database cannot be written now (read-only, I/O error).
    Unavailable(String),
    /// 507: the database cannot grow (disk or configured limit full).
    InsufficientStorage(String),
    /// 500: logged, never shown.
    Internal(String),
}

impl ApiError {
    /// 422 for a field.
    pub fn field(e: FieldError) -> Self {
        ApiError::Unprocessable {
            detail: e.message,
            field: Some(e.field),
        }
    }
}

impl From<StoreError> for ApiError {
    fn from(e: StoreError) -> Self {
        match e {
            StoreError::NotFound => ApiError::NotFound("no such resource".into()),
            StoreError::Conflict(m) => ApiError::Conflict(m),
            StoreError::IdempotencyMismatch(_) => ApiError::Unprocessable {
                detail: e.to_string(),
                field: Some("Idempotency-Key".into()),
            },
            StoreError::QueueFull(_) => ApiError::TooManyRequests {
                detail: e.to_string(),
                retry_after_s: 10,
            },
            ref full if full.is_full() => {
                tracing::error!(error = %full, "database full");
                ApiError::InsufficientStorage(
                    "the database is full (disk or --max-db-bytes); nothing was stored".into(),
                )
            }
            ref other if other.is_storage() => {
                tracing::error!(error = %other, "storage unavailable");
                ApiError::Unavailable(
                    "the database cannot be written at the moment; nothing was stored, retry later"
                        .into(),
                )
            }
            other => ApiError::Internal(other.to_string()),
        }
    }
}

impl From<RunError> for ApiError {
    fn from(e: RunError) -> Self {
        match e {
            RunError::Store(s) => s.into(),
            RunError::NotReady(m) => ApiError::Conflict(m),
            // The job is kept as stored (nothing is changed or lost); the client learns which
            // job and field this sprung cannot read instead of a bare 500.
            e @ RunError::StoredSpec { .. } => {
                tracing::error!(error = %e, "stored job unreadable");
                ApiError::Conflict(e.to_string())
            }
            RunError::Field(f) => ApiError::field(f),
            RunError::NotFound(m) => ApiError::NotFound(m),
            RunError::Conflict {
                detail,
                field: None,
            } => ApiError::Conflict(detail),
            RunError::Conflict {
                detail,
                field: Some(field),
            } => ApiError::ConflictAt { detail, field },
            other => ApiError::Internal(other.to_string()),
        }
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let mut retry_after = None;
        let mut authenticate = false;
        let (status, title, detail, field) = match self {
            ApiError::BadRequest { detail, field } => {
                (StatusCode::BAD_REQUEST, "Bad request", detail, field)
            }
            ApiError::Unauthorized(d) => {
                authenticate = true;
                (StatusCode::UNAUTHORIZED, "Unauthorized", d, None)
            }
            ApiError::NotFound(d) => (StatusCode::NOT_FOUND, "Not found", d, None),
            ApiError::Conflict(d) => (StatusCode::CONFLICT, "Conflict", d, None),
            ApiError::ConflictAt { detail, field } => {
                (StatusCode::CONFLICT, "Conflict", detail, Some(field))
            }
            ApiError::MethodNotAllowed => (
                StatusCode::METHOD_NOT_ALLOWED,
                "Method not allowed",
                "method not allowed on this path; see openapi.yaml".to_string(),
                None,
            ),
            ApiError::NotReady { database, runner } => {
                return (
                    StatusCode::SERVICE_UNAVAILABLE,
                    axum::Json(crate::runner::bodies::Readiness { database, runner }),
                )
                    .into_response();
            }
            ApiError::UnsupportedMediaType(d) => (
                StatusCode::UNSUPPORTED_MEDIA_TYPE,
                "Unsupported media type",
                d,
                Some("Content-Type".to_string()),
            ),
            ApiError::PayloadTooLarge(d) => {
                (StatusCode::PAYLOAD_TOO_LARGE, "Payload too large", d, None)
            }
            ApiError::Unprocessable { detail, field } => (
                StatusCode::UNPROCESSABLE_ENTITY,
                "Invalid request",
                detail,
                field,
            ),
            ApiError::TooManyRequests {
                detail,
                retry_after_s,
            } => {
                retry_after = Some(retry_after_s);
                (
                    StatusCode::TOO_MANY_REQUESTS,
                    "Too many requests",
                    detail,
                    None,
                )
            }
            ApiError::Unavailable(d) => {
                retry_after = Some(5);
                (
                    StatusCode::SERVICE_UNAVAILABLE,
                    "Service unavailable",
                    d,
                    None,
                )
            }
            ApiError::InsufficientStorage(d) => (
                StatusCode::INSUFFICIENT_STORAGE,
                "Insufficient storage",
                d,
                None,
            ),
            ApiError::Internal(d) => {
                tracing::error!(error = %d, "internal error");
                (
                    StatusCode::INTERNAL_SERVER_ERROR,
                    "Internal error",
                    "the server could not complete the request; see its log".to_string(),
                    None,
                )
            }
        };
        problem(
            status,
            title,
            &detail,
            field.as_deref(),
            retry_after,
            authenticate,
        )
    }
}

/// A problem+json response.
fn problem(
    status: StatusCode,
    title: &'static str,
    detail: &str,
    field: Option<&str>,
    retry_after_s: Option<u64>,
    authenticate: bool,
) -> Response {
    let body = crate::runner::bodies::Problem::new(
        status.as_u16(),
        title,
        detail.to_string(),
        field.map(str::to_string),
    );
    let mut resp = (status, crate::runner::bodies::bytes(&body)).into_response();
    let h = resp.headers_mut();
    h.insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static("application/problem+json"),
    );
    if let Some(s) = retry_after_s {
        h.insert(header::RETRY_AFTER, HeaderValue::from(s));
    }
    if authenticate {
        h.insert(
            header::WWW_AUTHENTICATE,
            HeaderValue::from_static("Bearer realm=\"sprung\""),
        );
    }
    resp
}
