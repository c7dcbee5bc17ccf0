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

/// Latin-hypercube plan settings.
// The schemas of this and the other request structs deriving `JsonSchema` are openapi.yaml's
// (`http::openapi`), their doc comments the descriptions.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PlanRequest {
    /// Number of samples to plan and simulate, at least 3. The server's maximum is configurable
    /// (`--max-samples`, default 200, never above 1000); more answer 422. A job created
    /// from `data` has no plan: leave it out or give 0.
    #[serde(default, deserialize_with = "whole_number")]
    #[schemars(with = "Option<u64>", range(min = 0, max = 1000), extend("default" = 20))]
    pub samples: Option<u64>,
    /// `maximin` optimises the design for its smallest inter-point distance
    /// (Morris-Mitchell φ_p), `correlation` for the smallest sum of squared column
    /// correlations, `discrepancy` for the smallest centred L2 discrepancy, each by the
    /// enhanced stochastic evolutionary algorithm (Jin, Chen and Sudjianto 2005); `random`
    /// keeps the first draw (a random point in each stratum); `centered` puts every point
    /// at the centre of its strata. Every design has one point per stratum in every
    /// dimension.
    #[schemars(extend("default" = "maximin"))]
    pub criterion: Option<LhsCriterion>,
    /// Candidate exchanges the plan optimiser evaluates (its budget).
    #[serde(default, deserialize_with = "whole_number")]
    #[schemars(
        with = "Option<u64>",
        range(min = 0, max = MAX_PLAN_ITERATIONS),
        extend("default" = 10000)
    )]
    pub iterations: Option<u64>,
    /// Random seed (at most 2^53 - 1). Default is a fresh seed, which is stored and
    /// returned so the job stays reproducible.
    #[serde(default, deserialize_with = "whole_number")]
    #[schemars(with = "Option<u64>", range(min = 0, max = MAX_SEED))]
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

/// A handling:comfort weight pair; the two weights must sum to 1 (tolerance 1e-9).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RatioSpec {
    /// Handling weight.
    #[schemars(range(min = 0, max = 1))]
    pub handling: f64,
    /// Comfort weight.
    #[schemars(range(min = 0, max = 1))]
    pub comfort: f64,
}

/// Gaussian-process surrogate settings.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SurrogateRequest {
    /// `auto` (the default): each process fits every kernel below and keeps the one of
    /// highest leave-one-out log predictive density (the surrogate's `model_selection`
    /// names it and the runner-up); `matern52` (Matérn 5/2), `matern32` (Matérn 3/2) or
    /// `se` (squared exponential) of the length-scaled Euclidean distance;
    /// `matern52_product` / `matern32_product`: product over inputs of one-dimensional
    /// Matérn correlations (as in SMT and egobox).
    #[schemars(extend("default" = "auto"))]
    pub kernel: Option<Auto<Kernel>>,
    /// Likelihood optimiser starts.
    #[serde(default, deserialize_with = "whole_number")]
    #[schemars(with = "Option<u64>", range(min = 1, max = MAX_STARTS), extend("default" = 8))]
    pub starts: Option<u64>,
    /// `per_score` fits one process to each score (the paper's way); `per_response` fits
    /// one process per raw response the objectives use and computes the scores from the
    /// predicted responses with the samples' normalisation.
    #[schemars(extend("default" = "per_score"))]
    pub mode: Option<SurrogateMode>,
    /// `fixed` (a jitter of 1e-12 of the process variance, raised ×100 only if the
    /// factorisation fails, the raise recorded in the surrogate's `nugget_raised_from`:
    /// built-in simulations are deterministic) or `estimated` (a noise variance by maximum
    /// likelihood, for measured data). Default: `fixed` for built-in models, `estimated`
    /// for external ones.
    #[schemars(extend("default" = "fixed"))]
    pub noise: Option<Noise>,
    /// The processes' mean function, estimated by generalised least squares; `auto` chooses
    /// it with the kernel. Default: `auto` when the kernel is `auto`, else `constant`.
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

/// Handling and comfort scores (dimensionless, min-max normalised over the samples; 1 = best
/// sample on every term).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ScoresSpec {
    /// Handling score.
    #[schemars(range(min = -MAX_REFERENCE_SCORE, max = MAX_REFERENCE_SCORE))]
    pub handling: f64,
    /// Comfort score.
    #[schemars(range(min = -MAX_REFERENCE_SCORE, max = MAX_REFERENCE_SCORE))]
    pub comfort: f64,
}
