//! The API's response bodies as typed structs, made here from the store's rows and served by
//! `http` (the stored results, built at the fit, are served as stored: [`SurrogateList`],
//! [`RecommendationList`] and [`ParetoFront`] describe what `http` writes around them). Their JSON Schemas are derived from these types (schemars, doc comments as the
//! descriptions) and are openapi.yaml's `components/schemas` of the same names:
//! `http::openapi::document` takes them from [`component_schemas`], and `tests/api/openapi.rs`
//! fails when the committed document differs (`UPDATE_OPENAPI=1` rewrites it).
//!
//! Served bytes: every body is written through a `serde_json::Value` ([`to_json`], [`bytes`]),
//! whose object keys are sorted, as the `json!` bodies of earlier releases were; so a struct's
//! field order is its schema's, and the bytes clients receive do not depend on it.

use schemars::{JsonSchema, Schema, SchemaGenerator, generate::SchemaSettings, json_schema};
use serde::Serialize;
use serde_json::Value;

mod answers;
mod models;
mod samples;
mod service;

pub use answers::{ExtensionCreated, ExtensionList, ResultsRecorded, SampleFailed};
pub use models::{
    Curve, CurveAxis, Model, ModelKind, ModelList, ModelParameter, ModelResponse, Objectives,
    Scenario, Setting, SimulateResult, Study, Term, Trace, VehicleDatum,
};
pub use samples::{Sample, SampleList, SampleParameter, SampleStatus, request_params};
pub use service::{
    Health, ModelQueue, Problem, PublishToStored, Readiness, RunningTask, TaskQueue, Worker,
    Workers,
};

use super::spec::EXTERNAL_MODEL;
use crate::core::gp::{Kernel, MeanFunction, Noise};
use crate::core::study::{Scalarisation, SurrogateMode};
use crate::store::{JobRow, JobStatus};

/// The JSON value of a body (object keys sorted).
pub fn to_json<T: Serialize>(body: &T) -> Value {
    serde_json::to_value(body).expect("response bodies serialise: string keys only")
}

/// The served bytes of a body: those of [`to_json`].
pub fn bytes<T: Serialize>(body: &T) -> Vec<u8> {
    to_json(body).to_string().into_bytes()
}

/// The JSON Schemas of the bodies typed here (and of the types they name), by schema name,
/// with `$ref`s into `#/components/schemas/`: what openapi.yaml's schemas of those names are.
pub fn component_schemas() -> serde_json::Map<String, Value> {
    let mut generator = SchemaSettings::draft2020_12()
        .for_serialize()
        .with(|s| s.definitions_path = "/components/schemas".into())
        .into_generator();
    generator.subschema_for::<Job>();
    generator.subschema_for::<JobList>();
    generator.subschema_for::<RecommendationList>();
    generator.subschema_for::<ParetoFront>();
    generator.subschema_for::<SurrogateList>();
    generator.subschema_for::<SampleList>();
    generator.subschema_for::<Problem>();
    generator.subschema_for::<Health>();
    generator.subschema_for::<Readiness>();
    generator.subschema_for::<Workers>();
    generator.subschema_for::<ModelList>();
    generator.subschema_for::<SimulateResult>();
    generator.subschema_for::<ExtensionList>();
    generator.subschema_for::<ExtensionCreated>();
    generator.subschema_for::<ResultsRecorded>();
    generator.subschema_for::<SampleFailed>();
    let mut schemas = generator.take_definitions(true);
    schemas.values_mut().for_each(drop_number_formats);
    schemas
}

/// Removes the `format`s schemars gives Rust's number types (`uint64`, `double`, ...): the
/// JSON says nothing of them, and the ranges that matter are `minimum`/`maximum`.
pub fn drop_number_formats(schema: &mut Value) {
    const RUST_NUMBERS: [&str; 12] = [
        "int8", "int16", "int32", "int64", "int", "uint8", "uint16", "uint32", "uint64", "uint",
        "float", "double",
    ];
    match schema {
        Value::Object(map) => {
            if map
                .get("format")
                .and_then(Value::as_str)
                .is_some_and(|f| RUST_NUMBERS.contains(&f))
            {
                map.remove("format");
            }
            map.values_mut().for_each(drop_number_formats);
        }
        Value::Array(items) => items.iter_mut().for_each(drop_number_formats),
        _ => {}
    }
}

/// Removes `names` from a schema's `required`: fields that bodies stored or served by older
/// releases lack, or that are documented as optional although this release always writes them.
fn not_required(names: &'static [&'static str]) -> impl Fn(&mut Schema) {
    move |schema: &mut Schema| {
        if let Some(Value::Array(required)) = schema.get_mut("required") {
            required.retain(|r| !names.iter().any(|n| r == n));
        }
    }
}

