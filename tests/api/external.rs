//! External models over ask/tell: a team's own test track posts measured results.
//!
//! The "test track" here is a stand-in: sprung's built-in `ev-cornering` model, called
//! directly, with paper 003's experiment knobs mapped linearly onto its bounds (compression
//! knob 1..12 onto the front damping 1500..2500 N s/m, rebound knob 1..22 onto the rear damping,
//! spring index 1..3 onto both stiffnesses 18000..35000 N/m) and seeded Gaussian measurement
//! noise (2 % of the value) from ChaCha8. sprung itself only sees the knob positions and the
//! noisy numbers.

use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{Value, json};

use crate::helpers::{TestApp, spawn_app, submit_job};

const SAMPLES: usize = 12;

/// Knob positions of paper 003's Table 3 (compression 1-12, rebound 1-22, three springs).
pub(crate) fn external_job() -> Value {
    json!({
        "model": "external",
        "external": {
            "parameters": [
                {"name": "compression_knob", "unit": "1", "scale": "integer", "low": 1, "high": 12},
                {"name": "rebound_knob", "unit": "1", "scale": "integer", "low": 1, "high": 22},
                {"name": "spring_index", "unit": "1", "levels": [1, 2, 3]}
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
        "plan": {"samples": SAMPLES, "seed": 3, "iterations": 2000},
        "ratios": [{"handling": 0.3, "comfort": 0.7}, {"handling": 0.7, "comfort": 0.3}],
        "surrogate": {"starts": 2}
    })
}

/// The stand-in test track: knob positions in, noisy (roll angle, heave acceleration) out.
struct Track {
    rng: ChaCha8Rng,
}

impl Track {
    fn measure(&mut self, params: &Value) -> (f64, f64) {
        let lin = |v: f64, (k0, k1): (f64, f64), (lo, hi): (f64, f64)| {
            lo + (v - k0) / (k1 - k0) * (hi - lo)
        };
        let comp = params["compression_knob"].as_f64().unwrap();
        let reb = params["rebound_knob"].as_f64().unwrap();
        let spring = params["spring_index"].as_f64().unwrap();
        let k = lin(spring, (1.0, 3.0), (18_000.0, 35_000.0));
        let c_f = lin(comp, (1.0, 12.0), (1_500.0, 2_500.0));
        let c_r = lin(reb, (1.0, 22.0), (1_500.0, 2_500.0));
        let model = sprung::core::sim::find_model("ev-cornering").unwrap();
        let info = model.info();
        let vehicle: Vec<f64> = info.vehicle.iter().map(|v| v.default).collect();
        let r = model.evaluate(&[k, k, c_f, c_r], &vehicle).unwrap();
        let at = |name: &str| {
            r[info
                .default_scenario()
                .responses
                .iter()
                .position(|x| x.name == name)
                .unwrap()]
        };
        let noisy = |v: f64, rng: &mut ChaCha8Rng| {
            // Box-Muller: a standard normal from two uniforms.
            let (u1, u2): (f64, f64) = (rng.random::<f64>().max(1e-12), rng.random());
            v * (1.0 + 0.02 * (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos())
        };
        (
            noisy(at("roll_angle_rms"), &mut self.rng),
            noisy(at("heave_acceleration_rms"), &mut self.rng),
        )
    }
}

async fn post(
    app: &TestApp,
    path: &str,
    content_type: &str,
    body: String,
    key: Option<&str>,
) -> (u16, Value, bool) {
    let mut req = app
        .client
        .post(app.url(path))
        .header("content-type", content_type)
        .body(body);
    if let Some(k) = key {
        req = req.header("idempotency-key", k);
    }
    let r = req.send().await.unwrap();
    let status = r.status().as_u16();
    let replayed = r.headers().get("idempotent-replayed").is_some();
    if status >= 400 {
        assert_eq!(
            r.headers()["content-type"],
            "application/problem+json",
            "{path}"
        );
    }
    (status, r.json().await.unwrap_or(Value::Null), replayed)
}

async fn post_json(app: &TestApp, path: &str, body: Value) -> (u16, Value) {
    let (s, v, _) = post(app, path, "application/json", body.to_string(), None).await;
    (s, v)
}

/// Asserts a problem answer with this status and field.
fn problem(answer: (u16, Value), status: u16, field: Option<&str>) {
    let (s, v) = answer;
    assert_eq!(s, status, "{v}");
    assert_eq!(v["status"], status, "{v}");
    if let Some(f) = field {
        assert_eq!(v["field"], f, "{v}");
    }
}

/// Polls until every surrogate of the job was fitted to `n` samples.
async fn wait_for_fit(app: &TestApp, id: i64, n: u64) -> Value {
    let start = Instant::now();
    loop {
        let (s, v) = app.get(&format!("/v1/jobs/{id}/surrogates")).await;
        if s == 200
            && v["surrogates"]
                .as_array()
                .unwrap()
                .iter()
                .all(|x| x["n_samples"] == n)
        {
            return v;
        }
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no fit with {n} samples: {s} {v}"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

fn result_row(i: u64, (roll, heave): (f64, f64)) -> Value {
    json!({"sample_index": i, "responses": {"roll_angle_rms": roll, "heave_acceleration_rms": heave}})
}

fn is_knob(v: &Value, lo: f64, hi: f64) -> bool {
    let x = v.as_f64().unwrap();
    x.fract() == 0.0 && (lo..=hi).contains(&x)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_test_track_posts_results_in_batches_and_as_csv_and_the_fits_follow() {
    let (app, _dir) = spawn_app().await;
    let mut track = Track {
        rng: ChaCha8Rng::seed_from_u64(2025),
    };
    let (s, job) = app.post_json("/v1/jobs", &external_job()).await;
    assert_eq!(s, 202, "{job}");
    let id = job["id"].as_i64().unwrap();
    assert_eq!(job["status"], "running");
    assert_eq!(job["awaiting_results"], true);
    assert_eq!(job["progress"]["samples_pending"], SAMPLES);
    assert_eq!(job["request"]["external"]["responses"][1]["unit"], "m/s^2");

    // The plan is stored at once, and every planned value is a knob position.
    let (s, pending) = app
        .get(&format!("/v1/jobs/{id}/samples?status=pending"))
        .await;
    assert_eq!(s, 200);
    let plan: Vec<Value> = pending["samples"].as_array().unwrap().clone();
    assert_eq!(plan.len(), SAMPLES);
    for p in &plan {
        let x = &p["params"];
        assert!(is_knob(&x["compression_knob"], 1.0, 12.0), "{x}");
        assert!(is_knob(&x["rebound_knob"], 1.0, 22.0), "{x}");
        assert!(is_knob(&x["spring_index"], 1.0, 3.0), "{x}");
    }
    // A 12-sample Latin hypercube spreads the 12 compression positions one per sample.
    let mut comp: Vec<i64> = plan
        .iter()
        .map(|p| p["params"]["compression_knob"].as_f64().unwrap() as i64)
        .collect();
    comp.sort();
    assert_eq!(comp, (1..=12).collect::<Vec<_>>());
    let params = |i: usize| plan[i]["params"].clone();
    let (s, _) = app.get(&format!("/v1/jobs/{id}/surrogates")).await;
    assert_eq!(s, 409, "no fit before any result");

    // Batch 1: five samples as JSON, with an Idempotency-Key; the retry stores nothing.
    let rows: Vec<Value> = (0..5)
        .map(|i| result_row(i as u64, track.measure(&params(i))))
        .collect();
    let body = json!({"results": rows}).to_string();
    let path = format!("/v1/jobs/{id}/responses");
    let (s, first, replayed) =
        post(&app, &path, "application/json", body.clone(), Some("b1")).await;
    assert_eq!((s, replayed), (200, false), "{first}");
    assert_eq!(first["recorded"].as_array().unwrap().len(), 5);
    let (s, again, replayed) = post(&app, &path, "application/json", body, Some("b1")).await;
    assert_eq!((s, replayed), (200, true));
    assert_eq!(again["recorded"], first["recorded"]);
    assert_eq!(again["job"]["progress"]["samples_done"], 5);

    // Fits, recommendations and the front appear after the first batch.
    let sur = wait_for_fit(&app, id, 5).await;
    for x in sur["surrogates"].as_array().unwrap() {
        // 5 samples over 3 parameters is fewer than 2 per parameter + 1: flagged.
        assert_eq!(x["diagnostics"]["supported"], false, "{x}");
        assert!(
            x["diagnostics"]["warnings"][0]
                .as_str()
                .unwrap()
                .contains("too few samples: 5 for 3 parameters"),
            "{x}"
        );
    }
    let (s, recs) = app.get(&format!("/v1/jobs/{id}/recommendations")).await;
    assert_eq!(s, 200);
    let recs = recs["recommendations"].as_array().unwrap().clone();
    assert_eq!(recs.len(), 2);
    for r in &recs {
        assert_eq!(r["n_samples"], 5);
        assert!(r["verification"].is_null());
        assert!(
            r["verification_note"]
                .as_str()
                .unwrap()
                .contains("external")
        );
        let p = r["parameters"].as_array().unwrap();
        assert!(is_knob(&p[0]["value"], 1.0, 12.0), "{r}");
        assert!(is_knob(&p[1]["value"], 1.0, 22.0), "{r}");
        assert!(is_knob(&p[2]["value"], 1.0, 3.0), "{r}");
        assert_eq!(p[0]["unit"], "1");
    }
    let (s, front) = app.get(&format!("/v1/jobs/{id}/pareto")).await;
    assert_eq!(s, 200);
    assert_eq!(front["n_samples"], 5);

    // One sample posted alone, and a repeat of sample 0: the fit uses the mean.
    let m5 = track.measure(&params(5));
    let (s, v) = post_json(
        &app,
        &format!("/v1/jobs/{id}/samples/5/responses"),
        json!({"responses": result_row(5, m5)["responses"]}),
    )
    .await;
    assert_eq!(s, 200, "{v}");
    assert_eq!(v["recorded"][0], json!({"sample_index": 5, "repeat": 1}));
    let first0 = rows[0]["responses"]["roll_angle_rms"].as_f64().unwrap();
    let m0 = track.measure(&params(0));
    let (s, v) = post_json(
        &app,
        &format!("/v1/jobs/{id}/samples/0/responses"),
        json!({"responses": result_row(0, m0)["responses"]}),
    )
    .await;
    assert_eq!(s, 200, "{v}");
    assert_eq!(v["recorded"][0]["repeat"], 2);
    let (_, samples) = app.get(&format!("/v1/jobs/{id}/samples")).await;
    let s0 = &samples["samples"][0];
    assert_eq!(s0["repeats"], 2);
    let mean = s0["responses"][0]["value"].as_f64().unwrap();
    assert!(
        (mean - (first0 + m0.0) / 2.0).abs() <= 1e-12 * mean.abs(),
        "{s0}"
    );
    assert_eq!(s0["responses"][0]["unit"], "rad");

    // The test of sample 6 was aborted.
    let (s, v) = post_json(
        &app,
        &format!("/v1/jobs/{id}/samples/6/fail"),
        json!({"reason": "red flag on lap 2"}),
    )
    .await;
    assert_eq!(s, 200, "{v}");
    assert_eq!(v["job"]["progress"]["samples_failed"], 1);
    assert_eq!(v["job"]["progress"]["samples_pending"], 5);

    // Batch 2 as CSV with units in the header: samples 7, 8, 9.
    let mut csv =
        String::from("sample_index,roll_angle_rms [rad],heave_acceleration_rms [m/s^2]\n");
    for i in 7..10 {
        let (r, h) = track.measure(&params(i));
        csv.push_str(&format!("{i},{r},{h}\n"));
    }
    let (s, v, _) = post(&app, &path, "text/csv", csv, None).await;
    assert_eq!(s, 200, "{v}");
    assert_eq!(v["recorded"].as_array().unwrap().len(), 3);
    let sur = wait_for_fit(&app, id, 9).await;
    assert_eq!(
        sur["surrogates"][0]["diagnostics"]["loo"]
            .as_array()
            .unwrap()
            .len(),
        9
    );
    let (_, recs) = app.get(&format!("/v1/jobs/{id}/recommendations")).await;
    assert_eq!(recs["recommendations"][0]["n_samples"], 9);
    let (_, front) = app.get(&format!("/v1/jobs/{id}/pareto")).await;
    assert_eq!(front["n_samples"], 9);
    let (_, j) = app.get(&format!("/v1/jobs/{id}")).await;
    assert_eq!(j["status"], "running", "two samples still pending");

    // The last two: every sample is done or failed, so the job ends done after a final fit.
    let rows: Vec<Value> = (10..12)
        .map(|i| result_row(i as u64, track.measure(&params(i))))
        .collect();
    let (s, v) = post_json(&app, &path, json!({"results": rows})).await;
    assert_eq!(s, 200, "{v}");
    let job = app.wait_done(id, Duration::from_secs(120)).await;
    assert_eq!(job["status"], "done", "{job}");
    assert_eq!(job["awaiting_results"], false);
    assert_eq!(job["progress"]["samples_done"], 11);
    assert_eq!(job["progress"]["samples_failed"], 1);
    assert_eq!(job["progress"]["samples_pending"], 0);
    let sur = wait_for_fit(&app, id, 11).await;
    let loo: Vec<i64> = sur["surrogates"][0]["diagnostics"]["loo"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["sample_index"].as_i64().unwrap())
        .collect();
    assert!(
        !loo.contains(&6),
        "the failed sample is left out of the fit"
    );
    // A finished job takes no more results.
    let (s, _) = post_json(
        &app,
        &format!("/v1/jobs/{id}/samples/1/responses"),
        json!({"responses": result_row(1, m0)["responses"]}),
    )
    .await;
    assert_eq!(s, 409);
    app.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_results_get_a_clear_4xx_and_store_nothing() {
    let (app, _dir) = spawn_app().await;
    let id = submit_job(&app.client, &app.base, &external_job()).await;
    let one = |i: u64| format!("/v1/jobs/{id}/samples/{i}/responses");
    let many = format!("/v1/jobs/{id}/responses");
    let ok = json!({"roll_angle_rms": 0.01, "heave_acceleration_rms": 0.5});
    let (s, v) = post_json(
        &app,
        &format!("/v1/jobs/{id}/samples/3/fail"),
        json!({"reason": "tyre"}),
    )
    .await;
    assert_eq!(s, 200, "{v}");

    // Unknown job and unknown sample: 404; in a batch the row's field (422).
    problem(
        post_json(&app, "/v1/jobs/9999/responses", json!({"results": []})).await,
        404,
        None,
    );
    problem(
        post_json(&app, &one(99), json!({"responses": ok})).await,
        404,
        None,
    );
    problem(
        post_json(
            &app,
            &format!("/v1/jobs/{id}/samples/99/fail"),
            json!({"reason": "x"}),
        )
        .await,
        404,
        None,
    );
    problem(
        post_json(
            &app,
            &format!("/v1/jobs/{id}/samples/-1/responses"),
            json!({"responses": ok}),
        )
        .await,
        404,
        None,
    );
    problem(
        post_json(
            &app,
            &many,
            json!({"results": [{"sample_index": 99, "responses": ok}]}),
        )
        .await,
        422,
        Some("results[0].sample_index"),
    );
    // A failed sample: 409, naming the row in a batch; failing it again: 409.
    problem(
        post_json(&app, &one(3), json!({"responses": ok})).await,
        409,
        None,
    );
    problem(
        post_json(&app, &many, json!({"results": [{"sample_index": 0, "responses": ok}, {"sample_index": 3, "responses": ok}]})).await,
        409,
        Some("results[1].sample_index"),
    );
    problem(
        post_json(
            &app,
            &format!("/v1/jobs/{id}/samples/3/fail"),
            json!({"reason": "again"}),
        )
        .await,
        409,
        None,
    );
    // Missing, extra and non-numeric responses: 422 naming the field.
    problem(
        post_json(
            &app,
            &one(0),
            json!({"responses": {"roll_angle_rms": 0.01}}),
        )
        .await,
        422,
        Some("responses.heave_acceleration_rms"),
    );
    problem(
        post_json(&app, &one(0), json!({"responses": {"roll_angle_rms": 0.01, "heave_acceleration_rms": 0.5, "lap_time_s": 60}})).await,
        422,
        Some("responses.lap_time_s"),
    );
    problem(
        post_json(
            &app,
            &one(0),
            json!({"responses": {"roll_angle_rms": "NaN", "heave_acceleration_rms": 0.5}}),
        )
        .await,
        422,
        Some("responses.roll_angle_rms"),
    );
    problem(
        post_json(
            &app,
            &format!("/v1/jobs/{id}/samples/0/fail"),
            json!({"reason": ""}),
        )
        .await,
        422,
        Some("reason"),
    );
    // JSON cannot carry infinity: 1e999 is malformed (400); CSV can say inf (422).
    let (s, _, _) = post(
        &app,
        &one(0),
        "application/json",
        r#"{"responses": {"roll_angle_rms": 1e999, "heave_acceleration_rms": 0.5}}"#.into(),
        None,
    )
    .await;
    assert_eq!(s, 400);
    let (s, v, _) = post(
        &app,
        &many,
        "text/csv",
        "sample_index,roll_angle_rms,heave_acceleration_rms\n0,0.01,0.5\n1,inf,0.5\n".into(),
        None,
    )
    .await;
    problem((s, v), 422, Some("line[3].roll_angle_rms"));
    let (s, v, _) = post(
        &app,
        &many,
        "text/csv",
        "sample_index,roll_angle_rms [deg],heave_acceleration_rms\n0,0.6,0.5\n".into(),
        None,
    )
    .await;
    problem((s, v), 422, Some("header[1]"));
    let (s, v, _) = post(&app, &many, "text/plain", "0,1,2".into(), None).await;
    problem((s, v), 415, Some("Content-Type"));
    // Only the batch reads CSV: the single sample's post and the fail answer 415 for it.
    let csv = "roll_angle_rms,heave_acceleration_rms\n0.01,0.5\n";
    let (s, v, _) = post(&app, &one(0), "text/csv", csv.into(), None).await;
    problem((s, v), 415, Some("Content-Type"));
    let fail = format!("/v1/jobs/{id}/samples/0/fail");
    let (s, v, _) = post(&app, &fail, "text/csv", "reason\ntyre\n".into(), None).await;
    problem((s, v), 415, Some("Content-Type"));
    // A job waiting for results is running: it is not deleted until cancelled (409).
    let r = app
        .client
        .delete(app.url(&format!("/v1/jobs/{id}")))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status().as_u16(), 409);
    // The same Idempotency-Key with another body: 422.
    let body = |x: f64| {
        json!({"results": [{"sample_index": 1, "responses": {"roll_angle_rms": x, "heave_acceleration_rms": 0.5}}]}).to_string()
    };
    let (s, _, _) = post(&app, &many, "application/json", body(0.01), Some("k")).await;
    assert_eq!(s, 200);
    let (s, v, _) = post(&app, &many, "application/json", body(0.02), Some("k")).await;
    problem((s, v), 422, Some("Idempotency-Key"));

    // Nothing of the refused posts was stored: only sample 1 is done, once.
    let (_, samples) = app.get(&format!("/v1/jobs/{id}/samples")).await;
    let done: Vec<(i64, i64)> = samples["samples"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|s| s["status"] == "done")
        .map(|s| (s["index"].as_i64().unwrap(), s["repeats"].as_i64().unwrap()))
        .collect();
    assert_eq!(done, [(1, 1)]);

    // A built-in job takes no results.
    let builtin = submit_job(
        &app.client,
        &app.base,
        &json!({"model": "ev-cornering", "plan": {"samples": 3, "iterations": 10}, "surrogate": {"starts": 1}}),
    )
    .await;
    problem(
        post_json(
            &app,
            &format!("/v1/jobs/{builtin}/samples/0/responses"),
            json!({"responses": ok}),
        )
        .await,
        409,
        None,
    );
    // A cancelled external job takes none either, and its cancel is immediate.
    let (s, v) = app
        .post_json(&format!("/v1/jobs/{id}/cancel"), &json!({}))
        .await;
    assert_eq!((s, v["status"].as_str()), (202, Some("cancelled")), "{v}");
    problem(
        post_json(&app, &one(0), json!({"responses": ok})).await,
        409,
        None,
    );
    app.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_external_declarations_name_their_field() {
    let (app, _dir) = spawn_app().await;
    let base = external_job();
    let with = |pointer: &str, value: Value| {
        let mut b = base.clone();
        *b.pointer_mut(pointer).unwrap() = value;
        b
    };
    let without = |pointer: &str, key: &str| {
        let mut b = base.clone();
        b.pointer_mut(pointer)
            .unwrap()
            .as_object_mut()
            .unwrap()
            .remove(key);
        b
    };
    for (body, field) in [
        (
            without("/external/responses/1", "unit"),
            "external.responses[1].unit",
        ),
        (
            with("/external/responses/1/name", json!("roll_angle_rms")),
            "external.responses[1].name",
        ),
        (
            with("/external/responses/0/name", json!("roll angle")),
            "external.responses[0].name",
        ),
        (
            with("/external/responses/0/unit", json!("m,s")),
            "external.responses[0].unit",
        ),
        (with("/external/responses", json!([])), "external.responses"),
        (
            without("/external/parameters/0", "low"),
            "external.parameters[0].low",
        ),
        (
            with("/external/parameters/0/low", json!(1.5)),
            "external.parameters[0].low",
        ),
        (
            with("/external/parameters/2/levels", json!([1, 3, 2])),
            "external.parameters[2].levels[2]",
        ),
        (
            without("/external/parameters/1", "unit"),
            "external.parameters[1].unit",
        ),
        (
            with("/external/parameters/0/name", json!("rebound_knob")),
            "external.parameters[1].name",
        ),
        (without("", "objectives"), "objectives"),
        (
            with("/objectives/comfort/0/response", json!("lap_time_s")),
            "objectives.comfort[0].response",
        ),
        (without("", "external"), "external"),
        (with("/model", json!("ev-cornering")), "external"),
        (with("/plan/samples", json!(3)), "plan.samples"),
        (
            with("/external/parameters", json!([1])),
            "external.parameters[0]",
        ),
    ] {
        problem(
            post_json(&app, "/v1/jobs", body.clone()).await,
            422,
            Some(field),
        );
    }
    let mut b = base.clone();
    b["vehicle"] = json!({"sprung_mass_kg": 250});
    problem(post_json(&app, "/v1/jobs", b).await, 422, Some("vehicle"));
    let mut b = base.clone();
    b["parameters"] = json!([{"name": "x", "low": 0, "high": 1}]);
    problem(
        post_json(&app, "/v1/jobs", b).await,
        422,
        Some("parameters"),
    );
    let (_, list) = app.get("/v1/jobs").await;
    assert_eq!(list["total"], 0, "nothing was stored");
    app.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_waiting_external_job_survives_a_restart_and_keeps_taking_results() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("ext.db");
    let app = crate::helpers::spawn_on(db.clone()).await;
    let id = submit_job(&app.client, &app.base, &external_job()).await;
    let (_, pending) = app
        .get(&format!("/v1/jobs/{id}/samples?status=pending"))
        .await;
    let plan = pending["samples"].as_array().unwrap().clone();
    let mut track = Track {
        rng: ChaCha8Rng::seed_from_u64(7),
    };
    let rows: Vec<Value> = (0..4)
        .map(|i| result_row(i, track.measure(&plan[i as usize]["params"])))
        .collect();
    let (s, v) = post_json(
        &app,
        &format!("/v1/jobs/{id}/responses"),
        json!({"results": rows}),
    )
    .await;
    assert_eq!(s, 200, "{v}");
    // Stopped right after the post: the fit may or may not have been stored.
    app.stop().await;
    let app = crate::helpers::spawn_on(db.clone()).await;
    // The same plan is still there, and the resumed runner fits the four stored samples.
    let (_, again) = app.get(&format!("/v1/jobs/{id}/samples")).await;
    let params = |v: &Value| {
        v["samples"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s["params"].clone())
            .collect::<Vec<_>>()
    };
    assert_eq!(
        params(&again),
        plan.iter().map(|s| s["params"].clone()).collect::<Vec<_>>()
    );
    wait_for_fit(&app, id, 4).await;
    let r = result_row(4, track.measure(&plan[4]["params"]));
    let (s, v) = post_json(
        &app,
        &format!("/v1/jobs/{id}/responses"),
        json!({"results": [r]}),
    )
    .await;
    assert_eq!(s, 200, "{v}");
    wait_for_fit(&app, id, 5).await;
    app.stop().await;
    let (ok, report, err) = crate::helpers::run_cli(&["check", "--db", db.to_str().unwrap()]);
    assert!(ok, "{report}\n{err}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_estimated_noise_of_measured_responses_is_near_the_noise_that_was_added() {
    // Two smooth responses of two inputs with Gaussian noise of known sd 0.05, posted as one
    // CSV batch; per-response processes with the external default (estimated noise). The ML
    // estimate of a noise sd from n = 40 points has a relative standard error of about
    // 1/sqrt(2(n - p)) ≈ 12 %, so ±35 % is roughly three standard errors.
    const NOISE_SD: f64 = 0.05;
    let (app, _dir) = spawn_app().await;
    let body = json!({
        "model": "external",
        "external": {
            "parameters": [
                {"name": "a", "unit": "1", "low": 0, "high": 1},
                {"name": "b", "unit": "1", "low": 0, "high": 1}
            ],
            "responses": [
                {"name": "f", "unit": "m"},
                {"name": "g", "unit": "m"}
            ]
        },
        "objectives": {
            "handling": [{"response": "f", "weight": 1.0, "sense": "maximize"}],
            "comfort": [{"response": "g", "weight": 1.0, "sense": "maximize"}]
        },
        "plan": {"samples": 40, "seed": 8, "iterations": 2000},
        "ratios": [{"handling": 0.5, "comfort": 0.5}],
        "surrogate": {"starts": 4, "mode": "per_response"}
    });
    let id = submit_job(&app.client, &app.base, &body).await;
    let (_, samples) = app
        .get(&format!("/v1/jobs/{id}/samples?status=pending"))
        .await;
    let samples = samples["samples"].as_array().unwrap().clone();
    assert_eq!(samples.len(), 40);
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    let mut normal = || {
        let (u1, u2): (f64, f64) = (rng.random::<f64>().max(1e-12), rng.random());
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    };
    let mut csv = String::from("sample_index,f [m],g [m]\n");
    for s in &samples {
        let (a, b) = (
            s["params"]["a"].as_f64().unwrap(),
            s["params"]["b"].as_f64().unwrap(),
        );
        let f = (3.0 * a).sin() + b * b;
        let g = (1.0 - a) * (2.0 * b).cos();
        csv.push_str(&format!(
            "{},{},{}\n",
            s["index"],
            f + NOISE_SD * normal(),
            g + NOISE_SD * normal()
        ));
    }
    let path = format!("/v1/jobs/{id}/responses");
    let (s, v, _) = post(&app, &path, "text/csv", csv, None).await;
    assert_eq!(s, 200, "{v}");
    let job = app.wait_done(id, Duration::from_secs(120)).await;
    assert_eq!(job["status"], "done", "{job}");
    let sur = wait_for_fit(&app, id, 40).await;
    for s in sur["surrogates"].as_array().unwrap() {
        assert_eq!(s["noise"], "estimated", "{s}");
        assert_eq!(s["noise_variance_unit"], "(m)²", "{s}");
        let sd = s["noise_variance"].as_f64().unwrap().sqrt();
        assert!(
            (sd - NOISE_SD).abs() <= 0.35 * NOISE_SD,
            "{}: estimated noise sd {sd}, added {NOISE_SD}",
            s["objective"]
        );
    }
}
