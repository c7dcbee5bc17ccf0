//! The model catalogue as served (`GET /v1/models`, `GET /v1/models/{name}`) and single runs
//! (`POST /v1/models/{name}/simulate`): the built-in models of `core::sim` and the simulator
//! commands of the configuration file, shaped alike, so the HTTP layer needs no `core` types.

use serde_json::Value;

use super::bodies::{
    CurveAxis, Model, ModelKind, ModelList, ModelParameter, ModelResponse, Objectives, Ratio,
    Scenario, Setting, SimulateResult, Study, Term, Trace, VehicleDatum,
};
use super::command::{SimulatorDef, Simulators};
use super::spec::SimulateInput;
use super::studies::paper_studies;
use crate::core::score;
use crate::core::sim::{self, ModelInfo, ScenarioInfo, SettingKind, find_model, models};
use crate::core::study::paper_ratios;
use crate::store::ResponseValue;

fn terms(t: &[score::Term]) -> Vec<Term> {
    t.iter()
        .map(|t| Term {
            response: t.response.to_string(),
            weight: t.weight,
            sense: t.sense.name(),
        })
        .collect()
}

fn responses(s: &ScenarioInfo) -> Vec<ModelResponse> {
    s.responses
        .iter()
        .map(|r| ModelResponse {
            name: r.name.to_string(),
            unit: r.unit.to_string(),
            description: r.description,
        })
        .collect()
}

fn objectives(s: &ScenarioInfo) -> Objectives {
    Objectives {
        handling: terms(&s.default_objectives.handling),
        comfort: terms(&s.default_objectives.comfort),
    }
}

fn ratios() -> Vec<Ratio> {
    paper_ratios()
        .iter()
        .map(|r| Ratio {
            handling: r.handling,
            comfort: r.comfort,
        })
        .collect()
}

fn scenario(s: &ScenarioInfo) -> Scenario {
    let settings = s
        .settings
        .iter()
        .map(|x| match &x.kind {
            SettingKind::Number {
                default,
                min_allowed,
                max_allowed,
            } => Setting::Number {
                name: x.name,
                unit: x.unit,
                description: x.description,
                default: *default,
                min_allowed: *min_allowed,
                max_allowed: *max_allowed,
            },
            SettingKind::Choice { options, default } => Setting::Choice {
                name: x.name,
                description: x.description,
                options: options.clone(),
                default: options[*default],
            },
            SettingKind::Series {
                x: xs,
                y: ys,
                x_allowed,
                y_allowed,
                max_points,
                default,
            } => Setting::Series {
                name: x.name,
                description: x.description,
                x: CurveAxis {
                    name: xs.0,
                    unit: xs.1,
                    min_allowed: x_allowed.0,
                    max_allowed: x_allowed.1,
                },
                y: CurveAxis {
                    name: ys.0,
                    unit: ys.1,
                    min_allowed: y_allowed.0,
                    max_allowed: y_allowed.1,
                },
                max_points: *max_points,
                default: super::bodies::Curve {
                    x: default.0.to_vec(),
                    y: default.1.to_vec(),
                },
            },
        })
        .collect();
    Scenario {
        name: s.name,
        description: s.description,
        settings,
        responses: responses(s),
        default_objectives: objectives(s),
    }
}

fn builtin_model(m: &ModelInfo) -> Model {
    Model {
        name: m.name.to_string(),
        kind: ModelKind::Builtin,
        timeout_s: None,
        concurrency: None,
        title: m.title.to_string(),
        source: m.source,
        parameters: m
            .parameters
            .iter()
            .map(|p| ModelParameter {
                name: p.name.to_string(),
                unit: p.unit.to_string(),
                description: p.description,
                default_low: p.default_low,
                default_high: p.default_high,
                nominal: p.nominal,
                min_allowed: p.min_allowed,
                max_allowed: p.max_allowed,
                scale: None,
                levels: None,
            })
            .collect(),
        vehicle: m
            .vehicle
            .iter()
            .map(|v| VehicleDatum {
                name: v.name,
                unit: v.unit,
                description: v.description,
                default: v.default,
                min_allowed: v.min_allowed,
                max_allowed: v.max_allowed,
            })
            .collect(),
        // The papers' studies as job bodies (the browser's study form starts from the first).
        studies: Some(
            paper_studies(m.name)
                .map(|s| Study {
                    name: s.name,
                    title: s.title,
                    job: serde_json::from_str::<Value>(s.job).unwrap_or(Value::Null),
                })
                .collect(),
        ),
        scenarios: m.scenarios.iter().map(scenario).collect(),
        // The default scenario's responses and objectives, as before scenarios existed.
        responses: responses(m.default_scenario()),
        default_objectives: Some(objectives(m.default_scenario())),
        default_ratios: ratios(),
    }
}

