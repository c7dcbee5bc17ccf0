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

/// Body of `POST /v1/jobs`. Only `model` is required; every other field may be left out
/// (or be null) to take the model's or the service's default. Unknown fields, and arrays
/// or other values where an object belongs, are rejected (422). Integer fields also
/// accept whole numbers written as floats (e.g. `20.0`).
// Its schema in openapi.yaml is derived from this type, doc comments as the descriptions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct JobRequest {
    /// Model name, as listed by `GET /v1/models`: a built-in model (`ev-cornering`), a
    /// simulator command of the server's configuration file (its `name`, kind `command`;
    /// none unless the operator registered one), or `external` for a model the team runs
    /// itself (a car on a track, its own simulator), declared in `external`. An unknown
    /// name is refused (422) with the known ones listed.
    #[schemars(extend("examples" = ["ev-cornering", EXTERNAL_MODEL]))]
    pub model: String,
    /// Parameters to vary (at least one, each at most once, and at most the server's
    /// `--max-parameters`, default 16; more answer 422). Default: all of the model's
    /// parameters with their default bounds. Parameters not listed are held at their
    /// nominal value (returned as the job's `request.fixed`).
    #[schemars(length(min = 1))]
    pub parameters: Option<Vec<ParamRequest>>,
    /// Vehicle and scenario data overrides by name (see the model's `vehicle` list), each
    /// in that datum's unit and within its `min_allowed`..`max_allowed`.
    #[schemars(extend("example" = {"sprung_mass_kg": 250}))]
    pub vehicle: Option<BTreeMap<String, f64>>,
    /// Plan settings.
    pub plan: Option<PlanRequest>,
    /// Handling and comfort objectives. Default is the model's (the paper's).
    pub objectives: Option<ObjectivesSpec>,
    /// Handling:comfort ratios to recommend for: between 1 and 101, each summing to 1
    /// (tolerance 1e-9). Default: the nine ratios 0.1:0.9, 0.2:0.8, ..., 0.9:0.1.
    #[schemars(length(min = 1, max = MAX_RATIOS))]
    pub ratios: Option<Vec<RatioSpec>>,
    /// Surrogate settings.
    pub surrogate: Option<SurrogateRequest>,
    /// `weighted_sum` (the paper's: maximise w_h handling + w_c comfort), `tchebycheff`
    /// (augmented Tchebycheff distance to the utopia point, which also reaches concave
    /// stretches of the front) or `achievement` (augmented achievement scalarisation from
    /// the aspiration `reference_point`: an attainable aspiration gives a point that
    /// dominates it).
    #[schemars(extend("default" = "weighted_sum"))]
    pub recommendation_method: Option<Scalarisation>,
    /// Aspiration scores for `recommendation_method` `achievement` (422 with any other
    /// method). Default is the nominal point's predicted scores.
    pub reference_point: Option<ScoresSpec>,
    /// Required with model `external` (422 with any other model): the parameters the team
    /// sets and the responses it measures. An external job takes no `parameters` or
    /// `vehicle` and needs `objectives` over its declared responses; its plan needs at
    /// least max(3, parameters + 1) samples. Its plan is stored at once and the job is
    /// `running` while it waits for results (it does not count against
    /// `--max-queued-jobs`).
    pub external: Option<ExternalRequest>,
    /// Data the team already has, for model `external` only (422 `data` with any other
    /// model): the job is created from it instead of a plan. Either CSV text with a
    /// header row naming each declared parameter and response once (as `name` or `name
    /// [unit]`; a unit must match the declared one; columns in any order), then one row
    /// per measurement; or an array of objects with a number for each declared parameter
    /// and response. Rows with the same parameter values are repeats of one sample (the
    /// fit uses their mean). Every value must be finite, within its parameter's bounds, a
    /// whole number for scale `integer` and one of the levels for `levels`. A parameter
    /// that declares neither `low` nor `high` (nor levels) takes its bounds from the
    /// data's smallest and largest value (listed in the job's `request.data.inferred_bounds`).
    /// Errors answer 422 naming the cell: `data.line[n].<column>` (n the 1-based line of
    /// the text), `data.header[k]` (unknown, repeated or wrong-unit column), `data.header`
    /// (missing column), `data[i].<name>` for JSON rows, or `data` (no rows, more distinct
    /// settings than `--max-samples`, fewer than max(3, parameters + 1)). A body above
    /// `--max-body-bytes` answers 413. Such a job takes no `plan` beyond `plan.seed`
    /// (`plan.samples` absent or 0): it is stored `running` with its samples done in the
    /// creating transaction, fitted at once, and `done` after the fit. It takes no later
    /// results (409): a new job from all of the data gives the answer for more rows.
    // `default` changes nothing for an `Option` (absent is `None`); it tells the schema's
    // derive that a field with its own schema is not required.
    #[serde(default)]
    #[schemars(schema_with = "data_schema")]
    pub data: Option<serde_json::Value>,
    /// The built-in model's scenario (see `scenarios` of GET /v1/models/{name}); default its
    /// first. 422 for an unknown one or with model `external`.
    #[schemars(length(max = 64))]
    pub scenario: Option<String>,
    /// The scenario's settings by name, each a number in the setting's range, the name of one
    /// of its options, or for a `series` setting a curve `{"x": [...], "y": [...]}` (x
    /// strictly increasing; both within the setting's allowed ranges; 2 to `max_points`
    /// points); the others take their defaults. 422 names an unknown setting, a value of the
    /// wrong kind or out of range, and for a curve the point
    /// (`scenario_settings.road_profile.x[3]`).
    pub scenario_settings: Option<BTreeMap<String, SettingSpec>>,
    /// Bounds on responses that recommendations and the front must respect (paper 000
    /// minimises vibration subject to a maximum roll angle). Each constrained response gets
    /// its own surrogate unless the objectives already model it. 422 names an unknown
    /// response, an entry with neither max nor min, min >= max, a response listed twice, or
    /// more than 8 entries.
    #[schemars(length(max = MAX_CONSTRAINTS))]
    pub constraints: Option<Vec<ConstraintSpec>>,
}

