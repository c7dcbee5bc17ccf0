//! The model catalogue as served (`GET /v1/models`, `GET /v1/models/{name}`) and single runs
//! (`POST /v1/models/{name}/simulate`): the built-in models of `core::sim` and the simulator
//! commands of the configuration file, shaped alike, so the HTTP layer needs no `core` types.

use serde_json::{Value, json};

use super::command::{SimulatorDef, Simulators};
use super::spec::SimulateInput;
use super::studies::paper_studies;
use crate::core::score::Term;
use crate::core::sim::{Model, ModelInfo, ScenarioInfo, SettingKind, find_model, models};
use crate::core::study::paper_ratios;

fn terms(t: &[Term]) -> Value {
    Value::Array(
        t.iter()
            .map(|t| json!({"response": t.response, "weight": t.weight, "sense": t.sense.name()}))
            .collect(),
    )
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
        let t = |terms: &[super::spec::TermSpec]| {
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

/// Every model: the built-in ones, then the configured simulator commands.
pub fn all_models(simulators: &Simulators) -> Value {
    let builtin = models().iter().map(|m| model_json(m.info()));
    let commands = simulators.defs().into_iter().map(command_json);
    json!({"models": builtin.chain(commands).collect::<Vec<_>>()})
}

/// One model by name (a simulator command first, as jobs resolve them), or `None`.
pub fn one_model(simulators: &Simulators, name: &str) -> Option<Value> {
    if let Some(s) = simulators.find(name) {
        return Some(command_json(&s.def));
    }
    find_model(name).map(|m| model_json(m.info()))
}

/// The built-in model named `name`.
pub fn builtin(name: &str) -> Option<&'static dyn Model> {
    find_model(name)
}

/// One validated run: its parameters and responses with their units, the traces when asked,
/// and the time it took; `Err` is why the simulation failed.
pub fn simulate(input: &SimulateInput) -> Result<Value, String> {
    let started = std::time::Instant::now();
    let info = input.model.info();
    let scenario = &info.scenarios[input.run.scenario];
    let values = input
        .model
        .simulate(&input.run, &input.params, &input.vehicle)
        .map_err(|e| e.to_string())?;
    let traces = if input.traces {
        input
            .model
            .traces(&input.run, &input.params, &input.vehicle)
            .map_err(|e| e.to_string())?
    } else {
        Vec::new()
    };
    Ok(json!({
        "model": info.name,
        "scenario": scenario.name,
        "parameters": info.parameters.iter().zip(&input.params).map(|(p, v)| json!({"name": p.name, "unit": p.unit, "value": v})).collect::<Vec<_>>(),
        "responses": scenario.responses.iter().zip(&values).map(|(r, v)| json!({"name": r.name, "unit": r.unit, "value": v})).collect::<Vec<_>>(),
        "traces": traces.iter().map(|t| json!({"name": t.name, "x_label": t.x_label, "y_label": t.y_label, "x": t.x, "y": t.y})).collect::<Vec<_>>(),
        "elapsed_ms": started.elapsed().as_secs_f64() * 1e3,
    }))
}