/// A simulator command of the configuration file, shaped like a built-in model. The command
/// line, working directory and environment are never shown.
fn command_model(d: &SimulatorDef) -> Model {
    let objectives = d.default_objectives.as_ref().map(|o| {
        let t = |terms: &[super::spec::TermSpec]| {
            terms
                .iter()
                .map(|t| Term {
                    response: t.response.clone(),
                    weight: t.weight,
                    sense: t.sense.name(),
                })
                .collect()
        };
        Objectives {
            handling: t(&o.handling),
            comfort: t(&o.comfort),
        }
    });
    Model {
        name: d.name.clone(),
        kind: ModelKind::Command,
        timeout_s: Some(d.timeout_s),
        concurrency: Some(d.concurrency),
        title: d.title.clone(),
        source: "simulator command registered in the server's configuration file",
        parameters: d
            .parameters
            .iter()
            .map(|p| ModelParameter {
                name: p.spec.name.clone(),
                unit: p.spec.unit.clone(),
                description: "",
                default_low: p.spec.low,
                default_high: p.spec.high,
                nominal: p.nominal,
                min_allowed: p.spec.low,
                max_allowed: p.spec.high,
                scale: Some(p.spec.scale),
                levels: p.spec.levels.clone(),
            })
            .collect(),
        vehicle: Vec::new(),
        studies: None,
        // A command has no built-in scenarios: it runs what its script runs.
        scenarios: Vec::new(),
        responses: d
            .responses
            .iter()
            .map(|r| ModelResponse {
                name: r.name.clone(),
                unit: r.unit.clone(),
                description: "",
            })
            .collect(),
        default_objectives: objectives,
        default_ratios: ratios(),
    }
}

/// Every model: the built-in ones, then the configured simulator commands.
pub fn all_models(simulators: &Simulators) -> ModelList {
    let builtin = models().iter().map(|m| builtin_model(m.info()));
    let commands = simulators.defs().into_iter().map(command_model);
    ModelList {
        models: builtin.chain(commands).collect(),
    }
}

/// One model by name (a simulator command first, as jobs resolve them), or `None`.
pub fn one_model(simulators: &Simulators, name: &str) -> Option<Model> {
    if let Some(s) = simulators.find(name) {
        return Some(command_model(&s.def));
    }
    find_model(name).map(|m| builtin_model(m.info()))
}

/// The built-in model named `name`.
pub fn builtin(name: &str) -> Option<&'static dyn sim::Model> {
    find_model(name)
}

/// One validated run: its parameters and responses with their units, the traces when asked,
/// and the time it took; `Err` is why the simulation failed.
pub fn simulate(input: &SimulateInput) -> Result<SimulateResult, String> {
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
    let value = |name: &str, unit: &str, value: f64| ResponseValue {
        name: name.to_string(),
        unit: unit.to_string(),
        value,
    };
    Ok(SimulateResult {
        model: info.name,
        scenario: scenario.name,
        parameters: info
            .parameters
            .iter()
            .zip(&input.params)
            .map(|(p, v)| value(p.name, p.unit, *v))
            .collect(),
        responses: scenario
            .responses
            .iter()
            .zip(&values)
            .map(|(r, v)| value(r.name, r.unit, *v))
            .collect(),
        traces: traces
            .into_iter()
            .map(|t| Trace {
                name: t.name,
                x_label: t.x_label,
                y_label: t.y_label,
                x: t.x,
                y: t.y,
            })
            .collect(),
        elapsed_ms: started.elapsed().as_secs_f64() * 1e3,
    })
}
