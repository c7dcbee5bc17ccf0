//! The HTTP layer: routes, JSON shapes and status codes. Handlers validate, then call the
//! store or the runner on blocking threads; nothing here computes.

mod cache;
pub mod error;
mod etag;
mod extend;
mod external;
pub mod guard;
mod jobs;
mod models;
pub mod openapi;
pub mod ui;
mod workers;

use std::collections::HashMap;
use std::sync::Arc;
use std::time::Duration;

use axum::Router;
use axum::body::Bytes;
use axum::extract::{DefaultBodyLimit, FromRequest, Request};
use axum::http::{HeaderValue, Method, StatusCode, header};
use serde::Deserialize;
use serde::de::DeserializeOwned;
use tower_http::cors::{AllowOrigin, CorsLayer};
use tower_http::timeout::TimeoutLayer;
use tower_http::trace::TraceLayer;

pub use error::ApiError;
pub use guard::{Caller, RateLimiter};

use crate::runner::RunnerHandle;
use crate::runner::spec::Limits;
use crate::store::Db;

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
    /// Job limits.
    pub limits: Limits,
    /// Most unfinished jobs per team.
    pub max_queued_jobs: i64,
    /// Whether requests without a key are served while no team exists (loopback or --insecure).
    pub open_mode_allowed: bool,
    /// Per-key rate limiter.
    pub rate: Arc<RateLimiter>,
    /// Simulator commands of the configuration file.
    pub simulators: crate::runner::command::Simulators,
    /// Served bodies of stored results while nothing is written.
    pub results: Arc<cache::ResultCache>,
    /// The NATS dispatcher of a server started with `--nats`.
    pub dist: Option<Arc<crate::dist::dispatch::Dispatcher>>,
}

/// HTTP settings that shape the router.
#[derive(Debug, Clone, Default)]
pub struct HttpSettings {
    /// Largest accepted request body.
    pub max_body_bytes: usize,
    /// Origins allowed by CORS (empty: same origin only).
    pub cors_origins: Vec<String>,
}

/// Declares the API's routes once: `ROUTES` (every routed (method, path), in openapi.yaml's
/// path syntax, which axum 0.8 shares), `OPERATIONS` (each route's operation, from
/// `openapi::operations`, which `openapi::document` makes the document's paths of) and
/// `api_routes`, which mounts exactly those on the router. So a route cannot be routed without
/// being documented, nor documented without being routed.
macro_rules! api_routes {
    ($($method:ident $path:literal ($operation:ident) => $handler:expr),* $(,)?) => {
        /// Every routed (method, path) of the API, in openapi.yaml's path syntax.
        pub const ROUTES: &[(&str, &str)] = &[$((stringify!($method), $path)),*];

        /// Every route's operation, in `ROUTES`' order.
        pub(crate) const OPERATIONS: &[(&str, &str, fn() -> openapi::Operation)] =
            &[$((stringify!($method), $path, openapi::operations::$operation)),*];

        fn api_routes(router: Router<AppState>) -> Router<AppState> {
            router$(.route($path, axum::routing::$method($handler)))*
        }
    };
}

