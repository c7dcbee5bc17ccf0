//! `GET /v1/models`, `GET /v1/models/{name}`, `GET /readyz`.

use axum::Json;
use axum::extract::{Path, State};
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use serde_json::{Value, json};

use super::{ApiError, AppState, RawBody, blocking, from_value, parse_value};
use crate::core::score::{Sense, Term};
use crate::core::sim::{ModelInfo, ScenarioInfo, SettingKind, find_model, models};
use crate::core::study::paper_ratios;
use crate::runner::command::SimulatorDef;
use crate::runner::spec::{FieldError, SimulateRequest};
use crate::runner::studies::paper_studies;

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
            SettingKind::Series { x: xs, y: ys, x_allowed, y_allowed, max_points, default } => json!({
                "name": x.name, "description": x.description, "kind": "series",
                "x": {"name": xs.0, "unit": xs.1, "min_allowed": x_allowed.0, "max_allowed": x_allowed.1},
                "y": {"name": ys.0, "unit": ys.1, "min_allowed": y_allowed.0, "max_allowed": y_allowed.1},
                "max_points": max_points,
                "default": {"x": default.0, "y": default.1},
            }),
        }).collect::<Vec<_>>(),
        "responses": responses_json(s),
        "default_objectives": objectives_json(s),
    })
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
        "scenarios": m.scenarios.iter().map(scenario_json).collect::<Vec<_>>(),
        // The default scenario's responses and objectives, as before scenarios existed.
        "responses": responses_json(m.default_scenario()),
        "default_objectives": objectives_json(m.default_scenario()),
        "default_ratios": paper_ratios().iter().map(|r| json!({"handling": r.handling, "comfort": r.comfort})).collect::<Vec<_>>(),
        // The papers' studies as job bodies (the browser's study form starts from the first).
        "studies": paper_studies(m.name).map(|s| json!({
            "name": s.name,
            "title": s.title,
            "job": serde_json::from_str::<Value>(s.job).unwrap_or(Value::Null),
        })).collect::<Vec<_>>(),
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
        // A command has no built-in scenarios: it runs what its script runs.
        "scenarios": [],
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
    let model =
        find_model(&name).ok_or_else(|| ApiError::NotFound(format!("no model named '{name}'")))?;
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
        let started = std::time::Instant::now();
        let info = input.model.info();
        let scenario = &info.scenarios[input.run.scenario];
        let failed = |e: crate::core::sim::SimError| ApiError::Unprocessable {
            detail: format!("the simulation failed: {e}"),
            field: None,
        };
        let values = input
            .model
            .simulate(&input.run, &input.params, &input.vehicle)
            .map_err(failed)?;
        let traces = if input.traces {
            input
                .model
                .traces(&input.run, &input.params, &input.vehicle)
                .map_err(failed)?
        } else {
            Vec::new()
        };
        Ok(Json(json!({
            "model": info.name,
            "scenario": scenario.name,
            "parameters": info.parameters.iter().zip(&input.params).map(|(p, v)| json!({"name": p.name, "unit": p.unit, "value": v})).collect::<Vec<_>>(),
            "responses": scenario.responses.iter().zip(&values).map(|(r, v)| json!({"name": r.name, "unit": r.unit, "value": v})).collect::<Vec<_>>(),
            "traces": traces.iter().map(|t| json!({"name": t.name, "x_label": t.x_label, "y_label": t.y_label, "x": t.x, "y": t.y})).collect::<Vec<_>>(),
            "elapsed_ms": started.elapsed().as_secs_f64() * 1e3,
        })))
    })
    .await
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
