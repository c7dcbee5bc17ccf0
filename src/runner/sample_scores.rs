//! Each evaluated sample's handling and comfort scores and its feasibility, so that a client
//! (the browser's front plot) can draw every sample beside the predicted front without
//! re-implementing the objectives.

use serde::Serialize;

use super::job::stored_spec;
use super::results::{resolved_objectives, response_row};
use crate::core::score::Normalisation;
use crate::store::SampleRow;

/// The scores of one done sample under the job's objectives.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SampleScores {
    /// Handling score (dimensionless, see `SCORE_UNIT`).
    pub handling: f64,
    /// Comfort score (dimensionless, see `SCORE_UNIT`).
    pub comfort: f64,
    /// Whether the sample's responses meet every constraint of the job (true without any).
    pub feasible: bool,
}

/// The scores of `rows` (one entry per row, `None` for rows not done), normalised over the
/// done rows given: with all of a job's samples (or its done ones) these are the scores the
/// stored fit was trained on. `None` when the stored request no longer reads as a job.
pub fn sample_scores(
    request: &serde_json::Value,
    rows: &[SampleRow],
) -> Option<Vec<Option<SampleScores>>> {
    let spec = stored_spec(request).ok()?;
    let declared = spec.responses();
    let names: Vec<&str> = declared.iter().map(|r| r.name.as_str()).collect();
    let obj = resolved_objectives(&spec, &names).ok()?;
    let raw: Vec<Option<Vec<f64>>> = rows
        .iter()
        .map(|s| {
            (s.status == "done")
                .then(|| response_row(&names, s))
                .flatten()
        })
        .collect();
    let done: Vec<Vec<f64>> = raw.iter().flatten().cloned().collect();
    let Some(norm) = Normalisation::from_samples(&done) else {
        return Some(vec![None; rows.len()]);
    };
    Some(
        raw.iter()
            .map(|r| {
                r.as_ref().map(|row| {
                    let (handling, comfort) = obj.scores(&norm, row);
                    SampleScores {
                        handling,
                        comfort,
                        feasible: obj.feasible(row),
                    }
                })
            })
            .collect(),
    )
}

/// A state of the sample's run outside the model's valid range.
// `crate::core::sim::StateWarning`, as served with the sample.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
#[schemars(inline)]
pub struct SampleWarning {
    /// What left its range, e.g. `cavitation`.
    pub name: String,
    /// What happened, with the value and the limit.
    pub message: String,
}

/// Each row's state warnings (empty for rows not done, and for jobs not on a built-in model):
/// read from the stored responses by the model, so old databases' samples get them too.
pub fn sample_warnings(request: &serde_json::Value, rows: &[SampleRow]) -> Vec<Vec<SampleWarning>> {
    let none = || vec![Vec::new(); rows.len()];
    let Ok(spec) = stored_spec(request) else {
        return none();
    };
    if spec.is_external() || spec.is_command() {
        return none();
    }
    let model = spec.model();
    let run = spec.run();
    let vehicle = spec.vehicle_vector();
    let names: Vec<&str> = spec
        .scenario_info()
        .responses
        .iter()
        .map(|r| r.name)
        .collect();
    rows.iter()
        .map(|s| {
            if s.status != "done" {
                return Vec::new();
            }
            let Some(row) = response_row(&names, s) else {
                return Vec::new();
            };
            model
                .state_warnings(&run, &vehicle, &row)
                .into_iter()
                .map(|w| SampleWarning {
                    name: w.name.to_string(),
                    message: w.message,
                })
                .collect()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::store::ResponseValue;
    use serde_json::json;

    fn row(index: i64, status: &str, a: f64, b: f64) -> SampleRow {
        SampleRow {
            index,
            status: status.into(),
            params: json!({"x": 0.0}),
            unit: vec![0.5],
            responses: if status == "done" {
                vec![
                    ResponseValue {
                        name: "a".into(),
                        value: a,
                        unit: "m".into(),
                    },
                    ResponseValue {
                        name: "b".into(),
                        value: b,
                        unit: "m".into(),
                    },
                ]
            } else {
                Vec::new()
            },
            error: None,
            evaluated_at: None,
            repeats: None,
        }
    }

    /// An external job maximising `a` for handling and minimising `b` for comfort, with
    /// `b <= 2` as a constraint.
    fn request() -> serde_json::Value {
        json!({
            "model": "external", "parameters": [{"name": "x", "unit": "1", "low": 0.0, "high": 1.0, "scale": "linear"}],
            "fixed": {}, "vehicle": {}, "samples": 3, "criterion": "maximin", "iterations": 10, "seed": 1,
            "objectives": {"handling": [{"response": "a", "weight": 1.0, "sense": "maximize"}],
                           "comfort": [{"response": "b", "weight": 1.0, "sense": "minimize"}]},
            "ratios": [{"handling": 0.5, "comfort": 0.5}], "kernel": "matern52", "starts": 1,
            "external": {"responses": [{"name": "a", "unit": "m"}, {"name": "b", "unit": "m"}]},
            "constraints": [{"response": "b", "max": 2.0}],
        })
    }

    #[test]
    fn scores_are_the_min_max_normalised_terms_of_the_done_samples() {
        let rows = [
            row(0, "done", 1.0, 3.0),
            row(1, "pending", 0.0, 0.0),
            row(2, "done", 3.0, 1.0),
            row(3, "done", 2.0, 2.0),
        ];
        let s = sample_scores(&request(), &rows).expect("a valid request");
        assert_eq!(s[1], None);
        // a over [1, 3] maximised: 0, 1, 0.5; b over [1, 3] minimised: 0, 1, 0.5.
        let expect = [
            (0, 0.0, 0.0, false),
            (2, 1.0, 1.0, true),
            (3, 0.5, 0.5, true),
        ];
        for (i, h, c, feasible) in expect {
            let got = s[i].expect("done");
            assert!((got.handling - h).abs() < 1e-12, "{i}: {got:?}");
            assert!((got.comfort - c).abs() < 1e-12, "{i}: {got:?}");
            assert_eq!(got.feasible, feasible, "{i}");
        }
    }

    #[test]
    fn no_done_sample_gives_no_scores() {
        let s = sample_scores(&request(), &[row(0, "pending", 0.0, 0.0)]).unwrap();
        assert_eq!(s, vec![None]);
        assert_eq!(sample_scores(&json!({"model": 3}), &[]), None);
    }
}