api_routes! {
    get "/healthz" (healthz) => || async { axum::Json(crate::runner::bodies::Health::OK) },
    get "/readyz" (readyz) => models::readyz,
    get "/v1/models" (list_models) => models::list,
    get "/v1/models/{name}" (get_model) => models::one,
    post "/v1/models/{name}/simulate" (simulate_model) => models::simulate,
    get "/v1/jobs" (list_jobs) => jobs::list,
    post "/v1/jobs" (create_job) => jobs::create,
    get "/v1/jobs/{id}" (get_job) => jobs::get_one,
    delete "/v1/jobs/{id}" (delete_job) => jobs::delete,
    post "/v1/jobs/{id}/cancel" (cancel_job) => jobs::cancel,
    post "/v1/jobs/{id}/extend" (extend_job) => extend::extend_job,
    get "/v1/jobs/{id}/extensions" (list_extensions) => extend::list_extensions,
    get "/v1/jobs/{id}/samples" (list_samples) => jobs::samples,
    post "/v1/jobs/{id}/samples/{idx}/responses" (post_sample_responses) => external::post_sample,
    post "/v1/jobs/{id}/samples/{idx}/fail" (fail_sample) => external::fail_sample,
    post "/v1/jobs/{id}/responses" (post_responses) => external::post_many,
    get "/v1/jobs/{id}/surrogates" (list_surrogates) => jobs::surrogates,
    get "/v1/jobs/{id}/recommendations" (list_recommendations) => jobs::recommendations,
    get "/v1/jobs/{id}/pareto" (get_pareto) => jobs::pareto,
    get "/v1/workers" (list_workers) => workers::list,
}

/// The router with all middleware.
pub fn router(state: AppState, settings: &HttpSettings) -> Router {
    let max_body = settings.max_body_bytes;
    let mut app = api_routes(Router::new())
        .fallback(|| async { ApiError::NotFound("no such route; see openapi.yaml".into()) })
        .method_not_allowed_fallback(|| async { ApiError::MethodNotAllowed })
        .layer(axum::middleware::from_fn_with_state(
            state.clone(),
            guard::authenticate,
        ))
        .layer(axum::Extension(BodyLimit(max_body)))
        .layer(DefaultBodyLimit::max(max_body))
        .layer(TimeoutLayer::with_status_code(
            StatusCode::REQUEST_TIMEOUT,
            REQUEST_TIMEOUT,
        ));
    if !settings.cors_origins.is_empty() {
        let origins: Vec<HeaderValue> = settings
            .cors_origins
            .iter()
            .filter_map(|o| o.parse().ok())
            .collect();
        app = app.layer(
            CorsLayer::new()
                .allow_origin(AllowOrigin::list(origins))
                .allow_methods([Method::GET, Method::POST, Method::DELETE])
                .allow_headers([
                    header::AUTHORIZATION,
                    header::CONTENT_TYPE,
                    header::HeaderName::from_static("idempotency-key"),
                ])
                .expose_headers([
                    header::LOCATION,
                    header::RETRY_AFTER,
                    header::HeaderName::from_static("idempotent-replayed"),
                ]),
        );
    }
    // The browser pages and their assets sit beside the API, outside authentication (the
    // page asks for a key when the API answers 401); JSON is compressed when asked.
    app.merge(ui::router())
        .layer(
            tower_http::compression::CompressionLayer::new()
                .gzip(true)
                .br(true),
        )
        .layer(axum::middleware::from_fn(guard::security_headers))
        .layer(TraceLayer::new_for_http())
        .with_state(state)
}

/// The configured body limit, for error messages.
#[derive(Debug, Clone, Copy)]
pub struct BodyLimit(pub usize);

/// Parses a JSON body into a value (400 for bad syntax or trailing data).
pub fn parse_value(bytes: &[u8]) -> Result<serde_json::Value, ApiError> {
    let de = &mut serde_json::Deserializer::from_slice(bytes);
    let v = serde_json::Value::deserialize(&mut *de).map_err(|e| ApiError::BadRequest {
        detail: format!("malformed JSON: {e}"),
        field: None,
    })?;
    de.end().map_err(|e| ApiError::BadRequest {
        detail: format!("malformed JSON: {e}"),
        field: None,
    })?;
    Ok(v)
}

/// Converts a parsed body to `T`, naming the path of the failing field (422).
pub fn from_value<T: DeserializeOwned>(v: serde_json::Value) -> Result<T, ApiError> {
    crate::runner::spec::read_body(v).map_err(|e| ApiError::Unprocessable {
        field: (e.field != ".").then_some(e.field),
        detail: e.message,
    })
}

/// The raw body, with a problem+json 413 beyond the limit.
pub struct RawBody(pub Bytes);

