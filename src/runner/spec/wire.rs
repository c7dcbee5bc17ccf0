//! The wire form of a job as a client sends it (`POST /v1/jobs`, `sprung run`), and how a
//! body is read: shapes first ([`check_shapes`]), then serde naming the failing field.

use super::*;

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

/// The declaration of an external model, as sent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExternalRequest {
    /// Parameters the team sets on its car or simulator.
    pub parameters: Vec<ExternalParamRequest>,
    /// Responses the team measures.
    pub responses: Vec<ExternalResponseRequest>,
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

/// A setting's value in a schema: a number, an option's name (at most 64 characters), or a
/// curve (schema `Curve`, which the model catalogue's bodies derive).
impl schemars::JsonSchema for SettingSpec {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "SettingSpec".into()
    }

    fn inline_schema() -> bool {
        true
    }

    fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
        schemars::json_schema!({
            "oneOf": [
                {"type": "number"},
                {"type": "string", "maxLength": 64},
                {"$ref": "#/components/schemas/Curve"},
            ]
        })
    }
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
