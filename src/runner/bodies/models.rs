//! The model catalogue (`GET /v1/models`, `GET /v1/models/{name}`) and single runs
//! (`POST /v1/models/{name}/simulate`), made by `runner::catalogue`.

use schemars::{JsonSchema, Schema, SchemaGenerator};
use serde::Serialize;
use serde_json::Value;

use super::Ratio;
use crate::core::doe::ScaleKind;
use crate::core::score::Sense;
use crate::store::ResponseValue;

/// `GET /v1/models`: the built-in models, then the configured simulator commands.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct ModelList {
    pub models: Vec<Model>,
}

/// Built-in models are compiled in; `command` models are run as configured processes.
#[derive(Debug, Clone, Copy, Serialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum ModelKind {
    Builtin,
    Command,
}

/// A model: its parameters, vehicle data, scenarios, responses and defaults.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct Model {
    #[schemars(extend("example" = "ev-cornering"))]
    pub name: String,
    /// `builtin`: compiled into sprung. `command`: a simulator command registered by the operator in the server's configuration file (`[[simulator]]`), run once per sample with the parameters as JSON on stdin and the responses read as JSON from stdout; its command line is never shown. A command's sample fails, with the reason in the sample's `error`, on a non-zero exit ("the simulator exited with status N; stderr: ..."), a timeout ("timed out after T s: the simulator was killed"), or unreadable output ("unreadable simulator output: ..."); such a model has no vehicle data, its parameters' allowed range is the configured one, and its `default_objectives` are null when the configuration gives none (jobs must then give objectives).
    pub kind: ModelKind,
    /// Commands only; seconds one run may take before it is killed.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(with = "f64")]
    pub timeout_s: Option<f64>,
    /// Commands only; most runs at once across all jobs.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(with = "usize", range(min = 1))]
    pub concurrency: Option<usize>,
    pub title: String,
    /// The paper the model comes from.
    pub source: &'static str,
    pub parameters: Vec<ModelParameter>,
    pub vehicle: Vec<VehicleDatum>,
    /// Built-in models: the papers' studies as `POST /v1/jobs` bodies (the files of `examples/`), the model's main one first. The browser's study form starts from the first, so that submitting it unchanged runs the paper's study.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(with = "Vec<Study>")]
    pub studies: Option<Vec<Study>>,
    /// The model's scenarios (manoeuvres, road inputs), the first being the default; each has its own settings, responses and default objectives.
    pub scenarios: Vec<Scenario>,
    /// The default scenario's responses.
    pub responses: Vec<ModelResponse>,
    pub default_objectives: Option<Objectives>,
    pub default_ratios: Vec<Ratio>,
}

/// A paper's study as a job body.
#[derive(Debug, Clone, Serialize, JsonSchema)]
#[schemars(inline)]
pub struct Study {
    /// The example's name, e.g. `004-quarter-car-hp`.
    pub name: &'static str,
    /// What the study reproduces.
    pub title: &'static str,
    /// The job body.
    #[schemars(schema_with = "super::any_object")]
    pub job: Value,
}

/// A parameter a job may vary.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct ModelParameter {
    #[schemars(extend("example" = "front_spring_stiffness_n_per_m"))]
    pub name: String,
    /// SI unit symbol of every value below.
    #[schemars(extend("example" = "N/m"))]
    pub unit: String,
    pub description: &'static str,
    /// Default lower bound, in `unit`.
    pub default_low: f64,
    /// Default upper bound, in `unit`.
    pub default_high: f64,
    /// Value used when the parameter is not varied, in `unit`.
    pub nominal: f64,
    /// Smallest accepted bound, in `unit`.
    pub min_allowed: f64,
    /// Largest accepted bound, in `unit`.
    pub max_allowed: f64,
    /// Simulator commands only; the configured scale, used when a job does not give one.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(schema_with = "scale_name")]
    pub scale: Option<ScaleKind>,
    /// Simulator commands with scale `levels` only; the configured levels.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(with = "Vec<f64>")]
    pub levels: Option<Vec<f64>>,
}

