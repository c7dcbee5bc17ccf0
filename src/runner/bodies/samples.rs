//! A job's samples (`GET /v1/jobs/{id}/samples`), made from the store's rows.

use schemars::{JsonSchema, Schema, SchemaGenerator, json_schema};
use serde::Serialize;
use serde_json::Value;

use super::{ParameterValue, ScorePair};
use crate::runner::sample_scores::{SampleWarning, sample_scores, sample_warnings};
use crate::store::{JobRow, ResponseValue, SampleRow};

/// The schema of a sample's `status` (a string column that the store's CHECK holds to these).
pub struct SampleStatus;

impl JsonSchema for SampleStatus {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "SampleStatus".into()
    }

    fn json_schema(_: &mut SchemaGenerator) -> Schema {
        json_schema!({"type": "string", "enum": ["pending", "done", "failed"]})
    }
}

/// A planned sample and, once evaluated, its responses.
#[derive(Debug, Clone, Serialize, JsonSchema)]
#[schemars(transform = super::not_required(&["repeats", "scores", "feasible", "warnings"]))]
pub struct Sample {
    /// Index in the plan.
    #[schemars(range(min = 0))]
    pub index: i64,
    #[schemars(with = "SampleStatus")]
    pub status: String,
    /// Varied parameters by name, each in its unit (see `parameter_units`).
    #[schemars(with = "std::collections::BTreeMap<String, f64>")]
    pub params: Value,
    /// The same setting as `params`, as a list of `{name, unit, value}` in the job's parameter order: the shape recommendations and the front use.
    #[schemars(with = "Vec<ParameterValue>")]
    pub parameters: Vec<SampleParameter>,
    /// Unit-box coordinates as planned (dimensionless, one per varied parameter).
    pub unit: Vec<f64>,
    /// Raw responses; empty until the sample is done.
    pub responses: Vec<ResponseValue>,
    /// Why the simulation failed; null otherwise.
    pub error: Option<String>,
    /// When the sample was evaluated; null while pending.
    #[schemars(extend("format" = "date-time"))]
    pub evaluated_at: Option<String>,
    /// External jobs, once measured; how many measurements were posted. `responses` are their means.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(with = "u64", range(min = 1))]
    pub repeats: Option<i64>,
    /// A done sample's handling and comfort scores under the job's objectives (dimensionless: weighted sums of responses min-max normalised over the job's done samples, 1 = best sample on every term); the scores the fit is trained on. Null for pending and failed samples, and when the list is filtered by a status other than `done` (the normalisation needs every done sample).
    pub scores: Option<ScorePair>,
    /// Whether a done sample's responses meet every constraint of the job (true when it has none); null when `scores` is.
    pub feasible: Option<bool>,
    /// States of a done sample's run outside the range where the built-in model's physics hold, read from its responses (so samples stored before this field get them too): `cavitation` when his-full-car's oil cavitated: a line or chamber stood at the 1 kPa floor holding vapour (or, with its `oil` setting `tension` and in samples stored before the floor, went below it); `tyre_lift_off` when a wheel's load fell to 0 (quarter-car-hp's road profile, three-axle-ihp's lane changes); `strut_at_stop` when quarter-car-hp's strut went past its stroke or below full extension onto its (assumed) end stops. Empty for most samples, and for simulator-command and external jobs. The samples CSV lists their names in its `warnings` column, `;` between them.
    pub warnings: Vec<SampleWarning>,
}

/// A sample's parameter as a [`ParameterValue`], its value the stored JSON number (so a
/// level stored as `2` is served as `2`, not `2.0`; null if the sample lacks it).
#[derive(Debug, Clone, Serialize)]
pub struct SampleParameter {
    pub name: String,
    pub unit: String,
    pub value: Value,
}

/// `GET /v1/jobs/{id}/samples`.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct SampleList {
    pub job_id: i64,
    /// Unit symbol of each varied parameter, by name.
    #[schemars(with = "Option<std::collections::BTreeMap<String, String>>")]
    pub parameter_units: Value,
    /// By plan index.
    pub samples: Vec<Sample>,
}

impl SampleList {
    /// The samples `rows` of `job`; `all_done` when they hold every done sample of the job
    /// (no status filter, or `done`), which the scores' normalisation needs.
    pub fn new(job: &JobRow, rows: Vec<SampleRow>, all_done: bool) -> SampleList {
        let declared = request_params(&job.request);
        let parameter_units = job.request["parameters"]
            .as_array()
            .map(|ps| {
                ps.iter()
                    .map(|p| {
                        (
                            p["name"].as_str().unwrap_or("").to_string(),
                            p["unit"].clone(),
                        )
                    })
                    .collect::<serde_json::Map<_, _>>()
                    .into()
            })
            .unwrap_or(Value::Null);
        // Each done sample's scores under the job's objectives (what the browser's front
        // plot draws beside the front), normalised over the done samples.
        let scores = all_done
            .then(|| sample_scores(&job.request, &rows))
            .flatten();
        // States outside the model's valid range (`[]` for most samples).
        let warnings = sample_warnings(&job.request, &rows);
        let samples = rows
            .into_iter()
            .zip(warnings)
            .enumerate()
            .map(|(i, (r, warnings))| {
                let s = scores.as_ref().and_then(|s| s[i]);
                Sample {
                    parameters: declared
                        .iter()
                        .map(|(name, unit)| SampleParameter {
                            name: name.clone(),
                            unit: unit.clone(),
                            value: r.params[name.as_str()].clone(),
                        })
                        .collect(),
                    index: r.index,
                    status: r.status,
                    params: r.params,
                    unit: r.unit,
                    responses: r.responses,
                    error: r.error,
                    evaluated_at: r.evaluated_at,
                    repeats: r.repeats,
                    scores: s.map(|s| ScorePair {
                        handling: s.handling,
                        comfort: s.comfort,
                    }),
                    feasible: s.map(|s| s.feasible),
                    warnings,
                }
            })
            .collect();
        SampleList {
            job_id: job.id,
            parameter_units,
            samples,
        }
    }
}

/// The varied parameters of a stored request: `(name, unit)`, in its order.
pub fn request_params(request: &Value) -> Vec<(String, String)> {
    request["parameters"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|p| {
            (
                p["name"].as_str().unwrap_or_default().to_string(),
                p["unit"].as_str().unwrap_or_default().to_string(),
            )
        })
        .collect()
}