impl<S: Send + Sync> FromRequest<S> for RawBody {
    type Rejection = ApiError;

    async fn from_request(req: Request, state: &S) -> Result<Self, Self::Rejection> {
        let limit = req.extensions().get::<BodyLimit>().map_or(0, |b| b.0);
        Bytes::from_request(req, state)
            .await
            .map(RawBody)
            .map_err(|e| {
                if e.status() == StatusCode::PAYLOAD_TOO_LARGE {
                    ApiError::PayloadTooLarge(format!(
                        "request bodies are limited to {limit} bytes"
                    ))
                } else {
                    ApiError::BadRequest {
                        detail: e.body_text(),
                        field: None,
                    }
                }
            })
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

#[cfg(test)]
mod tests {
    /// Every API route is mounted by `api_routes!`, so it is in `ROUTES`, which the contract
    /// test holds to openapi.yaml: no other `.route(` (nor `.route_service(`, `.nest(`,
    /// `.nest_service(`) in http/ but the browser pages' own.
    #[test]
    fn api_routes_are_mounted_only_from_the_routes_table() {
        let mut tables = 0;
        for path in http_sources() {
            let name = path.file_name().unwrap().to_str().unwrap().to_string();
            let text = std::fs::read_to_string(&path).unwrap();
            for (n, line) in text.lines().enumerate() {
                let code = line.split("//").next().unwrap_or("");
                // Split so that this test does not name them.
                let mounts = [
                    concat!(".ro", "ute("),
                    concat!(".ro", "ute_service("),
                    concat!(".ne", "st("),
                    concat!(".ne", "st_service("),
                ]
                .iter()
                .any(|m| code.contains(m));
                if !mounts {
                    continue;
                }
                let table = name == "mod.rs" && code.contains("$path");
                let page = name == "ui.rs"
                    && !["\"/v1", "healthz", "readyz"]
                        .iter()
                        .any(|p| code.contains(p));
                assert!(table || page, "{name}:{}: {line}", n + 1);
                tables += usize::from(table);
            }
        }
        assert_eq!(tables, 1);
    }

    /// ARCHITECTURE.md: http reaches the numerics and the database only through runner and
    /// store (a tidy check in the manner of rust-analyzer's `tidy.rs`).
    #[test]
    fn http_reaches_numerics_and_sql_only_through_runner_and_store() {
        let mut checked = Vec::new();
        for path in http_sources() {
            let text = std::fs::read_to_string(&path).unwrap();
            for (n, line) in text.lines().enumerate() {
                let code = line.split("//").next().unwrap_or("");
                // Split so that this file does not name them; `crate::{core, ..}` too.
                let banned = [concat!("crate::", "core"), concat!("rus", "qlite")];
                let grouped = code.contains("crate::{")
                    && code
                        .split(['{', ',', '}'])
                        .any(|p| p.trim().starts_with("core"));
                assert!(
                    !grouped && !banned.iter().any(|b| code.contains(b)),
                    "{}:{}: {line}",
                    path.display(),
                    n + 1
                );
            }
            checked.push(path);
        }
        assert!(checked.len() >= 14, "{checked:?}");
        assert!(
            checked.iter().any(|p| p.ends_with("openapi/operations.rs")),
            "{checked:?}"
        );
    }

    /// Every `.rs` file under `src/http/`, its subfolders (`openapi/`) included.
    fn http_sources() -> Vec<std::path::PathBuf> {
        let mut dirs = vec![std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src/http")];
        let mut files = Vec::new();
        while let Some(dir) = dirs.pop() {
            for entry in std::fs::read_dir(&dir).unwrap() {
                let path = entry.unwrap().path();
                if path.is_dir() {
                    dirs.push(path);
                } else if path.extension().is_some_and(|e| e == "rs") {
                    files.push(path);
                }
            }
        }
        files.sort();
        files
    }
}