/// A job's `data`: CSV text, an array of row objects, or nothing.
fn data_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
    schemars::json_schema!({
        "anyOf": [
            {
                "type": "string",
                "example": "compression_knob [1],spring_index [1],roll_angle_rms [rad],heave_acceleration_rms [m/s^2]\n\
                3,1,0.0121,0.84\n\
                3,1,0.0125,0.86\n\
                9,2,0.0102,0.93\n",
            },
            {
                "type": "array",
                "minItems": 1,
                "items": {"type": "object", "additionalProperties": {"type": "number"}},
            },
            {"type": "null"},
        ],
    })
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
    #[schemars(with = "Option<u64>", range(min = 0, max = MAX_SAMPLES_CEILING), extend("default" = 20))]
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ConstraintSpec {
    /// Response name.
    pub response: String,
    /// Largest allowed value, in the response's unit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(range(min = -MAX_CONSTRAINT_BOUND, max = MAX_CONSTRAINT_BOUND))]
    pub max: Option<f64>,
    /// Smallest allowed value, in the response's unit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(range(min = -MAX_CONSTRAINT_BOUND, max = MAX_CONSTRAINT_BOUND))]
    pub min: Option<f64>,
    /// Posterior probability with which recommendations and predicted front points must
    /// meet the bounds (default 0.5, the surrogate mean meets them; 0.95 keeps the mean
    /// 1.645 sd inside). Outside [0.5, 0.999] answers 422 naming
    /// `constraints[i].confidence`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(range(min = MIN_CONSTRAINT_CONFIDENCE, max = MAX_CONSTRAINT_CONFIDENCE))]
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
    /// `fixed` (a jitter of 2.2e-14 of the process variance, or n·2.2e-16 on n samples if
    /// larger; raised ×100 only if the factorisation fails, the raise recorded in the
    /// surrogate's `nugget_raised_from`: built-in simulations are deterministic) or
    /// `estimated` (a noise variance by maximum likelihood, for measured data). Default:
    /// `fixed` for built-in models, `estimated` for external ones.
    #[schemars(extend("default" = "fixed"))]
    pub noise: Option<Noise>,
    /// The processes' mean function, estimated by generalised least squares; `auto` chooses
    /// it with the kernel. Default: `auto` when the kernel is `auto`, else `constant`.
    pub mean: Option<Auto<MeanFunction>>,
}