impl JsonSchema for JobStatus {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "JobStatus".into()
    }

    fn json_schema(_: &mut SchemaGenerator) -> Schema {
        let names = [
            JobStatus::Queued,
            JobStatus::Running,
            JobStatus::Fitting,
            JobStatus::Done,
            JobStatus::Failed,
            JobStatus::Cancelled,
        ]
        .map(JobStatus::as_str);
        json_schema!({
            "type": "string",
            "description": "`queued` waiting for the runner; `running` samples being simulated, or for an\nexternal job, waiting for results to be posted (`awaiting_results`; its provisional\nsurrogates, recommendations and front are served once enough samples are done); `fitting`\nsurrogates, recommendations and front being computed; `done` results available;\n`failed` stopped by an error (see `error`); `cancelled` by a client.\n",
            "enum": names,
        })
    }
}

/// A job: its state, progress, stored request and links (`GET /v1/jobs/{id}`, and the job
/// in the answers of `POST /v1/jobs`, cancel, extend and result posts).
#[derive(Debug, Clone, Serialize, JsonSchema)]
#[schemars(transform = not_required(&["awaiting_results"]))]
// `request` is a JobSpec unless this sprung cannot read it (`request_error`).
#[schemars(extend(
    "if" = {"properties": {"request_error": {"type": "string"}}, "required": ["request_error"]},
    "then" = {"properties": {"request": {"type": "object", "description": "The request as stored by the sprung that created the job."}}},
    "else" = {"properties": {"request": {"$ref": "#/components/schemas/JobSpec"}}},
))]
pub struct Job {
    #[schemars(range(min = 1))]
    pub id: i64,
    pub status: JobStatus,
    pub model: String,
    pub progress: Progress,
    /// An external job that is running, i.e. waiting for results to be posted.
    pub awaiting_results: bool,
    /// Seed actually used (also `request.seed`).
    #[schemars(range(min = 0, max = 9_007_199_254_740_991u64))]
    pub seed: i64,
    /// The stored, fully defaulted request (schema `JobSpec`); a job stored by a sprung whose options this one does not know (see `request_error`) is served as stored.
    #[schemars(schema_with = "any_object")]
    pub request: Value,
    /// Null when this sprung reads the stored `request`. Otherwise why not, naming the job and the field (e.g. a kernel or noise name of another version), as the 409 of the job's extensions and extra ratios says; such a job is still served with its samples and stored results, and a queued one fails with this reason.
    pub request_error: Option<String>,
    /// Version of sprung that created the job.
    pub sprung_version: String,
    /// Why the job failed; null otherwise.
    pub error: Option<String>,
    pub cancel_requested: bool,
    /// RFC 3339, UTC.
    #[schemars(extend("format" = "date-time"))]
    pub created_at: String,
    /// When evaluation started; null while queued.
    #[schemars(extend("format" = "date-time"))]
    pub started_at: Option<String>,
    /// When the job reached a final state; null before.
    #[schemars(extend("format" = "date-time"))]
    pub finished_at: Option<String>,
    #[schemars(extend("format" = "date-time"))]
    pub updated_at: String,
    pub links: JobLinks,
}

fn any_object(_: &mut SchemaGenerator) -> Schema {
    json_schema!({"type": "object"})
}

/// How far a job's samples are.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct Progress {
    /// With `--nats`, in `GET /v1/jobs/{id}` only: pending samples a worker is evaluating now.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(with = "u64")]
    pub samples_in_flight: Option<u64>,
    /// Samples not evaluated (simulated or measured) yet.
    pub samples_pending: u64,
    /// Samples simulated successfully.
    pub samples_done: u64,
    /// Samples whose simulation failed.
    pub samples_failed: u64,
    /// Samples planned.
    pub samples_total: u64,
    /// (done + failed) / total; 0 when nothing is planned.
    #[schemars(range(min = 0, max = 1))]
    pub fraction: f64,
}

/// Where a job's parts are.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct JobLinks {
    #[serde(rename = "self")]
    #[schemars(extend("format" = "uri-reference", "example" = "/v1/jobs/1"))]
    pub self_: String,
    #[schemars(extend("format" = "uri-reference"))]
    pub samples: String,
    #[schemars(extend("format" = "uri-reference"))]
    pub surrogates: String,
    #[schemars(extend("format" = "uri-reference"))]
    pub recommendations: String,
    #[schemars(extend("format" = "uri-reference"))]
    pub pareto: String,
    /// External jobs only; the samples to run next.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(with = "String", extend("format" = "uri-reference"))]
    pub pending_samples: Option<String>,
    /// External jobs only; where to post results.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(with = "String", extend("format" = "uri-reference"))]
    pub responses: Option<String>,
}

