//! Sequential sampling through HTTP: `POST /v1/jobs/{id}/extend` on a built-in ev-cornering
//! job (each method, evaluated and refitted like the first samples) and on an external job
//! (new samples pending until their results are posted), and every refusal.

use std::time::Duration;

use serde_json::{Value, json};

use crate::helpers::{TestApp, spawn_app, submit_job};

const WAIT: Duration = Duration::from_secs(120);

async fn extend(app: &TestApp, id: i64, body: &Value) -> (u16, Value) {
    app.post_json(&format!("/v1/jobs/{id}/extend"), body).await
}

fn indices(ext: &Value) -> Vec<i64> {
    ext["extension"]["sample_indices"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_i64().unwrap())
        .collect()
}

/// Every stored fit and recommendation says it used `n` samples.
async fn assert_fitted_on(app: &TestApp, id: i64, n: i64) {
    let (_, sur) = app.get(&format!("/v1/jobs/{id}/surrogates")).await;
    let sur = sur["surrogates"].as_array().unwrap().clone();
    assert!(!sur.is_empty());
    for s in &sur {
        assert_eq!(s["n_samples"], n, "{s}");
    }
    let (_, recs) = app.get(&format!("/v1/jobs/{id}/recommendations")).await;
    let recs = recs["recommendations"].as_array().unwrap().clone();
    assert!(!recs.is_empty());
    for r in &recs {
        assert_eq!(r["n_samples"], n, "{}", r["ratio"]);
    }
    let (_, front) = app.get(&format!("/v1/jobs/{id}/pareto")).await;
    assert_eq!(front["n_samples"], n);
}

fn unit_distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}

