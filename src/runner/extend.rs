//! Sequential sampling (`POST /v1/jobs/{id}/extend`): checks the request, chooses the new
//! points (`core::acquire`) from the stored samples and surrogates, and stores them with the
//! next indices in one transaction. A built-in job is then re-queued and evaluates, refits
//! and recommends exactly as for its first samples; an external job waits for their results.

use serde_json::Value;

use super::job::{RunError, job_spec, planned_sample};
use super::results;
use super::spec::{
    FieldError, Limits, MAX_SEED, RATIO_SUM_TOLERANCE, RatioSpec, Sent, check_fields, read_body,
    required,
};
use crate::core::acquire::{self, AcquireError, Acquisition, METHOD_NAMES, Method};
use crate::core::study::Ratio;
use crate::store::extend::NewExtension;
use crate::store::external::PostKey;
use crate::store::{Db, JobRow, JobStatus};

/// A checked extension request.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExtendRequest {
    /// How many samples to add.
    pub samples: usize,
    /// How to place them.
    pub method: Acquisition,
    /// Seed given by the client (`None`: derived from the job's seed and the round).
    pub seed: Option<u64>,
}

// `POST /v1/jobs/{id}/extend` body, as sent: `parse_request` reads it into an
// `ExtendRequest`, in the order and words of its checks. Its schema in openapi.yaml is
// derived from this type, doc comments as the descriptions.
#[derive(Debug, Clone, PartialEq, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(rename = "ExtendRequest", transform = required(&["samples", "method"]))]
pub struct ExtendBody {
    /// How many samples to add; with the job's existing samples at most the samples-per-job
    /// limit (default 200).
    #[serde(default)]
    #[schemars(range(min = 1))]
    pub samples: Sent<u64>,
    // How to place them.
    #[serde(default)]
    pub method: Sent<Method>,
    /// Required with (and only with) expected_improvement. Both weights strictly between 0 and
    /// 1, summing to 1.
    #[serde(default)]
    pub ratio: Sent<RatioArg>,
    /// Seed of the candidates and the pairing (default derived from the job's seed and the
    /// round).
    #[serde(default)]
    #[schemars(range(max = MAX_SEED))]
    pub seed: Sent<u64>,
}

/// The fields of [`ExtendBody`], in the order they are checked.
const EXTEND_FIELDS: &[&str] = &["samples", "method", "ratio", "seed"];

/// An extension's ratio: `"0.8:0.2"` or `{"handling": 0.8, "comfort": 0.2}`.
#[derive(Debug, Clone, PartialEq)]
pub enum RatioArg {
    /// `handling:comfort`.
    Text(String),
    /// The weights by name.
    Weights(RatioSpec),
}

/// A string, or an object of the two weights (not an array, which serde would read as the
/// weights in order).
impl<'de> serde::Deserialize<'de> for RatioArg {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        match Value::deserialize(d)? {
            Value::String(s) => Ok(RatioArg::Text(s)),
            v @ Value::Object(_) => RatioSpec::deserialize(v)
                .map(RatioArg::Weights)
                .map_err(D::Error::custom),
            _ => Err(D::Error::custom("not a string or an object")),
        }
    }
}

impl schemars::JsonSchema for RatioArg {
    fn inline_schema() -> bool {
        true
    }

    fn schema_name() -> std::borrow::Cow<'static, str> {
        "RatioArg".into()
    }

    fn json_schema(generator: &mut schemars::SchemaGenerator) -> schemars::Schema {
        let weights = generator.subschema_for::<RatioSpec>();
        schemars::json_schema!({
            "oneOf": [
                {
                    "type": "string",
                    "pattern": "^\\s*[0-9.eE+-]+\\s*:\\s*[0-9.eE+-]+\\s*$",
                    "example": "0.8:0.2",
                },
                weights,
            ],
        })
    }
}

fn err<T>(field: &str, message: impl Into<String>) -> Result<T, FieldError> {
    Err(FieldError {
        field: field.into(),
        message: message.into(),
    })
}

