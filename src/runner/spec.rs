//! Job requests: the wire form a client sends, and the validated, fully defaulted form that is
//! stored with the job and executed. Validation lives here so that the server and `sprung run`
//! accept exactly the same jobs.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::core::doe::{Dimension, LhsCriterion, MAX_LEVELS, Scale, ScaleKind, Space};
use crate::core::gp::{Kernel, MeanFunction, ModelChoice, Noise};
use crate::core::names::Auto;
use crate::core::score::{Constraint, Objectives, Sense, Term};
use crate::core::sim::{
    Model, ModelInfo, ScenarioInfo, ScenarioRun, Series, SettingKind, SettingValue, find_model,
    models,
};
use crate::core::study::{Ratio, Scalarisation, SurrogateMode, paper_ratios};

use super::command::{SimulatorDef, Simulators};
pub use super::data::ImportedSample;

mod names;
pub use names::{DATA_CRITERION, PlanCriterion};
#[cfg(test)]
mod reliability_tests;
#[cfg(test)]
mod stored_tests;

/// Default most samples a job may plan (`--max-samples`). The GP fit is O(n³) per likelihood
/// evaluation; at 200 points a job still fits in seconds on two cores.
pub const MAX_SAMPLES: u64 = 200;

/// Configurable limits on a job.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Most samples.
    pub max_samples: u64,
    /// Most varied parameters.
    pub max_parameters: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_samples: MAX_SAMPLES,
            max_parameters: 16,
        }
    }
}
/// Fewest samples: a surrogate needs three points.
pub const MIN_SAMPLES: u64 = 3;
/// Most optimiser iterations of the plan.
pub const MAX_PLAN_ITERATIONS: u64 = 1_000_000;
/// Most ratios per job or query.
pub const MAX_RATIOS: usize = 101;
/// Most GP optimiser starts.
pub const MAX_STARTS: u64 = 64;
/// Largest seed: 2^53 - 1, exactly representable in JSON numbers everywhere.
pub const MAX_SEED: u64 = (1 << 53) - 1;
/// Tolerance on `handling + comfort = 1`.
pub const RATIO_SUM_TOLERANCE: f64 = 1e-9;

/// Reads an optional non-negative whole number, also when written as `20.0` or `2e1` (JSON
/// Schema counts those as integers too).
fn whole_number<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<u64>, D::Error> {
    use serde::de::Error;
    let v: Option<serde_json::Number> = Option::deserialize(d)?;
    let Some(n) = v else { return Ok(None) };
    if let Some(u) = n.as_u64() {
        return Ok(Some(u));
    }
    match n.as_f64() {
        Some(f) if f >= 0.0 && f.fract() == 0.0 && f <= u64::MAX as f64 => Ok(Some(f as u64)),
        _ => Err(D::Error::custom(format!(
            "expected a non-negative whole number, got {n}"
        ))),
    }
}

/// Where a request must have a JSON object (serde would also read a struct from an array).
const OBJECT_PATHS: &[&str] = &[
    "",
    "/plan",
    "/surrogate",
    "/objectives",
    "/vehicle",
    "/external",
    "/scenario_settings",
];
/// Where a request must have an array of objects.
const OBJECT_ARRAY_PATHS: &[&str] = &[
    "/parameters",
    "/ratios",
    "/objectives/handling",
    "/objectives/comfort",
    "/constraints",
    "/external/parameters",
    "/external/responses",
];

/// Checks that the request's objects are JSON objects, naming the first field that is not.
pub fn check_shapes(v: &serde_json::Value) -> Result<(), FieldError> {
    let name = |p: &str| {
        if p.is_empty() {
            "body".to_string()
        } else {
            p.trim_start_matches('/').replace('/', ".")
        }
    };
    for p in OBJECT_PATHS {
        match v.pointer(p) {
            None | Some(serde_json::Value::Null) | Some(serde_json::Value::Object(_)) => {}
            Some(_) => return err(name(p), "must be a JSON object"),
        }
    }
    for p in OBJECT_ARRAY_PATHS {
        if let Some(serde_json::Value::Array(items)) = v.pointer(p) {
            for (i, item) in items.iter().enumerate() {
                if !item.is_object() {
                    return err(format!("{}[{i}]", name(p)), "must be a JSON object");
                }
            }
        }
    }
    Ok(())
}

/// Reads a parsed body as `T`, naming the path of the failing field (`.` for the body
/// itself), as the server reads every JSON body.
pub fn read_body<T: serde::de::DeserializeOwned>(v: serde_json::Value) -> Result<T, FieldError> {
    serde_path_to_error::deserialize(v).map_err(|e| FieldError {
        field: e.path().to_string(),
        message: e.into_inner().to_string(),
    })
}

/// A `POST /v1/jobs` body as the server reads it before validating it: the shapes of its
/// objects ([`check_shapes`]), then its fields ([`read_body`]).
pub fn read_job_request(v: serde_json::Value) -> Result<JobRequest, FieldError> {
    check_shapes(&v)?;
    read_body(v)
}

/// A parameter to vary, as sent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParamRequest {
    /// Model parameter name.
    pub name: String,
    /// Lower bound (defaults to the model's).
    pub low: Option<f64>,
    /// Upper bound (defaults to the model's).
    pub high: Option<f64>,
    /// `linear` (default), `log`, `integer` or `levels`.
    pub scale: Option<ScaleKind>,
    /// The allowed values, strictly increasing (scale `levels`, implied when given).
    pub levels: Option<Vec<f64>>,
    /// Holds the parameter at this value instead of varying it.
    pub value: Option<f64>,
}

/// Plan settings, as sent.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanRequest {
    /// Number of samples (default 20).
    #[serde(default, deserialize_with = "whole_number")]
    pub samples: Option<u64>,
    /// `maximin` (default), `correlation`, `discrepancy`, `random` or `centered`.
    pub criterion: Option<LhsCriterion>,
    /// Optimiser swaps (default 10 000, the paper's).
    #[serde(default, deserialize_with = "whole_number")]
    pub iterations: Option<u64>,
    /// Seed; filled in when absent.
    #[serde(default, deserialize_with = "whole_number")]
    pub seed: Option<u64>,
}

/// One weighted response term, as sent and stored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TermSpec {
    /// Response name.
    pub response: String,
    /// Weight, finite and non-negative.
    pub weight: f64,
    /// `maximize` or `minimize`.
    pub sense: Sense,
}

/// Objectives, as sent and stored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectivesSpec {
    /// Handling terms.
    pub handling: Vec<TermSpec>,
    /// Comfort terms.
    pub comfort: Vec<TermSpec>,
}

/// Largest magnitude of a constraint bound.
pub const MAX_CONSTRAINT_BOUND: f64 = 1e12;

/// Smallest constraint confidence: 0.5 bounds the surrogate mean.
pub const MIN_CONSTRAINT_CONFIDENCE: f64 = 0.5;

/// Largest constraint confidence: Φ⁻¹(0.999) = 3.09 sd; beyond it the bound rests on the
/// Gaussian tail of a surrogate fitted to tens of points.
pub const MAX_CONSTRAINT_CONFIDENCE: f64 = 0.999;

/// Most constraints a job may state.
pub const MAX_CONSTRAINTS: usize = 8;

/// A bound on a response that recommendations must respect, as sent and stored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConstraintSpec {
    /// Response name.
    pub response: String,
    /// Largest allowed value, in the response's unit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<f64>,
    /// Smallest allowed value, in the response's unit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min: Option<f64>,
    /// Posterior probability with which recommendations must meet the bounds, in
    /// [`MIN_CONSTRAINT_CONFIDENCE`, `MAX_CONSTRAINT_CONFIDENCE`] (default 0.5: the surrogate
    /// mean meets them).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub confidence: Option<f64>,
}

/// A ratio, as sent and stored.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RatioSpec {
    /// Handling weight.
    pub handling: f64,
    /// Comfort weight.
    pub comfort: f64,
}

/// Surrogate settings, as sent.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SurrogateRequest {
    /// `auto` (default: chosen per process by leave-one-out predictive density), `matern52`,
    /// `matern32`, `se`, `matern52_product` or `matern32_product`.
    pub kernel: Option<Auto<Kernel>>,
    /// Likelihood optimiser starts (default 8).
    #[serde(default, deserialize_with = "whole_number")]
    pub starts: Option<u64>,
    /// `per_score` (default, the paper's) or `per_response`.
    pub mode: Option<SurrogateMode>,
    /// `fixed` (default: a jitter for deterministic simulations) or `estimated`.
    pub noise: Option<Noise>,
    /// `auto` (default with kernel `auto`), `constant` (default with a named kernel) or `linear`.
    pub mean: Option<Auto<MeanFunction>>,
}

