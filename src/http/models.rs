//! `GET /v1/models`, `GET /v1/models/{name}`, `GET /readyz`.

use axum::Json;
use axum::extract::{Path, State};
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use serde_json::{Value, json};

use super::{ApiError, AppState, blocking};
use crate::core::score::{Sense, Term};
use crate::core::sim::{ModelInfo, ScenarioInfo, SettingKind, find_model, models};
use crate::core::study::paper_ratios;

fn terms(t: &[Term]) -> Value {
    Value::Array(t.iter().map(|t| json!({"response": t.response, "weight": t.weight, "sense": if t.sense == Sense::Maximize { "maximize" } else { "minimize" }})).collect())
}

fn responses_json(s: &ScenarioInfo) -> Value {
    Value::Array(
        s.responses
            .iter()
            .map(|r| json!({"name": r.name, "unit": r.unit, "description": r.description}))
            .collect(),
    )
}

fn objectives_json(s: &ScenarioInfo) -> Value {
    json!({"handling": terms(&s.default_objectives.handling), "comfort": terms(&s.default_objectives.comfort)})
}

fn scenario_json(s: &ScenarioInfo) -> Value {
    json!({
        "name": s.name,
        "description": s.description,
        "settings": s.settings.iter().map(|x| match &x.kind {
            SettingKind::Number { default, min_allowed, max_allowed } => json!({
                "name": x.name, "unit": x.unit, "description": x.description, "kind": "number",
                "default": default, "min_allowed": min_allowed, "max_allowed": max_allowed,
            }),
            SettingKind::Choice { options, default } => json!({
                "name": x.name, "description": x.description, "kind": "choice",
                "options": options, "default": options[*default],
            }),
        }).collect::<Vec<_>>(),
        "responses": responses_json(s),
        "default_objectives": objectives_json(s),
    })
}

fn model_json(m: &ModelInfo) -> Value {
    json!({
        "name": m.name,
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
        "scenarios": m.scenarios.iter().map(scenario_json).collect::<Vec<_>>(),
        // The default scenario's responses and objectives, as before scenarios existed.
        "responses": responses_json(m.default_scenario()),
        "default_objectives": objectives_json(m.default_scenario()),
        "default_ratios": paper_ratios().iter().map(|r| json!({"handling": r.handling, "comfort": r.comfort})).collect::<Vec<_>>(),
    })
}

pub async fn list() -> Json<Value> {
    Json(json!({"models": models().iter().map(|m| model_json(m.info())).collect::<Vec<_>>()}))
}

pub async fn one(Path(name): Path<String>) -> Result<Json<Value>, ApiError> {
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
