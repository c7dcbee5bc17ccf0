//! Every 422 of docs/RELIABILITY.md's "Bad input" tables, checked on validation itself, without
//! a server: the body is read as `POST /v1/jobs` reads it ([`read_job_request`], the same code
//! the handler calls), then validated ([`JobRequest::validate`]); each case names the field the
//! problem must name and the words its message must hold (the allowed range or names). The
//! HTTP layer adds only the status and the problem+json envelope (`tests/api/errors.rs`).
//! The one 422 that is not validation, an Idempotency-Key reused with another body, is the
//! store's (`store::tests`, `StoreError::IdempotencyMismatch`).

use serde_json::{Value, json};

use super::job::RunError;
use super::spec::*;

/// The problem a body gets, or a panic naming the body when it is accepted.
fn problem(body: Value) -> FieldError {
    match read_job_request(body.clone()).and_then(|r| r.validate(&Limits::default(), || 1)) {
        Ok(_) => panic!("accepted: {body}"),
        Err(e) => e,
    }
}

fn ev(extra: Value) -> Value {
    let mut body = json!({"model": "ev-cornering"});
    for (k, v) in extra.as_object().unwrap() {
        body[k] = v.clone();
    }
    body
}

/// Checks each `(body, field, words)`: the field named exactly, every word in the message.
fn check(cases: Vec<(Value, &str, &[&str])>) {
    for (body, field, words) in cases {
        let e = problem(body.clone());
        assert_eq!(e.field, field, "{body}: {e}");
        for w in words {
            assert!(e.message.contains(w), "{body}: `{}` lacks `{w}`", e.message);
        }
    }
}

const K: &str = "front_spring_stiffness_n_per_m";
const C: &str = "front_damping_n_s_per_m";