impl Job {
    /// The body of a stored job.
    pub fn new(j: &JobRow) -> Job {
        let count = |n: i64| u64::try_from(n).unwrap_or(0);
        let fraction = if j.samples_total > 0 {
            (j.samples_done + j.samples_failed) as f64 / j.samples_total as f64
        } else {
            0.0
        };
        let base = format!("/v1/jobs/{}", j.id);
        let pending = (j.samples_total - j.samples_done - j.samples_failed).max(0);
        let external = j.model == EXTERNAL_MODEL;
        Job {
            id: j.id,
            status: j.status,
            model: j.model.clone(),
            progress: Progress {
                samples_in_flight: None,
                samples_pending: count(pending),
                samples_done: count(j.samples_done),
                samples_failed: count(j.samples_failed),
                samples_total: count(j.samples_total),
                fraction,
            },
            awaiting_results: external && j.status == JobStatus::Running && pending > 0,
            seed: j.seed,
            request: j.request.clone(),
            // A job stored by a sprung whose options this one does not know is served as
            // stored, saying why (the 409 of its queries, or the runner's reason for failing it).
            request_error: super::job::job_spec(j.id, &j.request)
                .err()
                .map(|e| e.to_string()),
            sprung_version: j.sprung_version.clone(),
            error: j.error.clone(),
            cancel_requested: j.cancel_requested,
            created_at: j.created_at.clone(),
            started_at: j.started_at.clone(),
            finished_at: j.finished_at.clone(),
            updated_at: j.updated_at.clone(),
            links: JobLinks {
                self_: base.clone(),
                samples: format!("{base}/samples"),
                surrogates: format!("{base}/surrogates"),
                recommendations: format!("{base}/recommendations"),
                pareto: format!("{base}/pareto"),
                pending_samples: external.then(|| format!("{base}/samples?status=pending")),
                responses: external.then(|| format!("{base}/responses")),
            },
        }
    }
}

/// A page of the caller's jobs (`GET /v1/jobs`).
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct JobList {
    /// Newest first.
    pub jobs: Vec<Job>,
    /// Number of jobs matching the filter.
    #[schemars(range(min = 0))]
    pub total: i64,
    #[schemars(range(min = 1, max = 100))]
    pub limit: i64,
    #[schemars(range(min = 0))]
    pub offset: i64,
}

// ------------------------------------------------------------------ recommendations and front

fn names_schema(names: &[&str], nullable: bool) -> Schema {
    let mut names: Vec<Value> = names.iter().map(|n| Value::from(*n)).collect();
    if nullable {
        names.push(Value::Null);
        json_schema!({"type": ["string", "null"], "enum": names})
    } else {
        json_schema!({"type": "string", "enum": names})
    }
}

fn scalarisation_name(_: &mut SchemaGenerator) -> Schema {
    names_schema(&Scalarisation::NAMES, false)
}

fn surrogate_mode_name(_: &mut SchemaGenerator) -> Schema {
    names_schema(&SurrogateMode::NAMES, false)
}

/// The scores' shape of the request's `reference_point` (`ScoresSpec`), or null.
fn scores_spec_or_null(_: &mut SchemaGenerator) -> Schema {
    json_schema!({"anyOf": [{"$ref": "#/components/schemas/ScoresSpec"}, {"type": "null"}]})
}

/// A handling:comfort weight pair summing to 1.
#[derive(Debug, Clone, Copy, Serialize, JsonSchema)]
pub struct Ratio {
    #[schemars(range(min = 0, max = 1))]
    pub handling: f64,
    #[schemars(range(min = 0, max = 1))]
    pub comfort: f64,
}

/// A handling and a comfort score (dimensionless).
#[derive(Debug, Clone, Copy, Serialize, JsonSchema)]
#[schemars(inline)]
pub struct ScorePair {
    pub handling: f64,
    pub comfort: f64,
}

impl From<(f64, f64)> for ScorePair {
    fn from((handling, comfort): (f64, f64)) -> Self {
        ScorePair { handling, comfort }
    }
}

/// A varied parameter's value in its unit.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct ParameterValue {
    pub name: String,
    /// Value in `unit`.
    pub value: f64,
    /// SI unit symbol, e.g. `N/m`.
    pub unit: String,
}

/// Surrogate posterior mean and standard deviation of a score (dimensionless).
#[derive(Debug, Clone, Copy, Serialize, JsonSchema)]
pub struct Prediction {
    pub mean: f64,
    #[schemars(range(min = 0))]
    pub sd: f64,
}

