//! Jobs created from data a team already has, and the CSV exports of recommendations, fronts
//! and surrogates.
//!
//! The team's records are a stand-in: sprung's built-in `ev-cornering` model, called directly
//! by the test at the points of a built-in job's plan, written to CSV with units in the header.
//! sprung only sees the CSV. The same data must give the same fit, so the job created from it
//! must recommend what the built-in job recommends.

use std::collections::HashMap;
use std::time::Duration;

use serde_json::{Value, json};

use crate::helpers::{TestApp, spawn_app, spawn_with};

const SEED: u64 = 2025;
const SAMPLES: usize = 14;

/// The inputs of the two jobs differ only by the unit-box rounding of `(x - low) / (high -
/// low)` against the plan's own coordinate (a few ulp). The likelihood optimiser (projected
/// L-BFGS) and the recommendation optimiser (SPG) stop on relative tolerances near 1e-8 to
/// 1e-10, so the fits and optima agree far tighter than this; 1e-6 of a value's scale (the
/// parameter range, or 1 for the dimensionless scores) leaves room for that and nothing else.
/// Measured: the length scales of the two jobs differ by about 1e-11 relative.
const SAME_FIT_TOL: f64 = 1e-6;

fn builtin_job() -> Value {
    json!({
        "model": "ev-cornering",
        "parameters": [
            {"name": "front_spring_stiffness_n_per_m", "low": 18000, "high": 35000},
            {"name": "rear_spring_stiffness_n_per_m", "low": 18000, "high": 35000},
            {"name": "front_damping_n_s_per_m", "low": 1500, "high": 2500},
            {"name": "rear_damping_n_s_per_m", "low": 1500, "high": 2500}
        ],
        "plan": {"samples": SAMPLES, "seed": SEED, "iterations": 2000},
        "ratios": [{"handling": 0.2, "comfort": 0.8}, {"handling": 0.8, "comfort": 0.2}],
        "surrogate": {"starts": 2, "noise": "estimated"}
    })
}

async fn post_raw(app: &TestApp, path: &str, content_type: &str, body: String) -> (u16, Value) {
    let r = app
        .client
        .post(app.url(path))
        .header("content-type", content_type)
        .body(body)
        .send()
        .await
        .unwrap();
    let status = r.status().as_u16();
    if status >= 400 {
        assert_eq!(r.headers()["content-type"], "application/problem+json");
    }
    (status, r.json().await.unwrap_or(Value::Null))
}

async fn get_text(app: &TestApp, path: &str, accept: Option<&str>) -> (u16, String, String) {
    let mut req = app.client.get(app.url(path));
    if let Some(a) = accept {
        req = req.header("accept", a);
    }
    let r = req.send().await.unwrap();
    let status = r.status().as_u16();
    let ct = r
        .headers()
        .get("content-type")
        .map(|v| v.to_str().unwrap().to_string())
        .unwrap_or_default();
    (status, ct, r.text().await.unwrap())
}

/// A plain CSV reader for the exports: quoted cells (RFC 4180) may hold commas and quotes.
fn parse_csv(text: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let mut rows = Vec::new();
    for line in text.lines().filter(|l| !l.is_empty()) {
        let mut cells = Vec::new();
        let mut cur = String::new();
        let mut quoted = false;
        let mut chars = line.chars().peekable();
        while let Some(c) = chars.next() {
            match (c, quoted) {
                ('"', true) if chars.peek() == Some(&'"') => {
                    cur.push('"');
                    chars.next();
                }
                ('"', _) => quoted = !quoted,
                (',', false) => cells.push(std::mem::take(&mut cur)),
                (c, _) => cur.push(c),
            }
        }
        cells.push(cur);
        rows.push(cells);
    }
    let header = rows.remove(0);
    (header, rows)
}