/// The declaration of an external model, as sent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(rename = "ExternalModel", extend("example" = external_example()))]
pub struct ExternalRequest {
    /// At most `--max-parameters` (default 16), each name once.
    #[schemars(length(min = 1))]
    pub parameters: Vec<ExternalParamRequest>,
    /// Responses the team measures.
    #[schemars(length(min = 1, max = MAX_EXTERNAL_RESPONSES))]
    pub responses: Vec<ExternalResponseRequest>,
}

/// The example of [`ExternalRequest`]'s schema.
fn external_example() -> serde_json::Value {
    serde_json::json!({
        "parameters": [
            {"name": "compression_knob", "unit": "1", "scale": "integer", "low": 1, "high": 12},
            {"name": "rebound_knob", "unit": "1", "scale": "integer", "low": 1, "high": 22},
            {"name": "spring_index", "unit": "1", "levels": [1, 2, 3]},
        ],
        "responses": [
            {"name": "lap_time_s", "unit": "s"},
            {"name": "body_accel_rms", "unit": "m/s^2"},
        ],
    })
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

/// A field of a body read field by field, as sent: absent, a `T`, or a value that is not one,
/// kept so that the body's checks refuse it in their own order and words (serde's error for a
/// wrong type would come first, in the order of the keys, and in serde's words). Its schema
/// is `T`'s: what the checks accept.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Sent<T> {
    /// Not in the body (with `#[serde(default)]`).
    #[default]
    Absent,
    /// A `T`.
    Is(T),
    /// Anything else, `null` included unless `T` reads it.
    Not(serde_json::Value),
}

impl<'de, T: serde::de::DeserializeOwned> Deserialize<'de> for Sent<T> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = serde_json::Value::deserialize(d)?;
        Ok(match T::deserialize(&v) {
            Ok(t) => Sent::Is(t),
            Err(_) => Sent::Not(v),
        })
    }
}

impl<T: schemars::JsonSchema> schemars::JsonSchema for Sent<T> {
    fn inline_schema() -> bool {
        true
    }

    fn schema_name() -> std::borrow::Cow<'static, str> {
        format!("Sent_{}", T::schema_name()).into()
    }

    fn json_schema(generator: &mut schemars::SchemaGenerator) -> schemars::Schema {
        generator.subschema_for::<T>()
    }
}

/// Adds `names` to a schema's `required`: the fields of a body read as sent ([`Sent`], with
/// `#[serde(default)]`, so that a missing one is refused by the body's checks in their words)
/// that the checks require.
pub fn required(names: &'static [&'static str]) -> impl Fn(&mut schemars::Schema) {
    move |schema: &mut schemars::Schema| {
        let list = schema
            .ensure_object()
            .entry("required")
            .or_insert_with(|| serde_json::Value::Array(Vec::new()));
        if let serde_json::Value::Array(list) = list {
            list.extend(names.iter().map(|n| serde_json::Value::from(*n)));
        }
    }
}

/// Checks that `v` is a JSON object of only `fields` before its fields are read: `field` (its
/// path, `body` for the body) with `not_object` otherwise, or the first unknown key (under
/// `field` unless it is the body) with `unknown`.
pub fn check_fields(
    v: &serde_json::Value,
    field: &str,
    fields: &[&str],
    not_object: &str,
    unknown: &str,
) -> Result<(), FieldError> {
    let Some(m) = v.as_object() else {
        return err(field, not_object);
    };
    if let Some(k) = m.keys().find(|k| !fields.contains(&k.as_str())) {
        let at = if field == "body" {
            k.clone()
        } else {
            format!("{field}.{k}")
        };
        return err(at, unknown);
    }
    Ok(())
}