/// The `surrogate.kernel` and `surrogate.mean` value that lets the fit choose (the default of
/// new jobs).
pub const AUTO: &str = crate::core::names::AUTO;

/// The model name of a job whose samples are evaluated outside sprung (ask/tell).
pub const EXTERNAL_MODEL: &str = "external";
/// Most responses an external model may declare.
pub const MAX_EXTERNAL_RESPONSES: usize = 32;
/// Longest name of an external parameter or response.
pub const MAX_NAME_LEN: usize = 64;
/// Longest unit of an external parameter or response.
pub const MAX_UNIT_LEN: usize = 32;
/// Largest magnitude of an external parameter's bound or level.
pub const MAX_EXTERNAL_VALUE: f64 = 1e12;

/// Fewest successful samples before surrogates are fitted: three, and one more than the number
/// of varied parameters (a constant mean and one length scale per parameter need that much).
pub fn min_fit_samples(parameters: usize) -> usize {
    (MIN_SAMPLES as usize).max(parameters + 1)
}

/// A parameter of an external model, as sent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExternalParamRequest {
    /// Name (letters, digits, `_`, `-`, `.`).
    pub name: String,
    /// Unit symbol (`1` for a dimensionless index).
    pub unit: Option<String>,
    /// Lower bound.
    pub low: Option<f64>,
    /// Upper bound.
    pub high: Option<f64>,
    /// `linear` (default), `log`, `integer` or `levels`.
    pub scale: Option<ScaleKind>,
    /// The allowed values, strictly increasing.
    pub levels: Option<Vec<f64>>,
}

/// A response of an external model, as sent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExternalResponseRequest {
    /// Name (letters, digits, `_`, `-`, `.`).
    pub name: String,
    /// Unit symbol.
    pub unit: Option<String>,
}

/// The declaration of an external model, as sent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExternalRequest {
    /// Parameters the team sets on its car or simulator.
    pub parameters: Vec<ExternalParamRequest>,
    /// Responses the team measures.
    pub responses: Vec<ExternalResponseRequest>,
}

/// A declared response with its unit, as stored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ResponseSpec {
    /// Name.
    pub name: String,
    /// Unit.
    pub unit: String,
}

/// What an external job stores beyond its parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExternalSpec {
    /// The declared responses, in order.
    pub responses: Vec<ResponseSpec>,
}

/// The model-dependent part of a validated job.
struct ModelPart {
    model: String,
    parameters: Vec<ParamSpec>,
    fixed: BTreeMap<String, f64>,
    vehicle: BTreeMap<String, f64>,
    responses: Vec<ResponseSpec>,
    default_objectives: Option<ObjectivesSpec>,
    external: Option<ExternalSpec>,
    scenario: Option<String>,
    scenario_settings: BTreeMap<String, SettingSpec>,
    /// The rows of the request's data and the parameters whose bounds they gave.
    data: Option<(super::data::DataTable, Vec<String>)>,
    simulator: Option<SimulatorSpec>,
}

pub(crate) fn check_name(field: &str, name: &str) -> Result<(), FieldError> {
    if name.is_empty()
        || name.len() > MAX_NAME_LEN
        || !name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c))
    {
        return err(
            field,
            format!("'{name}' is not a name: 1 to {MAX_NAME_LEN} letters, digits, '_', '-' or '.'"),
        );
    }
    Ok(())
}

fn check_unit(field: &str, unit: &Option<String>) -> Result<String, FieldError> {
    let Some(u) = unit else {
        return err(field, "needs a unit (use \"1\" for a dimensionless index)");
    };
    if u.is_empty()
        || u.len() > MAX_UNIT_LEN
        || u.trim() != u
        || u.chars().any(|c| c.is_control() || ",[]\"".contains(c))
    {
        return err(
            field,
            format!(
                "'{u}' is not a unit: 1 to {MAX_UNIT_LEN} characters without commas, brackets, quotes or surrounding spaces (\"1\" for dimensionless)"
            ),
        );
    }
    Ok(u.clone())
}

/// Validates declared parameters (of an external model or a configured simulator command):
/// names, units, bounds, scales and levels; fields are named `{prefix}[i].field`.
pub fn declared_parameters(
    prefix: &str,
    params: &[ExternalParamRequest],
) -> Result<Vec<ParamSpec>, FieldError> {
    let mut parameters: Vec<ParamSpec> = Vec::new();
    for (i, p) in params.iter().enumerate() {
        let f = format!("{prefix}[{i}]");
        check_name(&format!("{f}.name"), &p.name)?;
        if parameters.iter().any(|q| q.name == p.name) {
            return err(
                format!("{f}.name"),
                format!("parameter '{}' is declared twice", p.name),
            );
        }
        let unit = check_unit(&format!("{f}.unit"), &p.unit)?;
        let req = ParamRequest {
            name: p.name.clone(),
            low: p.low,
            high: p.high,
            scale: p.scale,
            levels: p.levels.clone(),
            value: None,
        };
        parameters.push(param_spec(
            &f,
            &req,
            &unit,
            None,
            (-MAX_EXTERNAL_VALUE, MAX_EXTERNAL_VALUE),
        )?);
    }
    Ok(parameters)
}

/// Validates declared responses: between 1 and [`MAX_EXTERNAL_RESPONSES`], named, with units,
/// none twice and none called `sample_index`.
pub fn declared_responses(
    prefix: &str,
    list: &[ExternalResponseRequest],
) -> Result<Vec<ResponseSpec>, FieldError> {
    if !(1..=MAX_EXTERNAL_RESPONSES).contains(&list.len()) {
        return err(
            prefix,
            format!(
                "declare between 1 and {MAX_EXTERNAL_RESPONSES} responses, got {}",
                list.len()
            ),
        );
    }
    let mut responses: Vec<ResponseSpec> = Vec::new();
    for (i, r) in list.iter().enumerate() {
        let f = format!("{prefix}[{i}]");
        check_name(&format!("{f}.name"), &r.name)?;
        if responses.iter().any(|q| q.name == r.name) || r.name == "sample_index" {
            return err(
                format!("{f}.name"),
                format!("response '{}' is declared twice or reserved", r.name),
            );
        }
        let unit = check_unit(&format!("{f}.unit"), &r.unit)?;
        responses.push(ResponseSpec {
            name: r.name.clone(),
            unit,
        });
    }
    Ok(responses)
}

/// Checks objectives against the responses they may use: at least one term per score, known
/// responses, weights in [0, 1e6], senses `maximize` or `minimize`.
pub fn check_objectives(
    prefix: &str,
    o: &ObjectivesSpec,
    responses: &[ResponseSpec],
) -> Result<(), FieldError> {
    let part_responses = responses;
    for (which, terms) in [("handling", &o.handling), ("comfort", &o.comfort)] {
        if terms.is_empty() {
            return err(format!("{prefix}.{which}"), "needs at least one term");
        }
        for (i, t) in terms.iter().enumerate() {
            let f = format!("{prefix}.{which}[{i}]");
            if !part_responses.iter().any(|r| r.name == t.response) {
                return err(
                    format!("{f}.response"),
                    format!(
                        "unknown response '{}'; known: {}",
                        t.response,
                        part_responses
                            .iter()
                            .map(|r| r.name.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                );
            }
            check_range(&format!("{f}.weight"), t.weight, 0.0, 1e6)?;
        }
    }
    Ok(())
}

/// `POST /v1/jobs` body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JobRequest {
    /// Model name.
    pub model: String,
    /// Parameters to vary; default: all of the model's with its bounds.
    pub parameters: Option<Vec<ParamRequest>>,
    /// Vehicle-data overrides by name.
    pub vehicle: Option<BTreeMap<String, f64>>,
    /// Plan settings.
    pub plan: Option<PlanRequest>,
    /// Objectives; default: the model's (the paper's).
    pub objectives: Option<ObjectivesSpec>,
    /// Ratios; default: 0.1:0.9 ... 0.9:0.1.
    pub ratios: Option<Vec<RatioSpec>>,
    /// Surrogate settings.
    pub surrogate: Option<SurrogateRequest>,
    /// `weighted_sum` (default, the paper's), `tchebycheff` or `achievement`.
    pub recommendation_method: Option<Scalarisation>,
    /// Aspiration scores of the `achievement` method (default: the nominal point's predicted).
    pub reference_point: Option<ScoresSpec>,
    /// The declaration of model `external`: its parameters and responses.
    pub external: Option<ExternalRequest>,
    /// Data the team already has (model `external` only): CSV text with a header row, or an
    /// array of row objects; its rows become the job's samples instead of a plan.
    pub data: Option<serde_json::Value>,
    /// The model's scenario (default: its first).
    pub scenario: Option<String>,
    /// Settings of the scenario by name: numbers, or option names for choices.
    pub scenario_settings: Option<BTreeMap<String, SettingSpec>>,
    /// Bounds on responses that recommendations must respect.
    pub constraints: Option<Vec<ConstraintSpec>>,
}

/// A scenario setting's value as sent and stored: a number, an option's name, or a curve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum SettingSpec {
    /// A number setting.
    Number(f64),
    /// A choice setting's option.
    Choice(String),
    /// A series setting's curve: `{"x": [...], "y": [...]}` in the setting's units.
    Series(SeriesSpec),
}

