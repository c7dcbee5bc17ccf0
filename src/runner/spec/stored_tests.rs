//! Stored jobs: a job is stored as its `JobSpec` serialised to JSON text in `jobs.request_json`
//! (`runner::create_job` → `Db::create_job`). The literals below are requests stored by the
//! sprung before the options became enums (jobs 3 and 4 of `tests/fixtures/v0-sprung.db`,
//! copied from `tests/fixtures/v0-sprung/job-{3,4}.json`, and a job stored before the
//! surrogate options, scales and methods existed); they must still read to the same options
//! and serialise back to the same JSON.

use super::*;
use crate::core::score::Sense;

/// Job 3 of the fixture: every option away from its default.
const JOB_3: &str = r#"{"constraints": [{"confidence": 0.9, "max": 1.0, "response": "roll_angle_rms"}], "criterion": "correlation", "fixed": {"rear_damping_n_s_per_m": 2000.0}, "iterations": 500, "kernel": "se", "mean_function": "linear", "model": "ev-cornering", "noise": "estimated", "objectives": {"comfort": [{"response": "heave_acceleration_rms", "sense": "minimize", "weight": 0.45}, {"response": "pitch_acceleration_rms", "sense": "minimize", "weight": 0.3}, {"response": "roll_acceleration_rms", "sense": "minimize", "weight": 0.25}], "handling": [{"response": "yaw_rate_gain_rms", "sense": "maximize", "weight": 0.4}, {"response": "roll_angle_rms", "sense": "minimize", "weight": 0.35}, {"response": "lateral_acceleration_rms", "sense": "minimize", "weight": 0.25}]}, "parameters": [{"high": 35000.0, "low": 18000.0, "name": "front_spring_stiffness_n_per_m", "scale": "log", "unit": "N/m"}, {"high": 35000.0, "levels": [18000.0, 26000.0, 35000.0], "low": 18000.0, "name": "rear_spring_stiffness_n_per_m", "scale": "levels", "unit": "N/m"}, {"high": 2500.0, "low": 1500.0, "name": "front_damping_n_s_per_m", "scale": "integer", "unit": "N s/m"}], "ratios": [{"comfort": 0.75, "handling": 0.25}, {"comfort": 0.25, "handling": 0.75}], "recommendation_method": "achievement", "reference_point": {"comfort": 0.9, "handling": 0.9}, "samples": 10, "seed": 11, "starts": 2, "surrogate_mode": "per_response", "vehicle": {"accel_end_s": 3.0, "cg_height_m": 0.25, "cg_to_front_axle_m": 0.61, "cg_to_rear_axle_m": 0.5, "cruise_end_s": 7.0, "cruise_speed_m_per_s": 3.5, "duration_s": 10.0, "half_track_m": 0.55, "pitch_inertia_kg_m2": 105.0, "roll_inertia_kg_m2": 65.0, "sprung_mass_kg": 243.0, "time_step_s": 0.001, "track_radius_m": 5.0, "yaw_inertia_kg_m2": 140.0}}"#;

/// Job 4 of the fixture: a job created from data (criterion `data`).
const JOB_4: &str = r#"{"criterion": "data", "data": {"format": "csv", "inferred_bounds": [], "repeated_rows": 1, "rows": 9, "samples": 8}, "external": {"responses": [{"name": "roll_angle_rms", "unit": "rad"}, {"name": "heave_acceleration_rms", "unit": "m/s^2"}]}, "fixed": {}, "iterations": 0, "kernel": "matern32", "mean_function": "constant", "model": "external", "noise": "estimated", "objectives": {"comfort": [{"response": "heave_acceleration_rms", "sense": "minimize", "weight": 1.0}], "handling": [{"response": "roll_angle_rms", "sense": "minimize", "weight": 1.0}]}, "parameters": [{"high": 12.0, "low": 1.0, "name": "compression_knob", "scale": "integer", "unit": "1"}, {"high": 3.0, "levels": [1.0, 2.0, 3.0], "low": 1.0, "name": "spring_index", "scale": "levels", "unit": "1"}], "ratios": [{"comfort": 0.5, "handling": 0.5}], "recommendation_method": "tchebycheff", "samples": 8, "seed": 5, "starts": 2, "surrogate_mode": "per_score", "vehicle": {}}"#;