#[tokio::test]
async fn a_built_in_job_is_extended_by_each_method_and_refitted_on_the_new_samples() {
    let (app, _dir) = spawn_app().await;
    let mut body = crate::helpers::example_job();
    body["plan"]["samples"] = json!(12);
    body["plan"]["iterations"] = json!(2000);
    let id = submit_job(&app.client, &app.base, &body).await;
    assert_eq!(app.wait_done(id, WAIT).await["status"], "done");

    let mut total = 12;
    for (round, (method, k)) in [
        (json!({"method": "space_filling"}), 4),
        (json!({"method": "max_variance"}), 3),
        (
            json!({"method": "expected_improvement", "ratio": "0.8:0.2"}),
            3,
        ),
    ]
    .into_iter()
    .enumerate()
    {
        let mut req = method.clone();
        req["samples"] = json!(k);
        let (s, ext) = extend(&app, id, &req).await;
        assert_eq!(s, 202, "{ext}");
        assert_eq!(ext["extension"]["round"], round as i64 + 1);
        assert_eq!(ext["extension"]["method"], method["method"]);
        assert_eq!(indices(&ext), (total..total + k).collect::<Vec<_>>());
        assert_eq!(ext["job"]["progress"]["samples_total"], total + k);
        // Queued again; the runner may already have started it.
        let status = ext["job"]["status"].as_str().unwrap();
        assert!(
            ["queued", "running", "fitting", "done"].contains(&status),
            "{ext}"
        );
        total += k;
        let job = app.wait_done(id, WAIT).await;
        assert_eq!(job["status"], "done", "{job}");
        assert_eq!(job["progress"]["samples_done"], total);
        assert_eq!(job["progress"]["samples_pending"], 0);
        assert_fitted_on(&app, id, total).await;
        // The new samples were simulated, within the bounds, and apart from the earlier ones.
        let (_, samples) = app.get(&format!("/v1/jobs/{id}/samples")).await;
        let samples = samples["samples"].as_array().unwrap().clone();
        assert_eq!(samples.len() as i64, total);
        let unit = |s: &Value| -> Vec<f64> { serde_json::from_value(s["unit"].clone()).unwrap() };
        for s in &samples[(total - k) as usize..] {
            assert_eq!(s["status"], "done");
            assert_eq!(s["responses"].as_array().unwrap().len(), 7, "{s}");
            let k_f = s["params"]["front_spring_stiffness_n_per_m"]
                .as_f64()
                .unwrap();
            assert!((18_000.0..=35_000.0).contains(&k_f), "{s}");
            for other in &samples[..(total - k) as usize] {
                assert!(
                    unit_distance(&unit(s), &unit(other)) > 1e-3,
                    "{s} repeats {other}"
                );
            }
        }
    }

    // Idempotency-Key: the retry replays the first answer and adds nothing.
    let send = || {
        app.client
            .post(app.url(&format!("/v1/jobs/{id}/extend")))
            .header("idempotency-key", "round-4")
            .json(&json!({"samples": 2, "method": "space_filling", "seed": 9}))
            .send()
    };
    let first = send().await.unwrap();
    assert_eq!(first.status().as_u16(), 202);
    let first: Value = first.json().await.unwrap();
    app.wait_done(id, WAIT).await;
    let again = send().await.unwrap();
    assert_eq!(again.status().as_u16(), 202);
    assert_eq!(again.headers()["idempotent-replayed"], "true");
    let again: Value = again.json().await.unwrap();
    assert_eq!(again["extension"], first["extension"]);
    assert_eq!(first["extension"]["seed"], 9);
    assert_eq!(again["job"]["progress"]["samples_total"], total + 2);
    let other = app
        .client
        .post(app.url(&format!("/v1/jobs/{id}/extend")))
        .header("idempotency-key", "round-4")
        .json(&json!({"samples": 3, "method": "space_filling"}))
        .send()
        .await
        .unwrap();
    assert_eq!(other.status().as_u16(), 422);
    total += 2;

    // Refusals, each naming its field.
    let max = 200 - total;
    for (req, field, words) in [
        (
            json!({"samples": 0, "method": "space_filling"}),
            "samples",
            "[1, ",
        ),
        (
            json!({"samples": max + 1, "method": "space_filling"}),
            "samples",
            "at most 200",
        ),
        (
            json!({"samples": 2, "method": "random"}),
            "method",
            "space_filling, max_variance, expected_improvement",
        ),
        (
            json!({"samples": 2, "method": "expected_improvement"}),
            "ratio",
            "required",
        ),
        (
            json!({"samples": 2, "method": "expected_improvement", "ratio": "1:0"}),
            "ratio.handling",
            "(0, 1)",
        ),
        (
            json!({"samples": 2, "method": "expected_improvement", "ratio": {"handling": 0.5, "comfort": 0.6}}),
            "ratio",
            "must be 1",
        ),
        (
            json!({"samples": 2, "method": "space_filling", "seed": -3}),
            "seed",
            "whole number",
        ),
        (
            json!({"samples": 2, "method": "space_filling", "extra": 1}),
            "extra",
            "unknown field",
        ),
    ] {
        let (s, p) = extend(&app, id, &req).await;
        assert_eq!(s, 422, "{req}: {p}");
        assert_eq!(p["field"], field, "{req}: {p}");
        assert!(p["detail"].as_str().unwrap().contains(words), "{req}: {p}");
    }
    let (s, _) = extend(
        &app,
        9999,
        &json!({"samples": 1, "method": "space_filling"}),
    )
    .await;
    assert_eq!(s, 404);
    let r = app
        .client
        .post(app.url(&format!("/v1/jobs/{id}/extend")))
        .header("content-type", "application/json")
        .body("{\"samples\": ")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status().as_u16(), 400);
    assert_eq!(
        app.get(&format!("/v1/jobs/{id}")).await.1["progress"]["samples_total"],
        total
    );

    // The list holds the four stored rounds (the replay and the refusals added none), in
    // order, each as its POST answered it, and they account for every sample.
    let (s, list) = app.get(&format!("/v1/jobs/{id}/extensions")).await;
    assert_eq!(s, 200, "{list}");
    let rounds = list["extensions"].as_array().unwrap();
    let methods: Vec<&str> = rounds
        .iter()
        .map(|e| e["method"].as_str().unwrap())
        .collect();
    assert_eq!(
        methods,
        [
            "space_filling",
            "max_variance",
            "expected_improvement",
            "space_filling"
        ]
    );
    assert_eq!(rounds[3], first["extension"]);
    assert_eq!(rounds[2]["ratio"], json!({"handling": 0.8, "comfort": 0.2}));
    assert_eq!(list["samples_planned_first"], 12);
    let added: i64 = rounds.iter().map(|e| e["samples"].as_i64().unwrap()).sum();
    assert_eq!(12 + added, total);
    let (s, _) = app.get("/v1/jobs/9999/extensions").await;
    assert_eq!(s, 404);
}

