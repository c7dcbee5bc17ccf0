//! `GET /v1/workers`: the workers connected over NATS and the queue of tasks (docs/SCALING.md).

use axum::Json;
use axum::extract::State;

use super::{ApiError, AppState};
use crate::runner::bodies::Workers;

/// Connected workers, queue depth per model and recent publish-to-stored latency; without
/// `--nats`, `"nats": false` and nothing queued (samples are evaluated in-process).
pub async fn list(State(st): State<AppState>) -> Result<Json<serde_json::Value>, ApiError> {
    let body = match &st.dist {
        Some(d) => d.workers_view().await,
        None => Workers::in_process(),
    };
    Ok(Json(crate::runner::bodies::to_json(&body)))
}
