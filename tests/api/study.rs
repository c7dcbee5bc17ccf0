//! The paper 003 study end to end through HTTP.

use std::collections::HashSet;
use std::time::Duration;

use serde_json::Value;

use crate::helpers::{example_job, spawn_app, spawn_on};

async fn results(app: &crate::helpers::TestApp, id: i64) -> Value {
    crate::helpers::results(&app.client, &app.base, id).await
}

/// Each surrogate's `sensitivity` against two independent readings of the same surrogate: its
/// main-effect curves (a different estimator: the curve's variance over the parameter, by the
/// trapezoidal rule on its 21 points, over the pick-freeze variance, is the first-order index)
/// and the bounds (the curves' grids span each parameter's range); indices are shares of the
/// variance, so `0 <= S_i <= ST_i` and `sum S_i <= 1` up to their sd.
fn check_sensitivity(sur: &[Value], bounds: &[(&str, f64, f64)]) {
    let f = |v: &Value| v.as_f64().unwrap();
    let list = |v: &Value| -> Vec<f64> { v.as_array().unwrap().iter().map(f).collect() };
    for s in sur {
        let sens = &s["sensitivity"];
        let (s1, s1sd) = (list(&sens["first_order"]), list(&sens["first_order_sd"]));
        let (st, stsd) = (list(&sens["total"]), list(&sens["total_sd"]));
        assert_eq!(s1.len(), bounds.len(), "{sens}");
        let sum: f64 = s1.iter().sum();
        let sum_sd = s1sd.iter().map(|v| v * v).sum::<f64>().sqrt();
        assert!(sum <= 1.0 + 3.0 * sum_sd + 0.02, "sum S1 {sum}: {sens}");
        let variance = f(&sens["variance"]);
        for (i, (name, lo, hi)) in bounds.iter().enumerate() {
            assert_eq!(sens["inputs"][i], *name);
            let tol = 3.0 * (s1sd[i] + stsd[i]) + 0.02;
            assert!(
                s1[i] >= -tol && s1[i] <= st[i] + tol,
                "{name}: S1 {} ST {}",
                s1[i],
                st[i]
            );
            let me = &sens["main_effects"][i];
            assert_eq!(me["input"], *name);
            let (x, m) = (list(&me["x"]), list(&me["mean"]));
            assert_eq!(x.len(), 21);
            assert!((x[0] - lo).abs() < 1e-9 * hi && (x[20] - hi).abs() < 1e-9 * hi);
            let (lo_band, hi_band) = (list(&me["lo"]), list(&me["hi"]));
            assert!((0..21).all(|k| lo_band[k] <= m[k] && m[k] <= hi_band[k]));
            let w = |k: usize| {
                if k == 0 || k == 20 {
                    0.5 / 20.0
                } else {
                    1.0 / 20.0
                }
            };
            let mean: f64 = (0..21).map(|k| w(k) * m[k]).sum();
            let v_i: f64 = (0..21).map(|k| w(k) * (m[k] - mean).powi(2)).sum();
            assert!(
                (v_i / variance - s1[i]).abs() < 0.02 + 3.0 * s1sd[i],
                "{name}: main effect's share {} against S1 {}",
                v_i / variance,
                s1[i]
            );
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_paper_003_study_runs_end_to_end_and_survives_a_restart() {
    let (app, _dir) = spawn_app().await;
    let (s, models) = app.get("/v1/models").await;
    assert_eq!(s, 200);
    assert_eq!(models["models"][0]["name"], "ev-cornering");

    let resp = app
        .client
        .post(app.url("/v1/jobs"))
        .json(&example_job())
        .send()
        .await
        .unwrap();
    assert_eq!(resp.status().as_u16(), 202);
    let location = resp.headers()["location"].to_str().unwrap().to_string();
    let job: Value = resp.json().await.unwrap();
    let id = job["id"].as_i64().unwrap();
    assert_eq!(location, format!("/v1/jobs/{id}"));
    assert_eq!(job["seed"], 2025);

    let job = app.wait_done(id, Duration::from_secs(120)).await;
    assert_eq!(job["status"], "done", "{job}");
    assert_eq!(job["progress"]["samples_done"], 20);

    // 20 samples inside the bounds, one per stratum in every dimension.
    let (_, samples) = app.get(&format!("/v1/jobs/{id}/samples")).await;
    let samples = samples["samples"].as_array().unwrap().clone();
    assert_eq!(samples.len(), 20);
    let bounds = [
        ("front_spring_stiffness_n_per_m", 18_000.0, 35_000.0),
        ("rear_spring_stiffness_n_per_m", 18_000.0, 35_000.0),
        ("front_damping_n_s_per_m", 1_500.0, 2_500.0),
        ("rear_damping_n_s_per_m", 1_500.0, 2_500.0),
    ];
    for (name, lo, hi) in bounds {
        let strata: HashSet<i64> = samples
            .iter()
            .map(|s| {
                let v = s["params"][name].as_f64().unwrap();
                assert!((lo..=hi).contains(&v), "{name} = {v}");
                ((v - lo) / (hi - lo) * 20.0).floor() as i64
            })
            .collect();
        assert_eq!(strata.len(), 20, "{name}: strata {strata:?}");
    }
    for s in &samples {
        assert_eq!(s["status"], "done");
        let r = s["responses"].as_array().unwrap();
        assert_eq!(r.len(), 7);
        assert!(
            r.iter()
                .all(|r| r["unit"].as_str().is_some_and(|u| !u.is_empty()))
        );
    }

    // Two surrogates with diagnostics; the smooth linear model is easy to learn.
    let (_, sur) = app.get(&format!("/v1/jobs/{id}/surrogates")).await;
    let sur = sur["surrogates"].as_array().unwrap();
    assert_eq!(sur.len(), 2);
    for s in sur {
        let q2 = s["diagnostics"]["loo_q2"].as_f64().unwrap();
        assert!(q2 > 0.9, "{}: Q2 {q2}", s["objective"]);
        assert_eq!(s["diagnostics"]["loo"].as_array().unwrap().len(), 20);
    }
    check_sensitivity(sur, &bounds);
    // The surrogates' CSV carries the indices, equal to the JSON's.
    let csv = app
        .client
        .get(app.url(&format!("/v1/jobs/{id}/surrogates?format=csv")))
        .send()
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = header
        .iter()
        .position(|h| *h == "sobol_total_rear_damping_n_s_per_m [1]")
        .unwrap_or_else(|| panic!("{header:?}"));
    for (row, s) in lines.zip(sur) {
        let cell: f64 = row.split(',').nth(col).unwrap().parse().unwrap();
        assert_eq!(cell, s["sensitivity"]["total"][3].as_f64().unwrap());
    }

    // Nine recommendations; paper 003 Table 2: both springs at the upper bound at every ratio,
    // low damping for handling-heavy ratios, high damping for comfort-heavy ones.
    let (_, recs) = app.get(&format!("/v1/jobs/{id}/recommendations")).await;
    let recs = recs["recommendations"].as_array().unwrap().clone();
    assert_eq!(recs.len(), 9);
    for r in &recs {
        let p = r["parameters"].as_array().unwrap();
        for spring in &p[..2] {
            let v = spring["value"].as_f64().unwrap();
            assert!(v > 34_000.0, "stiffness {v} at {}", r["ratio"]);
        }
        assert!(r["verification"]["total"].as_f64().is_some());
        assert!(r["predicted"]["total"]["sd"].as_f64().unwrap() >= 0.0);
    }
    let damping = |r: &Value| {
        r["parameters"][2]["value"].as_f64().unwrap()
            + r["parameters"][3]["value"].as_f64().unwrap()
    };
    assert!(
        damping(&recs[0]) > damping(&recs[8]),
        "comfort-heavy damping should exceed handling-heavy damping"
    );
    // Table 7's trend: at 0.8:0.2 the verified handling beats the baseline by a wide margin.
    let r08 = &recs[7];
    assert!((r08["ratio"]["handling"].as_f64().unwrap() - 0.8).abs() < 1e-12);
    assert!(
        r08["improvement_over_baseline"]["verified_handling_percent"]
            .as_f64()
            .unwrap()
            > 50.0
    );
    // ...and the surrogates are (rightly) sure the recommendation beats the nominal point.
    let p = r08["probability_better_than_baseline"].as_f64().unwrap();
    assert!((0.9..=1.0).contains(&p), "P(better) {p}");

    // The front: no evaluated member is dominated by an evaluated sample.
    let (_, front) = app.get(&format!("/v1/jobs/{id}/pareto")).await;
    let pts = front["points"].as_array().unwrap();
    let evaluated: Vec<(f64, f64)> = pts
        .iter()
        .filter(|p| p["source"] == "evaluated")
        .map(|p| {
            (
                p["handling"].as_f64().unwrap(),
                p["comfort"].as_f64().unwrap(),
            )
        })
        .collect();
    assert!(!evaluated.is_empty() && pts.iter().any(|p| p["source"] == "predicted"));
    let all_scores: Vec<(f64, f64)> = {
        let (_, sur) = app.get(&format!("/v1/jobs/{id}/surrogates")).await;
        let h = &sur["surrogates"][0]["diagnostics"]["loo"];
        let c = &sur["surrogates"][1]["diagnostics"]["loo"];
        (0..20)
            .map(|i| {
                (
                    h[i]["observed"].as_f64().unwrap(),
                    c[i]["observed"].as_f64().unwrap(),
                )
            })
            .collect()
    };
    for p in &evaluated {
        assert!(
            !all_scores
                .iter()
                .any(|q| q.0 >= p.0 && q.1 >= p.1 && (q.0 > p.0 || q.1 > p.1)),
            "dominated front member {p:?}"
        );
    }

    // Every predicted front point says which scalarisation found it.
    assert!(
        pts.iter()
            .filter(|p| p["source"] == "predicted")
            .all(|p| p["method"] == "weighted_sum" || p["method"] == "tchebycheff")
    );
    assert!(front["weighted_sum_gaps"].is_array());

    // Extra ratios computed from the stored surrogates, and stored.
    let (s, extra) = app
        .get(&format!("/v1/jobs/{id}/recommendations?ratios=0.75:0.25"))
        .await;
    assert_eq!(s, 200, "{extra}");
    assert_eq!(extra["recommendations"].as_array().unwrap().len(), 1);

    // Everything is still there after a restart on the same database.
    let before = results(&app, id).await;
    let db_path = app.db_path.clone();
    app.stop().await;
    let app = spawn_on(db_path).await;
    let after = results(&app, id).await;
    assert_eq!(before, after);
    assert_eq!(
        after["recommendations"]["recommendations"]
            .as_array()
            .unwrap()
            .len(),
        10
    );

    // The same seed gives the same results (20.0 is the same whole number as 20).
    let mut again = example_job();
    again["plan"]["samples"] = serde_json::json!(20.0);
    let (s, job2) = app.post_json("/v1/jobs", &again).await;
    assert_eq!(s, 202);
    let id2 = job2["id"].as_i64().unwrap();
    assert_eq!(
        app.wait_done(id2, Duration::from_secs(120)).await["status"],
        "done"
    );
    let second = results(&app, id2).await;
    assert_eq!(before["samples"], second["samples"]);
    assert_eq!(before["surrogates"], second["surrogates"]);
    assert_eq!(before["pareto"], second["pareto"]);
    let job_ratios: Vec<&Value> = before["recommendations"]["recommendations"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|r| r["ratio"]["handling"] != 0.75)
        .collect();
    let second_recs: Vec<&Value> = second["recommendations"]["recommendations"]
        .as_array()
        .unwrap()
        .iter()
        .collect();
    assert_eq!(job_ratios, second_recs);

    // Listing, filtering and deleting.
    let (_, list) = app.get("/v1/jobs?status=done&limit=1").await;
    assert_eq!(list["total"], 2);
    assert_eq!(list["jobs"].as_array().unwrap().len(), 1);
    let del = app
        .client
        .delete(app.url(&format!("/v1/jobs/{id2}")))
        .send()
        .await
        .unwrap();
    assert_eq!(del.status().as_u16(), 204);
    assert_eq!(app.get(&format!("/v1/jobs/{id2}")).await.0, 404);
    app.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_tchebycheff_job_recommends_intermediate_damping_where_the_weighted_sum_picks_corners() {
    let (app, _dir) = spawn_app().await;
    let mut job = example_job();
    job["recommendation_method"] = serde_json::json!("tchebycheff");
    let (s, j) = app.post_json("/v1/jobs", &job).await;
    assert_eq!(s, 202, "{j}");
    let id = j["id"].as_i64().unwrap();
    assert_eq!(
        app.wait_done(id, Duration::from_secs(120)).await["status"],
        "done"
    );
    let (_, recs) = app.get(&format!("/v1/jobs/{id}/recommendations")).await;
    let recs = recs["recommendations"].as_array().unwrap();
    assert!(recs.iter().all(|r| r["method"] == "tchebycheff"));
    // At 0.5:0.5 the rear damping sits strictly inside its range (the weighted sum puts it on
    // a bound), as in paper 003's Table 2 where c_r varies between the ratios.
    let c_r = recs[4]["parameters"][3]["value"].as_f64().unwrap();
    assert!(c_r > 1_550.0 && c_r < 2_450.0, "rear damping {c_r}");
    app.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn levels_integer_log_and_fixed_parameters_plan_and_recommend_only_allowed_values() {
    let (app, _dir) = spawn_app().await;
    let springs = [18_000.0, 22_000.0, 26_000.0, 30_000.0, 35_000.0];
    let body = serde_json::json!({
        "model": "ev-cornering",
        "parameters": [
            {"name": "front_spring_stiffness_n_per_m", "levels": springs},
            {"name": "front_damping_n_s_per_m", "scale": "log", "low": 1500, "high": 2500},
            {"name": "rear_damping_n_s_per_m", "scale": "integer", "low": 1500, "high": 1510},
            {"name": "rear_spring_stiffness_n_per_m", "value": 30000}
        ],
        "plan": {"samples": 20, "seed": 11, "iterations": 2000, "criterion": "correlation"},
        "ratios": [{"handling": 0.8, "comfort": 0.2}, {"handling": 0.2, "comfort": 0.8}],
        "surrogate": {"starts": 3}
    });
    let id = crate::helpers::submit_job(&app.client, &app.base, &body).await;
    let job = app.wait_done(id, Duration::from_secs(120)).await;
    assert_eq!(job["status"], "done", "{job}");
    assert_eq!(
        job["request"]["fixed"]["rear_spring_stiffness_n_per_m"],
        30000.0
    );
    assert_eq!(job["request"]["parameters"][0]["scale"], "levels");
    assert_eq!(job["request"]["parameters"][1]["scale"], "log");

    let (_, samples) = app.get(&format!("/v1/jobs/{id}/samples")).await;
    let samples = samples["samples"].as_array().unwrap().clone();
    assert_eq!(samples.len(), 20);
    // 20 samples over 5 levels: each level exactly 4 times; 11 integer levels: 1 or 2 each.
    let mut per_level = [0; 5];
    let mut per_integer = [0; 11];
    let mut log_strata = HashSet::new();
    for s in &samples {
        let p = &s["params"];
        let k = p["front_spring_stiffness_n_per_m"].as_f64().unwrap();
        per_level[springs.iter().position(|v| *v == k).expect("a level")] += 1;
        let c = p["rear_damping_n_s_per_m"].as_f64().unwrap();
        assert_eq!(c.fract(), 0.0, "{c}");
        per_integer[(c - 1500.0) as usize] += 1;
        // Log scale: one point per stratum of ln(c) over [ln 1500, ln 2500].
        let f = p["front_damping_n_s_per_m"].as_f64().unwrap();
        assert!((1500.0..=2500.0).contains(&f), "{f}");
        log_strata.insert(((f / 1500.0).ln() / (2500.0f64 / 1500.0).ln() * 20.0).floor() as i64);
        assert!(p.get("rear_spring_stiffness_n_per_m").is_none(), "{p}");
    }
    assert_eq!(per_level, [4; 5]);
    assert!(
        per_integer.iter().all(|&n| n == 1 || n == 2),
        "{per_integer:?}"
    );
    assert_eq!(log_strata.len(), 20, "{log_strata:?}");

    let (_, res) = app.get(&format!("/v1/jobs/{id}/recommendations")).await;
    let recs = res["recommendations"].as_array().expect("recommendations");
    assert_eq!(recs.len(), 2);
    for r in recs {
        let v = |name: &str| {
            r["parameters"]
                .as_array()
                .unwrap()
                .iter()
                .find(|p| p["name"] == name)
                .unwrap()["value"]
                .as_f64()
                .unwrap()
        };
        assert!(
            springs.contains(&v("front_spring_stiffness_n_per_m")),
            "{r}"
        );
        assert_eq!(v("rear_damping_n_s_per_m").fract(), 0.0, "{r}");
        assert!(r["verification"]["total"].is_number(), "{r}");
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn per_response_surrogates_and_the_achievement_method_are_served_and_rebuilt() {
    let (app, _dir) = spawn_app().await;
    let body = serde_json::json!({
        "model": "ev-cornering",
        "plan": {"samples": 16, "seed": 5, "iterations": 2000, "criterion": "discrepancy"},
        "ratios": [{"handling": 0.8, "comfort": 0.2}],
        "surrogate": {"starts": 3, "mode": "per_response", "noise": "estimated", "mean": "linear"},
        "recommendation_method": "achievement",
        "reference_point": {"handling": 0.7, "comfort": 0.6}
    });
    let id = crate::helpers::submit_job(&app.client, &app.base, &body).await;
    let job = app.wait_done(id, Duration::from_secs(120)).await;
    assert_eq!(job["status"], "done", "{job}");

    // One process per response the paper's objectives use, each in the response's unit.
    let (_, models) = app.get("/v1/models/ev-cornering").await;
    let mut used: Vec<String> = Vec::new();
    for side in ["handling", "comfort"] {
        for t in models["default_objectives"][side].as_array().unwrap() {
            let r = t["response"].as_str().unwrap().to_string();
            if !used.contains(&r) {
                used.push(r);
            }
        }
    }
    let (_, sur) = app.get(&format!("/v1/jobs/{id}/surrogates")).await;
    let sur = sur["surrogates"].as_array().unwrap().clone();
    let names: Vec<String> = sur
        .iter()
        .map(|s| s["objective"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(names, used);
    for s in &sur {
        assert_eq!(s["target"], "response", "{s}");
        assert_eq!(s["surrogate_mode"], "per_response");
        let unit = models["responses"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["name"] == s["objective"])
            .unwrap()["unit"]
            .clone();
        assert_eq!(s["output_unit"], unit, "{s}");
        assert_eq!(s["noise"], "estimated", "{s}");
        assert!(s["noise_variance"].as_f64().unwrap() >= 0.0, "{s}");
        assert_eq!(s["mean_function"], "linear", "{s}");
        assert_eq!(s["mean_coefficients"].as_array().unwrap().len(), 5, "{s}");
        assert!(s["diagnostics"]["loo_q2"].as_f64().unwrap() > 0.9, "{s}");
    }

    let (_, recs) = app.get(&format!("/v1/jobs/{id}/recommendations")).await;
    let r = &recs["recommendations"][0];
    assert_eq!(r["method"], "achievement", "{r}");
    assert_eq!(r["surrogate_mode"], "per_response");
    assert_eq!(r["reference_point"]["handling"], 0.7);
    // The aspiration is attainable under the surrogates here, so the point dominates it.
    assert!(
        r["predicted"]["handling"]["mean"].as_f64().unwrap() >= 0.7 - 1e-6,
        "{r}"
    );
    assert!(
        r["predicted"]["comfort"]["mean"].as_f64().unwrap() >= 0.6 - 1e-6,
        "{r}"
    );

    // Extra ratios rebuild the per-response processes from their stored hyperparameters.
    let (s, more) = app
        .get(&format!("/v1/jobs/{id}/recommendations?ratios=0.6:0.4"))
        .await;
    assert_eq!(s, 200, "{more}");
    let more = more["recommendations"].as_array().unwrap();
    assert_eq!(more.len(), 1, "{more:?}");
    assert_eq!(more[0]["ratio"]["handling"], 0.6);
    assert_eq!(more[0]["surrogate_mode"], "per_response");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn samples_export_as_csv_with_units_in_the_header() {
    let (app, _dir) = spawn_app().await;
    let body = serde_json::json!({
        "model": "ev-cornering",
        "plan": {"samples": 5, "seed": 4, "iterations": 100},
        "ratios": [{"handling": 0.5, "comfort": 0.5}],
        "surrogate": {"starts": 1}
    });
    let id = crate::helpers::submit_job(&app.client, &app.base, &body).await;
    app.wait_done(id, Duration::from_secs(120)).await;
    let (_, json) = app.get(&format!("/v1/jobs/{id}/samples")).await;
    let (_, model) = app.get("/v1/models/ev-cornering").await;
    for req in [
        app.client
            .get(app.url(&format!("/v1/jobs/{id}/samples?format=csv"))),
        app.client
            .get(app.url(&format!("/v1/jobs/{id}/samples")))
            .header("accept", "text/csv"),
    ] {
        let r = req.send().await.unwrap();
        assert_eq!(r.status().as_u16(), 200);
        assert!(
            r.headers()["content-type"]
                .to_str()
                .unwrap()
                .starts_with("text/csv")
        );
        let text = r.text().await.unwrap();
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        assert_eq!(&header[..2], ["sample_index", "status"]);
        assert!(
            header.contains(&"front_damping_n_s_per_m [N s/m]"),
            "{header:?}"
        );
        let responses = model["responses"].as_array().unwrap();
        // sample_index, status, 4 parameters, the responses, repeats, error, warnings (the last
        // an addition of issue 15, at the end so that positional readers keep their columns).
        assert_eq!(header.len(), 2 + 4 + responses.len() + 3, "{header:?}");
        assert_eq!(header[header.len() - 3..], ["repeats", "error", "warnings"]);
        let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
        assert_eq!(rows.len(), 5);
        // Every number in the CSV is the JSON's, in the same units.
        for (row, s) in rows.iter().zip(json["samples"].as_array().unwrap()) {
            assert_eq!(row[0], s["index"].to_string());
            assert_eq!(row[1], "done");
            for (cell, h) in row.iter().zip(&header).skip(2) {
                let Some((name, unit)) = h.strip_suffix(']').and_then(|h| h.split_once(" ["))
                else {
                    continue;
                };
                let v: f64 = cell.parse().unwrap();
                let expected = s["params"][name].as_f64().or_else(|| {
                    s["responses"]
                        .as_array()
                        .unwrap()
                        .iter()
                        .find(|r| r["name"] == name)
                        .map(|r| {
                            assert_eq!(r["unit"], unit);
                            r["value"].as_f64().unwrap()
                        })
                });
                // serde_json's default float parser may be one ulp off a correctly rounded
                // parse (it lacks `float_roundtrip`), so compare to 1e-15 relative.
                let e = expected.unwrap_or(f64::NAN);
                assert!((v - e).abs() <= 1e-15 * e.abs(), "{name}: {v} vs {e}");
            }
        }
    }
    let (s, v) = app.get(&format!("/v1/jobs/{id}/samples?format=xml")).await;
    assert_eq!(s, 400, "{v}");
    assert_eq!(v["field"], "format");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_constrained_job_recommends_settings_that_meet_the_bound_when_verified() {
    // Paper 000 optimises comfort subject to a maximum roll angle; here the same mechanism on
    // paper 003's model: the handling-heavy ratios trade heave comfort away, so a cap on the
    // heave acceleration at the samples' lower quartile binds for them.
    let (app, _dir) = spawn_app().await;
    let mut job = example_job();
    job["plan"]["samples"] = serde_json::json!(24);
    let id = crate::helpers::submit_job(&app.client, &app.base, &job).await;
    app.wait_done(id, Duration::from_secs(120)).await;
    let (_, samples) = app.get(&format!("/v1/jobs/{id}/samples")).await;
    let mut heave: Vec<f64> = samples["samples"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| {
            s["responses"]
                .as_array()
                .unwrap()
                .iter()
                .find(|r| r["name"] == "yaw_rate_gain_rms")
                .unwrap()["value"]
                .as_f64()
                .unwrap()
        })
        .collect();
    heave.sort_by(f64::total_cmp);
    let span = heave[heave.len() - 1] - heave[0];
    let cap = heave[heave.len() / 2];
    job["constraints"] = serde_json::json!([{"response": "yaw_rate_gain_rms", "max": cap}]);
    let id = crate::helpers::submit_job(&app.client, &app.base, &job).await;
    assert_eq!(
        app.wait_done(id, Duration::from_secs(180)).await["status"],
        "done"
    );
    let (_, recs) = app.get(&format!("/v1/jobs/{id}/recommendations")).await;
    let recs = recs["recommendations"].as_array().unwrap();
    assert_eq!(recs.len(), 9);
    let (mut binding, mut violated) = (0, 0);
    for r in recs {
        assert_eq!(r["feasible_on_surrogate"], true, "{r}");
        let c = &r["constraints"][0];
        assert_eq!(c["response"], "yaw_rate_gain_rms");
        assert_eq!(c["unit"], "1/s");
        assert_eq!(c["bound"], "max");
        assert!(
            c["predicted_margin"].as_f64().unwrap() >= -1e-4 * span,
            "{c}"
        );
        let v = c["verified_value"].as_f64().unwrap();
        let sd = c["predicted"]["sd"].as_f64().unwrap();
        assert_eq!(c["verified_violated"], v > cap, "{c}");
        if v > cap {
            violated += 1;
            // A point on the bound of the surrogate mean breaks it about half the time, but
            // only within the surrogate's own uncertainty there.
            assert!(v - cap <= 3.0 * sd, "{c}");
        }
        if c["predicted_margin"].as_f64().unwrap().abs() < 0.02 * span {
            binding += 1;
            assert!((c["probability_satisfied"].as_f64().unwrap() - 0.5).abs() < 0.1);
        }
    }
    // The cap binds for the handling-heavy ratios (the yaw-rate gain is a handling term that
    // the unconstrained optimum maximises), and leaves the comfort-heavy ones alone.
    assert!(binding >= 3, "the cap binds for {binding} of 9 ratios");
    assert!(binding < 9, "the cap binds for every ratio");
    assert!(violated <= binding);

    // With a confidence of 0.9 every recommendation keeps Φ⁻¹(0.9) = 1.28 sd inside the cap:
    // P(holds) at least 0.9 on the surrogate (less the 1e-4-of-span tolerance).
    job["constraints"] =
        serde_json::json!([{"response": "yaw_rate_gain_rms", "max": cap, "confidence": 0.9}]);
    let confident = crate::helpers::submit_job(&app.client, &app.base, &job).await;
    let done = app.wait_done(confident, Duration::from_secs(180)).await;
    assert_eq!(done["status"], "done");
    assert_eq!(done["request"]["constraints"][0]["confidence"], 0.9);
    let (_, recs) = app
        .get(&format!("/v1/jobs/{confident}/recommendations"))
        .await;
    for r in recs["recommendations"].as_array().unwrap() {
        assert_eq!(r["feasible_on_surrogate"], true, "{r}");
        let c = &r["constraints"][0];
        assert_eq!(c["confidence"], 0.9);
        let (m, sd) = (
            c["predicted_margin"].as_f64().unwrap(),
            c["predicted"]["sd"].as_f64().unwrap(),
        );
        let at = c["margin_at_confidence"].as_f64().unwrap();
        assert!((at - (m - 1.281_551_6 * sd)).abs() <= 1e-6 * span, "{c}");
        assert!(at >= -1e-4 * span, "{c}");
        assert!(c["probability_satisfied"].as_f64().unwrap() > 0.89, "{c}");
    }
    for bad in [0.4, 1.0] {
        job["constraints"] =
            serde_json::json!([{"response": "yaw_rate_gain_rms", "max": cap, "confidence": bad}]);
        let (s, p) = app.post_json("/v1/jobs", &job).await;
        assert_eq!(s, 422, "{p}");
        assert_eq!(p["field"], "constraints[0].confidence", "{p}");
        assert!(
            p["detail"].as_str().unwrap().contains("[0.5, 0.999]"),
            "{p}"
        );
    }
    app.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn one_simulation_through_http_equals_the_library_call_and_bad_inputs_name_their_field() {
    let (app, _dir) = spawn_app().await;
    let (s, v) = app
        .post_json(
            "/v1/models/ev-cornering/simulate",
            &serde_json::json!({"parameters": {"front_spring_stiffness_n_per_m": 30000.0}}),
        )
        .await;
    assert_eq!(s, 200, "{v}");
    let model = sprung::core::sim::find_model("ev-cornering").unwrap();
    let info = model.info();
    let params: Vec<f64> = info
        .parameters
        .iter()
        .map(|p| {
            if p.name == "front_spring_stiffness_n_per_m" {
                30000.0
            } else {
                p.nominal
            }
        })
        .collect();
    let vehicle: Vec<f64> = info.vehicle.iter().map(|d| d.default).collect();
    let expected = model.evaluate(&params, &vehicle).unwrap();
    let got = v["responses"].as_array().unwrap();
    assert_eq!(got.len(), expected.len());
    for (g, (e, r)) in got
        .iter()
        .zip(expected.iter().zip(&info.default_scenario().responses))
    {
        assert_eq!(g["name"], r.name);
        assert_eq!(g["unit"], r.unit);
        // Exact up to serde_json's float parsing, which without its `float_roundtrip`
        // feature may land one ulp away.
        let g = g["value"].as_f64().unwrap();
        assert!((g - e).abs() <= 2.0 * f64::EPSILON * e.abs(), "{g} vs {e}");
    }
    assert_eq!(v["scenario"], "circle");
    for (body, field) in [
        (
            serde_json::json!({"parameters": {"wing_angle": 1}}),
            "parameters.wing_angle",
        ),
        (
            serde_json::json!({"parameters": {"front_spring_stiffness_n_per_m": 1e9}}),
            "parameters.front_spring_stiffness_n_per_m",
        ),
        (serde_json::json!({"scenario": "figure-eight"}), "scenario"),
        (
            serde_json::json!({"vehicle": {"sprung_mass_kg": -1}}),
            "vehicle.sprung_mass_kg",
        ),
        (serde_json::json!({"parameters": [1]}), "parameters"),
    ] {
        let (s, v) = app
            .post_json("/v1/models/ev-cornering/simulate", &body)
            .await;
        assert_eq!(s, 422, "{body}: {v}");
        assert_eq!(v["field"], field, "{v}");
    }
    let (s, _) = app
        .post_json("/v1/models/hovercraft/simulate", &serde_json::json!({}))
        .await;
    assert_eq!(s, 404);
    app.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_road_profile_of_the_users_own_runs_through_http_and_a_bad_point_is_named() {
    let (app, _dir) = spawn_app().await;
    let (_, model) = app.get("/v1/models/quarter-car-hp").await;
    let scenario = model["scenarios"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["name"] == "road-profile")
        .expect("listed")
        .clone();
    let setting = scenario["settings"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["kind"] == "series")
        .expect("a series setting")
        .clone();
    assert_eq!(setting["x"]["unit"], "m", "{setting}");
    assert_eq!(setting["y"]["unit"], "m", "{setting}");
    let name = setting["name"].as_str().unwrap().to_string();
    let run = |profile: Value, speed: f64| {
        serde_json::json!({"scenario": "road-profile",
            "scenario_settings": {name.clone(): profile, "speed_m_per_s": speed}})
    };
    let peak = |v: &Value| {
        v["responses"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["name"] == "peak_vertical_acceleration_m_per_s2")
            .unwrap()["value"]
            .as_f64()
            .unwrap()
    };
    // A level road at any height leaves the truck at rest on its static equilibrium.
    let (s, flat) = app
        .post_json(
            "/v1/models/quarter-car-hp/simulate",
            &run(serde_json::json!({"x": [0, 50], "y": [0.2, 0.2]}), 5.0),
        )
        .await;
    assert_eq!(s, 200, "{flat}");
    assert!(peak(&flat) < 1e-8, "{flat}");
    // A 40 mm ramp over 2 m, taken faster, shakes the body harder (the ramp's rate grows).
    let ramp = serde_json::json!({"x": [0, 5, 7, 30], "y": [0, 0, 0.04, 0.04]});
    let (_, slow) = app
        .post_json(
            "/v1/models/quarter-car-hp/simulate",
            &run(ramp.clone(), 2.0),
        )
        .await;
    let (_, fast) = app
        .post_json("/v1/models/quarter-car-hp/simulate", &run(ramp, 8.0))
        .await;
    assert!(
        peak(&fast) > peak(&slow) && peak(&slow) > 0.0,
        "{slow} {fast}"
    );
    // The bad point is named, with the units.
    let (s, p) = app
        .post_json(
            "/v1/models/quarter-car-hp/simulate",
            &run(serde_json::json!({"x": [0, 5, 4], "y": [0, 0, 0]}), 5.0),
        )
        .await;
    assert_eq!(s, 422, "{p}");
    assert_eq!(p["field"], format!("scenario_settings.{name}.x[2]"), "{p}");
    assert!(
        p["detail"].as_str().unwrap().contains("distance in m"),
        "{p}"
    );
    app.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn samples_whose_his_circuits_cavitate_carry_a_warning() {
    // Issue 15: with all four HIS valves at 60 % (paper 001's closed end) a 10 cm left-front
    // step would draw the circuits far below zero absolute (docs/models/his-full-car.md:
    // -4.4 MPa with oil in tension); with the default floor they stand at 1 kPa with vapour.
    // No sample goes below the floor; each done sample carries `cavitation` exactly when its
    // min_circuit_pressure_pa is at the floor, in the JSON and in the CSV's warnings column; an
    // ev-cornering sample carries none.
    let (app, _dir) = spawn_app().await;
    let valve = |name: &str| serde_json::json!({"name": name, "low": 0.6, "high": 0.62});
    let job = serde_json::json!({
        "model": "his-full-car",
        "scenario": "left-front-step",
        "scenario_settings": {"configuration": "his", "step_height_m": 0.1, "static_circuit_pressure_pa": 1000000},
        "parameters": [
            valve("front_cylinder_valve_opening_fraction"),
            valve("rear_cylinder_valve_opening_fraction"),
            valve("accumulator_a_valve_opening_fraction"),
            valve("accumulator_b_valve_opening_fraction"),
            {"name": "accumulator_precharge_pa", "low": 50000, "high": 500000}
        ],
        "plan": {"samples": 6, "seed": 7, "iterations": 100}
    });
    let (s, created) = app.post_json("/v1/jobs", &job).await;
    assert_eq!(s, 202, "{created}");
    let id = created["id"].as_i64().unwrap();
    let done = app.wait_done(id, Duration::from_secs(120)).await;
    assert_eq!(done["status"], "done", "{done}");
    let (_, list) = app.get(&format!("/v1/jobs/{id}/samples")).await;
    let samples = list["samples"].as_array().unwrap();
    let mut warned = 0;
    for smp in samples {
        let p = smp["responses"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["name"] == "min_circuit_pressure_pa")
            .unwrap()["value"]
            .as_f64()
            .unwrap();
        let w = smp["warnings"].as_array().unwrap();
        assert!(p >= 1_000.0, "below the floor: {smp}");
        if p == 1_000.0 {
            warned += 1;
            assert_eq!(w.len(), 1, "{smp}");
            assert_eq!(w[0]["name"], "cavitation");
            assert!(
                w[0]["message"].as_str().unwrap().contains("1 kPa floor"),
                "{smp}"
            );
        } else {
            assert!(w.is_empty(), "{smp}");
        }
    }
    assert!(warned > 0, "no sample at the cavitation floor: {list}");
    let r = reqwest::get(app.url(&format!("/v1/jobs/{id}/samples?format=csv")))
        .await
        .unwrap();
    let csv = r.text().await.unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = header.iter().position(|h| *h == "warnings").unwrap();
    let flagged = csv
        .lines()
        .skip(1)
        .filter(|l| l.split(',').nth(col) == Some("cavitation"))
        .count();
    assert_eq!(flagged, warned, "{csv}");

    let small = serde_json::json!({"model": "ev-cornering", "plan": {"samples": 3, "seed": 1, "iterations": 10}});
    let (_, created) = app.post_json("/v1/jobs", &small).await;
    let id = created["id"].as_i64().unwrap();
    app.wait_done(id, Duration::from_secs(60)).await;
    let (_, list) = app.get(&format!("/v1/jobs/{id}/samples")).await;
    for smp in list["samples"].as_array().unwrap() {
        assert_eq!(smp["warnings"], serde_json::json!([]), "{smp}");
    }
}