/// Checks that every cell of a CSV export equals the JSON value it stands for. `pointer`
/// maps a header to the JSON pointer of its value in a row (written here, independently of
/// the server): numbers must parse back to the same f64, text and flags must match, null is
/// an empty cell.
fn assert_round_trip(
    csv: &str,
    json_rows: &[Value],
    pointer: impl Fn(&str) -> String,
    what: &str,
) -> Vec<String> {
    let (header, rows) = parse_csv(csv);
    assert_eq!(rows.len(), json_rows.len(), "{what}: one row per JSON item");
    for (cells, item) in rows.iter().zip(json_rows) {
        assert_eq!(cells.len(), header.len(), "{what}");
        for (h, cell) in header.iter().zip(cells) {
            let p = pointer(h);
            let v = item.pointer(&p).unwrap_or(&Value::Null);
            match v {
                Value::Null => assert_eq!(cell, "", "{what}: {h} ({p}) should be empty"),
                Value::Number(n) => assert_eq!(
                    cell.parse::<f64>()
                        .unwrap_or_else(|_| panic!("{what}: {h} = '{cell}'")),
                    n.as_f64().unwrap(),
                    "{what}: {h} ({p})"
                ),
                Value::String(s) => assert_eq!(cell, s, "{what}: {h} ({p})"),
                Value::Bool(b) => assert_eq!(cell, &b.to_string(), "{what}: {h} ({p})"),
                Value::Array(a) => {
                    let joined: Vec<&str> = a.iter().map(|x| x.as_str().unwrap()).collect();
                    assert_eq!(cell, &joined.join("; "), "{what}: {h} ({p})");
                }
                Value::Object(_) => panic!("{what}: {h} ({p}) is an object"),
            }
        }
    }
    header
}

/// The header's name without its unit.
fn bare(h: &str) -> &str {
    h.split(" [").next().unwrap()
}

fn recommendation_pointer(params: &[String]) -> impl Fn(&str) -> String + '_ {
    move |h: &str| {
        let name = bare(h);
        if let Some(i) = params.iter().position(|p| p == name) {
            return format!("/parameters/{i}/value");
        }
        match name {
            "ratio_handling" => "/ratio/handling".into(),
            "ratio_comfort" => "/ratio/comfort".into(),
            "best_sample_index" => "/best_sample/sample_index".into(),
            "improvement_predicted_total" => {
                "/improvement_over_baseline/predicted_total_percent".into()
            }
            "improvement_verified_total" => {
                "/improvement_over_baseline/verified_total_percent".into()
            }
            n if n.starts_with("predicted_") && n.ends_with("_sd") => format!(
                "/predicted/{}/sd",
                n.trim_start_matches("predicted_").trim_end_matches("_sd")
            ),
            n if n.starts_with("predicted_") => {
                format!("/predicted/{}/mean", n.trim_start_matches("predicted_"))
            }
            n if n.starts_with("best_sample_") => {
                format!("/best_sample/{}", n.trim_start_matches("best_sample_"))
            }
            n if n.starts_with("verified_") => {
                format!("/verification/{}", n.trim_start_matches("verified_"))
            }
            n if n.starts_with("baseline_") => {
                format!("/baseline/{}", n.trim_start_matches("baseline_"))
            }
            n => format!("/{n}"),
        }
    }
}

fn front_pointer(params: &[String]) -> impl Fn(&str) -> String + '_ {
    move |h: &str| {
        let name = bare(h);
        match params.iter().position(|p| p == name) {
            Some(i) => format!("/parameters/{i}/value"),
            None => format!("/{name}"),
        }
    }
}

fn surrogate_pointer(params: &[String]) -> impl Fn(&str) -> String + '_ {
    move |h: &str| {
        let name = bare(h);
        if let Some(p) = name.strip_prefix("length_scale_") {
            let i = params.iter().position(|q| q == p).unwrap();
            return format!("/length_scales_unit_box/{i}");
        }
        for (prefix, key) in [
            ("sobol_first_order_sd_", "first_order_sd"),
            ("sobol_first_order_", "first_order"),
            ("sobol_total_sd_", "total_sd"),
            ("sobol_total_", "total"),
        ] {
            let found = name
                .strip_prefix(prefix)
                .and_then(|p| params.iter().position(|q| q == p));
            if let Some(i) = found {
                return format!("/sensitivity/{key}/{i}");
            }
        }
        match name {
            "loo_q2"
            | "loo_rmse"
            | "loo_max_abs_error"
            | "loo_coverage_95"
            | "variance_adequacy"
            | "log_marginal_likelihood"
            | "supported"
            | "warnings" => format!("/diagnostics/{name}"),
            "variance_factor" => "/variance_calibration/variance_factor".into(),
            n => format!("/{n}"),
        }
    }
}