fn whole(field: &str, v: &Value) -> Result<u64, FieldError> {
    match v.as_u64() {
        Some(u) => Ok(u),
        None => match v.as_f64() {
            Some(f) if f >= 0.0 && f.fract() == 0.0 && f <= MAX_SEED as f64 => Ok(f as u64),
            _ => err(
                field,
                format!("must be a non-negative whole number, got {v}"),
            ),
        },
    }
}

/// A ratio for expected improvement, in the job body's form `{"handling": 0.8, "comfort":
/// 0.2}` or the query's `"0.8:0.2"`: both weights strictly between 0 and 1, summing to 1.
fn ratio(v: &Sent<RatioArg>) -> Result<Ratio, FieldError> {
    let (h, c) = match v {
        Sent::Is(RatioArg::Weights(w)) => (w.handling, w.comfort),
        Sent::Is(RatioArg::Text(s)) => {
            let Some((h, c)) = s.split_once(':') else {
                return err(
                    "ratio",
                    format!("'{s}' is not of the form handling:comfort, e.g. 0.8:0.2"),
                );
            };
            match (h.trim().parse::<f64>(), c.trim().parse::<f64>()) {
                (Ok(h), Ok(c)) => (h, c),
                _ => {
                    return err(
                        "ratio",
                        format!("'{s}' is not two numbers handling:comfort"),
                    );
                }
            }
        }
        // Weights that did not read as numbers (a `RatioSpec`): the first field at fault.
        Sent::Not(Value::Object(m)) => {
            if let Some(k) = m.keys().find(|k| *k != "handling" && *k != "comfort") {
                return err(
                    &format!("ratio.{k}"),
                    "unknown field; expected handling and comfort",
                );
            }
            let get = |k: &str| {
                m.get(k).and_then(Value::as_f64).ok_or_else(|| FieldError {
                    field: format!("ratio.{k}"),
                    message: "give a number strictly between 0 and 1".into(),
                })
            };
            (get("handling")?, get("comfort")?)
        }
        _ => {
            return err(
                "ratio",
                "give {\"handling\": h, \"comfort\": c} or \"h:c\", e.g. \"0.8:0.2\"",
            );
        }
    };
    for (name, w) in [("handling", h), ("comfort", c)] {
        if !(w.is_finite() && w > 0.0 && w < 1.0) {
            return err(
                &format!("ratio.{name}"),
                format!("{w} is outside the allowed range (0, 1), bounds excluded"),
            );
        }
    }
    if (h + c - 1.0).abs() > RATIO_SUM_TOLERANCE {
        return err(
            "ratio",
            format!("handling + comfort must be 1, got {}", h + c),
        );
    }
    Ok(Ratio {
        handling: h,
        comfort: c,
    })
}

/// Checks an extension body against the limits, for a job that has `samples_now` samples.
pub fn parse_request(
    v: &Value,
    limits: &Limits,
    samples_now: i64,
) -> Result<ExtendRequest, FieldError> {
    check_fields(
        v,
        "body",
        EXTEND_FIELDS,
        "must be a JSON object with samples, method, ratio, seed",
        "unknown field; expected samples, method, ratio, seed",
    )?;
    let body = read_body::<ExtendBody>(v.clone())?;
    let room = (limits.max_samples as i64 - samples_now).max(0) as u64;
    let samples = match &body.samples {
        Sent::Absent => return err("samples", "required: how many samples to add"),
        Sent::Is(n) => *n,
        Sent::Not(v) => whole("samples", v)?,
    };
    if room == 0 {
        return err(
            "samples",
            format!(
                "the job already has {samples_now} samples, the most a job may have ({})",
                limits.max_samples
            ),
        );
    }
    if samples < 1 || samples > room {
        return err(
            "samples",
            format!(
                "{samples} is outside the allowed range [1, {room}]: the job has {samples_now} samples and a job may have at most {}",
                limits.max_samples
            ),
        );
    }
    let allowed = METHOD_NAMES.join(", ");
    let method = match &body.method {
        Sent::Absent => return err("method", format!("required; one of {allowed}")),
        Sent::Is(method) => *method,
        Sent::Not(v) => {
            return err("method", format!("unknown method {v}; one of {allowed}"));
        }
    };
    let given = match &body.ratio {
        Sent::Absent => None,
        r => Some(r),
    };
    let method = match (method, given) {
        (Method::ExpectedImprovement, Some(r)) => Acquisition::ExpectedImprovement(ratio(r)?),
        (Method::ExpectedImprovement, None) => {
            return err(
                "ratio",
                "required with expected_improvement: the handling:comfort ratio whose weighted total is improved, e.g. \"0.8:0.2\"",
            );
        }
        (_, Some(_)) => {
            return err(
                "ratio",
                format!("only expected_improvement takes a ratio, not {method}"),
            );
        }
        (Method::MaxVariance, None) => Acquisition::MaxVariance,
        (Method::SpaceFilling, None) => Acquisition::SpaceFilling,
    };
    let seed = match &body.seed {
        Sent::Absent | Sent::Not(Value::Null) => None,
        Sent::Is(s) => Some(*s),
        Sent::Not(v) => Some(whole("seed", v)?),
    };
    if let Some(s) = seed
        && s > MAX_SEED
    {
        return err(
            "seed",
            format!("{s} is outside the allowed range [0, {MAX_SEED}]"),
        );
    }
    Ok(ExtendRequest {
        samples: samples as usize,
        method,
        seed,
    })
}