/// A curve as sent and stored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SeriesSpec {
    /// Abscissae, strictly increasing.
    pub x: Vec<f64>,
    /// Values, one per abscissa.
    pub y: Vec<f64>,
}

/// A `(handling, comfort)` pair of scores, as sent and stored.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScoresSpec {
    /// Handling score.
    pub handling: f64,
    /// Comfort score.
    pub comfort: f64,
}

/// Largest magnitude of an aspiration score: scores are O(1) (1 = best sample on every term),
/// so anything beyond this is a mistake rather than an aspiration.
pub const MAX_REFERENCE_SCORE: f64 = 1e3;

/// A varied parameter with its bounds and unit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParamSpec {
    /// Name.
    pub name: String,
    /// Unit.
    pub unit: String,
    /// Lower bound.
    pub low: f64,
    /// Upper bound.
    pub high: f64,
    /// `linear`, `log`, `integer` or `levels` (absent in jobs stored before scales existed).
    #[serde(default)]
    pub scale: ScaleKind,
    /// The allowed values of a `levels` parameter.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub levels: Option<Vec<f64>>,
}

impl ParamSpec {
    /// The parameter as a design dimension.
    pub fn dimension(&self) -> Dimension {
        let scale = match self.scale {
            ScaleKind::Log => Scale::Log,
            ScaleKind::Integer => Scale::Integer,
            ScaleKind::Levels => Scale::Levels(self.levels.clone().unwrap_or_default()),
            ScaleKind::Linear => Scale::Linear,
        };
        Dimension {
            name: self.name.clone(),
            low: self.low,
            high: self.high,
            scale,
        }
    }
}

/// The validated, defaulted job, stored as the job's request.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JobSpec {
    /// Model name.
    pub model: String,
    /// Varied parameters.
    pub parameters: Vec<ParamSpec>,
    /// Parameters held at their nominal value.
    pub fixed: BTreeMap<String, f64>,
    /// Full vehicle data (defaults with overrides applied).
    pub vehicle: BTreeMap<String, f64>,
    /// Number of samples.
    pub samples: u64,
    /// `maximin`, `correlation`, `discrepancy`, `random` or `centered` (`data` for a job
    /// created from data).
    pub criterion: PlanCriterion,
    /// Plan optimiser swaps.
    pub iterations: u64,
    /// Seed actually used.
    pub seed: u64,
    /// Objectives.
    pub objectives: ObjectivesSpec,
    /// Ratios.
    pub ratios: Vec<RatioSpec>,
    /// `auto` (new jobs' default) or a kernel name.
    pub kernel: Auto<Kernel>,
    /// GP optimiser starts.
    pub starts: u64,
    /// `per_score` or `per_response` (absent in jobs stored before it existed).
    #[serde(default = "default_surrogate_mode")]
    pub surrogate_mode: SurrogateMode,
    /// `fixed` or `estimated` (absent in jobs stored before it existed).
    #[serde(default = "default_noise")]
    pub noise: Noise,
    /// `auto`, `constant` or `linear` (absent in jobs stored before it existed).
    #[serde(default = "default_mean")]
    pub mean_function: Auto<MeanFunction>,
    /// `weighted_sum`, `tchebycheff` or `achievement` (absent in jobs stored before it existed).
    #[serde(default = "default_method")]
    pub recommendation_method: Scalarisation,
    /// Aspiration scores of the achievement method, when given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference_point: Option<ScoresSpec>,
    /// The declared responses of model `external` (absent for built-in models).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub external: Option<ExternalSpec>,
    /// The built-in model's scenario (absent in jobs stored before scenarios existed: the
    /// model's first).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scenario: Option<String>,
    /// Every setting of the scenario, defaults filled in.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub scenario_settings: BTreeMap<String, SettingSpec>,
    /// Bounds on responses that recommendations must respect.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub constraints: Vec<ConstraintSpec>,
    /// What the job's data held, for a job created from data (absent for planned jobs).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub data: Option<DataSummary>,
    /// The samples read from the data, carried from validation to the job's creation; never
    /// stored in the request (they are the job's samples).
    #[serde(skip)]
    pub imported: Option<Vec<ImportedSample>>,
    /// The responses of a simulator command from the configuration file (absent otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub simulator: Option<SimulatorSpec>,
}

/// What a job's data held, as stored with the job.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DataSummary {
    /// `csv` or `rows`.
    pub format: String,
    /// Rows given.
    pub rows: u64,
    /// Distinct parameter settings (the job's samples).
    pub samples: u64,
    /// Rows that repeat an earlier row's parameter values (stored as repeats).
    pub repeated_rows: u64,
    /// Parameters that declared no bounds and took them from the data's smallest and largest
    /// values.
    pub inferred_bounds: Vec<String>,
}

/// What a job on a configured simulator command stores beyond its parameters: the command's
/// responses (never the command line, which stays in the configuration file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimulatorSpec {
    /// Always `command`.
    pub kind: String,
    /// The responses, in the configured order.
    pub responses: Vec<ResponseSpec>,
}

// The defaults of options absent in jobs stored before they existed.
fn default_noise() -> Noise {
    Noise::Fixed
}

fn default_mean() -> Auto<MeanFunction> {
    Auto::Is(MeanFunction::Constant)
}

fn default_surrogate_mode() -> SurrogateMode {
    SurrogateMode::PerScore
}

fn default_method() -> Scalarisation {
    Scalarisation::WeightedSum
}

/// A request field that is not acceptable, and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {message}")]
pub struct FieldError {
    /// Path of the field, e.g. `parameters[1].low`.
    pub field: String,
    /// What is wrong and what is allowed.
    pub message: String,
}

fn err<T>(field: impl Into<String>, message: impl Into<String>) -> Result<T, FieldError> {
    Err(FieldError {
        field: field.into(),
        message: message.into(),
    })
}

fn check_range(field: &str, v: f64, min: f64, max: f64) -> Result<(), FieldError> {
    if !v.is_finite() {
        return err(field, "must be a finite number");
    }
    if v < min || v > max {
        return err(
            field,
            format!("{v} is outside the allowed range [{min}, {max}]"),
        );
    }
    Ok(())
}

/// Parses `"0.8:0.2,0.5:0.5"` into ratios (the query form).
pub fn parse_ratio_list(field: &str, s: &str) -> Result<Vec<RatioSpec>, FieldError> {
    let mut out = Vec::new();
    for (i, part) in s.split(',').enumerate() {
        let f = format!("{field}[{i}]");
        let Some((h, c)) = part.trim().split_once(':') else {
            return err(
                f,
                format!("'{part}' is not of the form handling:comfort, e.g. 0.8:0.2"),
            );
        };
        let h: f64 = h
            .trim()
            .parse()
            .or_else(|_| err(&f, format!("'{h}' is not a number")))?;
        let c: f64 = c
            .trim()
            .parse()
            .or_else(|_| err(&f, format!("'{c}' is not a number")))?;
        out.push(RatioSpec {
            handling: h,
            comfort: c,
        });
    }
    validate_ratios(field, &out)?;
    Ok(out)
}

/// Each ratio in [0, 1] and summing to 1; between 1 and [`MAX_RATIOS`] of them.
pub fn validate_ratios(field: &str, ratios: &[RatioSpec]) -> Result<(), FieldError> {
    if ratios.is_empty() || ratios.len() > MAX_RATIOS {
        return err(
            field,
            format!(
                "give between 1 and {MAX_RATIOS} ratios, got {}",
                ratios.len()
            ),
        );
    }
    for (i, r) in ratios.iter().enumerate() {
        check_range(&format!("{field}[{i}].handling"), r.handling, 0.0, 1.0)?;
        check_range(&format!("{field}[{i}].comfort"), r.comfort, 0.0, 1.0)?;
        if (r.handling + r.comfort - 1.0).abs() > RATIO_SUM_TOLERANCE {
            return err(
                format!("{field}[{i}]"),
                format!(
                    "handling + comfort must be 1, got {} + {} = {}",
                    r.handling,
                    r.comfort,
                    r.handling + r.comfort
                ),
            );
        }
    }
    Ok(())
}

fn objectives_to_spec(o: &Objectives) -> ObjectivesSpec {
    let t = |terms: &[Term]| {
        terms
            .iter()
            .map(|t| TermSpec {
                response: t.response.clone(),
                weight: t.weight,
                sense: t.sense,
            })
            .collect()
    };
    ObjectivesSpec {
        handling: t(&o.handling),
        comfort: t(&o.comfort),
    }
}