fn scale_name(_: &mut SchemaGenerator) -> Schema {
    super::names_schema(&ScaleKind::NAMES, false)
}

/// A vehicle datum a job may override.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct VehicleDatum {
    #[schemars(extend("example" = "sprung_mass_kg"))]
    pub name: &'static str,
    #[schemars(extend("example" = "kg"))]
    pub unit: &'static str,
    pub description: &'static str,
    /// Default value, in `unit`.
    pub default: f64,
    /// Smallest accepted override, in `unit`.
    pub min_allowed: f64,
    /// Largest accepted override, in `unit`.
    pub max_allowed: f64,
}

/// A raw response the model returns.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct ModelResponse {
    #[schemars(extend("example" = "roll_angle_rms"))]
    pub name: String,
    #[schemars(extend("example" = "rad"))]
    pub unit: String,
    pub description: &'static str,
}

/// A scenario of a built-in model (a manoeuvre, a road input).
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct Scenario {
    #[schemars(extend("example" = "road-step"))]
    pub name: &'static str,
    pub description: &'static str,
    pub settings: Vec<Setting>,
    pub responses: Vec<ModelResponse>,
    pub default_objectives: Objectives,
}

/// A scenario setting a job may give (`scenario_settings`), by its kind.
#[derive(Debug, Clone, Serialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "lowercase")]
#[schemars(inline)]
pub enum Setting {
    /// A number in `unit`.
    Number {
        name: &'static str,
        unit: &'static str,
        description: &'static str,
        default: f64,
        min_allowed: f64,
        max_allowed: f64,
    },
    /// One of `options`.
    Choice {
        name: &'static str,
        description: &'static str,
        options: Vec<&'static str>,
        default: &'static str,
    },
    /// A curve y(x) (see `Curve`).
    Series {
        name: &'static str,
        description: &'static str,
        x: CurveAxis,
        y: CurveAxis,
        #[schemars(range(min = 2))]
        max_points: usize,
        default: Curve,
    },
}

/// A curve y(x) for a `series` setting (a road profile, a steering-angle time series), linear between points and held at its end values outside them; units as the setting lists.
#[derive(Debug, Clone, Serialize, JsonSchema)]
#[schemars(extend("additionalProperties" = false))]
pub struct Curve {
    /// Abscissae, strictly increasing.
    pub x: Vec<f64>,
    /// One value per abscissa.
    pub y: Vec<f64>,
}

/// An axis of a `series` setting: its name, unit and accepted range.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct CurveAxis {
    #[schemars(extend("example" = "distance"))]
    pub name: &'static str,
    #[schemars(extend("example" = "m"))]
    pub unit: &'static str,
    pub min_allowed: f64,
    pub max_allowed: f64,
}

/// A score's terms.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct Objectives {
    pub handling: Vec<Term>,
    pub comfort: Vec<Term>,
}

/// A weighted response of a score.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct Term {
    /// Response name.
    pub response: String,
    /// Weight (dimensionless).
    #[schemars(range(min = 0))]
    pub weight: f64,
    #[schemars(schema_with = "sense_name")]
    pub sense: &'static str,
}

fn sense_name(_: &mut SchemaGenerator) -> Schema {
    super::names_schema(&Sense::NAMES, false)
}

/// `POST /v1/models/{name}/simulate`: one run's parameters and responses in their units, its traces when asked, and the time it took.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct SimulateResult {
    pub model: &'static str,
    pub scenario: &'static str,
    pub parameters: Vec<ResponseValue>,
    pub responses: Vec<ResponseValue>,
    pub traces: Vec<Trace>,
    pub elapsed_ms: f64,
}

/// A time or distance history of a run.
#[derive(Debug, Clone, Serialize, JsonSchema)]
#[schemars(inline)]
pub struct Trace {
    pub name: String,
    pub x_label: String,
    pub y_label: String,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
}