#[test]
fn the_first_table_s_bad_job_bodies_name_their_field_and_what_is_allowed() {
    check(vec![
        // wrong type
        (
            ev(json!({"plan": {"samples": "20"}})),
            "plan.samples",
            &["invalid type: string \"20\", expected a JSON number"],
        ),
        // array where an object belongs
        (
            ev(json!({"plan": [20]})),
            "plan",
            &["must be a JSON object"],
        ),
        (
            ev(json!({"parameters": [[K]]})),
            "parameters[0]",
            &["must be a JSON object"],
        ),
        // value outside the model's range
        (
            ev(json!({"parameters": [{"name": C, "low": 1}]})),
            "parameters[0].low",
            &["1 is outside the allowed range [10, 50000]"],
        ),
        (
            ev(json!({"vehicle": {"sprung_mass_kg": 1e6}})),
            "vehicle.sprung_mass_kg",
            &["1000000 is outside the allowed range [1, 100000]"],
        ),
        // negative or fractional count
        (
            ev(json!({"plan": {"seed": -5}})),
            "plan.seed",
            &["expected a non-negative whole number, got -5"],
        ),
        (
            ev(json!({"plan": {"samples": 20.5}})),
            "plan.samples",
            &["expected a non-negative whole number, got 20.5"],
        ),
        // counts out of their ranges
        (
            ev(json!({"plan": {"samples": 2}})),
            "plan.samples",
            &["2 is outside the allowed range [3, 200]"],
        ),
        (
            ev(json!({"plan": {"iterations": 2_000_000}})),
            "plan.iterations",
            &["outside the allowed range [0, 1000000]"],
        ),
        (
            ev(json!({"plan": {"seed": 1u64 << 60}})),
            "plan.seed",
            &["outside the allowed range [0, 9007199254740991]"],
        ),
        (
            ev(json!({"surrogate": {"starts": 0}})),
            "surrogate.starts",
            &["0 is outside the allowed range [1, 64]"],
        ),
        // NaN or infinity as strings
        (
            ev(json!({"parameters": [{"name": K, "low": "NaN"}]})),
            "parameters[0].low",
            &["invalid type: string \"NaN\", expected f64"],
        ),
        (
            ev(json!({"vehicle": {"sprung_mass_kg": "Infinity"}})),
            "vehicle.sprung_mass_kg",
            &["invalid type: string \"Infinity\", expected f64"],
        ),
        // bounds reversed
        (
            ev(json!({"parameters": [{"name": C, "low": 2500, "high": 1500}]})),
            "parameters[0].low",
            &["low (2500) must be below high (1500)"],
        ),
        // unknown field, with the allowed ones
        (
            ev(json!({"colour": "red"})),
            "colour",
            &["unknown field `colour`", "`model`", "`constraints`"],
        ),
        (
            ev(json!({"plan": {"samples": 20, "colour": "red"}})),
            "plan.colour",
            &["unknown field `colour`", "`samples`"],
        ),
        // unknown vehicle datum, parameter, model, response: the list of known names
        (
            ev(json!({"vehicle": {"wings": 2}})),
            "vehicle.wings",
            &["unknown vehicle datum; known: sprung_mass_kg, "],
        ),
        (
            ev(json!({"parameters": [{"name": "wing_angle"}]})),
            "parameters[0].name",
            &[&format!(
                "unknown parameter 'wing_angle' of ev-cornering; known: {K}, "
            )],
        ),
        (
            json!({"model": "hovercraft"}),
            "model",
            &["unknown model 'hovercraft'; known: ", "ev-cornering"],
        ),
        (
            ev(json!({"objectives": {
                "handling": [{"response": "lap_time", "weight": 1, "sense": "minimize"}],
                "comfort": [{"response": "roll_angle_rms", "weight": 1, "sense": "minimize"}]}})),
            "objectives.handling[0].response",
            &["unknown response 'lap_time'; known: ", "roll_angle_rms"],
        ),
        (
            ev(json!({"objectives": {
                "handling": [{"response": "roll_angle_rms", "weight": -1, "sense": "minimize"}],
                "comfort": [{"response": "roll_angle_rms", "weight": 1, "sense": "minimize"}]}})),
            "objectives.handling[0].weight",
            &["-1 is outside the allowed range [0, 1000000]"],
        ),
        // ratios not summing to 1
        (
            ev(json!({"ratios": [{"handling": 0.5, "comfort": 0.6}]})),
            "ratios[0]",
            &["handling + comfort must be 1, got 0.5 + 0.6 = 1.1"],
        ),
        (
            ev(json!({"ratios": [{"handling": 1.5, "comfort": -0.5}]})),
            "ratios[0].handling",
            &["1.5 is outside the allowed range [0, 1]"],
        ),
        (
            ev(json!({"ratios": []})),
            "ratios",
            &["give between 1 and 101 ratios, got 0"],
        ),
        // unicode in names: echoed back, with the known names
        (
            json!({"model": "ev-cörnering-🚗"}),
            "model",
            &["unknown model 'ev-cörnering-🚗'; known: ", "ev-cornering"],
        ),
        (
            ev(json!({"parameters": [{"name": "k_f\u{0}"}]})),
            "parameters[0].name",
            &["unknown parameter 'k_f\u{0}' of ev-cornering; known: "],
        ),
        // SQL in strings is a name like any other
        (
            json!({"model": "ev-cornering'; DROP TABLE jobs;--"}),
            "model",
            &["unknown model 'ev-cornering'; DROP TABLE jobs;--'; known: "],
        ),
    ]);
}

#[test]
fn ratios_in_a_query_are_checked_like_those_of_a_body() {
    let e = parse_ratio_list("ratios", "0.8:0.2,0.5:0.6").unwrap_err();
    assert_eq!(e.field, "ratios[1]");
    assert_eq!(
        e.message,
        "handling + comfort must be 1, got 0.5 + 0.6 = 1.1"
    );
    let e = parse_ratio_list("ratios", "0.8-0.2").unwrap_err();
    assert_eq!(
        (e.field.as_str(), e.message.as_str()),
        (
            "ratios[0]",
            "'0.8-0.2' is not of the form handling:comfort, e.g. 0.8:0.2"
        )
    );
}