#[tokio::test]
async fn a_built_in_job_is_not_extended_while_it_is_evaluated_or_after_a_cancel() {
    let (app, _dir) = spawn_app().await;
    // Samples of tens of milliseconds each: the second extension arrives while the first
    // one's four samples are being simulated.
    let slow = submit_job(&app.client, &app.base, &crate::helpers::slow_job(8, 2)).await;
    let (s, p) = extend(
        &app,
        slow,
        &json!({"samples": 1, "method": "space_filling"}),
    )
    .await;
    assert_eq!(s, 409, "{p}");
    assert_eq!(app.wait_done(slow, WAIT).await["status"], "done");
    let (s, ext) = extend(
        &app,
        slow,
        &json!({"samples": 4, "method": "space_filling"}),
    )
    .await;
    assert_eq!(s, 202, "{ext}");
    let (s, p) = extend(
        &app,
        slow,
        &json!({"samples": 1, "method": "space_filling"}),
    )
    .await;
    assert_eq!(s, 409, "{p}");
    assert!(
        p["detail"]
            .as_str()
            .unwrap()
            .contains("extend it once it is done"),
        "{p}"
    );
    let job = app.wait_done(slow, WAIT).await;
    assert_eq!(job["progress"]["samples_done"], 12, "{job}");

    let id = submit_job(&app.client, &app.base, &crate::helpers::slow_job(40, 1)).await;
    let (s, _) = app
        .post_json(&format!("/v1/jobs/{id}/cancel"), &json!({}))
        .await;
    assert_eq!(s, 202);
    app.wait_done(id, WAIT).await;
    let (s, p) = extend(&app, id, &json!({"samples": 2, "method": "space_filling"})).await;
    assert_eq!(s, 409, "{p}");
    assert!(p["detail"].as_str().unwrap().contains("cancelled"), "{p}");
    // A refused extension stores no round.
    let (s, list) = app.get(&format!("/v1/jobs/{id}/extensions")).await;
    assert_eq!(s, 200, "{list}");
    assert_eq!(list["extensions"], json!([]), "{list}");
    assert_eq!(list["samples_planned_first"], 40, "{list}");
}

/// The knob job of paper 003's Table 3 (`external::external_job`) with `samples`, one ratio
/// and a fixed nugget.
fn external_job(samples: u64) -> Value {
    let mut job = crate::external::external_job();
    job["plan"]["samples"] = json!(samples);
    job["plan"]["seed"] = json!(5);
    job["ratios"] = json!([{"handling": 0.8, "comfort": 0.2}]);
    job["surrogate"] = json!({"starts": 2, "noise": "fixed"});
    job
}

/// A smooth stand-in for the track (no noise): stiffer springs and more damping cut the roll
/// and raise the heave acceleration.
fn measure(p: &Value) -> Value {
    let (c, r, s) = (
        p["compression_knob"].as_f64().unwrap(),
        p["rebound_knob"].as_f64().unwrap(),
        p["spring_index"].as_f64().unwrap(),
    );
    json!({
        "roll_angle_rms": 0.02 - 0.003 * s - 0.0004 * c - 0.0002 * r + 0.00002 * c * r,
        "heave_acceleration_rms": 0.5 + 0.1 * s + 0.02 * c + 0.01 * r + 0.001 * c * c,
    })
}