/// Fetches the recommendations, front and surrogates as JSON and as CSV (by `format` and by
/// `Accept`) and checks that each CSV parses back to the JSON values. Returns the headers.
async fn check_exports(app: &TestApp, id: i64, params: &[String]) -> [Vec<String>; 3] {
    let (_, recs) = app.get(&format!("/v1/jobs/{id}/recommendations")).await;
    let recs = recs["recommendations"].as_array().unwrap().clone();
    let (s, ct, csv) = get_text(
        app,
        &format!("/v1/jobs/{id}/recommendations?format=csv"),
        None,
    )
    .await;
    assert_eq!((s, ct.as_str()), (200, "text/csv; charset=utf-8"), "{csv}");
    let (_, _, by_accept) = get_text(
        app,
        &format!("/v1/jobs/{id}/recommendations"),
        Some("text/csv"),
    )
    .await;
    assert_eq!(by_accept, csv, "Accept: text/csv gives the same CSV");
    let rh = assert_round_trip(
        &csv,
        &recs,
        recommendation_pointer(params),
        "recommendations",
    );

    let (_, front) = app.get(&format!("/v1/jobs/{id}/pareto")).await;
    let points: Vec<Value> = front["points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            let mut p = p.clone();
            p["n_samples"] = front["n_samples"].clone();
            p
        })
        .collect();
    let (s, _, csv) = get_text(app, &format!("/v1/jobs/{id}/pareto?format=csv"), None).await;
    assert_eq!(s, 200, "{csv}");
    let fh = assert_round_trip(&csv, &points, front_pointer(params), "front");

    let (_, sur) = app.get(&format!("/v1/jobs/{id}/surrogates")).await;
    let sur = sur["surrogates"].as_array().unwrap().clone();
    let (s, _, csv) = get_text(
        app,
        &format!("/v1/jobs/{id}/surrogates"),
        Some("text/csv;q=1"),
    )
    .await;
    assert_eq!(s, 200, "{csv}");
    let sh = assert_round_trip(&csv, &sur, surrogate_pointer(params), "surrogates");

    // JSON stays the default, and an unknown format is a 400 naming it.
    let (s, ct, _) = get_text(
        app,
        &format!("/v1/jobs/{id}/pareto?format=json"),
        Some("text/csv"),
    )
    .await;
    assert_eq!((s, ct.as_str()), (200, "application/json"));
    let (s, v) = app
        .get(&format!("/v1/jobs/{id}/recommendations?format=xlsx"))
        .await;
    assert_eq!((s, v["field"].as_str()), (400, Some("format")), "{v}");
    [rh, fh, sh]
}