#[test]
fn the_second_table_s_scales_options_and_constraints_name_their_field_and_what_is_allowed() {
    check(vec![
        // levels not increasing, too few, outside the model's range, with bounds
        (
            ev(json!({"parameters": [{"name": K, "levels": [20000, 30000, 25000]}]})),
            "parameters[0].levels[2]",
            &["levels must be strictly increasing"],
        ),
        (
            ev(json!({"parameters": [{"name": K, "levels": [20000]}]})),
            "parameters[0].levels",
            &["give between 2 and", "levels, got 1"],
        ),
        (
            ev(json!({"parameters": [{"name": K, "levels": [20000, 1e9]}]})),
            "parameters[0].levels[1]",
            &["1000000000 is outside the allowed range [1000, 500000]"],
        ),
        (
            ev(json!({"parameters": [{"name": K, "levels": [20000, 30000], "low": 1}]})),
            "parameters[0].levels",
            &["leave low and high out"],
        ),
        (
            ev(json!({"parameters": [{"name": K, "scale": "log", "levels": [1, 2]}]})),
            "parameters[0].levels",
            &["levels need scale 'levels' (or no scale), not 'log'"],
        ),
        (
            ev(
                json!({"parameters": [{"name": K, "scale": "integer", "low": 20000.5, "high": 30000}]}),
            ),
            "parameters[0].low",
            &["an integer scale needs whole-number bounds, got 20000.5"],
        ),
        // a fixed value with bounds, out of range, every parameter fixed, listed twice
        (
            ev(json!({"parameters": [{"name": K, "value": 30000, "low": 20000}]})),
            "parameters[0].value",
            &["takes no low, high, scale or levels"],
        ),
        (
            ev(json!({"parameters": [{"name": K, "value": 1e12}]})),
            "parameters[0].value",
            &["outside the allowed range [1000, 500000]"],
        ),
        (
            ev(json!({"parameters": [{"name": K, "value": 30000}]})),
            "parameters",
            &["at least one must vary"],
        ),
        (
            ev(json!({"parameters": [{"name": K, "value": 30000}, {"name": K, "low": 20000}]})),
            "parameters[1].name",
            &[&format!("parameter '{K}' is listed twice")],
        ),
        // unknown scale, noise, mean, mode, kernel, criterion, method: the allowed names
        (
            ev(json!({"parameters": [{"name": K, "scale": "cubic"}]})),
            "parameters[0].scale",
            &["'cubic' is not one of: linear, log, integer, levels"],
        ),
        (
            ev(json!({"surrogate": {"noise": "white"}})),
            "surrogate.noise",
            &["'white' is not one of: fixed, estimated"],
        ),
        (
            ev(json!({"surrogate": {"mean": "quadratic"}})),
            "surrogate.mean",
            &["'quadratic' is not one of: auto, constant, linear"],
        ),
        (
            ev(json!({"surrogate": {"mode": "per_sample"}})),
            "surrogate.mode",
            &["'per_sample' is not one of: per_score, per_response"],
        ),
        (
            ev(json!({"surrogate": {"kernel": "cubic"}})),
            "surrogate.kernel",
            &[
                "'cubic' is not one of: auto, matern52, matern32, se, matern52_product, matern32_product",
            ],
        ),
        (
            ev(json!({"plan": {"criterion": "entropy"}})),
            "plan.criterion",
            &["'entropy' is not one of: maximin, correlation, discrepancy, random, centered"],
        ),
        (
            ev(json!({"recommendation_method": "pareto-magic"})),
            "recommendation_method",
            &["'pareto-magic' is not one of: weighted_sum, tchebycheff, achievement"],
        ),
        (
            ev(json!({"objectives": {
                "handling": [{"response": "roll_angle_rms", "weight": 1, "sense": "up"}],
                "comfort": [{"response": "roll_angle_rms", "weight": 1, "sense": "minimize"}]}})),
            "objectives.handling[0].sense",
            &["'up' is not one of: maximize, minimize"],
        ),
        // reference point without the achievement method, or out of range
        (
            ev(json!({"reference_point": {"handling": 1, "comfort": 1}})),
            "reference_point",
            &["only used by recommendation_method 'achievement'"],
        ),
        (
            ev(json!({"recommendation_method": "achievement",
                      "reference_point": {"handling": 1e9, "comfort": 1}})),
            "reference_point.handling",
            &["1000000000 is outside the allowed range [-1000, 1000]"],
        ),
        // unknown scenario or setting, setting of the wrong kind or out of range
        (
            ev(json!({"scenario": "figure-eight"})),
            "scenario",
            &["unknown scenario 'figure-eight' of ev-cornering; known: circle"],
        ),
        (
            ev(json!({"scenario_settings": {"speed_m_per_s": 3}})),
            "scenario_settings.speed_m_per_s",
            &["scenario 'circle' takes no settings"],
        ),
        (
            json!({"model": "three-axle-ihp", "scenario": "random-road",
                   "scenario_settings": {"road_class": "Z"}}),
            "scenario_settings.road_class",
            &["'Z' is not one of: A, B, C, D, E, F, G, H"],
        ),
        (
            json!({"model": "three-axle-ihp", "scenario": "random-road",
                   "scenario_settings": {"road_class": 3}}),
            "scenario_settings.road_class",
            &["must be one of: A, B, C, D, E, F, G, H"],
        ),
        (
            json!({"model": "three-axle-ihp", "scenario": "random-road",
                   "scenario_settings": {"duration_s": 100}}),
            "scenario_settings.duration_s",
            &["100 is outside the allowed range [1, 60]"],
        ),
        // constraints: no bound, min >= max, a response twice, unknown, confidence, too large
        (
            ev(json!({"constraints": [{"response": "roll_angle_rms"}]})),
            "constraints[0]",
            &["give max, min or both"],
        ),
        (
            ev(json!({"constraints": [{"response": "roll_angle_rms", "min": 2, "max": 1}]})),
            "constraints[0].min",
            &["2 is not below max 1"],
        ),
        (
            ev(
                json!({"constraints": [{"response": "roll_angle_rms", "max": 1},
                                      {"response": "roll_angle_rms", "min": 0}]}),
            ),
            "constraints[1].response",
            &["'roll_angle_rms' is constrained twice"],
        ),
        (
            ev(json!({"constraints": [{"response": "roll_rate", "max": 1}]})),
            "constraints[0].response",
            &["unknown response 'roll_rate'; known: ", "roll_angle_rms"],
        ),
        (
            ev(
                json!({"constraints": [{"response": "roll_angle_rms", "max": 1, "confidence": 0.3}]}),
            ),
            "constraints[0].confidence",
            &["0.3 is outside the allowed range [0.5, 0.999]"],
        ),
        (
            ev(json!({"constraints": [{"response": "roll_angle_rms", "max": 1e300}]})),
            "constraints[0].max",
            &["outside the allowed range [-1000000000000, 1000000000000]"],
        ),
    ]);
}