/// The seed of round `round` of a job when the client gives none: the job's seed mixed with
/// the round (golden-ratio multiplier), within the seeds the API accepts.
pub fn round_seed(job_seed: i64, round: i64) -> u64 {
    ((job_seed as u64) ^ (round as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15)) & MAX_SEED
}

/// Whether the job may be extended now, or the conflict that says why not.
fn check_state(job: &JobRow, external: bool) -> Result<(), RunError> {
    let conflict = |detail: String| RunError::Conflict {
        detail,
        field: None,
    };
    if external {
        if job.cancel_requested || !matches!(job.status, JobStatus::Running | JobStatus::Done) {
            return Err(conflict(format!(
                "job {} is {}; only an external job that waits for results or is done can be extended",
                job.id,
                if job.cancel_requested && !job.status.is_final() {
                    "being cancelled"
                } else {
                    job.status.as_str()
                }
            )));
        }
        return Ok(());
    }
    match job.status {
        JobStatus::Done => Ok(()),
        JobStatus::Queued | JobStatus::Running | JobStatus::Fitting => Err(conflict(format!(
            "job {} is {}: its built-in evaluation is under way; extend it once it is done",
            job.id,
            job.status.as_str()
        ))),
        s => Err(conflict(format!(
            "job {} is {}; only a done job can be extended",
            job.id,
            s.as_str()
        ))),
    }
}