fn close(a: &Value, b: &Value, scale: f64, what: &str) {
    let (a, b) = (a.as_f64().unwrap(), b.as_f64().unwrap());
    assert!(
        (a - b).abs() <= SAME_FIT_TOL * scale,
        "{what}: {a} vs {b} (tolerance {} of {scale})",
        SAME_FIT_TOL
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_job_from_existing_data_recommends_what_the_built_in_job_on_the_same_points_does() {
    let (app, _dir) = spawn_app().await;
    let (s, builtin) = app.post_json("/v1/jobs", &builtin_job()).await;
    assert_eq!(s, 202, "{builtin}");
    let builtin_id = builtin["id"].as_i64().unwrap();
    let (_, model) = app.get("/v1/models/ev-cornering").await;
    let job = app.wait_done(builtin_id, Duration::from_secs(180)).await;
    assert_eq!(job["status"], "done", "{job}");

    // The team's records: the model evaluated at the built-in job's plan points.
    let (_, samples) = app.get(&format!("/v1/jobs/{builtin_id}/samples")).await;
    let samples = samples["samples"].as_array().unwrap().clone();
    assert_eq!(samples.len(), SAMPLES);
    let sim = sprung::core::sim::find_model("ev-cornering").unwrap();
    let info = sim.info();
    let vehicle: Vec<f64> = info.vehicle.iter().map(|v| v.default).collect();
    let params: Vec<String> = builtin["request"]["parameters"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["name"].as_str().unwrap().to_string())
        .collect();
    let units: HashMap<&str, &str> = model["parameters"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| (p["name"].as_str().unwrap(), p["unit"].as_str().unwrap()))
        .collect();
    let responses = model["responses"].as_array().unwrap();
    let header: Vec<String> = params
        .iter()
        .map(|p| format!("{p} [{}]", units[p.as_str()]))
        .chain(responses.iter().map(|r| {
            format!(
                "{} [{}]",
                r["name"].as_str().unwrap(),
                r["unit"].as_str().unwrap()
            )
        }))
        .collect();
    let mut csv = vec![header.join(",")];
    for s in &samples {
        let full: Vec<f64> = info
            .parameters
            .iter()
            .map(|p| s["params"][p.name].as_f64().unwrap())
            .collect();
        let values = sim.evaluate(&full, &vehicle).unwrap();
        // The records are the simulation's own numbers: the built-in job stored the same, to
        // the last bits (the test binary's inlined copy of the model may round differently).
        for (v, stored) in values.iter().zip(s["responses"].as_array().unwrap()) {
            let x = stored["value"].as_f64().unwrap();
            assert!((v - x).abs() <= 1e-12 * x.abs(), "{v} vs {x}");
        }
        csv.push(
            full.iter()
                .chain(&values)
                .map(|v| v.to_string())
                .collect::<Vec<_>>()
                .join(","),
        );
    }
    let csv = csv.join("\n") + "\n";

    let data_job = json!({
        "model": "external",
        "external": {
            "parameters": builtin["request"]["parameters"].as_array().unwrap().iter().map(|p| json!({
                "name": p["name"], "unit": p["unit"], "low": p["low"], "high": p["high"]
            })).collect::<Vec<_>>(),
            "responses": responses.iter().map(|r| json!({"name": r["name"], "unit": r["unit"]})).collect::<Vec<_>>(),
        },
        "objectives": model["default_objectives"],
        "ratios": builtin_job()["ratios"],
        "plan": {"seed": SEED},
        "surrogate": {"starts": 2},
        "data": csv,
    });
    let (s, job) = app.post_json("/v1/jobs", &data_job).await;
    assert_eq!(s, 202, "{job}");
    let id = job["id"].as_i64().unwrap();
    assert_eq!(
        job["request"]["data"],
        json!({"format": "csv", "rows": SAMPLES, "samples": SAMPLES, "repeated_rows": 0, "inferred_bounds": []})
    );
    assert_eq!(job["request"]["criterion"], "data");
    assert_eq!(job["request"]["noise"], "estimated");
    assert_eq!(job["progress"]["samples_done"], SAMPLES);
    assert_eq!(job["awaiting_results"], false);
    let job = app.wait_done(id, Duration::from_secs(180)).await;
    assert_eq!(job["status"], "done", "{job}");

    // The samples are the records, in their order and units.
    let (_, stored) = app.get(&format!("/v1/jobs/{id}/samples")).await;
    for (a, b) in stored["samples"].as_array().unwrap().iter().zip(&samples) {
        assert_eq!(a["status"], "done");
        assert_eq!(a["params"], b["params"]);
        assert_eq!(a["responses"], b["responses"]);
        assert_eq!(a["repeats"], 1);
    }

    // Same data, same settings: the same surrogates...
    let (_, sur_b) = app.get(&format!("/v1/jobs/{builtin_id}/surrogates")).await;
    let (_, sur_d) = app.get(&format!("/v1/jobs/{id}/surrogates")).await;
    let (sur_b, sur_d) = (
        sur_b["surrogates"].as_array().unwrap(),
        sur_d["surrogates"].as_array().unwrap(),
    );
    assert_eq!(sur_d.len(), 2);
    for (b, d) in sur_b.iter().zip(sur_d) {
        assert_eq!(d["objective"], b["objective"]);
        assert_eq!(d["n_samples"], SAMPLES);
        for k in 0..params.len() {
            let l = &b["length_scales_unit_box"][k];
            close(
                &d["length_scales_unit_box"][k],
                l,
                l.as_f64().unwrap(),
                "length scale",
            );
        }
        let lml = &b["diagnostics"]["log_marginal_likelihood"];
        close(
            &d["diagnostics"]["log_marginal_likelihood"],
            lml,
            lml.as_f64().unwrap().abs().max(1.0),
            "log likelihood",
        );
    }
    // ...and the same recommendations: settings within 1e-6 of their range, scores within
    // 1e-6 (they are O(1)). Only the built-in job can verify them by simulation.
    let (_, rb) = app
        .get(&format!("/v1/jobs/{builtin_id}/recommendations"))
        .await;
    let (_, rd) = app.get(&format!("/v1/jobs/{id}/recommendations")).await;
    let (rb, rd) = (
        rb["recommendations"].as_array().unwrap(),
        rd["recommendations"].as_array().unwrap(),
    );
    assert_eq!(rd.len(), 2);
    let ranges = [17_000.0, 17_000.0, 1_000.0, 1_000.0];
    for (b, d) in rb.iter().zip(rd) {
        assert_eq!(d["ratio"], b["ratio"]);
        assert_eq!(d["n_samples"], SAMPLES);
        for (k, range) in ranges.iter().enumerate() {
            close(
                &d["parameters"][k]["value"],
                &b["parameters"][k]["value"],
                *range,
                "recommended setting",
            );
            assert_eq!(d["parameters"][k]["unit"], b["parameters"][k]["unit"]);
        }
        for score in ["handling", "comfort", "total"] {
            for m in ["mean", "sd"] {
                close(
                    &d["predicted"][score][m],
                    &b["predicted"][score][m],
                    1.0,
                    "predicted score",
                );
            }
        }
        assert!(d["verification"].is_null() && b["verification"]["total"].is_number());
    }
    let (_, fd) = app.get(&format!("/v1/jobs/{id}/pareto")).await;
    assert_eq!(fd["n_samples"], SAMPLES);
    assert!(!fd["points"].as_array().unwrap().is_empty());

    // CSV exports of both jobs parse back to their JSON, with units in the header.
    let [rh, fh, sh] = check_exports(&app, builtin_id, &params).await;
    for h in [&rh, &fh] {
        assert!(
            h.contains(&"front_spring_stiffness_n_per_m [N/m]".to_string()),
            "{h:?}"
        );
        assert!(
            h.contains(&"rear_damping_n_s_per_m [N s/m]".to_string()),
            "{h:?}"
        );
    }
    assert!(rh.contains(&"predicted_total_sd [1]".to_string()), "{rh:?}");
    assert!(rh.contains(&"verified_total [1]".to_string()), "{rh:?}");
    assert!(rh.contains(&"n_samples".to_string()), "{rh:?}");
    assert!(sh.contains(&"loo_q2 [1]".to_string()), "{sh:?}");
    assert_eq!(sh.last().map(String::as_str), Some("variance_factor [1]"));
    let [rh_d, ..] = check_exports(&app, id, &params).await;
    assert_eq!(
        rh_d, rh,
        "external and built-in jobs export the same columns"
    );

    // A job made from data takes no later results: it is its data.
    let (s, v) = post_raw(
        &app,
        &format!("/v1/jobs/{id}/responses"),
        "text/csv",
        format!(
            "sample_index,{}\n",
            responses
                .iter()
                .map(|r| r["name"].as_str().unwrap())
                .collect::<Vec<_>>()
                .join(",")
        ) + "0,1,1,1,1,1,1,1\n",
    )
    .await;
    assert_eq!(s, 409, "{v}");
    assert!(
        v["detail"].as_str().unwrap().contains("created from data"),
        "{v}"
    );
    assert!(v["detail"].as_str().unwrap().contains("extend"), "{v}");

    // Extended like any external job, it waits for the new samples' results (here the
    // model's own numbers at the new settings) and refits on the data plus them.
    let (s, ext) = app
        .post_json(
            &format!("/v1/jobs/{id}/extend"),
            &json!({"samples": 2, "method": "space_filling"}),
        )
        .await;
    assert_eq!(s, 202, "{ext}");
    assert_eq!(ext["job"]["status"], "running", "{ext}");
    let (_, pending) = app
        .get(&format!("/v1/jobs/{id}/samples?status=pending"))
        .await;
    let pending = pending["samples"].as_array().unwrap().clone();
    assert_eq!(pending.len(), 2, "{pending:?}");
    for p in &pending {
        let full: Vec<f64> = info
            .parameters
            .iter()
            .map(|q| p["params"][q.name].as_f64().unwrap())
            .collect();
        let values = sim.evaluate(&full, &vehicle).unwrap();
        let body: serde_json::Map<String, Value> = responses
            .iter()
            .zip(&values)
            .map(|(r, v)| (r["name"].as_str().unwrap().to_string(), json!(v)))
            .collect();
        let idx = p["index"].as_i64().unwrap();
        let (s, v) = app
            .post_json(
                &format!("/v1/jobs/{id}/samples/{idx}/responses"),
                &json!({ "responses": body }),
            )
            .await;
        assert!(s == 200 || s == 201, "{s} {v}");
    }
    let job = app.wait_done(id, Duration::from_secs(120)).await;
    assert_eq!(job["status"], "done", "{job}");
    let (_, sur) = app.get(&format!("/v1/jobs/{id}/surrogates")).await;
    assert_eq!(sur["surrogates"][0]["n_samples"], SAMPLES + 2, "{sur}");
    app.stop().await;
}

fn knob_declaration() -> Value {
    json!({
        "parameters": [
            {"name": "compression_knob", "unit": "1", "scale": "integer", "low": 1, "high": 12},
            {"name": "spring_index", "unit": "1", "levels": [1, 2, 3]},
            {"name": "camber_rad", "unit": "rad"}
        ],
        "responses": [
            {"name": "roll_angle_rms", "unit": "rad"},
            {"name": "heave_acceleration_rms", "unit": "m/s^2"}
        ]
    })
}

fn knob_job(data: Value) -> Value {
    json!({
        "model": "external",
        "external": knob_declaration(),
        "objectives": {
            "handling": [{"response": "roll_angle_rms", "weight": 1.0, "sense": "minimize"}],
            "comfort": [{"response": "heave_acceleration_rms", "weight": 1.0, "sense": "minimize"}]
        },
        "ratios": [{"handling": 0.5, "comfort": 0.5}],
        "plan": {"seed": 7},
        "surrogate": {"starts": 2},
        "data": data
    })
}

const HEADER: &str = "compression_knob [1],spring_index,camber_rad [rad],roll_angle_rms [rad],heave_acceleration_rms [m/s^2]";

/// Rows of a smooth stand-in response surface (not a model: the bad-input cases need valid
/// rows around the one bad cell).
fn good_rows(n: usize) -> Vec<String> {
    (0..n)
        .map(|i| {
            let knob = 1 + (i * 5) % 12;
            let spring = 1 + i % 3;
            let camber = -0.03 + 0.005 * i as f64;
            let roll = 0.01 + 0.001 * knob as f64 - 0.002 * spring as f64 + camber * camber;
            let heave = 0.5 + 0.02 * knob as f64 + 0.1 * spring as f64;
            format!("{knob},{spring},{camber},{roll},{heave}")
        })
        .collect()
}

fn csv_with(header: &str, rows: &[String]) -> Value {
    Value::from(format!("{header}\n{}\n", rows.join("\n")))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_data_is_refused_naming_the_row_and_column_and_repeats_and_bounds_come_from_rows() {
    let dir = tempfile::tempdir().unwrap();
    let app = spawn_with(dir.path().join("t.db"), |c| {
        c.max_samples = 8;
        c.max_body_bytes = 8192;
    })
    .await;
    let rows = good_rows(6);
    let with_row = |line: usize, row: &str| {
        let mut r = rows.clone();
        r[line - 2] = row.to_string();
        csv_with(HEADER, &r)
    };
    let cases: Vec<(Value, u16, &str)> = vec![
        // Out of the declared bounds, off the levels, not a knob position: row and column.
        (
            with_row(3, "13,1,0,0.01,0.5"),
            422,
            "data.line[3].compression_knob",
        ),
        (
            with_row(4, "2,2.5,0,0.01,0.5"),
            422,
            "data.line[4].spring_index",
        ),
        (
            with_row(2, "2.5,1,0,0.01,0.5"),
            422,
            "data.line[2].compression_knob",
        ),
        // Non-numeric and non-finite cells.
        (
            with_row(5, "2,1,0,abc,0.5"),
            422,
            "data.line[5].roll_angle_rms",
        ),
        (
            with_row(5, "2,1,0,0.01,inf"),
            422,
            "data.line[5].heave_acceleration_rms",
        ),
        (with_row(6, "2,1,0,0.01"), 422, "data.line[6]"),
        // Missing, extra and repeated columns; a unit that is not the declared one.
        (
            csv_with(
                "compression_knob,spring_index,camber_rad,roll_angle_rms",
                &rows
                    .iter()
                    .map(|r| r.rsplit_once(',').unwrap().0.to_string())
                    .collect::<Vec<_>>(),
            ),
            422,
            "data.header",
        ),
        (
            csv_with(
                &format!("{HEADER},lap_time_s"),
                &rows.iter().map(|r| format!("{r},61.2")).collect::<Vec<_>>(),
            ),
            422,
            "data.header[5]",
        ),
        (
            csv_with(&HEADER.replace("[m/s^2]", "[g]"), &rows),
            422,
            "data.header[4]",
        ),
        (
            csv_with(
                &HEADER.replace("camber_rad [rad]", "camber_rad [deg]"),
                &rows,
            ),
            422,
            "data.header[2]",
        ),
        // More distinct settings than --max-samples (8), fewer than a fit needs (4 for 3
        // parameters: 5 rows but 3 settings), no rows.
        (csv_with(HEADER, &good_rows(9)), 422, "data"),
        (
            csv_with(HEADER, &[&rows[..3], &rows[..2]].concat()),
            422,
            "data",
        ),
        (Value::from(format!("{HEADER}\n")), 422, "data"),
        (json!(42), 422, "data"),
        // JSON rows: the same checks, named by row index.
        (
            json!([
                {"compression_knob": 1, "spring_index": 1, "camber_rad": 0, "roll_angle_rms": 0.01, "heave_acceleration_rms": 0.5},
                {"compression_knob": 2, "spring_index": 1, "camber_rad": 0, "roll_angle_rms": 0.01}
            ]),
            422,
            "data[1].heave_acceleration_rms",
        ),
        (
            json!([
                {"compression_knob": 1, "spring_index": 1, "camber_rad": 0, "roll_angle_rms": 0.01, "heave_acceleration_rms": 0.5},
                {"compression_knob": 0, "spring_index": 1, "camber_rad": 0.1, "roll_angle_rms": 0.01, "heave_acceleration_rms": 0.5}
            ]),
            422,
            "data[1].compression_knob",
        ),
    ];
    for (data, status, field) in cases {
        let (s, v) = app.post_json("/v1/jobs", &knob_job(data.clone())).await;
        assert_eq!(
            (s, v["field"].as_str()),
            (status, Some(field)),
            "{data}: {v}"
        );
    }
    // Too large a body for --max-body-bytes: 413 before anything is read.
    let (s, v) = app
        .post_json(
            "/v1/jobs",
            &knob_job(csv_with(HEADER, &vec![rows[0].clone(); 400])),
        )
        .await;
    assert_eq!(s, 413, "{v}");
    // A plan, a built-in model, a parameter whose data never varies, a name used twice.
    let good = csv_with(HEADER, &rows);
    let mut planned = knob_job(good.clone());
    planned["plan"]["samples"] = json!(10);
    let mut builtin = json!({"model": "ev-cornering", "data": good.clone()});
    let mut flat = knob_job(csv_with(
        HEADER,
        &rows
            .iter()
            .map(|r| {
                let c: Vec<&str> = r.split(',').collect();
                format!("{},{},0.01,{},{}", c[0], c[1], c[3], c[4])
            })
            .collect::<Vec<_>>(),
    ));
    let mut twice = knob_job(good.clone());
    twice["external"]["responses"][0]["name"] = json!("camber_rad");
    for (body, field) in [
        (&mut planned, "plan.samples"),
        (&mut builtin, "data"),
        (&mut flat, "external.parameters[2].low"),
        (&mut twice, "external.responses[0].name"),
    ] {
        let (s, v) = app.post_json("/v1/jobs", body).await;
        assert_eq!((s, v["field"].as_str()), (422, Some(field)), "{v}");
    }
    let (_, list) = app.get("/v1/jobs").await;
    assert_eq!(list["total"], 0, "nothing was stored");

    // Good data as JSON rows, with two repeats: the repeats are one sample each, its
    // responses their mean; camber's bounds come from the rows and the job says so.
    let mut json_rows: Vec<Value> = rows
        .iter()
        .map(|r| {
            let c: Vec<f64> = r.split(',').map(|x| x.parse().unwrap()).collect();
            json!({"compression_knob": c[0], "spring_index": c[1], "camber_rad": c[2], "roll_angle_rms": c[3], "heave_acceleration_rms": c[4]})
        })
        .collect();
    let mut repeat = json_rows[1].clone();
    repeat["roll_angle_rms"] = json!(json_rows[1]["roll_angle_rms"].as_f64().unwrap() + 0.004);
    json_rows.push(repeat);
    let mut again = json_rows[1].clone();
    again["roll_angle_rms"] = json!(json_rows[1]["roll_angle_rms"].as_f64().unwrap() - 0.001);
    json_rows.push(again);
    let (s, job) = app
        .post_json("/v1/jobs", &knob_job(Value::Array(json_rows.clone())))
        .await;
    assert_eq!(s, 202, "{job}");
    let id = job["id"].as_i64().unwrap();
    assert_eq!(
        job["request"]["data"],
        json!({"format": "rows", "rows": 8, "samples": 6, "repeated_rows": 2, "inferred_bounds": ["camber_rad"]})
    );
    let camber = &job["request"]["parameters"][2];
    let cambers: Vec<f64> = json_rows
        .iter()
        .map(|r| r["camber_rad"].as_f64().unwrap())
        .collect();
    let (lo, hi) = cambers
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &c| {
            (a.min(c), b.max(c))
        });
    assert_eq!(
        (camber["low"].as_f64(), camber["high"].as_f64()),
        (Some(lo), Some(hi))
    );
    assert_eq!(camber["unit"], "rad");
    let (_, samples) = app.get(&format!("/v1/jobs/{id}/samples")).await;
    let s1 = &samples["samples"][1];
    assert_eq!(s1["repeats"], 3);
    let r = |i: usize| json_rows[i]["roll_angle_rms"].as_f64().unwrap();
    let mean = (r(1) + r(6) + r(7)) / 3.0;
    let stored = s1["responses"][0]["value"].as_f64().unwrap();
    // SQLite's AVG sums in double precision: within a few ulp of the mean.
    assert!(
        (stored - mean).abs() <= 4.0 * f64::EPSILON * mean,
        "{stored} vs {mean}"
    );
    let job = app.wait_done(id, Duration::from_secs(120)).await;
    assert_eq!(job["status"], "done", "{job}");
    let params: Vec<String> = ["compression_knob", "spring_index", "camber_rad"]
        .map(String::from)
        .to_vec();
    let [rh, fh, _] = check_exports(&app, id, &params).await;
    for h in [&rh, &fh] {
        for col in [
            "compression_knob [1]",
            "spring_index [1]",
            "camber_rad [rad]",
        ] {
            assert!(h.contains(&col.to_string()), "{h:?}");
        }
    }
    // Results, repeats and failures are refused clearly.
    for path in [
        format!("/v1/jobs/{id}/samples/0/responses"),
        format!("/v1/jobs/{id}/samples/0/fail"),
    ] {
        let (s, v) = app
            .post_json(&path, &json!({"responses": {"roll_angle_rms": 0.01, "heave_acceleration_rms": 0.5}, "reason": "x"}))
            .await;
        assert_eq!(s, 409, "{path}: {v}");
    }
    app.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_job_from_data_is_fitted_before_its_results_are_read() {
    // The job is created `running` with every sample done; the fit follows at once.
    let (app, _dir) = spawn_app().await;
    let (s, job) = app
        .post_json("/v1/jobs", &knob_job(csv_with(HEADER, &good_rows(7))))
        .await;
    assert_eq!(s, 202, "{job}");
    let id = job["id"].as_i64().unwrap();
    let (s, v) = app.get(&format!("/v1/jobs/{id}/pareto")).await;
    assert!(
        s == 200 || (s == 409 && v["detail"].as_str().unwrap().contains("being fitted")),
        "{s} {v}"
    );
    let job = app.wait_done(id, Duration::from_secs(120)).await;
    assert_eq!(job["status"], "done", "{job}");
    let (s, sur) = app.get(&format!("/v1/jobs/{id}/surrogates")).await;
    assert_eq!(s, 200);
    assert_eq!(sur["surrogates"][0]["n_samples"], 7);
    app.stop().await;
}