#[test]
fn one_run_with_an_unknown_or_out_of_range_parameter_names_it() {
    let model = crate::core::sim::find_model("ev-cornering").unwrap();
    for (body, field, words) in [
        (
            json!({"parameters": {"wing_angle": 1}}),
            "parameters.wing_angle",
            format!("unknown parameter of ev-cornering; known: {K}, "),
        ),
        (
            json!({"parameters": {C: 1}}),
            "parameters.front_damping_n_s_per_m",
            "1 is outside the allowed range [10, 50000]".to_string(),
        ),
        (
            json!({"vehicle": {"wings": 2}}),
            "vehicle.wings",
            "unknown vehicle datum; known: ".to_string(),
        ),
    ] {
        let e = read_body::<SimulateRequest>(body.clone())
            .and_then(|r| r.validate(model).map(|_| ()))
            .unwrap_err();
        assert_eq!(e.field, field, "{body}");
        assert!(e.message.contains(&words), "{body}: {}", e.message);
    }
}

/// The declaration of `tests/api/data.rs`: two knobs (integer and levels), a camber, two
/// responses.
fn knob_job(data: Value) -> Value {
    json!({
        "model": "external",
        "external": {
            "parameters": [
                {"name": "compression_knob", "unit": "1", "scale": "integer", "low": 1, "high": 12},
                {"name": "spring_index", "unit": "1", "levels": [1, 2, 3]},
                {"name": "camber_rad", "unit": "rad", "low": -0.05, "high": 0.05}
            ],
            "responses": [
                {"name": "roll_angle_rms", "unit": "rad"},
                {"name": "heave_acceleration_rms", "unit": "m/s^2"}
            ]
        },
        "objectives": {
            "handling": [{"response": "roll_angle_rms", "weight": 1.0, "sense": "minimize"}],
            "comfort": [{"response": "heave_acceleration_rms", "weight": 1.0, "sense": "minimize"}]
        },
        "data": data
    })
}