/// A job stored before scales, surrogate modes, noise, mean functions and recommendation
/// methods existed (none of those fields present).
const OLD_JOB: &str = r#"{"model": "ev-cornering", "parameters": [{"name": "front_spring_stiffness_n_per_m", "unit": "N/m", "low": 18000.0, "high": 35000.0}], "fixed": {}, "vehicle": {}, "samples": 5, "criterion": "maximin", "iterations": 10, "seed": 1, "objectives": {"handling": [{"response": "roll_angle_rms", "weight": 1.0, "sense": "minimize"}], "comfort": [{"response": "heave_acceleration_rms", "weight": 1.0, "sense": "minimize"}]}, "ratios": [{"handling": 0.5, "comfort": 0.5}], "kernel": "matern52", "starts": 2}"#;

fn read(text: &str) -> (JobSpec, serde_json::Value) {
    let v: serde_json::Value = serde_json::from_str(text).unwrap();
    (serde_json::from_value(v.clone()).unwrap(), v)
}

#[test]
fn a_spec_stored_before_the_enums_reads_to_the_same_options_and_serialises_back_unchanged() {
    let (s, v) = read(JOB_3);
    assert_eq!(s.criterion, PlanCriterion::Lhs(LhsCriterion::Correlation));
    assert_eq!(s.kernel, Auto::Is(Kernel::SquaredExponential));
    assert_eq!(s.mean_function, Auto::Is(MeanFunction::Linear));
    assert_eq!(s.noise, Noise::Estimated);
    assert_eq!(s.surrogate_mode, SurrogateMode::PerResponse);
    assert_eq!(s.recommendation_method, Scalarisation::Achievement);
    let scales: Vec<ScaleKind> = s.parameters.iter().map(|p| p.scale).collect();
    assert_eq!(
        scales,
        [ScaleKind::Log, ScaleKind::Levels, ScaleKind::Integer]
    );
    assert_eq!(s.objectives.handling[0].sense, Sense::Maximize);
    assert_eq!(s.objectives.comfort[0].sense, Sense::Minimize);
    assert_eq!(serde_json::to_value(&s).unwrap(), v);

    let (s, v) = read(JOB_4);
    assert_eq!(s.criterion, PlanCriterion::Data);
    assert_eq!(s.kernel, Auto::Is(Kernel::Matern32));
    assert_eq!(s.mean_function, Auto::Is(MeanFunction::Constant));
    assert_eq!(s.recommendation_method, Scalarisation::Tchebycheff);
    assert_eq!(serde_json::to_value(&s).unwrap(), v);
}

#[test]
fn a_spec_stored_before_the_options_existed_reads_with_the_defaults_of_that_time() {
    let (s, _) = read(OLD_JOB);
    assert_eq!(s.parameters[0].scale, ScaleKind::Linear);
    assert_eq!(s.surrogate_mode, SurrogateMode::PerScore);
    assert_eq!(s.noise, Noise::Fixed);
    assert_eq!(s.mean_function, Auto::Is(MeanFunction::Constant));
    assert_eq!(s.recommendation_method, Scalarisation::WeightedSum);
    assert_eq!(s.model_choice(), ModelChoice::default());
}

#[test]
fn a_new_job_stores_auto_and_the_names_of_its_options() {
    let request: JobRequest = serde_json::from_value(serde_json::json!({
        "model": "ev-cornering",
        "plan": {"samples": 5, "criterion": "centered"},
        "surrogate": {"mode": "per_response"},
        "parameters": [{"name": "front_spring_stiffness_n_per_m", "scale": "log"}]
    }))
    .unwrap();
    let spec = request.validate(&Limits::default(), || 1).unwrap();
    let v = serde_json::to_value(&spec).unwrap();
    assert_eq!(v["kernel"], "auto");
    assert_eq!(v["mean_function"], "auto");
    assert_eq!(v["criterion"], "centered");
    assert_eq!(v["noise"], "fixed");
    assert_eq!(v["surrogate_mode"], "per_response");
    assert_eq!(v["recommendation_method"], "weighted_sum");
    assert_eq!(v["parameters"][0]["scale"], "log");
    assert_eq!(spec.model_choice(), ModelChoice::AUTO);
    let back: JobSpec = serde_json::from_value(v).unwrap();
    assert_eq!(back, spec);
}
