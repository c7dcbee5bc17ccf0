//! Teams, keys, limits, idempotency and storage faults.

use std::time::{Duration, Instant};

use serde_json::{Value, json};
use sprung::app::App;
use sprung::config::Config;

use crate::helpers::{example_job, run_cli as cli, slow_job, spawn_with};

async fn send(
    app: &crate::helpers::TestApp,
    method: &str,
    path: &str,
    key: Option<&str>,
    body: Option<&Value>,
) -> (u16, reqwest::header::HeaderMap, Value) {
    let mut rb = match method {
        "GET" => app.client.get(app.url(path)),
        "POST" => app.client.post(app.url(path)),
        "DELETE" => app.client.delete(app.url(path)),
        _ => unreachable!(),
    };
    if let Some(k) = key {
        rb = rb.bearer_auth(k);
    }
    if let Some(b) = body {
        rb = rb.json(b);
    }
    let r = rb.send().await.unwrap();
    let status = r.status().as_u16();
    let headers = r.headers().clone();
    (status, headers, r.json().await.unwrap_or(Value::Null))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn teams_see_only_their_own_jobs_and_keys_can_be_revoked_and_rotated() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("teams.db");
    let dbs = db.to_str().unwrap();
    let (ok, alpha, err) = cli(&["team", "add", "alpha", "--db", dbs]);
    assert!(ok, "{err}");
    assert!(alpha.starts_with("sprung_"), "{alpha}");
    let (_, beta, _) = cli(&["team", "add", "beta", "--db", dbs]);
    let (ok, _, err) = cli(&["team", "add", "alpha", "--db", dbs]);
    assert!(!ok && err.contains("exists"), "{err}");
    let (_, list, _) = cli(&["team", "list", "--db", dbs]);
    assert!(
        list.contains("alpha") && list.contains("beta") && !list.contains(&alpha),
        "keys are never listed: {list}"
    );

    let app = spawn_with(db.clone(), |_| {}).await;
    // Probes are public; everything else needs a key once a team exists.
    assert_eq!(send(&app, "GET", "/healthz", None, None).await.0, 200);
    let (s, h, body) = send(&app, "GET", "/v1/jobs", None, None).await;
    assert_eq!(s, 401);
    assert_eq!(h["content-type"], "application/problem+json");
    assert!(
        h["www-authenticate"]
            .to_str()
            .unwrap()
            .starts_with("Bearer")
    );
    assert!(body["detail"].as_str().unwrap().contains("Bearer"));
    assert_eq!(
        send(&app, "GET", "/v1/jobs", Some("sprung_wrong"), None)
            .await
            .0,
        401
    );

    let (s, _, job) = send(&app, "POST", "/v1/jobs", Some(&alpha), Some(&example_job())).await;
    assert_eq!(s, 202);
    let id = job["id"].as_i64().unwrap();
    assert_eq!(
        send(&app, "GET", &format!("/v1/jobs/{id}"), Some(&alpha), None)
            .await
            .0,
        200
    );
    // Beta sees exactly what a missing job looks like.
    let (s, _, theirs) = send(&app, "GET", &format!("/v1/jobs/{id}"), Some(&beta), None).await;
    let (s2, _, missing) = send(&app, "GET", "/v1/jobs/999999", Some(&beta), None).await;
    assert_eq!((s, s2), (404, 404));
    assert_eq!(
        theirs["detail"]
            .as_str()
            .unwrap()
            .replace(&id.to_string(), "N"),
        missing["detail"].as_str().unwrap().replace("999999", "N")
    );
    for (m, p) in [
        ("DELETE", format!("/v1/jobs/{id}")),
        ("POST", format!("/v1/jobs/{id}/cancel")),
        ("GET", format!("/v1/jobs/{id}/samples")),
    ] {
        assert_eq!(
            send(&app, m, &p, Some(&beta), Some(&json!({}))).await.0,
            404,
            "{m} {p}"
        );
    }
    assert_eq!(
        send(&app, "GET", "/v1/jobs", Some(&beta), None).await.2["total"],
        0
    );
    assert_eq!(
        send(&app, "GET", "/v1/jobs", Some(&alpha), None).await.2["total"],
        1
    );

    // Rotation: the old key stops working at once, the new one works.
    let (ok, beta2, _) = cli(&["team", "rotate", "beta", "--db", dbs]);
    assert!(ok && beta2 != beta);
    assert_eq!(
        send(&app, "GET", "/v1/jobs", Some(&beta), None).await.0,
        401
    );
    assert_eq!(
        send(&app, "GET", "/v1/jobs", Some(&beta2), None).await.0,
        200
    );
    // Revocation: the key fails; the team's jobs stay stored.
    assert!(cli(&["team", "revoke", "alpha", "--db", dbs]).0);
    assert_eq!(
        send(&app, "GET", "/v1/jobs", Some(&alpha), None).await.0,
        401
    );
    app.stop().await;
    let (ok, report, _) = cli(&["check", "--db", dbs]);
    assert!(ok && report.contains("1 jobs"), "{report}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_non_loopback_address_needs_a_team_or_an_explicit_insecure_flag() {
    let dir = tempfile::tempdir().unwrap();
    let config = Config::with("0.0.0.0:0", dir.path().join("a.db"));
    let err = App::build(config.clone())
        .await
        .err()
        .expect("refused")
        .to_string();
    assert!(
        err.contains("refusing") && err.contains("team add"),
        "{err}"
    );
    // With the flag it starts (and is dropped at once without serving).
    assert!(
        App::build(Config {
            insecure: true,
            ..config
        })
        .await
        .is_ok()
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_response_carries_security_headers_and_cors_follows_the_configuration() {
    let dir = tempfile::tempdir().unwrap();
    let app = spawn_with(dir.path().join("c.db"), |c| {
        c.cors_origins = vec!["https://ui.example".into()]
    })
    .await;
    for path in ["/healthz", "/v1/models", "/v1/jobs/12345", "/nowhere"] {
        let r = app
            .client
            .get(app.url(path))
            .header("origin", "https://ui.example")
            .send()
            .await
            .unwrap();
        let h = r.headers();
        assert_eq!(h["x-content-type-options"], "nosniff", "{path}");
        assert_eq!(h["x-frame-options"], "DENY", "{path}");
        assert!(
            h["content-security-policy"]
                .to_str()
                .unwrap()
                .contains("default-src 'none'"),
            "{path}"
        );
        assert_eq!(
            h["access-control-allow-origin"], "https://ui.example",
            "{path}"
        );
    }
    let r = app
        .client
        .get(app.url("/v1/models"))
        .header("origin", "https://evil.example")
        .send()
        .await
        .unwrap();
    assert!(r.headers().get("access-control-allow-origin").is_none());
    app.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn configured_limits_are_answered_with_clear_4xx() {
    let dir = tempfile::tempdir().unwrap();
    let app = spawn_with(dir.path().join("l.db"), |c| {
        c.max_samples = 60;
        c.max_parameters = 2;
        c.max_queued_jobs = 1;
        c.max_body_bytes = 4096;
    })
    .await;
    let two = |samples: u64, seed: u64| {
        let mut j = slow_job(samples, seed);
        j["parameters"] = json!([{"name": "front_spring_stiffness_n_per_m"}, {"name": "front_damping_n_s_per_m"}]);
        j
    };
    let (s, _, v) = send(&app, "POST", "/v1/jobs", None, Some(&two(61, 1))).await;
    assert_eq!((s, v["field"].as_str()), (422, Some("plan.samples")));
    assert!(v["detail"].as_str().unwrap().contains("[3, 60]"), "{v}");
    let (s, _, v) = send(&app, "POST", "/v1/jobs", None, Some(&example_job())).await;
    assert_eq!((s, v["field"].as_str()), (422, Some("parameters")), "{v}");
    let big = json!({"model": "ev-cornering", "pad": "x".repeat(5000)});
    assert_eq!(
        send(&app, "POST", "/v1/jobs", None, Some(&big)).await.0,
        413
    );
    // One unfinished job per team: the second is refused with Retry-After.
    let (s, _, first) = send(&app, "POST", "/v1/jobs", None, Some(&two(60, 3))).await;
    assert_eq!(s, 202, "{first}");
    let (s, h, v) = send(&app, "POST", "/v1/jobs", None, Some(&two(60, 4))).await;
    assert_eq!(s, 429, "{v}");
    assert!(h["retry-after"].to_str().unwrap().parse::<u64>().unwrap() >= 1);
    // Reads answer promptly while the job computes.
    let start = Instant::now();
    for _ in 0..20 {
        assert_eq!(send(&app, "GET", "/v1/jobs", None, None).await.0, 200);
    }
    assert!(
        start.elapsed() < Duration::from_secs(5),
        "20 reads took {:?}",
        start.elapsed()
    );
    app.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn requests_beyond_the_rate_limit_get_429_with_retry_after() {
    let dir = tempfile::tempdir().unwrap();
    let app = spawn_with(dir.path().join("r.db"), |c| c.rate_limit_per_s = 2.0).await;
    let mut statuses = Vec::new();
    for _ in 0..8 {
        let (s, h, _) = send(&app, "GET", "/v1/models", None, None).await;
        if s == 429 {
            assert!(h.contains_key("retry-after"));
        }
        statuses.push(s);
    }
    // A burst of 2 x 2/s = 4 passes; requests sent within a few ms beyond it are refused.
    assert_eq!(&statuses[..4], &[200, 200, 200, 200]);
    assert!(statuses[4..].contains(&429), "{statuses:?}");
    assert_eq!(
        send(&app, "GET", "/healthz", None, None).await.0,
        200,
        "probes are not rate limited"
    );
    app.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_retried_post_with_the_same_idempotency_key_creates_nothing_new() {
    let dir = tempfile::tempdir().unwrap();
    let app = spawn_with(dir.path().join("i.db"), |_| {}).await;
    let post = |key: &'static str, body: Value| {
        let req = app
            .client
            .post(app.url("/v1/jobs"))
            .header("idempotency-key", key)
            .json(&body);
        async move { req.send().await.unwrap() }
    };
    let a = post("retry-1", example_job()).await;
    assert_eq!(a.status().as_u16(), 202);
    assert!(a.headers().get("idempotent-replayed").is_none());
    let a: Value = a.json().await.unwrap();
    let b = post("retry-1", example_job()).await;
    assert_eq!(b.status().as_u16(), 202);
    assert_eq!(b.headers()["idempotent-replayed"], "true");
    let b: Value = b.json().await.unwrap();
    assert_eq!(a["id"], b["id"]);
    let mut other = example_job();
    other["plan"]["seed"] = json!(1);
    let c = post("retry-1", other).await;
    assert_eq!(c.status().as_u16(), 422);
    let c: Value = c.json().await.unwrap();
    assert_eq!(c["field"], "Idempotency-Key");
    assert_eq!(
        send(&app, "GET", "/v1/jobs", None, None).await.2["total"],
        1
    );
    app.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_full_database_gives_507_keeps_reads_working_and_recovers_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("full.db");
    // Room for the schema (migration 0003 added four 4 KiB pages, 0004 two: the extensions
    // table and its primary-key index) and about one small job, not for 200 samples of
    // responses.
    let app = spawn_with(db.clone(), |c| c.max_db_bytes = 184 * 1024).await;
    let (s, _, job) = send(&app, "POST", "/v1/jobs", None, Some(&json!({"model": "ev-cornering", "plan": {"samples": 200, "seed": 5, "iterations": 100}, "surrogate": {"starts": 1}}))).await;
    assert_eq!(s, 202, "{job}");
    let id = job["id"].as_i64().unwrap();
    // The runner fills the file; new jobs are then refused with 507, nothing half-stored.
    let start = Instant::now();
    let refused = loop {
        let (s, _, v) = send(&app, "POST", "/v1/jobs", None, Some(&slow_job(3, 9))).await;
        if s == 507 {
            break v;
        }
        assert!(s == 202 || s == 429, "{s}: {v}");
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "database never filled"
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    };
    assert!(
        refused["detail"].as_str().unwrap().contains("full"),
        "{refused}"
    );
    let (s, _, j) = send(&app, "GET", &format!("/v1/jobs/{id}"), None, None).await;
    assert_eq!(s, 200);
    assert!(j["progress"]["samples_done"].as_i64().unwrap() < 200, "{j}");
    app.stop().await;
    // With room again the job resumes where it stopped and finishes; the check is clean.
    let app = spawn_with(db.clone(), |_| {}).await;
    let done = app.wait_done(id, Duration::from_secs(120)).await;
    assert_eq!(done["status"], "done", "{done}");
    assert_eq!(done["progress"]["samples_done"], 200);
    app.stop().await;
    let (ok, report, err) = cli(&["check", "--db", db.to_str().unwrap()]);
    assert!(ok, "{report}\n{err}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_client_that_hangs_up_mid_post_never_leaves_a_stored_job_unqueued() {
    // Regression (found by the load test): the job was stored, the handler dropped with the
    // connection before queueing it, and the job stayed queued until a restart.
    let dir = tempfile::tempdir().unwrap();
    let app = spawn_with(dir.path().join("h.db"), |c| c.max_queued_jobs = 1000).await;
    let impatient = reqwest::Client::builder()
        .timeout(Duration::from_micros(1500))
        .build()
        .unwrap();
    let body = json!({"model": "ev-cornering", "plan": {"samples": 3, "iterations": 10, "seed": 1}, "surrogate": {"starts": 1}, "ratios": [{"handling": 0.5, "comfort": 0.5}]});
    for _ in 0..40 {
        let _ = impatient.post(app.url("/v1/jobs")).json(&body).send().await;
    }
    let start = Instant::now();
    loop {
        let (_, _, list) = send(&app, "GET", "/v1/jobs?limit=100", None, None).await;
        let jobs = list["jobs"].as_array().unwrap();
        if jobs.iter().all(|j| j["status"] == "done") {
            break;
        }
        let stuck: Vec<(&Value, &Value)> = jobs
            .iter()
            .filter(|j| j["status"] != "done")
            .map(|j| (&j["id"], &j["status"]))
            .collect();
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "stored jobs never run: {stuck:?}"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    app.stop().await;
}