/// Validates one varied parameter's bounds and scale against the model's limits.
fn param_spec(
    f: &str,
    p: &ParamRequest,
    unit: &str,
    defaults: Option<(f64, f64)>,
    (min_allowed, max_allowed): (f64, f64),
) -> Result<ParamSpec, FieldError> {
    let scale = p.scale.unwrap_or(if p.levels.is_some() {
        ScaleKind::Levels
    } else {
        ScaleKind::Linear
    });
    let (low, high, levels) = match scale {
        ScaleKind::Linear | ScaleKind::Log | ScaleKind::Integer => {
            if p.levels.is_some() {
                return err(
                    format!("{f}.levels"),
                    format!("levels need scale 'levels' (or no scale), not '{scale}'"),
                );
            }
            let (low, high) = match (p.low, p.high, defaults) {
                (Some(l), Some(h), _) => (l, h),
                (l, h, Some((dl, dh))) => (l.unwrap_or(dl), h.unwrap_or(dh)),
                (None, _, None) => {
                    return err(
                        format!("{f}.low"),
                        "needs low and high (or a list of levels)",
                    );
                }
                (_, None, None) => {
                    return err(
                        format!("{f}.high"),
                        "needs low and high (or a list of levels)",
                    );
                }
            };
            check_range(&format!("{f}.low"), low, min_allowed, max_allowed)?;
            check_range(&format!("{f}.high"), high, min_allowed, max_allowed)?;
            if low >= high {
                return err(
                    format!("{f}.low"),
                    format!("low ({low}) must be below high ({high})"),
                );
            }
            if scale == ScaleKind::Log && low <= 0.0 {
                return err(
                    format!("{f}.low"),
                    format!("a log scale needs low > 0, got {low}"),
                );
            }
            if scale == ScaleKind::Integer {
                for (name, v) in [("low", low), ("high", high)] {
                    if v.fract() != 0.0 {
                        return err(
                            format!("{f}.{name}"),
                            format!("an integer scale needs whole-number bounds, got {v}"),
                        );
                    }
                }
                if high - low >= MAX_LEVELS as f64 {
                    return err(
                        format!("{f}.high"),
                        format!("an integer scale may have at most {MAX_LEVELS} levels"),
                    );
                }
            }
            (low, high, None)
        }
        ScaleKind::Levels => {
            if p.low.is_some() || p.high.is_some() {
                return err(
                    format!("{f}.levels"),
                    "a levels parameter takes its bounds from its levels; leave low and high out",
                );
            }
            let Some(levels) = p.levels.clone() else {
                return err(
                    format!("{f}.levels"),
                    "scale 'levels' needs the list of levels",
                );
            };
            if !(2..=MAX_LEVELS).contains(&levels.len()) {
                return err(
                    format!("{f}.levels"),
                    format!(
                        "give between 2 and {MAX_LEVELS} levels, got {}",
                        levels.len()
                    ),
                );
            }
            for (k, v) in levels.iter().enumerate() {
                check_range(&format!("{f}.levels[{k}]"), *v, min_allowed, max_allowed)?;
            }
            if let Some(k) = levels.windows(2).position(|w| w[0] >= w[1]) {
                return err(
                    format!("{f}.levels[{}]", k + 1),
                    "levels must be strictly increasing",
                );
            }
            (levels[0], levels[levels.len() - 1], Some(levels))
        }
    };
    Ok(ParamSpec {
        name: p.name.clone(),
        unit: unit.into(),
        low,
        high,
        scale,
        levels,
    })
}

impl JobRequest {
    /// Validates against the model catalogue and fills every default. `fresh_seed` supplies a
    /// seed when the request has none.
    pub fn validate(
        &self,
        limits: &Limits,
        fresh_seed: impl FnOnce() -> u64,
    ) -> Result<JobSpec, FieldError> {
        self.validate_with(limits, &Simulators::default(), fresh_seed)
    }

