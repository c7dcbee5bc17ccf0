//! `GET /v1/models`, `GET /v1/models/{name}`, `GET /readyz`.

use axum::Json;
use axum::extract::{Path, State};
use serde_json::Value;

use super::{ApiError, AppState, RawBody, blocking, from_value, parse_value};
use crate::runner::bodies::{self, Readiness};
use crate::runner::catalogue;
use crate::runner::spec::{FieldError, SimulateRequest};

pub async fn list(State(st): State<AppState>) -> Json<Value> {
    Json(bodies::to_json(&catalogue::all_models(&st.simulators)))
}

pub async fn one(
    State(st): State<AppState>,
    Path(name): Path<String>,
) -> Result<Json<Value>, ApiError> {
    catalogue::one_model(&st.simulators, &name)
        .map(|m| Json(bodies::to_json(&m)))
        .ok_or_else(|| ApiError::NotFound(format!("no model named '{name}'")))
}

/// `POST /v1/models/{name}/simulate`: one run of a built-in model at given parameters, with
/// its responses in their units and, when asked, its traces.
pub async fn simulate(
    State(st): State<AppState>,
    Path(name): Path<String>,
    RawBody(body): RawBody,
) -> Result<Json<Value>, ApiError> {
    if st.simulators.find(&name).is_some() {
        // A command may take its whole timeout and holds a process slot of the jobs; it runs
        // inside jobs only.
        return Err(ApiError::NotFound(format!(
            "'{name}' is a simulator command: single runs are for built-in models; submit a job with \"model\": \"{name}\" to run it"
        )));
    }
    let model = catalogue::builtin(&name)
        .ok_or_else(|| ApiError::NotFound(format!("no model named '{name}'")))?;
    let value = parse_value(&body)?;
    for p in ["/scenario_settings", "/parameters", "/vehicle"] {
        match value.pointer(p) {
            None | Some(Value::Null) | Some(Value::Object(_)) => {}
            Some(_) => {
                return Err(ApiError::field(FieldError {
                    field: p.trim_start_matches('/').into(),
                    message: "must be a JSON object".into(),
                }));
            }
        }
    }
    let req: SimulateRequest = from_value(value)?;
    let input = req.validate(model).map_err(ApiError::field)?;
    blocking(move || {
        catalogue::simulate(&input)
            .map(|r| Json(bodies::to_json(&r)))
            .map_err(|e| ApiError::Unprocessable {
                detail: format!("the simulation failed: {e}"),
                field: None,
            })
    })
    .await
}

pub async fn readyz(State(st): State<AppState>) -> Result<Json<Readiness>, ApiError> {
    let db = st.db.clone();
    let database = blocking(move || db.ping().map_err(ApiError::from))
        .await
        .is_ok();
    let runner = st.runner.is_running();
    if database && runner {
        Ok(Json(Readiness { database, runner }))
    } else {
        Err(ApiError::NotReady { database, runner })
    }
}