#[derive(Debug, Clone, Copy, Serialize, JsonSchema)]
pub struct PredictedScores {
    pub handling: Prediction,
    pub comfort: Prediction,
    pub total: Prediction,
}

/// Scores (dimensionless); `total` is the ratio-weighted sum.
#[derive(Debug, Clone, Copy, Serialize, JsonSchema)]
pub struct Scores {
    pub handling: f64,
    pub comfort: f64,
    pub total: f64,
}

/// The best evaluated sample for this ratio, with its scores (dimensionless).
#[derive(Debug, Clone, Copy, Serialize, JsonSchema)]
pub struct BestSample {
    pub sample_index: usize,
    pub handling: f64,
    pub comfort: f64,
    pub total: f64,
}

/// The centre of the design box (the paper's baseline), simulated, with its scores (dimensionless).
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct Baseline {
    pub parameters: Vec<ParameterValue>,
    pub handling: f64,
    pub comfort: f64,
    pub total: f64,
}

/// Percent change over the baseline, `100 * (new - baseline) / |baseline|`; null when the baseline score is 0 or the recommendation could not be verified.
#[derive(Debug, Clone, Copy, Serialize, JsonSchema)]
pub struct Improvement {
    pub predicted_total_percent: Option<f64>,
    pub verified_total_percent: Option<f64>,
    pub verified_handling_percent: Option<f64>,
    pub verified_comfort_percent: Option<f64>,
}

/// A constraint of the job at a recommended point.
#[derive(Debug, Clone, Serialize, JsonSchema)]
#[schemars(inline)]
pub struct ConstraintAtPoint {
    pub response: String,
    pub unit: String,
    #[schemars(extend("enum" = ["max", "min"]))]
    pub bound: &'static str,
    /// The bound, in the response's unit.
    pub value: f64,
    pub predicted: Prediction,
    /// bound - mean (max) or mean - bound (min), in the response's unit; positive when it holds.
    pub predicted_margin: f64,
    #[schemars(range(min = 0, max = 1))]
    pub probability_satisfied: f64,
    /// The constraint's required probability (0.5 unless the job set it).
    #[schemars(range(min = 0.5, max = 1))]
    pub confidence: f64,
    /// predicted_margin - Φ⁻¹(confidence)·sd, in the response's unit; the point meets the constraint on the surrogate when it is not negative (within 1e-4 of the response's span over the samples).
    pub margin_at_confidence: f64,
    /// The verification run's value (null for external models).
    pub verified_value: Option<f64>,
    /// True when the verification run broke the constraint.
    pub verified_violated: Option<bool>,
}

/// The recommended setting for one ratio, as stored at the fit and served.
#[derive(Debug, Clone, Serialize, JsonSchema)]
#[schemars(transform = not_required(&[
    "method_description",
    "reference_point",
    "surrogate_mode_description",
    "verification_note",
    "n_samples",
    "probability_better_than_baseline",
    "constraints",
    "feasible_on_surrogate",
]))]
pub struct Recommendation {
    pub ratio: Ratio,
    /// Scalarisation that chose the point (the job's recommendation_method).
    #[schemars(schema_with = "scalarisation_name")]
    pub method: &'static str,
    pub method_description: &'static str,
    /// The utopia point (tchebycheff) or aspiration point (achievement) the scalarisation measured from; null for the weighted sum.
    #[schemars(schema_with = "scores_spec_or_null")]
    pub reference_point: Option<ScorePair>,
    #[schemars(schema_with = "surrogate_mode_name")]
    pub surrogate_mode: &'static str,
    pub surrogate_mode_description: &'static str,
    /// Recommended values of the varied parameters, each in its unit.
    pub parameters: Vec<ParameterValue>,
    pub predicted: PredictedScores,
    pub best_sample: BestSample,
    /// Scores of a simulation at the recommended point (with the samples' normalisation); null when that simulation failed.
    pub verification: Option<Scores>,
    /// External jobs and jobs on a simulator command; why there is no verification, baseline or improvement (sprung cannot run an external model, and does not run a command at recommended settings).
    pub verification_note: Option<&'static str>,
    /// Samples the surrogates behind this recommendation were fitted to.
    #[schemars(range(min = 3))]
    pub n_samples: usize,
    /// Probability under the surrogates that the weighted total at the recommended point exceeds the nominal point's, from each process's posterior covariance between the two points (handling and comfort processes taken as independent).
    #[schemars(range(min = 0, max = 1))]
    pub probability_better_than_baseline: f64,
    /// The job's constraints at the recommended point (empty without constraints). The point meets each with the constraint's confidence on the surrogate (a quadratic-penalty continuation on mean + Φ⁻¹(confidence)·sd); with the default 0.5 a point on a bound holds it with probability about 0.5, so read `probability_satisfied` and `verified_violated`, or ask for a higher `confidence`.
    pub constraints: Vec<ConstraintAtPoint>,
    /// False when no point of the space meets the constraints on the surrogate; the point is then the least infeasible found.
    pub feasible_on_surrogate: bool,
    /// Null when the baseline simulation failed.
    pub baseline: Option<Baseline>,
    /// Null when there is no baseline.
    pub improvement_over_baseline: Option<Improvement>,
    /// What every score is measured in (dimensionless, min-max normalised).
    pub score_unit: &'static str,
}