    /// [`JobRequest::validate`] on a server with these simulator commands configured.
    pub fn validate_with(
        &self,
        limits: &Limits,
        simulators: &Simulators,
        fresh_seed: impl FnOnce() -> u64,
    ) -> Result<JobSpec, FieldError> {
        if self.data.is_some() && self.model != EXTERNAL_MODEL {
            return err(
                "data",
                format!(
                    "only model '{EXTERNAL_MODEL}' is created from data (declare its parameters and responses in 'external'); '{}' is simulated by sprung",
                    self.model
                ),
            );
        }
        let mut part = if self.model == EXTERNAL_MODEL {
            self.external_part()?
        } else if let Some(sim) = simulators.find(&self.model) {
            self.command_part(&sim.def)?
        } else {
            self.builtin_part(simulators)?
        };
        let parameters = &part.parameters;
        if parameters.len() > limits.max_parameters {
            return err(
                "parameters",
                format!(
                    "{} parameters varied; this server allows at most {}",
                    parameters.len(),
                    limits.max_parameters
                ),
            );
        }
        let plan = self.plan.clone().unwrap_or_default();
        let max_samples = limits.max_samples;
        let min_fit = min_fit_samples(part.parameters.len()) as u64;
        let imported = match part.data.take() {
            None => None,
            Some((table, inferred)) => {
                if plan.samples.is_some_and(|n| n != 0) {
                    return err(
                        "plan.samples",
                        "a job created from data has no plan: its samples are the data's rows; leave plan.samples out (or 0)",
                    );
                }
                if plan.criterion.is_some() || plan.iterations.is_some() {
                    return err(
                        if plan.criterion.is_some() {
                            "plan.criterion"
                        } else {
                            "plan.iterations"
                        },
                        "a job created from data has no plan; only plan.seed (for the surrogate and recommendation optimisers) applies",
                    );
                }
                let samples = table.samples(&part.parameters)?;
                let n = samples.len() as u64;
                if n > max_samples {
                    return err(
                        "data",
                        format!(
                            "{n} distinct parameter settings in {} rows; this server allows at most {max_samples} samples per job",
                            table.rows.len()
                        ),
                    );
                }
                if n < min_fit {
                    return err(
                        "data",
                        format!(
                            "{n} distinct parameter settings cannot support surrogates over {} parameters; give at least {min_fit}",
                            part.parameters.len()
                        ),
                    );
                }
                let rows = table.rows.len() as u64;
                Some((
                    DataSummary {
                        format: table.format.into(),
                        rows,
                        samples: n,
                        repeated_rows: rows - n,
                        inferred_bounds: inferred,
                    },
                    samples,
                ))
            }
        };
        let samples = match &imported {
            Some((summary, _)) => summary.samples,
            None => plan.samples.unwrap_or(20),
        };
        if !(MIN_SAMPLES..=max_samples).contains(&samples) {
            return err(
                "plan.samples",
                format!("{samples} is outside the allowed range [{MIN_SAMPLES}, {max_samples}]"),
            );
        }
        if part.external.is_some() && samples < min_fit {
            return err(
                "plan.samples",
                format!(
                    "{samples} samples cannot support surrogates over {} parameters; plan at least {min_fit}",
                    part.parameters.len()
                ),
            );
        }
        let criterion = match &imported {
            Some(_) => PlanCriterion::Data,
            None => PlanCriterion::Lhs(plan.criterion.unwrap_or(LhsCriterion::Maximin)),
        };
        let iterations = match &imported {
            Some(_) => 0,
            None => plan.iterations.unwrap_or(10_000),
        };
        if iterations > MAX_PLAN_ITERATIONS {
            return err(
                "plan.iterations",
                format!("{iterations} is outside the allowed range [0, {MAX_PLAN_ITERATIONS}]"),
            );
        }
        let seed = match plan.seed {
            Some(s) if s > MAX_SEED => {
                return err(
                    "plan.seed",
                    format!("{s} is outside the allowed range [0, {MAX_SEED}]"),
                );
            }
            Some(s) => s,
            None => fresh_seed() & MAX_SEED,
        };
        let objectives = match &self.objectives {
            None => match &part.default_objectives {
                Some(o) => o.clone(),
                None if part.simulator.is_some() => {
                    return err(
                        "objectives",
                        format!(
                            "simulator '{}' has no default objectives in the server's configuration file: give handling and comfort terms over its responses",
                            part.model
                        ),
                    );
                }
                None => {
                    return err(
                        "objectives",
                        "an external model needs objectives: handling and comfort terms over its declared responses",
                    );
                }
            },
            Some(o) => {
                check_objectives("objectives", o, &part.responses)?;
                o.clone()
            }
        };
        let constraints = self.constraints.clone().unwrap_or_default();
        if constraints.len() > MAX_CONSTRAINTS {
            return err(
                "constraints",
                format!(
                    "{} constraints; at most {MAX_CONSTRAINTS}",
                    constraints.len()
                ),
            );
        }
        for (i, c) in constraints.iter().enumerate() {
            let f = format!("constraints[{i}]");
            if !part.responses.iter().any(|r| r.name == c.response) {
                return err(
                    format!("{f}.response"),
                    format!(
                        "unknown response '{}'; known: {}",
                        c.response,
                        part.responses
                            .iter()
                            .map(|r| r.name.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                );
            }
            let m = MAX_CONSTRAINT_BOUND;
            match (c.min, c.max) {
                (None, None) => {
                    return err(f, "give max, min or both (in the response's unit)");
                }
                (lo, hi) => {
                    if let Some(v) = lo {
                        check_range(&format!("{f}.min"), v, -m, m)?;
                    }
                    if let Some(v) = hi {
                        check_range(&format!("{f}.max"), v, -m, m)?;
                    }
                    if let (Some(a), Some(b)) = (lo, hi)
                        && a >= b
                    {
                        return err(format!("{f}.min"), format!("{a} is not below max {b}"));
                    }
                }
            }
            if let Some(p) = c.confidence {
                check_range(
                    &format!("{f}.confidence"),
                    p,
                    MIN_CONSTRAINT_CONFIDENCE,
                    MAX_CONSTRAINT_CONFIDENCE,
                )?;
            }
            if constraints[..i].iter().any(|d| d.response == c.response) {
                return err(
                    format!("{f}.response"),
                    format!(
                        "'{}' is constrained twice; give min and max in one entry",
                        c.response
                    ),
                );
            }
        }
        let ratios = match &self.ratios {
            None => paper_ratios()
                .into_iter()
                .map(|r| RatioSpec {
                    handling: r.handling,
                    comfort: r.comfort,
                })
                .collect(),
            Some(r) => {
                validate_ratios("ratios", r)?;
                r.clone()
            }
        };
        let sur = self.surrogate.clone().unwrap_or_default();
        // New jobs choose the kernel (and, unless one is named, the mean) automatically;
        // stored jobs keep the kernel they name.
        let kernel = sur.kernel.unwrap_or(Auto::Auto);
        let starts = sur.starts.unwrap_or(8);
        if !(1..=MAX_STARTS).contains(&starts) {
            return err(
                "surrogate.starts",
                format!("{starts} is outside the allowed range [1, {MAX_STARTS}]"),
            );
        }
        // Measured (external) data is noisy: its processes estimate a noise variance unless
        // the request says otherwise; built-in simulations are deterministic.
        let noise = sur.noise.unwrap_or(if part.external.is_some() {
            Noise::Estimated
        } else {
            default_noise()
        });
        let mean_function = sur.mean.unwrap_or(if kernel.is_auto() {
            Auto::Auto
        } else {
            default_mean()
        });
        let surrogate_mode = sur.mode.unwrap_or_else(default_surrogate_mode);
        let recommendation_method = self.recommendation_method.unwrap_or_else(default_method);
        if let Some(r) = self.reference_point {
            if recommendation_method != Scalarisation::Achievement {
                return err(
                    "reference_point",
                    "a reference point is only used by recommendation_method 'achievement'",
                );
            }
            let m = MAX_REFERENCE_SCORE;
            check_range("reference_point.handling", r.handling, -m, m)?;
            check_range("reference_point.comfort", r.comfort, -m, m)?;
        }
        Ok(JobSpec {
            model: part.model,
            parameters: part.parameters,
            fixed: part.fixed,
            vehicle: part.vehicle,
            external: part.external,
            scenario: part.scenario,
            scenario_settings: part.scenario_settings,
            constraints,
            simulator: part.simulator,
            samples,
            criterion,
            iterations,
            seed,
            objectives,
            ratios,
            kernel,
            starts,
            surrogate_mode,
            noise,
            mean_function,
            recommendation_method,
            reference_point: self.reference_point,
            data: imported.as_ref().map(|(s, _)| s.clone()),
            imported: imported.map(|(_, samples)| samples),
        })
    }

    /// The external model's part of the spec: its declared parameters and responses.
    fn external_part(&self) -> Result<ModelPart, FieldError> {
        let Some(ext) = &self.external else {
            return err(
                "external",
                "model 'external' needs an 'external' object declaring its parameters and responses",
            );
        };
        if self.parameters.is_some() {
            return err(
                "parameters",
                "an external model declares its parameters in external.parameters",
            );
        }
        if self.vehicle.is_some() {
            return err("vehicle", "an external model has no vehicle data");
        }
        if self.scenario.is_some() {
            return err("scenario", "an external model has no built-in scenarios");
        }
        if self.scenario_settings.is_some() {
            return err(
                "scenario_settings",
                "an external model has no built-in scenarios",
            );
        }
        if ext.parameters.is_empty() {
            return err("external.parameters", "declare at least one parameter");
        }
        let mut declared: Vec<(String, String, ParamRequest)> = Vec::new();
        for (i, p) in ext.parameters.iter().enumerate() {
            let f = format!("external.parameters[{i}]");
            check_name(&format!("{f}.name"), &p.name)?;
            if declared.iter().any(|q| q.0 == p.name) {
                return err(
                    format!("{f}.name"),
                    format!("parameter '{}' is declared twice", p.name),
                );
            }
            let unit = check_unit(&format!("{f}.unit"), &p.unit)?;
            let req = ParamRequest {
                name: p.name.clone(),
                low: p.low,
                high: p.high,
                scale: p.scale,
                levels: p.levels.clone(),
                value: None,
            };
            declared.push((p.name.clone(), unit, req));
        }
        if !(1..=MAX_EXTERNAL_RESPONSES).contains(&ext.responses.len()) {
            return err(
                "external.responses",
                format!(
                    "declare between 1 and {MAX_EXTERNAL_RESPONSES} responses, got {}",
                    ext.responses.len()
                ),
            );
        }
        let mut responses: Vec<ResponseSpec> = Vec::new();
        for (i, r) in ext.responses.iter().enumerate() {
            let f = format!("external.responses[{i}]");
            check_name(&format!("{f}.name"), &r.name)?;
            if responses.iter().any(|q| q.name == r.name) || r.name == "sample_index" {
                return err(
                    format!("{f}.name"),
                    format!("response '{}' is declared twice or reserved", r.name),
                );
            }
            let unit = check_unit(&format!("{f}.unit"), &r.unit)?;
            responses.push(ResponseSpec {
                name: r.name.clone(),
                unit,
            });
        }
        let data = match &self.data {
            None => None,
            Some(v) => {
                if let Some((i, r)) = responses
                    .iter()
                    .enumerate()
                    .find(|(_, r)| declared.iter().any(|q| q.0 == r.name))
                {
                    return err(
                        format!("external.responses[{i}].name"),
                        format!(
                            "'{}' names both a parameter and a response; the data's columns must tell them apart",
                            r.name
                        ),
                    );
                }
                let names: Vec<(String, String)> = declared
                    .iter()
                    .map(|(n, u, _)| (n.clone(), u.clone()))
                    .collect();
                Some(super::data::read(v, &names, &responses)?)
            }
        };
        let ranges = data.as_ref().map(|t| t.ranges(declared.len()));
        let mut parameters: Vec<ParamSpec> = Vec::new();
        let mut inferred = Vec::new();
        for (i, (name, unit, req)) in declared.iter().enumerate() {
            let f = format!("external.parameters[{i}]");
            let range = ranges.as_ref().map(|r| r[i]);
            // Without a plan, bounds a parameter does not declare come from its data.
            if let Some((lo, hi)) = range
                && req.levels.is_none()
                && req.scale != Some(ScaleKind::Levels)
                && (req.low.is_none() || req.high.is_none())
            {
                if req.low.is_none() && req.high.is_none() && lo >= hi {
                    return err(
                        format!("{f}.low"),
                        format!(
                            "declares no bounds and every row of data has {name} = {lo}; declare low and high"
                        ),
                    );
                }
                inferred.push(name.clone());
            }
            parameters.push(param_spec(
                &f,
                req,
                unit,
                range,
                (-MAX_EXTERNAL_VALUE, MAX_EXTERNAL_VALUE),
            )?);
        }
        Ok(ModelPart {
            model: EXTERNAL_MODEL.into(),
            parameters,
            fixed: BTreeMap::new(),
            vehicle: BTreeMap::new(),
            responses: responses.clone(),
            default_objectives: None,
            external: Some(ExternalSpec { responses }),
            scenario: None,
            scenario_settings: BTreeMap::new(),
            data: data.map(|t| (t, inferred)),
            simulator: None,
        })
    }

    /// A configured simulator command's part of the spec: its parameters (all by default, or
    /// the listed ones, optionally narrowed or held at a value; the others at their nominal)
    /// and its responses.
    fn command_part(&self, def: &SimulatorDef) -> Result<ModelPart, FieldError> {
        if self.external.is_some() {
            return err(
                "external",
                format!(
                    "only model '{EXTERNAL_MODEL}' declares its own parameters and responses; '{}' is a configured simulator",
                    def.name
                ),
            );
        }
        if self.vehicle.is_some() {
            return err(
                "vehicle",
                format!("simulator '{}' has no vehicle data", def.name),
            );
        }
        let mut parameters: Vec<ParamSpec> = Vec::new();
        let mut pinned: BTreeMap<String, f64> = BTreeMap::new();
        match &self.parameters {
            None => parameters = def.parameters.iter().map(|p| p.spec.clone()).collect(),
            Some(list) => {
                if list.is_empty() {
                    return err(
                        "parameters",
                        "give at least one parameter to vary, or leave the field out to vary all",
                    );
                }
                for (i, p) in list.iter().enumerate() {
                    let f = format!("parameters[{i}]");
                    let Some(cfg) = def.parameters.iter().find(|c| c.spec.name == p.name) else {
                        return err(
                            format!("{f}.name"),
                            format!(
                                "unknown parameter '{}' of {}; known: {}",
                                p.name,
                                def.name,
                                def.parameters
                                    .iter()
                                    .map(|c| c.spec.name.as_str())
                                    .collect::<Vec<_>>()
                                    .join(", ")
                            ),
                        );
                    };
                    let c = &cfg.spec;
                    if held_at_value(&f, p, (c.low, c.high), &parameters, &mut pinned)? {
                        continue;
                    }
                    if p.low.is_none()
                        && p.high.is_none()
                        && p.scale.is_none()
                        && p.levels.is_none()
                    {
                        parameters.push(c.clone());
                        continue;
                    }
                    // Narrowed bounds keep the configured scale unless the job names one.
                    let req = ParamRequest {
                        scale: p.scale.or_else(|| {
                            (p.levels.is_none() && c.scale != ScaleKind::Levels).then_some(c.scale)
                        }),
                        ..p.clone()
                    };
                    parameters.push(param_spec(
                        &f,
                        &req,
                        &c.unit,
                        Some((c.low, c.high)),
                        (c.low, c.high),
                    )?);
                }
            }
        }
        if parameters.is_empty() {
            return err(
                "parameters",
                "every listed parameter is held at a value; at least one must vary",
            );
        }
        let fixed = def
            .parameters
            .iter()
            .filter(|c| !parameters.iter().any(|q| q.name == c.spec.name))
            .map(|c| {
                let v = pinned.get(&c.spec.name).copied().unwrap_or(c.nominal);
                (c.spec.name.clone(), v)
            })
            .collect();
        Ok(ModelPart {
            model: def.name.clone(),
            parameters,
            fixed,
            vehicle: BTreeMap::new(),
            responses: def.responses.clone(),
            default_objectives: def.default_objectives.clone(),
            external: None,
            scenario: None,
            scenario_settings: BTreeMap::new(),
            data: None,
            simulator: Some(SimulatorSpec {
                kind: "command".into(),
                responses: def.responses.clone(),
            }),
        })
    }

    /// The built-in model's part of the spec: its parameters, vehicle data and responses.
    fn builtin_part(&self, simulators: &Simulators) -> Result<ModelPart, FieldError> {
        if self.external.is_some() {
            return err(
                "external",
                format!(
                    "only model '{EXTERNAL_MODEL}' declares its own parameters and responses; '{}' is built in",
                    self.model
                ),
            );
        }
        let model = find_model(&self.model).ok_or_else(|| FieldError {
            field: "model".into(),
            message: format!(
                "unknown model '{}'; known: {}",
                self.model,
                models()
                    .iter()
                    .map(|m| m.info().name)
                    .chain(simulators.defs().iter().map(|d| d.name.as_str()))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        })?;
        let info = model.info();
        let mut parameters = Vec::new();
        let mut pinned: BTreeMap<String, f64> = BTreeMap::new();
        match &self.parameters {
            None => {
                for p in &info.parameters {
                    parameters.push(ParamSpec {
                        name: p.name.into(),
                        unit: p.unit.into(),
                        low: p.default_low,
                        high: p.default_high,
                        scale: ScaleKind::Linear,
                        levels: None,
                    });
                }
            }
            Some(list) => {
                if list.is_empty() {
                    return err(
                        "parameters",
                        "give at least one parameter to vary, or leave the field out to vary all",
                    );
                }
                for (i, p) in list.iter().enumerate() {
                    let f = format!("parameters[{i}]");
                    let Some(pi) = info.parameters.iter().find(|m| m.name == p.name) else {
                        return err(
                            format!("{f}.name"),
                            format!(
                                "unknown parameter '{}' of {}; known: {}",
                                p.name,
                                info.name,
                                info.parameters
                                    .iter()
                                    .map(|m| m.name)
                                    .collect::<Vec<_>>()
                                    .join(", ")
                            ),
                        );
                    };
                    let allowed = (pi.min_allowed, pi.max_allowed);
                    if held_at_value(&f, p, allowed, &parameters, &mut pinned)? {
                        continue;
                    }
                    parameters.push(param_spec(
                        &f,
                        p,
                        pi.unit,
                        Some((pi.default_low, pi.default_high)),
                        (pi.min_allowed, pi.max_allowed),
                    )?);
                }
            }
        }
        if parameters.is_empty() {
            return err(
                "parameters",
                "every listed parameter is held at a value; at least one must vary",
            );
        }
        let fixed = info
            .parameters
            .iter()
            .filter(|p| !parameters.iter().any(|q| q.name == p.name))
            .map(|p| {
                let v = pinned.get(p.name).copied().unwrap_or(p.nominal);
                (p.name.to_string(), v)
            })
            .collect();
        let vehicle = vehicle_data(info, self.vehicle.as_ref())?;
        let (index, scenario) = find_scenario(info, self.scenario.as_deref())?;
        let scenario_settings = scenario_settings(scenario, self.scenario_settings.as_ref())?;
        Ok(ModelPart {
            model: info.name.into(),
            parameters,
            fixed,
            vehicle,
            responses: scenario
                .responses
                .iter()
                .map(|r| ResponseSpec {
                    name: r.name.into(),
                    unit: r.unit.into(),
                })
                .collect(),
            default_objectives: Some(objectives_to_spec(&scenario.default_objectives)),
            external: None,
            scenario: (index > 0 || self.scenario.is_some()).then(|| scenario.name.to_string()),
            scenario_settings,
            data: None,
            simulator: None,
        })
    }
}

/// Checks that a listed parameter (field `f`) is not listed twice and, when it is held at a
/// value, that it takes no bounds, scale or levels and that the value lies in `allowed`;
/// records it in `pinned` and answers whether it was held.
fn held_at_value(
    f: &str,
    p: &ParamRequest,
    allowed: (f64, f64),
    varied: &[ParamSpec],
    pinned: &mut BTreeMap<String, f64>,
) -> Result<bool, FieldError> {
    if varied.iter().any(|q| q.name == p.name) || pinned.contains_key(&p.name) {
        return err(
            format!("{f}.name"),
            format!("parameter '{}' is listed twice", p.name),
        );
    }
    let Some(v) = p.value else {
        return Ok(false);
    };
    if p.low.is_some() || p.high.is_some() || p.scale.is_some() || p.levels.is_some() {
        return err(
            format!("{f}.value"),
            "a parameter held at a value takes no low, high, scale or levels",
        );
    }
    check_range(&format!("{f}.value"), v, allowed.0, allowed.1)?;
    pinned.insert(p.name.clone(), v);
    Ok(true)
}

/// The model's vehicle data: defaults with the given overrides, each checked.
fn vehicle_data(
    info: &ModelInfo,
    given: Option<&BTreeMap<String, f64>>,
) -> Result<BTreeMap<String, f64>, FieldError> {
    let mut vehicle: BTreeMap<String, f64> = info
        .vehicle
        .iter()
        .map(|v| (v.name.to_string(), v.default))
        .collect();
    for (name, value) in given.into_iter().flatten() {
        let f = format!("vehicle.{name}");
        let Some(vi) = info.vehicle.iter().find(|v| v.name == name) else {
            return err(
                f,
                format!(
                    "unknown vehicle datum; known: {}",
                    info.vehicle
                        .iter()
                        .map(|v| v.name)
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            );
        };
        check_range(&f, *value, vi.min_allowed, vi.max_allowed)?;
        vehicle.insert(name.clone(), *value);
    }
    Ok(vehicle)
}

/// The named scenario (default: the first) and its index.
fn find_scenario<'a>(
    info: &'a ModelInfo,
    name: Option<&str>,
) -> Result<(usize, &'a ScenarioInfo), FieldError> {
    match name {
        None => Ok((0, info.default_scenario())),
        Some(name) => info.scenario(name).ok_or_else(|| FieldError {
            field: "scenario".into(),
            message: format!(
                "unknown scenario '{name}' of {}; known: {}",
                info.name,
                info.scenarios
                    .iter()
                    .map(|s| s.name)
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }),
    }
}

/// The run of scenario `index` with these (checked) settings; missing ones at their defaults.
fn scenario_run(
    info: &ModelInfo,
    index: usize,
    settings: &BTreeMap<String, SettingSpec>,
) -> ScenarioRun {
    let mut run = info.default_run(index);
    for (s, v) in info.scenarios[index].settings.iter().zip(&mut run.settings) {
        match (settings.get(s.name), &s.kind) {
            (Some(SettingSpec::Number(x)), _) => *v = SettingValue::Number(*x),
            (Some(SettingSpec::Series(c)), SettingKind::Series { .. }) => {
                *v = SettingValue::Series(Series {
                    x: c.x.clone(),
                    y: c.y.clone(),
                });
            }
            (Some(SettingSpec::Choice(c)), SettingKind::Choice { options, .. }) => {
                if let Some(i) = options.iter().position(|o| o == c) {
                    *v = SettingValue::Choice(i);
                }
            }
            _ => {}
        }
    }
    run
}

/// `POST /v1/models/{name}/simulate` body: one run of a built-in model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulateRequest {
    /// Scenario (default: the model's first).
    pub scenario: Option<String>,
    /// Scenario settings by name.
    pub scenario_settings: Option<BTreeMap<String, SettingSpec>>,
    /// Parameter values by name (the others at their nominal values).
    pub parameters: Option<BTreeMap<String, f64>>,
    /// Vehicle-data overrides by name.
    pub vehicle: Option<BTreeMap<String, f64>>,
    /// Whether to return the model's traces (curves for plots).
    pub traces: Option<bool>,
}

/// A validated single run.
pub struct SimulateInput {
    /// The model.
    pub model: &'static dyn Model,
    /// The scenario and its settings.
    pub run: ScenarioRun,
    /// The full parameter vector, in the model's order.
    pub params: Vec<f64>,
    /// The full vehicle vector, in the model's order.
    pub vehicle: Vec<f64>,
    /// Whether traces were asked for.
    pub traces: bool,
}

impl SimulateRequest {
    /// Checks the request against the model, naming the field at fault.
    pub fn validate(&self, model: &'static dyn Model) -> Result<SimulateInput, FieldError> {
        let info = model.info();
        let vehicle = vehicle_data(info, self.vehicle.as_ref())?;
        let (index, scenario) = find_scenario(info, self.scenario.as_deref())?;
        let settings = scenario_settings(scenario, self.scenario_settings.as_ref())?;
        let given = self.parameters.clone().unwrap_or_default();
        for (name, value) in &given {
            let f = format!("parameters.{name}");
            let Some(p) = info.parameters.iter().find(|p| p.name == name) else {
                return err(
                    f,
                    format!(
                        "unknown parameter of {}; known: {}",
                        info.name,
                        info.parameters
                            .iter()
                            .map(|p| p.name)
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                );
            };
            check_range(&f, *value, p.min_allowed, p.max_allowed)?;
        }
        Ok(SimulateInput {
            model,
            run: scenario_run(info, index, &settings),
            params: info
                .parameters
                .iter()
                .map(|p| given.get(p.name).copied().unwrap_or(p.nominal))
                .collect(),
            vehicle: info.vehicle.iter().map(|v| vehicle[v.name]).collect(),
            traces: self.traces.unwrap_or(false),
        })
    }
}

/// Every setting of `scenario`: the given ones checked, the others at their defaults.
fn scenario_settings(
    scenario: &ScenarioInfo,
    given: Option<&BTreeMap<String, SettingSpec>>,
) -> Result<BTreeMap<String, SettingSpec>, FieldError> {
    let mut out = BTreeMap::new();
    for (name, value) in given.into_iter().flatten() {
        let f = format!("scenario_settings.{name}");
        let Some(s) = scenario.settings.iter().find(|s| s.name == name) else {
            return err(
                f,
                if scenario.settings.is_empty() {
                    format!("scenario '{}' takes no settings", scenario.name)
                } else {
                    format!(
                        "unknown setting of scenario '{}'; known: {}",
                        scenario.name,
                        scenario
                            .settings
                            .iter()
                            .map(|s| s.name)
                            .collect::<Vec<_>>()
                            .join(", ")
                    )
                },
            );
        };
        match (&s.kind, value) {
            (
                SettingKind::Number {
                    min_allowed,
                    max_allowed,
                    ..
                },
                SettingSpec::Number(x),
            ) => check_range(&f, *x, *min_allowed, *max_allowed)?,
            (SettingKind::Choice { options, .. }, SettingSpec::Choice(c)) => {
                if !options.contains(&c.as_str()) {
                    return err(f, format!("'{c}' is not one of: {}", options.join(", ")));
                }
            }
            (
                SettingKind::Series {
                    x: (xn, xu),
                    y: (yn, yu),
                    x_allowed,
                    y_allowed,
                    max_points,
                    ..
                },
                SettingSpec::Series(c),
            ) => {
                if let Some((at, why)) =
                    Series::problem(&c.x, &c.y, *x_allowed, *y_allowed, *max_points)
                {
                    return err(
                        format!("{f}.{at}"),
                        format!("{why} (x: {xn} in {xu}, y: {yn} in {yu})"),
                    );
                }
            }
            (SettingKind::Series { x, y, .. }, _) => {
                return err(
                    f,
                    format!(
                        "must be a curve {{\"x\": [...], \"y\": [...]}} ({} in {}, {} in {})",
                        x.0, x.1, y.0, y.1
                    ),
                );
            }
            (SettingKind::Number { .. }, _) => {
                return err(f, format!("must be a number ({})", s.unit));
            }
            (SettingKind::Choice { options, .. }, _) => {
                return err(f, format!("must be one of: {}", options.join(", ")));
            }
        }
        out.insert(name.clone(), value.clone());
    }
    for s in &scenario.settings {
        out.entry(s.name.to_string())
            .or_insert_with(|| match &s.kind {
                SettingKind::Number { default, .. } => SettingSpec::Number(*default),
                SettingKind::Choice { options, default } => {
                    SettingSpec::Choice(options[*default].to_string())
                }
                SettingKind::Series { default, .. } => SettingSpec::Series(SeriesSpec {
                    x: default.0.to_vec(),
                    y: default.1.to_vec(),
                }),
            });
    }
    Ok(out)
}

impl JobSpec {
    /// The model's scenario run of this job (built-in jobs only).
    pub fn run(&self) -> ScenarioRun {
        let info = self.model().info();
        let index = self
            .scenario
            .as_deref()
            .and_then(|n| info.scenario(n))
            .map_or(0, |(i, _)| i);
        scenario_run(info, index, &self.scenario_settings)
    }

    /// The built-in model's scenario of this job.
    pub fn scenario_info(&self) -> &'static ScenarioInfo {
        let info = self.model().info();
        &info.scenarios[self.run().scenario]
    }

    /// The model (built-in jobs only; see [`JobSpec::is_external`]).
    pub fn model(&self) -> &'static dyn Model {
        find_model(&self.model).expect("validated model")
    }

    /// Whether the samples are evaluated outside sprung (model `external`, ask/tell).
    pub fn is_external(&self) -> bool {
        self.external.is_some()
    }

    /// Whether the samples are evaluated by a simulator command of the configuration file.
    pub fn is_command(&self) -> bool {
        self.simulator.is_some()
    }

    /// Every parameter's value at a point of the varied ones (real units): the varied values
    /// and the fixed ones, by name. Used for simulator commands, which take all of them.
    pub fn all_params(&self, varied: &[f64]) -> BTreeMap<String, f64> {
        let mut all = self.fixed.clone();
        for (p, v) in self.parameters.iter().zip(varied) {
            all.insert(p.name.clone(), *v);
        }
        all
    }

    /// The responses with their units: the built-in model's or the declared ones.
    pub fn responses(&self) -> Vec<ResponseSpec> {
        if let Some(s) = &self.simulator {
            return s.responses.clone();
        }
        match &self.external {
            Some(e) => e.responses.clone(),
            None => self
                .scenario_info()
                .responses
                .iter()
                .map(|r| ResponseSpec {
                    name: r.name.into(),
                    unit: r.unit.into(),
                })
                .collect(),
        }
    }

    /// The design space of the varied parameters, or why it is not one (a stored job that
    /// was edited by hand).
    pub fn checked_space(&self) -> Result<Space, crate::core::doe::SpaceError> {
        Space::new(self.parameters.iter().map(ParamSpec::dimension).collect())
    }

    /// The design space of the varied parameters.
    pub fn space(&self) -> Space {
        self.checked_space().expect("validated bounds")
    }

    /// The plan criterion (a job created from data is never planned; its stored criterion
    /// `data` plans as maximin, as before).
    pub fn criterion(&self) -> LhsCriterion {
        self.criterion.lhs().unwrap_or(LhsCriterion::Maximin)
    }

    /// The objectives in core form.
    pub fn objectives(&self) -> Objectives {
        let t = |terms: &[TermSpec]| {
            terms
                .iter()
                .map(|t| Term {
                    response: t.response.clone(),
                    weight: t.weight,
                    sense: t.sense,
                })
                .collect()
        };
        Objectives {
            handling: t(&self.objectives.handling),
            comfort: t(&self.objectives.comfort),
        }
    }

    /// How the processes choose their nugget.
    pub fn noise(&self) -> Noise {
        self.noise
    }

    /// The kernel the fit starts from: the named one, or Matern 5/2 (the first candidate)
    /// when it is chosen automatically.
    pub fn kernel(&self) -> Kernel {
        self.kernel.named().unwrap_or(Kernel::Matern52)
    }

    /// Which parts of the model the fit chooses (those stored as `auto`).
    pub fn model_choice(&self) -> ModelChoice {
        ModelChoice {
            kernel: self.kernel.is_auto(),
            mean: self.mean_function.is_auto(),
        }
    }

    /// The constraints in core form, against the responses `names` (in the fit's order);
    /// an unknown response (a stored job edited by hand) is `Err(name)`.
    pub fn core_constraints(&self, names: &[&str]) -> Result<Vec<Constraint>, String> {
        let mut out = Vec::new();
        for c in &self.constraints {
            let k = names
                .iter()
                .position(|n| *n == c.response)
                .ok_or_else(|| c.response.clone())?;
            if let Some(b) = c.max {
                out.push(Constraint {
                    response: k,
                    bound: b,
                    upper: true,
                    confidence: c.confidence.unwrap_or(MIN_CONSTRAINT_CONFIDENCE),
                });
            }
            if let Some(b) = c.min {
                out.push(Constraint {
                    response: k,
                    bound: b,
                    upper: false,
                    confidence: c.confidence.unwrap_or(MIN_CONSTRAINT_CONFIDENCE),
                });
            }
        }
        Ok(out)
    }

    /// The processes' regression part: the named one, or the constant mean (the first
    /// candidate) when it is chosen automatically.
    pub fn mean_function(&self) -> MeanFunction {
        self.mean_function.named().unwrap_or(MeanFunction::Constant)
    }

    /// What the surrogates are fitted to.
    pub fn surrogate_mode(&self) -> SurrogateMode {
        self.surrogate_mode
    }

    /// The recommendation scalarisation.
    pub fn method(&self) -> Scalarisation {
        self.recommendation_method
    }

    /// The ratios in core form.
    pub fn ratios(&self) -> Vec<Ratio> {
        self.ratios
            .iter()
            .map(|r| Ratio {
                handling: r.handling,
                comfort: r.comfort,
            })
            .collect()
    }

    /// The model's full parameter vector for a point of the varied parameters (real units).
    pub fn full_params(&self, varied: &[f64]) -> Vec<f64> {
        self.model()
            .info()
            .parameters
            .iter()
            .map(
                |p| match self.parameters.iter().position(|q| q.name == p.name) {
                    Some(i) => varied[i],
                    // A parameter added to the model after the job was stored sits at its nominal.
                    None => self.fixed.get(p.name).copied().unwrap_or(p.nominal),
                },
            )
            .collect()
    }

    /// The model's vehicle vector.
    pub fn vehicle_vector(&self) -> Vec<f64> {
        self.model()
            .info()
            .vehicle
            .iter()
            .map(|v| self.vehicle.get(v.name).copied().unwrap_or(v.default))
            .collect()
    }

    /// Runs the model at a point of the varied parameters.
    pub fn evaluate(&self, varied: &[f64]) -> Result<Vec<f64>, crate::core::sim::SimError> {
        self.model().simulate(
            &self.run(),
            &self.full_params(varied),
            &self.vehicle_vector(),
        )
    }
}

#[cfg(test)]
mod example_jobs {
    use super::*;

    #[test]
    fn the_paper_004_example_job_validates_against_the_catalogue() {
        let request: JobRequest =
            serde_json::from_str(include_str!("../../examples/004-quarter-car-hp.json")).unwrap();
        let spec = request.validate(&Limits::default(), || 1).unwrap();
        assert_eq!(spec.model().info().name, "quarter-car-hp");
        assert_eq!(spec.scenario_info().name, "road-step");
        assert_eq!(spec.ratios().len(), 5);
        assert_eq!(spec.constraints.len(), 1);
    }

    #[test]
    fn every_example_job_on_a_built_in_model_validates() {
        // examples/quarter-car.json runs on the configured simulator of examples/sprung.toml
        // and is checked by the simulator-command tests.
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
        let mut checked = 0;
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            let name = path.file_name().unwrap().to_string_lossy().to_string();
            if !name.ends_with(".json") || name == "quarter-car.json" {
                continue;
            }
            let text = std::fs::read_to_string(&path).unwrap();
            let request: JobRequest =
                serde_json::from_str(&text).unwrap_or_else(|e| panic!("{name}: {e}"));
            let spec = request
                .validate(&Limits::default(), || 1)
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            assert!(find_model(&spec.model).is_some(), "{name}");
            checked += 1;
        }
        assert!(checked >= 10, "{checked} example jobs");
    }
}

#[cfg(test)]
mod series_tests {
    use super::*;
    use crate::core::score::Objectives;
    use crate::core::sim::SettingInfo;

