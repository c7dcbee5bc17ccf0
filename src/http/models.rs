//! `GET /v1/models`, `GET /v1/models/{name}`, `GET /readyz`.

use axum::Json;
use axum::extract::{Path, State};
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use serde_json::{Value, json};

use super::{ApiError, AppState, blocking};
use crate::core::score::{Sense, Term};
use crate::core::sim::{ModelInfo, find_model, models};
use crate::core::study::paper_ratios;
use crate::runner::command::SimulatorDef;

fn terms(t: &[Term]) -> Value {
    Value::Array(t.iter().map(|t| json!({"response": t.response, "weight": t.weight, "sense": if t.sense == Sense::Maximize { "maximize" } else { "minimize" }})).collect())
}

fn model_json(m: &ModelInfo) -> Value {
    json!({
        "name": m.name,
        "kind": "builtin",
        "title": m.title,
        "source": m.source,
        "parameters": m.parameters.iter().map(|p| json!({
            "name": p.name, "unit": p.unit, "description": p.description,
            "default_low": p.default_low, "default_high": p.default_high, "nominal": p.nominal,
            "min_allowed": p.min_allowed, "max_allowed": p.max_allowed,
        })).collect::<Vec<_>>(),
        "vehicle": m.vehicle.iter().map(|v| json!({
            "name": v.name, "unit": v.unit, "description": v.description, "default": v.default,
            "min_allowed": v.min_allowed, "max_allowed": v.max_allowed,
        })).collect::<Vec<_>>(),
        "responses": m.responses.iter().map(|r| json!({"name": r.name, "unit": r.unit, "description": r.description})).collect::<Vec<_>>(),
        "default_objectives": {"handling": terms(&m.default_objectives.handling), "comfort": terms(&m.default_objectives.comfort)},
        "default_ratios": paper_ratios().iter().map(|r| json!({"handling": r.handling, "comfort": r.comfort})).collect::<Vec<_>>(),
    })
}

/// A simulator command of the configuration file, shaped like a built-in model. The command
/// line, working directory and environment are never shown.
fn command_json(d: &SimulatorDef) -> Value {
    let objectives = d.default_objectives.as_ref().map(|o| {
        let t = |terms: &[crate::runner::spec::TermSpec]| {
            terms
                .iter()
                .map(|t| json!({"response": t.response, "weight": t.weight, "sense": t.sense}))
                .collect::<Vec<_>>()
        };
        json!({"handling": t(&o.handling), "comfort": t(&o.comfort)})
    });
    json!({
        "name": d.name,
        "kind": "command",
        "title": d.title,
        "source": "simulator command registered in the server's configuration file",
        "parameters": d.parameters.iter().map(|p| {
            let mut v = json!({
                "name": p.spec.name, "unit": p.spec.unit, "description": "",
                "default_low": p.spec.low, "default_high": p.spec.high, "nominal": p.nominal,
                "min_allowed": p.spec.low, "max_allowed": p.spec.high, "scale": p.spec.scale,
            });
            if let Some(l) = &p.spec.levels {
                v["levels"] = json!(l);
            }
            v
        }).collect::<Vec<_>>(),
        "vehicle": [],
        "responses": d.responses.iter().map(|r| json!({"name": r.name, "unit": r.unit, "description": ""})).collect::<Vec<_>>(),
        "default_objectives": objectives,
        "default_ratios": paper_ratios().iter().map(|r| json!({"handling": r.handling, "comfort": r.comfort})).collect::<Vec<_>>(),
        "timeout_s": d.timeout_s,
        "concurrency": d.concurrency,
    })
}

pub async fn list(State(st): State<AppState>) -> Json<Value> {
    let builtin = models().iter().map(|m| model_json(m.info()));
    let commands = st.simulators.defs().into_iter().map(command_json);
    Json(json!({"models": builtin.chain(commands).collect::<Vec<_>>()}))
}

pub async fn one(
    State(st): State<AppState>,
    Path(name): Path<String>,
) -> Result<Json<Value>, ApiError> {
    if let Some(s) = st.simulators.find(&name) {
        return Ok(Json(command_json(&s.def)));
    }
    find_model(&name)
        .map(|m| Json(model_json(m.info())))
        .ok_or_else(|| ApiError::NotFound(format!("no model named '{name}'")))
}

pub async fn readyz(State(st): State<AppState>) -> Response {
    let db = st.db.clone();
    let db_ok = blocking(move || db.ping().map_err(ApiError::from))
        .await
        .is_ok();
    let runner_ok = st.runner.is_running();
    let status = if db_ok && runner_ok {
        StatusCode::OK
    } else {
        StatusCode::SERVICE_UNAVAILABLE
    };
    (
        status,
        Json(json!({"database": db_ok, "runner": runner_ok})),
    )
        .into_response()
}