/// `GET /v1/jobs/{id}/recommendations`: the stored recommendations (as their sprung stored
/// them), or those of the asked `ratios`.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct RecommendationList {
    pub job_id: i64,
    #[schemars(with = "Vec<Recommendation>")]
    pub recommendations: Vec<Value>,
}

/// A point of the front: an evaluated sample or a surrogate optimum of the ratio sweep.
#[derive(Debug, Clone, Serialize, JsonSchema)]
#[schemars(transform = not_required(&["method"]))]
pub struct FrontPoint {
    /// `evaluated`: a simulated sample; `predicted`: a surrogate optimum of the ratio sweep.
    #[schemars(extend("enum" = ["evaluated", "predicted"]))]
    pub source: &'static str,
    /// Plan index of an evaluated point; null for predicted points.
    #[schemars(range(min = 0))]
    pub sample_index: Option<usize>,
    /// Handling weight whose optimum a predicted point is; null for evaluated points.
    #[schemars(range(min = 0, max = 1))]
    pub ratio_handling: Option<f64>,
    /// Scalarisation that found a predicted point; null for evaluated points.
    #[schemars(extend("enum" = ["weighted_sum", "tchebycheff", null]))]
    pub method: Option<&'static str>,
    /// Varied parameters, each in its unit.
    pub parameters: Vec<ParameterValue>,
    /// Handling score (dimensionless; predicted mean for predicted points).
    pub handling: f64,
    /// Comfort score (dimensionless; predicted mean for predicted points).
    pub comfort: f64,
}

/// A stretch between two adjacent sweep ratios that the weighted sum jumps over.
#[derive(Debug, Clone, Serialize, JsonSchema)]
#[schemars(inline, transform = not_required(&["detail"]))]
pub struct WeightedSumGap {
    pub ratio_handling_from: f64,
    pub ratio_handling_to: f64,
    pub from: ScorePair,
    pub to: ScorePair,
    #[schemars(range(min = 1))]
    pub unsupported_points: usize,
    pub detail: &'static str,
}

/// The front as stored at the fit (served with `job_id` first, as [`ParetoFront`]).
#[derive(Debug, Clone, Serialize, JsonSchema)]
#[schemars(transform = not_required(&["n_samples", "weighted_sum_gaps"]))]
pub struct Front {
    pub score_unit: &'static str,
    /// Samples the surrogates behind the front were fitted to.
    #[schemars(range(min = 3))]
    pub n_samples: usize,
    /// Number of handling weights in the sweep (0, 0.02, ..., 1).
    #[schemars(extend("example" = 51))]
    pub sweep_ratios: usize,
    pub points: Vec<FrontPoint>,
    /// Stretches between two adjacent sweep ratios that the weighted sum jumps over, where Tchebycheff finds non-dominated points below the chord joining the two weighted-sum optima (unreachable by any weighted sum).
    pub weighted_sum_gaps: Vec<WeightedSumGap>,
}

/// `GET /v1/jobs/{id}/pareto`: the stored front with its job's id (the schema of what
/// `http` writes: `"job_id"` put before the stored front's keys).
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct ParetoFront {
    pub job_id: i64,
    #[serde(flatten)]
    pub front: Front,
}

// ------------------------------------------------------------------ surrogates

fn kernel_name(_: &mut SchemaGenerator) -> Schema {
    names_schema(&Kernel::NAMES, false)
}

fn mean_function_name(_: &mut SchemaGenerator) -> Schema {
    names_schema(&MeanFunction::NAMES, false)
}

fn noise_name(_: &mut SchemaGenerator) -> Schema {
    names_schema(&Noise::NAMES, false)
}

/// Leave-one-out prediction of one training sample, in the surrogate's `output_unit`.
#[derive(Debug, Clone, Copy, Serialize, JsonSchema)]
pub struct LooPoint {
    pub sample_index: usize,
    pub observed: f64,
    pub predicted: f64,
    pub sd: f64,
    pub standardised_residual: f64,
}