const HEADER: &str = "compression_knob [1],spring_index,camber_rad [rad],roll_angle_rms [rad],heave_acceleration_rms [m/s^2]";

fn csv(rows: &[&str]) -> Value {
    Value::from(format!("{HEADER}\n{}\n", rows.join("\n")))
}

#[test]
fn data_rows_off_the_declaration_name_the_line_and_column() {
    let good = [
        "1,1,0,0.01,0.5",
        "6,2,0.01,0.02,0.6",
        "11,3,-0.01,0.03,0.7",
        "4,1,0.02,0.02,0.55",
    ];
    assert!(
        read_job_request(knob_job(csv(&good)))
            .and_then(|r| r.validate(&Limits::default(), || 1))
            .is_ok()
    );
    let with = |line: usize, row: &'static str| {
        let mut r = good.to_vec();
        r[line - 2] = row;
        csv(&r)
    };
    check(vec![
        (
            knob_job(with(3, "13,1,0,0.01,0.5")),
            "data.line[3].compression_knob",
            &["13 is outside the declared bounds [1, 12] of compression_knob"],
        ),
        (
            knob_job(with(4, "2,2.5,0,0.01,0.5")),
            "data.line[4].spring_index",
            &["2.5 is not one of the declared levels of spring_index [1, 2, 3]"],
        ),
        (
            knob_job(with(2, "2.5,1,0,0.01,0.5")),
            "data.line[2].compression_knob",
            &["2.5 is not a whole number; compression_knob has scale integer"],
        ),
        (
            knob_job(Value::from(
                "compression_knob,spring_index,camber_rad,roll_angle_rms\n1,1,0,0.01\n",
            )),
            "data.header",
            &["heave_acceleration_rms"],
        ),
    ]);
}

#[test]
fn a_results_batch_with_one_bad_cell_names_its_line_and_column() {
    let declared = [
        ResponseSpec {
            name: "roll_angle_rms".into(),
            unit: "rad".into(),
        },
        ResponseSpec {
            name: "heave_acceleration_rms".into(),
            unit: "m/s^2".into(),
        },
    ];
    let text = "sample_index,roll_angle_rms,heave_acceleration_rms\n0,0.01,0.5\n1,0.02,0.6\nabc,0.03,0.7\n";
    let text_bad_cell =
        "sample_index,roll_angle_rms,heave_acceleration_rms\n0,0.01,0.5\n1,0.02,0.6\n2,abc,0.7\n";
    for (text, field) in [
        (text, "line[4].sample_index"),
        (text_bad_cell, "line[4].roll_angle_rms"),
    ] {
        match crate::runner::external::rows_from_csv(text, &declared) {
            Err(RunError::Field(e)) => assert_eq!(e.field, field, "{}", e.message),
            other => panic!("{text}: {other:?}"),
        }
    }
}
