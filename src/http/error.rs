//! `ApiError`: the only place that maps failures to status codes, as RFC 9457
//! `application/problem+json` bodies naming the offending field.

use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde_json::json;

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
    /// 404.
    NotFound(String),
    /// 409: the resource is not in a state that allows this.
    Conflict(String),
    /// 413: body too large.
    PayloadTooLarge(String),
    /// 422: well-formed but invalid values.
    Unprocessable {
        detail: String,
        field: Option<String>,
    },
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
            other => ApiError::Internal(other.to_string()),
        }
    }
}

impl From<RunError> for ApiError {
    fn from(e: RunError) -> Self {
        match e {
            RunError::Store(s) => s.into(),
            RunError::NotReady(m) => ApiError::Conflict(m),
            RunError::Field(f) => ApiError::field(f),
            other => ApiError::Internal(other.to_string()),
        }
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let (status, title, detail, field) = match self {
            ApiError::BadRequest { detail, field } => {
                (StatusCode::BAD_REQUEST, "Bad request", detail, field)
            }
            ApiError::NotFound(d) => (StatusCode::NOT_FOUND, "Not found", d, None),
            ApiError::Conflict(d) => (StatusCode::CONFLICT, "Conflict", d, None),
            ApiError::PayloadTooLarge(d) => {
                (StatusCode::PAYLOAD_TOO_LARGE, "Payload too large", d, None)
            }
            ApiError::Unprocessable { detail, field } => (
                StatusCode::UNPROCESSABLE_ENTITY,
                "Invalid request",
                detail,
                field,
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
        let mut body = json!({"type": "about:blank", "title": title, "status": status.as_u16(), "detail": detail});
        if let Some(f) = field {
            body["field"] = json!(f);
        }
        let mut resp = (status, body.to_string()).into_response();
        resp.headers_mut().insert(
            header::CONTENT_TYPE,
            HeaderValue::from_static("application/problem+json"),
        );
        resp
    }
}
