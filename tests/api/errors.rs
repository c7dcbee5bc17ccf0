//! Bad input gets a 4xx problem+json naming the field.

use serde_json::{Value, json};

use crate::helpers::{example_job, slow_job, spawn_app};

async fn expect_problem(
    app: &crate::helpers::TestApp,
    body: reqwest::Body,
    status: u16,
    field: Option<&str>,
) -> Value {
    let r = app
        .client
        .post(app.url("/v1/jobs"))
        .header("content-type", "application/json")
        .body(body)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status().as_u16(), status);
    assert_eq!(r.headers()["content-type"], "application/problem+json");
    let v: Value = r.json().await.unwrap();
    assert_eq!(v["status"], status);
    assert!(
        v["title"].is_string() && v["detail"].is_string() && v["type"].is_string(),
        "{v}"
    );
    if let Some(f) = field {
        assert_eq!(v["field"], f, "{v}");
    }
    v
}

fn with(mut base: Value, pointer: &str, value: Value) -> reqwest::Body {
    *base.pointer_mut(pointer).unwrap() = value;
    base.to_string().into()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_scales_levels_and_fixed_values_name_their_field() {
    let (app, _dir) = spawn_app().await;
    let job = |p: Value| {
        reqwest::Body::from(json!({"model": "ev-cornering", "parameters": p}).to_string())
    };
    let k = "front_spring_stiffness_n_per_m";
    for (params, field, needle) in [
        (
            json!([{"name": k, "levels": [20000, 30000, 25000]}]),
            "parameters[0].levels[2]",
            "increasing",
        ),
        (
            json!([{"name": k, "levels": [20000]}]),
            "parameters[0].levels",
            "between 2",
        ),
        (
            json!([{"name": k, "levels": [20000, 1e9]}]),
            "parameters[0].levels[1]",
            "allowed range",
        ),
        (
            json!([{"name": k, "levels": [20000, 30000], "low": 1}]),
            "parameters[0].levels",
            "leave low",
        ),
        (
            json!([{"name": k, "scale": "cubic"}]),
            "parameters[0].scale",
            "linear, log, integer, levels",
        ),
        (
            json!([{"name": k, "scale": "integer", "low": 20000.5, "high": 30000}]),
            "parameters[0].low",
            "whole-number",
        ),
        (
            json!([{"name": k, "scale": "log", "levels": [1, 2]}]),
            "parameters[0].levels",
            "scale 'levels'",
        ),
        (
            json!([{"name": k, "value": 30000, "low": 20000}]),
            "parameters[0].value",
            "no low",
        ),
        (
            json!([{"name": k, "value": 1e12}]),
            "parameters[0].value",
            "allowed range",
        ),
        (
            json!([{"name": k, "value": 30000}]),
            "parameters",
            "at least one must vary",
        ),
        (
            json!([{"name": k, "value": 30000}, {"name": k, "low": 20000}]),
            "parameters[1].name",
            "twice",
        ),
    ] {
        let v = expect_problem(&app, job(params.clone()), 422, Some(field)).await;
        assert!(
            v["detail"].as_str().unwrap().contains(needle),
            "{params}: {v}"
        );
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_reference_points_and_surrogate_modes_name_their_field() {
    let (app, _dir) = spawn_app().await;
    for (body, field) in [
        (
            json!({"model": "ev-cornering", "reference_point": {"handling": 1, "comfort": 1}}),
            "reference_point",
        ),
        (
            json!({"model": "ev-cornering", "recommendation_method": "achievement",
                   "reference_point": {"handling": 1e9, "comfort": 1}}),
            "reference_point.handling",
        ),
        (
            json!({"model": "ev-cornering", "surrogate": {"mode": "per_sample"}}),
            "surrogate.mode",
        ),
        (
            json!({"model": "ev-cornering", "surrogate": {"noise": "white"}}),
            "surrogate.noise",
        ),
        (
            json!({"model": "ev-cornering", "surrogate": {"mean": "quadratic"}}),
            "surrogate.mean",
        ),
        (
            json!({"model": "ev-cornering", "scenario": "figure-eight"}),
            "scenario",
        ),
        (
            json!({"model": "ev-cornering", "scenario_settings": {"speed_m_per_s": 3}}),
            "scenario_settings.speed_m_per_s",
        ),
        (
            json!({"model": "ev-cornering", "scenario_settings": [1]}),
            "scenario_settings",
        ),
        (
            json!({"model": "ev-cornering", "constraints": [{"response": "roll_rate", "max": 1}]}),
            "constraints[0].response",
        ),
        (
            json!({"model": "ev-cornering", "constraints": [{"response": "roll_angle_rms"}]}),
            "constraints[0]",
        ),
        (
            json!({"model": "ev-cornering", "constraints": [{"response": "roll_angle_rms", "min": 2, "max": 1}]}),
            "constraints[0].min",
        ),
        (
            json!({"model": "ev-cornering", "constraints": [
                {"response": "roll_angle_rms", "max": 1}, {"response": "roll_angle_rms", "min": 0}]}),
            "constraints[1].response",
        ),
        (
            json!({"model": "ev-cornering", "constraints": [{"response": "roll_angle_rms", "max": 1e300}]}),
            "constraints[0].max",
        ),
    ] {
        expect_problem(&app, body.to_string().into(), 422, Some(field)).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn invalid_jobs_are_refused_with_the_field_and_the_allowed_range() {
    let (app, _dir) = spawn_app().await;
    let job = example_job();
    let v = expect_problem(
        &app,
        with(job.clone(), "/model", json!("hovercraft")),
        422,
        Some("model"),
    )
    .await;
    assert!(
        v["detail"].as_str().unwrap().contains("ev-cornering"),
        "{v}"
    );
    expect_problem(
        &app,
        with(job.clone(), "/parameters/0/name", json!("wing_angle")),
        422,
        Some("parameters[0].name"),
    )
    .await;
    let v = expect_problem(
        &app,
        with(job.clone(), "/parameters/0/low", json!(40_000)),
        422,
        Some("parameters[0].low"),
    )
    .await;
    assert!(v["detail"].as_str().unwrap().contains("below high"), "{v}");
    let v = expect_problem(
        &app,
        with(job.clone(), "/parameters/1/high", json!(1e9)),
        422,
        Some("parameters[1].high"),
    )
    .await;
    assert!(
        v["detail"].as_str().unwrap().contains("[1000, 500000]"),
        "{v}"
    );
    // Non-finite numbers cannot be written in JSON; as strings they are a type error.
    expect_problem(
        &app,
        with(job.clone(), "/parameters/2/low", json!("NaN")),
        422,
        Some("parameters[2].low"),
    )
    .await;
    expect_problem(
        &app,
        with(job.clone(), "/plan/samples", json!(0)),
        422,
        Some("plan.samples"),
    )
    .await;
    let v = expect_problem(
        &app,
        with(job.clone(), "/plan/samples", json!(100_000)),
        422,
        Some("plan.samples"),
    )
    .await;
    assert!(v["detail"].as_str().unwrap().contains("200"), "{v}");
    expect_problem(
        &app,
        with(job.clone(), "/plan/seed", json!(-1)),
        422,
        Some("plan.seed"),
    )
    .await;
    let v = expect_problem(
        &app,
        with(
            job.clone(),
            "/ratios/3",
            json!({"handling": 0.4, "comfort": 0.7}),
        ),
        422,
        Some("ratios[3]"),
    )
    .await;
    assert!(v["detail"].as_str().unwrap().contains("must be 1"), "{v}");
    expect_problem(
        &app,
        with(job.clone(), "/surrogate/kernel", json!("cubic")),
        422,
        Some("surrogate.kernel"),
    )
    .await;
    let mut tch = job.clone();
    tch["recommendation_method"] = json!("pareto-magic");
    expect_problem(
        &app,
        tch.to_string().into(),
        422,
        Some("recommendation_method"),
    )
    .await;
    expect_problem(
        &app,
        with(
            job.clone(),
            "/plan",
            json!({"samples": 20, "colour": "red"}),
        ),
        422,
        Some("plan.colour"),
    )
    .await;
    expect_problem(
        &app,
        "{\"model\": \"ev-cornering\",".to_string().into(),
        400,
        None,
    )
    .await;
    expect_problem(&app, "[1, 2, 3]".to_string().into(), 422, None).await;
    // serde would read a struct from an array; the API does not (found by schemathesis).
    expect_problem(
        &app,
        with(job.clone(), "/surrogate", json!([null, null])),
        422,
        Some("surrogate"),
    )
    .await;
    expect_problem(
        &app,
        with(job.clone(), "/ratios/0", json!([0.5, 0.5])),
        422,
        Some("ratios[0]"),
    )
    .await;
    expect_problem(
        &app,
        with(job.clone(), "/plan/samples", json!(20.5)),
        422,
        Some("plan.samples"),
    )
    .await;
    expect_problem(
        &app,
        "{\"model\": \"ev-cornering\"} trailing".to_string().into(),
        400,
        None,
    )
    .await;
    expect_problem(
        &app,
        "{\"model\": \"ev-cornering\", \"plan\": {\"samples\": 1e999}}"
            .to_string()
            .into(),
        400,
        None,
    )
    .await;
    expect_problem(&app, vec![b' '; 300 * 1024].into(), 413, None).await;
    // Nothing was stored by any of them.
    let (_, list) = app.get("/v1/jobs").await;
    assert_eq!(list["total"], 0);
    app.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn unknown_ids_are_404_and_unfinished_results_are_409() {
    let (app, _dir) = spawn_app().await;
    for path in [
        "/v1/jobs/999",
        "/v1/jobs/abc",
        "/v1/jobs/..%2F..%2Fetc",
        "/v1/jobs/999/samples",
        "/v1/jobs/0/pareto",
        "/v1/models/nope",
        "/nowhere",
    ] {
        let r = app.client.get(app.url(path)).send().await.unwrap();
        assert_eq!(r.status().as_u16(), 404, "{path}");
        assert_eq!(
            r.headers()["content-type"],
            "application/problem+json",
            "{path}"
        );
    }
    let (s, job) = app.post_json("/v1/jobs", &slow_job(60, 1)).await;
    assert_eq!(s, 202);
    let id = job["id"].as_i64().unwrap();
    for part in ["surrogates", "recommendations", "pareto"] {
        let (s, v) = app.get(&format!("/v1/jobs/{id}/{part}")).await;
        assert_eq!(s, 409, "{part}: {v}");
    }
    let (s, _) = app
        .get(&format!("/v1/jobs/{id}/recommendations?ratios=0.8:0.3"))
        .await;
    assert_eq!(s, 400);
    let (s, _) = app.get("/v1/jobs?status=sleeping").await;
    assert_eq!(s, 400);
    let (s, _) = app.get("/v1/jobs?limit=100000").await;
    assert_eq!(s, 400);
    // A running job cannot be deleted until cancelled; cancelling stops it at a sample boundary.
    let (s, c) = app
        .post_json(&format!("/v1/jobs/{id}/cancel"), &json!({}))
        .await;
    assert_eq!(s, 202, "{c}");
    let done = app.wait_done(id, std::time::Duration::from_secs(60)).await;
    assert_eq!(done["status"], "cancelled");
    assert!(done["progress"]["samples_done"].as_i64().unwrap() < 60);
    let (s, _) = app
        .post_json(&format!("/v1/jobs/{id}/cancel"), &json!({}))
        .await;
    assert_eq!(s, 409);
    let r = app
        .client
        .delete(app.url(&format!("/v1/jobs/{id}")))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status().as_u16(), 204);
    app.stop().await;
}