/// Chooses and stores the new samples of an extension. Returns the extension (round, method,
/// ratio, seed, new indices) and whether it was stored now (`false`: an idempotent replay).
/// The caller queues the job on the runner.
pub fn extend(
    db: &Db,
    job: &JobRow,
    req: &ExtendRequest,
    key: Option<PostKey<'_>>,
    max_unfinished: Option<i64>,
) -> Result<(Value, bool), RunError> {
    if let Some(k) = key
        && let Some(v) = db.extension_replay(k)?
    {
        return Ok((v, false));
    }
    let spec = job_spec(job.id, &job.request)?;
    check_state(job, spec.is_external())?;
    let (rounds, n) = db.extension_state(job.id)?;
    let round = rounds + 1;
    let seed = req.seed.unwrap_or_else(|| round_seed(job.seed, round));
    let existing: Vec<Vec<f64>> = db
        .samples(job.id, None)?
        .into_iter()
        .map(|s| s.unit)
        .collect();
    let space = spec.space();
    let points = match req.method {
        Acquisition::SpaceFilling => acquire::space_filling(&space, &existing, req.samples, seed),
        method => {
            let (_, _, sur) =
                results::stored_surrogates(db, job.id, &spec).map_err(|e| match e {
                    RunError::NotReady(m) => RunError::Conflict {
                        detail: format!(
                            "{m}; {} needs fitted surrogates (space_filling does not)",
                            method.name()
                        ),
                        field: Some("method".into()),
                    },
                    other => other,
                })?;
            acquire::acquire_batch(&sur, &space, &existing, method, req.samples, seed).map_err(
                |e| match e {
                    AcquireError::Exhausted { .. } => RunError::Field(FieldError {
                        field: "samples".into(),
                        message: e.to_string(),
                    }),
                    other => RunError::NotReady(other.to_string()),
                },
            )?
        }
    };
    let planned: Vec<_> = points
        .into_iter()
        .map(|u| planned_sample(&spec, &space, u))
        .collect();
    let ratio = match req.method {
        Acquisition::ExpectedImprovement(r) => Some((r.handling, r.comfort)),
        _ => None,
    };
    Ok(db.extend_job(
        job.id,
        &NewExtension {
            method: req.method.name(),
            ratio,
            seed: seed as i64,
            round,
            first_idx: n,
            samples: &planned,
            external: spec.is_external(),
            max_unfinished,
        },
        key,
    )?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn field(v: Value, now: i64) -> String {
        parse_request(&v, &Limits::default(), now)
            .unwrap_err()
            .field
    }

    #[test]
    fn extension_requests_name_the_offending_field() {
        let ok = parse_request(
            &json!({"samples": 4, "method": "expected_improvement", "ratio": "0.8:0.2"}),
            &Limits::default(),
            20,
        )
        .unwrap();
        assert_eq!(ok.samples, 4);
        assert_eq!(
            ok.method,
            Acquisition::ExpectedImprovement(Ratio {
                handling: 0.8,
                comfort: 0.2
            })
        );
        let obj = parse_request(
            &json!({"samples": 1, "method": "expected_improvement", "ratio": {"handling": 0.3, "comfort": 0.7}, "seed": 5}),
            &Limits::default(),
            20,
        )
        .unwrap();
        assert_eq!(obj.seed, Some(5));
        // The default limit is 200 samples a job: 20 + 181 passes it.
        assert_eq!(
            field(json!({"samples": 181, "method": "space_filling"}), 20),
            "samples"
        );
        assert_eq!(
            field(json!({"samples": 1, "method": "space_filling"}), 200),
            "samples"
        );
        assert_eq!(
            field(json!({"samples": 0, "method": "space_filling"}), 20),
            "samples"
        );
        assert_eq!(
            field(json!({"samples": 1.5, "method": "space_filling"}), 20),
            "samples"
        );
        assert_eq!(field(json!({"method": "space_filling"}), 20), "samples");
        assert_eq!(
            field(json!({"samples": 2, "method": "random"}), 20),
            "method"
        );
        assert_eq!(field(json!({"samples": 2}), 20), "method");
        assert_eq!(
            field(json!({"samples": 2, "method": "expected_improvement"}), 20),
            "ratio"
        );
        assert_eq!(
            field(
                json!({"samples": 2, "method": "expected_improvement", "ratio": "1:0"}),
                20
            ),
            "ratio.handling"
        );
        assert_eq!(
            field(
                json!({"samples": 2, "method": "expected_improvement", "ratio": "0.5:0.6"}),
                20
            ),
            "ratio"
        );
        assert_eq!(
            field(
                json!({"samples": 2, "method": "max_variance", "ratio": "0.5:0.5"}),
                20
            ),
            "ratio"
        );
        assert_eq!(
            field(
                json!({"samples": 2, "method": "max_variance", "seed": -1}),
                20
            ),
            "seed"
        );
        assert_eq!(
            field(json!({"samples": 2, "method": "max_variance", "k": 1}), 20),
            "k"
        );
        assert_eq!(field(json!([1]), 20), "body");
    }

    #[test]
    fn round_seeds_differ_by_round_and_stay_within_the_api_range() {
        let a = round_seed(2025, 1);
        let b = round_seed(2025, 2);
        assert_ne!(a, b);
        assert!(a <= MAX_SEED && b <= MAX_SEED);
        assert_eq!(round_seed(2025, 1), a);
    }

    /// paper 003's ev-cornering study with `samples` samples and plan seed `seed`.
    fn ev_cornering(samples: u64, seed: u64) -> crate::runner::spec::JobSpec {
        let mut v: Value =
            serde_json::from_str(include_str!("../../examples/ev-cornering.json")).unwrap();
        v["plan"]["samples"] = json!(samples);
        v["plan"]["seed"] = json!(seed);
        let req: crate::runner::spec::JobRequest = serde_json::from_value(v).unwrap();
        req.validate(&Limits::default(), || 0).unwrap()
    }

    /// The best simulated 0.8:0.2 total of a study on the fixed normalisation: over its
    /// samples and its own recommendation for that ratio (made as the service makes it, on
    /// the study's own normalisation), which is simulated; then over the samples alone; and
    /// the recommended parameters.
    fn best_simulated_total(
        spec: &crate::runner::spec::JobSpec,
        units: &[Vec<f64>],
        responses: &[Vec<f64>],
        fixed: &crate::core::score::Normalisation,
        ratio: Ratio,
    ) -> (f64, f64, Vec<f64>) {
        use crate::core::study::{self, Evaluated, RecommendOptions, Scalarisation};
        let names: Vec<String> = spec.responses().into_iter().map(|r| r.name).collect();
        let names: Vec<&str> = names.iter().map(String::as_str).collect();
        let obj = spec.objectives().resolve(&names).unwrap();
        let ev = Evaluated {
            index: (0..units.len()).collect(),
            unit_x: units.to_vec(),
            responses: responses.to_vec(),
        };
        let sur = study::fit_surrogates(
            &ev,
            &obj,
            &results::gp_settings(spec),
            spec.surrogate_mode(),
        )
        .unwrap();
        let space = spec.space();
        let rec = study::recommend(
            &sur,
            &obj,
            &space,
            &ev,
            &[ratio],
            RecommendOptions {
                seed: spec.seed,
                method: Scalarisation::WeightedSum,
                reference: None,
            },
            None,
        );
        let total = |r: &[f64]| {
            let (h, c) = obj.scores(fixed, r);
            ratio.handling * h + ratio.comfort * c
        };
        let verified = spec.evaluate(&rec[0].params).unwrap();
        let sampled = responses
            .iter()
            .map(|r| total(r))
            .fold(f64::NEG_INFINITY, f64::max);
        (
            sampled.max(total(&verified)),
            sampled,
            rec[0].params.clone(),
        )
    }

    /// The EI claim of issue 5 on paper 003's ev-cornering study, 0.8:0.2: for S seeds, a
    /// one-shot maximin plan of 20 samples against 12 maximin samples plus 8 EI samples in
    /// two batches of 4 (kriging believer), each study's best simulated total (samples and
    /// its verified recommendation) on one fixed normalisation: the min and max of every
    /// response over a 2000-point random Latin hypercube of the model (seed 1), so both
    /// studies are scored alike. Figures in docs/models/ev-cornering.md.
    #[test]
    fn expected_improvement_reaches_the_one_shot_plans_best_total_for_most_seeds() {
        use crate::core::doe::{LhsCriterion, LhsSettings, latin_hypercube};
        let ratio = Ratio {
            handling: 0.8,
            comfort: 0.2,
        };
        let reference = ev_cornering(20, 0);
        let space = reference.space();
        let eval = |spec: &crate::runner::spec::JobSpec, u: &[f64]| {
            spec.evaluate(&space.to_real(u)).unwrap()
        };
        let big = latin_hypercube(&LhsSettings {
            samples: 2000,
            dims: space.len(),
            criterion: LhsCriterion::Random,
            iterations: 0,
            seed: 1,
        });
        let big_r: Vec<Vec<f64>> = big.iter().map(|u| eval(&reference, u)).collect();
        let fixed = crate::core::score::Normalisation::from_samples(&big_r).unwrap();
        const SEEDS: u64 = 10;
        let (mut wins, mut sum_one, mut sum_ei) = (0, 0.0, 0.0);
        let (mut sample_wins, mut sums_sampled) = (0, (0.0, 0.0));
        for seed in 0..SEEDS {
            let one = ev_cornering(20, seed);
            let units: Vec<Vec<f64>> = super::super::job::plan(&one)
                .into_iter()
                .map(|p| p.unit)
                .collect();
            let resp: Vec<Vec<f64>> = units.iter().map(|u| eval(&one, u)).collect();
            let (t_one, s_one, p_one) = best_simulated_total(&one, &units, &resp, &fixed, ratio);

            let seq = ev_cornering(12, seed);
            let mut units: Vec<Vec<f64>> = super::super::job::plan(&seq)
                .into_iter()
                .map(|p| p.unit)
                .collect();
            let mut resp: Vec<Vec<f64>> = units.iter().map(|u| eval(&seq, u)).collect();
            for round in 1..=2 {
                use crate::core::study::{self, Evaluated};
                let names: Vec<String> = seq.responses().into_iter().map(|r| r.name).collect();
                let names: Vec<&str> = names.iter().map(String::as_str).collect();
                let obj = seq.objectives().resolve(&names).unwrap();
                let ev = Evaluated {
                    index: (0..units.len()).collect(),
                    unit_x: units.clone(),
                    responses: resp.clone(),
                };
                let sur = study::fit_surrogates(
                    &ev,
                    &obj,
                    &results::gp_settings(&seq),
                    seq.surrogate_mode(),
                )
                .unwrap();
                let batch = acquire::acquire_batch(
                    &sur,
                    &space,
                    &units,
                    Acquisition::ExpectedImprovement(ratio),
                    4,
                    round_seed(seq.seed as i64, round),
                )
                .unwrap();
                for u in batch {
                    resp.push(eval(&seq, &u));
                    units.push(u);
                }
            }
            assert_eq!(units.len(), 20);
            let (t_ei, s_ei, p_ei) = best_simulated_total(&seq, &units, &resp, &fixed, ratio);
            eprintln!(
                "seed {seed}: with recommendation one-shot {t_one:.4}, EI {t_ei:.4}; samples only one-shot {s_one:.4}, EI {s_ei:.4}; recommended {p_one:.0?} / {p_ei:.0?}"
            );
            if t_ei >= t_one {
                wins += 1;
            }
            if s_ei >= s_one {
                sample_wins += 1;
            }
            sum_one += t_one;
            sum_ei += t_ei;
            sums_sampled.0 += s_one;
            sums_sampled.1 += s_ei;
        }
        let n = SEEDS as f64;
        eprintln!(
            "with recommendation: EI >= one-shot for {wins} of {SEEDS} seeds; mean best total one-shot {:.4}, EI {:.4}",
            sum_one / n,
            sum_ei / n
        );
        eprintln!(
            "samples only: EI >= one-shot for {sample_wins} of {SEEDS} seeds; mean best total one-shot {:.4}, EI {:.4}",
            sums_sampled.0 / n,
            sums_sampled.1 / n
        );
        assert!(2 * wins > SEEDS, "EI won only {wins} of {SEEDS} seeds");
        assert!(
            2 * sample_wins > SEEDS,
            "EI's samples won only {sample_wins} of {SEEDS} seeds"
        );
    }

    /// The field and the words of each refusal, as the field-by-field reader before
    /// `ExtendBody` gave them (its checks' order included: a body with two faults names the
    /// one checked first).
    #[test]
    fn extension_refusals_keep_their_fields_words_and_order() {
        let ms = "space_filling, max_variance, expected_improvement";
        let cases: Vec<(Value, &str, String)> = vec![
            (json!([1]), "body", "must be a JSON object with samples, method, ratio, seed".into()),
            (
                json!({"samples": 1, "method": "space_filling", "x": 1}),
                "x",
                "unknown field; expected samples, method, ratio, seed".into(),
            ),
            (json!({"method": "space_filling"}), "samples", "required: how many samples to add".into()),
            (
                json!({"samples": "3", "method": "space_filling"}),
                "samples",
                "must be a non-negative whole number, got \"3\"".into(),
            ),
            (
                json!({"samples": 0, "method": "bogus"}),
                "samples",
                "0 is outside the allowed range [1, 190]: the job has 10 samples and a job may have at most 200".into(),
            ),
            (json!({"samples": 2}), "method", format!("required; one of {ms}")),
            (
                json!({"samples": 2, "method": "bogus", "ratio": 3}),
                "method",
                format!("unknown method \"bogus\"; one of {ms}"),
            ),
            (json!({"samples": 2, "method": 3}), "method", format!("unknown method 3; one of {ms}")),
            (json!({"samples": 2, "method": null}), "method", format!("unknown method null; one of {ms}")),
            (
                json!({"samples": 2, "method": "space_filling", "ratio": "0.5:0.5", "seed": "x"}),
                "ratio",
                "only expected_improvement takes a ratio, not space_filling".into(),
            ),
            (
                json!({"samples": 2, "method": "max_variance", "ratio": null}),
                "ratio",
                "only expected_improvement takes a ratio, not max_variance".into(),
            ),
            (
                json!({"samples": 2, "method": "expected_improvement", "ratio": null}),
                "ratio",
                "give {\"handling\": h, \"comfort\": c} or \"h:c\", e.g. \"0.8:0.2\"".into(),
            ),
            (
                json!({"samples": 2, "method": "expected_improvement", "ratio": "0.8"}),
                "ratio",
                "'0.8' is not of the form handling:comfort, e.g. 0.8:0.2".into(),
            ),
            (
                json!({"samples": 2, "method": "expected_improvement", "ratio": "a:b"}),
                "ratio",
                "'a:b' is not two numbers handling:comfort".into(),
            ),
            (
                json!({"samples": 2, "method": "expected_improvement", "ratio": {"handling": 0.8}}),
                "ratio.comfort",
                "give a number strictly between 0 and 1".into(),
            ),
            (
                json!({"samples": 2, "method": "expected_improvement", "ratio": {"handling": "0.8", "comfort": 0.2}}),
                "ratio.handling",
                "give a number strictly between 0 and 1".into(),
            ),
            (
                json!({"samples": 2, "method": "expected_improvement", "ratio": {"comfort": 0.2, "x": 1}}),
                "ratio.x",
                "unknown field; expected handling and comfort".into(),
            ),
            (
                json!({"samples": 2, "method": "expected_improvement", "ratio": {"handling": 1, "comfort": 0}}),
                "ratio.handling",
                "1 is outside the allowed range (0, 1), bounds excluded".into(),
            ),
            (
                json!({"samples": 2, "method": "expected_improvement", "ratio": [0.5, 0.5]}),
                "ratio",
                "give {\"handling\": h, \"comfort\": c} or \"h:c\", e.g. \"0.8:0.2\"".into(),
            ),
            (
                json!({"samples": 2, "method": "max_variance", "seed": "x"}),
                "seed",
                "must be a non-negative whole number, got \"x\"".into(),
            ),
            (
                json!({"samples": 2, "method": "max_variance", "seed": 9007199254740992u64}),
                "seed",
                "9007199254740992 is outside the allowed range [0, 9007199254740991]".into(),
            ),
        ];
        for (body, field, message) in cases {
            let e = parse_request(&body, &Limits::default(), 10).unwrap_err();
            assert_eq!(
                (e.field.as_str(), e.message.as_str()),
                (field, message.as_str()),
                "{body}"
            );
        }
        // Whole numbers written as floats, a null seed, both ratio forms.
        let ok = |body: Value| parse_request(&body, &Limits::default(), 10).unwrap();
        let r = ok(json!({"samples": 2.0, "method": "max_variance", "seed": 7.0}));
        assert_eq!(
            (r.samples, r.method, r.seed),
            (2, Acquisition::MaxVariance, Some(7))
        );
        let r = ok(json!({"samples": 2, "method": "space_filling", "seed": null}));
        assert_eq!((r.method, r.seed), (Acquisition::SpaceFilling, None));
        let ei = Acquisition::ExpectedImprovement(Ratio {
            handling: 0.25,
            comfort: 0.75,
        });
        for ratio in [
            json!(" 0.25 : 0.75 "),
            json!({"handling": 0.25, "comfort": 0.75}),
        ] {
            let r = ok(json!({"samples": 1, "method": "expected_improvement", "ratio": ratio}));
            assert_eq!(r.method, ei);
        }
    }
}