/// How well a surrogate predicts its own training samples.
#[derive(Debug, Clone, Serialize, JsonSchema)]
#[schemars(transform = not_required(&["supported", "warnings"]))]
pub struct Diagnostics {
    /// Leave-one-out coefficient of determination; null when the training scores do not vary.
    #[schemars(with = "Option<f64>")]
    pub loo_q2: f64,
    /// Leave-one-out root mean square error, in `output_unit`.
    pub loo_rmse: f64,
    /// Largest absolute leave-one-out error, in `output_unit`.
    pub loo_max_abs_error: f64,
    /// Fraction of samples inside their leave-one-out 95 % interval.
    #[schemars(range(min = 0, max = 1))]
    pub loo_coverage_95: f64,
    /// Mean squared standardised leave-one-out residual; about 1 when the predicted variances are calibrated.
    #[schemars(range(min = 0))]
    pub variance_adequacy: f64,
    /// Concentrated log marginal likelihood of the standardised outputs.
    pub log_marginal_likelihood: f64,
    /// Whether the data support the fit (no `warnings`).
    pub supported: bool,
    /// Why the data may not support the fit: fewer than 2 samples per parameter + 1, training values that barely vary (relative spread below 1e-6), or LOO Q2 below 0.5.
    pub warnings: Vec<String>,
    pub loo: Vec<LooPoint>,
}

/// One curve of a main effect.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct MainEffect {
    pub input: String,
    /// The parameter's unit, that of `x`.
    pub unit: String,
    /// Grid of the parameter's values (21 evenly spaced unit-box points, or each level of a discrete parameter), in `unit`.
    pub x: Vec<f64>,
    pub x_unit_box: Vec<f64>,
    /// Posterior mean of the surrogate averaged over the other parameters with this one at `x`, in `output_unit`.
    #[schemars(with = "Vec<Option<f64>>")]
    pub mean: Vec<f64>,
    /// `mean` - 1.96 posterior sd of that average.
    #[schemars(with = "Vec<Option<f64>>")]
    pub lo: Vec<f64>,
    /// `mean` + 1.96 posterior sd of that average.
    #[schemars(with = "Vec<Option<f64>>")]
    pub hi: Vec<f64>,
}

/// Variance-based sensitivity of the surrogate's posterior mean over the job's parameter box, each parameter uniform on its unit-box coordinate (over its levels when discrete) and independent (`method` says how it is estimated). Absent in fits stored before it existed.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct Sensitivity {
    pub method: &'static str,
    /// Parameter names, the order of every array below.
    pub inputs: Vec<String>,
    /// First-order Sobol index S_i of each parameter: the share of the output variance its main effect explains (dimensionless, 0 to 1 up to estimation error).
    #[schemars(with = "Vec<Option<f64>>")]
    pub first_order: Vec<f64>,
    /// Standard deviation of each S_i: the surrogate's uncertainty (posterior sample paths) and the Monte Carlo error (bootstrap) combined.
    #[schemars(with = "Vec<Option<f64>>")]
    pub first_order_sd: Vec<f64>,
    /// Total Sobol index ST_i: the share of the variance that involves the parameter, interactions included (dimensionless).
    #[schemars(with = "Vec<Option<f64>>")]
    pub total: Vec<f64>,
    #[schemars(with = "Vec<Option<f64>>")]
    pub total_sd: Vec<f64>,
    /// Variance of the posterior mean over the box, in `output_unit` squared.
    #[schemars(with = "Option<f64>")]
    pub variance: f64,
    /// Base rows of the pick-freeze estimates.
    pub base_rows: usize,
    /// One curve per parameter, in `inputs` order.
    pub main_effects: Vec<MainEffect>,
}