    fn profile_scenario() -> ScenarioInfo {
        static X: [f64; 3] = [0.0, 1.0, 2.0];
        static Y: [f64; 3] = [0.0, 0.1, 0.0];
        ScenarioInfo {
            name: "road-profile",
            description: "test",
            settings: vec![SettingInfo {
                name: "road_profile",
                unit: "",
                description: "test",
                kind: SettingKind::Series {
                    x: ("distance", "m"),
                    y: ("height", "m"),
                    x_allowed: (0.0, 100.0),
                    y_allowed: (-1.0, 1.0),
                    max_points: 5,
                    default: (&X, &Y),
                },
            }],
            responses: Vec::new(),
            default_objectives: Objectives {
                handling: Vec::new(),
                comfort: Vec::new(),
            },
        }
    }

    fn given(v: serde_json::Value) -> BTreeMap<String, SettingSpec> {
        serde_json::from_value(v).unwrap()
    }

    #[test]
    fn a_series_setting_is_checked_naming_the_point_and_filled_with_its_default() {
        let sc = profile_scenario();
        // Default filled in when absent.
        let out = scenario_settings(&sc, None).unwrap();
        assert_eq!(
            out["road_profile"],
            SettingSpec::Series(SeriesSpec {
                x: vec![0.0, 1.0, 2.0],
                y: vec![0.0, 0.1, 0.0]
            })
        );
        // A good curve is kept as given.
        let ok = given(serde_json::json!({"road_profile": {"x": [0, 5], "y": [0, 0.2]}}));
        assert_eq!(
            scenario_settings(&sc, Some(&ok)).unwrap()["road_profile"],
            ok["road_profile"]
        );
        for (v, field, words) in [
            (
                serde_json::json!({"road_profile": {"x": [0, 5, 4], "y": [0, 0, 0]}}),
                "scenario_settings.road_profile.x[2]",
                "not above",
            ),
            (
                serde_json::json!({"road_profile": {"x": [0, 5], "y": [0, 2]}}),
                "scenario_settings.road_profile.y[1]",
                "[-1, 1]",
            ),
            (
                serde_json::json!({"road_profile": {"x": [0, 1, 2, 3, 4, 5], "y": [0, 0, 0, 0, 0, 0]}}),
                "scenario_settings.road_profile.x",
                "from 2 to 5",
            ),
            (
                serde_json::json!({"road_profile": 3}),
                "scenario_settings.road_profile",
                "must be a curve",
            ),
        ] {
            let e = scenario_settings(&sc, Some(&given(v.clone()))).unwrap_err();
            assert_eq!(e.field, field, "{v}");
            assert!(e.message.contains(words), "{v}: {}", e.message);
        }
        // A curve with an unknown key is not a curve (serde's untagged enum refuses it).
        assert!(
            serde_json::from_value::<BTreeMap<String, SettingSpec>>(
                serde_json::json!({"road_profile": {"x": [0, 1], "y": [0, 0], "z": [1]}})
            )
            .is_err()
        );
    }
}
