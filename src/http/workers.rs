//! `GET /v1/workers`: the workers connected over NATS and the queue of tasks (docs/SCALING.md).

use axum::Json;
use axum::extract::State;
use serde_json::{Value, json};

use super::{ApiError, AppState};

/// Connected workers, queue depth per model and recent publish-to-stored latency; without
/// `--nats`, `"nats": false` and nothing queued (samples are evaluated in-process).
pub async fn list(State(st): State<AppState>) -> Result<Json<Value>, ApiError> {
    Ok(Json(match &st.dist {
        Some(d) => d.workers_view().await,
        None => json!({
            "nats": false,
            "workers": [],
            "queue": {"pending": 0, "in_flight": 0, "by_model": []},
            "results_stored": 0,
            "duplicates_dropped": 0,
            "publish_to_stored": {"results": 0, "p50_ms": null, "p99_ms": null, "overhead_p50_ms": null, "overhead_p99_ms": null},
        }),
    }))
}