/// A model the automatic choice tried, with its criterion values.
#[derive(Debug, Clone, Copy, Serialize, JsonSchema)]
#[schemars(transform = not_required(&[
    "gain_over_reference",
    "gain_standard_error",
    "cv_gain_over_reference",
    "cv_gain_standard_error",
    "cv_standardised_rms",
]))]
pub struct ModelCandidate {
    #[schemars(schema_with = "kernel_name")]
    pub kernel: &'static str,
    #[schemars(schema_with = "mean_function_name")]
    pub mean_function: &'static str,
    /// Mean leave-one-out log predictive density per training point, of the standardised outputs (the criterion; higher is better); null when the candidate could not be fitted.
    pub loo_log_predictive_density: Option<f64>,
    /// The candidate's concentrated log marginal likelihood, for comparison (not the criterion).
    pub log_marginal_likelihood: Option<f64>,
    /// Mean over training points of the paired differences of LOO log density between this candidate and the reference (the first candidate, Matérn 5/2 with a constant mean); null for the reference itself and for candidates that could not be fitted. Absent in fits stored before the guard existed.
    pub gain_over_reference: Option<f64>,
    /// Standard error of that mean (sample sd of the differences over √n).
    pub gain_standard_error: Option<f64>,
    /// This candidate's gain over the reference in the guard's refitted cross-validation (`guard.cv_folds` folds, both models refitted without each fold): the mean over training points of the paired differences of held-out log density. Null when the guard did not need it (the reference, a riskier candidate that failed the first test, or one ranked below the chosen model). Absent in fits stored before the cross-validation existed.
    pub cv_gain_over_reference: Option<f64>,
    /// Standard error of that mean.
    pub cv_gain_standard_error: Option<f64>,
    /// The rms of this candidate's standardised residuals (y - mean) / sd on the held-out points of that cross-validation: 1 for calibrated intervals. Null when it was not run.
    pub cv_standardised_rms: Option<f64>,
}

/// How the guard against over-confident models decided (absent in fits stored before it existed): a candidate riskier than the reference (a smoother kernel, a product form of another smoothness where the reference is isotropic, or more mean terms) replaces it only when its gain exceeds `threshold_standard_errors` standard errors (a one-sided paired t test at 5 %) and it passes that test on the held-out log densities of a refitted `cv_folds`-fold cross-validation too, with held-out standardised residuals of rms at most `cv_rms_limit` (or the reference's, if larger); a rougher kernel (Matérn 3/2) needs only a positive gain in that cross-validation, and the other form of the reference's kernel (the product Matérn 5/2 beside Matérn 5/2) a gain there of more than one standard error; the chosen model is the highest criterion value that clears the guard. Fits stored before 2026-12-17 guarded only smoother kernels and linear means, without the cross-validation; fits stored before 2026-12-18 guarded the product Matérn 5/2 as riskier than Matérn 5/2.
#[derive(Debug, Clone, Serialize, JsonSchema)]
#[schemars(inline, transform = not_required(&["description", "refitted_cv", "cv_folds", "cv_rms_limit"]))]
pub struct SelectionGuard {
    #[schemars(extend("enum" = [crate::core::gp::SELECTION_GUARD]))]
    pub rule: &'static str,
    pub description: &'static str,
    /// The 0.95 quantile of Student's t with n - 1 degrees of freedom.
    pub threshold_standard_errors: f64,
    pub reference: Option<ModelCandidate>,
    pub best_by_criterion: ModelCandidate,
    /// The best candidate's gain over the reference (null when it is the reference).
    pub gain: Option<f64>,
    pub standard_error: Option<f64>,
    /// Whether the guard passed over the best candidate by the criterion.
    pub decided: bool,
    /// Whether the chosen model is the reference although another had a higher criterion value.
    pub kept_reference: bool,
    /// Whether the LOO densities were computed with the hyperparameters re-estimated without each point (up to 40 points) rather than in closed form.
    pub refitted_loo: bool,
    /// Whether the guard ran its refitted cross-validation for at least one candidate (absent in fits stored before it existed).
    pub refitted_cv: bool,
    /// Folds of that cross-validation (a seeded random partition of the training points).
    #[schemars(range(min = 2))]
    pub cv_folds: usize,
    /// The largest held-out rms a riskier candidate may have (or the reference's, if larger): 1.96 / 1.645 = 1.19, the rms at which Gaussian errors fall within ±1.96 sd 90 % of the time.
    pub cv_rms_limit: f64,
}

/// The automatic model choice of a process.
#[derive(Debug, Clone, Serialize, JsonSchema)]
#[schemars(transform = not_required(&["criterion_description", "selected_on_samples", "guard"]))]
pub struct ModelSelection {
    #[schemars(extend("enum" = [crate::core::gp::SELECTION_CRITERION]))]
    pub criterion: &'static str,
    pub criterion_description: &'static str,
    pub chosen: ModelCandidate,
    pub runner_up: Option<ModelCandidate>,
    /// Every candidate, in the order tried.
    pub candidates: Vec<ModelCandidate>,
    /// With more than 300 samples the candidates are compared on a seeded random subset of 300 (their criterion values are then of that subset) and only the chosen model is fitted to every sample, from the subset's optimum; null when they were compared on all the samples.
    #[schemars(range(min = 1))]
    pub selected_on_samples: Option<usize>,
    pub guard: SelectionGuard,
}