async fn post_pending(app: &TestApp, id: i64) -> usize {
    let (_, pending) = app
        .get(&format!("/v1/jobs/{id}/samples?status=pending"))
        .await;
    let rows: Vec<Value> = pending["samples"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| json!({"sample_index": s["index"], "responses": measure(&s["params"])}))
        .collect();
    let n = rows.len();
    let (s, r) = app
        .post_json(
            &format!("/v1/jobs/{id}/responses"),
            &json!({"results": rows}),
        )
        .await;
    assert_eq!(s, 200, "{r}");
    n
}

#[tokio::test]
async fn an_external_job_is_extended_and_takes_the_new_samples_results() {
    let (app, _dir) = spawn_app().await;
    let id = submit_job(&app.client, &app.base, &external_job(6)).await;
    // No results yet: no surrogates, so the model-based methods are refused and say why.
    for req in [
        json!({"samples": 2, "method": "max_variance"}),
        json!({"samples": 2, "method": "expected_improvement", "ratio": "0.8:0.2"}),
    ] {
        let (s, p) = extend(&app, id, &req).await;
        assert_eq!(s, 409, "{p}");
        assert_eq!(p["field"], "method", "{p}");
        assert!(
            p["detail"]
                .as_str()
                .unwrap()
                .contains("space_filling does not"),
            "{p}"
        );
    }
    // Space filling needs none; the job keeps waiting.
    let (s, ext) = extend(&app, id, &json!({"samples": 2, "method": "space_filling"})).await;
    assert_eq!(s, 202, "{ext}");
    assert_eq!(indices(&ext), vec![6, 7]);
    assert_eq!(ext["job"]["status"], "running");
    assert_eq!(ext["job"]["awaiting_results"], true);
    assert_eq!(ext["job"]["progress"]["samples_pending"], 8);
    assert_eq!(post_pending(&app, id).await, 8);
    let job = app.wait_done(id, WAIT).await;
    assert_eq!(job["status"], "done", "{job}");
    assert_fitted_on(&app, id, 8).await;

    // A done external job extended by EI waits for results again.
    for (method, n) in [
        (
            json!({"samples": 3, "method": "expected_improvement", "ratio": {"handling": 0.8, "comfort": 0.2}}),
            11,
        ),
        (json!({"samples": 2, "method": "max_variance"}), 13),
    ] {
        let (s, ext) = extend(&app, id, &method).await;
        assert_eq!(s, 202, "{ext}");
        assert_eq!(ext["job"]["status"], "running");
        assert_eq!(ext["job"]["awaiting_results"], true);
        let (_, pending) = app
            .get(&format!("/v1/jobs/{id}/samples?status=pending"))
            .await;
        let pending = pending["samples"].as_array().unwrap().clone();
        assert_eq!(pending.len(), indices(&ext).len());
        let (_, all) = app.get(&format!("/v1/jobs/{id}/samples")).await;
        let all = all["samples"].as_array().unwrap().clone();
        for p in &pending {
            // Every new sample is a setting the knobs can take, and not one tried before.
            let c = p["params"]["compression_knob"].as_f64().unwrap();
            let r = p["params"]["rebound_knob"].as_f64().unwrap();
            let sp = p["params"]["spring_index"].as_f64().unwrap();
            assert!(c.fract() == 0.0 && (1.0..=12.0).contains(&c), "{p}");
            assert!(r.fract() == 0.0 && (1.0..=22.0).contains(&r), "{p}");
            assert!([1.0, 2.0, 3.0].contains(&sp), "{p}");
            let same = all.iter().filter(|o| o["params"] == p["params"]).count();
            assert_eq!(same, 1, "{p} repeats a setting");
        }
        post_pending(&app, id).await;
        let job = app.wait_done(id, WAIT).await;
        assert_eq!(job["status"], "done", "{job}");
        assert_eq!(job["progress"]["samples_total"], n);
        assert_fitted_on(&app, id, n).await;
    }
    // A cancelled external job is not extended.
    let id2 = submit_job(&app.client, &app.base, &external_job(6)).await;
    app.post_json(&format!("/v1/jobs/{id2}/cancel"), &json!({}))
        .await;
    let (s, p) = extend(&app, id2, &json!({"samples": 1, "method": "space_filling"})).await;
    assert_eq!(s, 409, "{p}");
}