/// A fitted Gaussian process: its settings, hyperparameters, sensitivity and diagnostics, as stored at the fit and served.
#[derive(Debug, Clone, Serialize, JsonSchema)]
#[schemars(transform = not_required(&[
    "target",
    "surrogate_mode",
    "mean_function_description",
    "mean_coefficients",
    "noise",
    "noise_variance",
    "noise_variance_unit",
    "nugget_raised_from",
    "model_selection",
    "variance_calibration",
    "sensitivity",
]))]
pub struct Surrogate {
    /// `handling` or `comfort` for a score's process, or the response's name in `per_response` mode.
    pub objective: String,
    #[schemars(extend("enum" = ["score", "response"]))]
    pub target: &'static str,
    #[schemars(schema_with = "surrogate_mode_name")]
    pub surrogate_mode: &'static str,
    /// Correlation; the `_product` kernels are products over inputs of one-dimensional Matérn correlations.
    #[schemars(schema_with = "kernel_name")]
    pub kernel: &'static str,
    /// The automatic model choice (kernel `auto` or mean `auto`); null when the job named both.
    pub model_selection: Option<ModelSelection>,
    /// How the automatically chosen model's variance was calibrated: it is refitted without each fold of a `cv_folds`-fold cross-validation, and when the rms of its held-out standardised residuals is above 1 its whole covariance is multiplied by that rms squared (a cross-validation estimate of the variance, Bachoc 2013, on refitted folds; the mean is unchanged). Null (or absent, in fits stored before 2026-12-17) when the job named both kernel and mean: the variance is then the likelihood's.
    pub variance_calibration: Option<VarianceCalibration>,
    #[schemars(schema_with = "mean_function_name")]
    pub mean_function: &'static str,
    pub mean_function_description: &'static str,
    /// `[β0]` for a constant mean, `[β0, β1..βd]` (per unit-box input) for a linear one, in `output_unit`.
    pub mean_coefficients: Vec<f64>,
    /// `fixed`: the nugget is a jitter for deterministic simulations; `estimated`: the nugget is the noise-to-signal variance ratio estimated by maximum likelihood.
    #[schemars(schema_with = "noise_name")]
    pub noise: &'static str,
    /// Nugget times the process variance, in `noise_variance_unit`; with estimated noise, the variance of the measurement noise.
    #[schemars(range(min = 0))]
    pub noise_variance: f64,
    pub noise_variance_unit: String,
    /// Training samples (successfully evaluated).
    pub n_samples: usize,
    /// Varied parameter names, in the order of `length_scales_unit_box`.
    pub inputs: Vec<String>,
    /// Length scales in unit-box coordinates (dimensionless).
    pub length_scales_unit_box: Vec<f64>,
    /// Nugget relative to the process variance.
    pub nugget: f64,
    /// The jitter the fit started from (the requested one, or n·2.2e-16 on n samples if larger) when the Cholesky factorisation failed with it and the fit raised it (×100 at a time) to `nugget`; null when it was not raised or the noise was estimated.
    pub nugget_raised_from: Option<f64>,
    /// Process variance, in `output_unit` squared.
    pub process_variance: f64,
    /// The mean's constant term β0, in `output_unit`.
    pub mean_constant: f64,
    /// What the surrogate's output (a score, or a response in per_response mode) is measured in.
    pub output_unit: String,
    pub sensitivity: Sensitivity,
    pub diagnostics: Diagnostics,
}

/// The calibration of an automatically chosen model's variance: the chosen model is refitted without each fold of a `cv_folds`-fold cross-validation, and when the rms of its held-out standardised residuals is above 1 its whole covariance is multiplied by that rms squared (a cross-validation estimate of the variance, Bachoc 2013, on refitted folds). The mean is unchanged; the factor is never below 1, because each fold's fit sees only part of the points.
#[derive(Debug, Clone, Serialize, JsonSchema)]
#[schemars(inline)]
pub struct VarianceCalibration {
    /// `refitted_cross_validation`.
    pub method: &'static str,
    #[schemars(range(min = 2))]
    pub cv_folds: usize,
    /// The rms of the held-out standardised residuals `(y - mean) / sd` before calibration (1 for calibrated intervals); null when no fold could be refitted.
    #[schemars(range(min = 0))]
    pub cv_standardised_rms: Option<f64>,
    /// What the likelihood's process variance was multiplied by, `max(1, cv_standardised_rms²)`; `process_variance`, `noise_variance` and every served sd include it.
    #[schemars(range(min = 1))]
    pub variance_factor: f64,
}

/// `GET /v1/jobs/{id}/surrogates`: the stored surrogates, as their sprung stored them.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct SurrogateList {
    pub job_id: i64,
    #[schemars(with = "Vec<Surrogate>")]
    pub surrogates: Vec<Value>,
}
