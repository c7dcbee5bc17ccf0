//! A real server process killed with SIGKILL mid-job resumes and finishes with exactly the
//! planned samples and the results of an uninterrupted run.

use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::{Value, json};

use crate::helpers::{get_json, poll_job, results, spawn_app, submit_job};

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

struct Server {
    child: Child,
    base: String,
}

async fn start_server(db: &std::path::Path) -> Server {
    start_server_with(db, &[]).await
}

async fn start_server_with(db: &std::path::Path, extra: &[&str]) -> Server {
    let client = reqwest::Client::new();
    for _attempt in 0..5 {
        let port = free_port();
        let child = Command::new(env!("CARGO_BIN_EXE_sprung"))
            .args([
                "serve",
                "--addr",
                &format!("127.0.0.1:{port}"),
                "--db",
                db.to_str().unwrap(),
                "--workers",
                "2",
            ])
            .args(extra)
            .env("RUST_LOG", "warn")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("start sprung");
        let base = format!("http://127.0.0.1:{port}");
        let mut server = Server { child, base };
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(20) {
            if let Ok(r) = client.get(format!("{}/healthz", server.base)).send().await
                && r.status().is_success()
            {
                return server;
            }
            if server.child.try_wait().unwrap().is_some() {
                break; // port taken between probe and bind: try another
            }
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
        let _ = server.child.kill();
        let _ = server.child.wait();
    }
    panic!("server did not start");
}

fn job() -> Value {
    // 60 samples at a 100x finer time step than the paper's: tens of ms each, so the kills
    // land mid-job.
    json!({
        "model": "ev-cornering",
        "vehicle": {"time_step_s": 1e-5},
        "plan": {"samples": 60, "seed": 77, "iterations": 2000},
        "surrogate": {"starts": 2},
        "ratios": [{"handling": 0.8, "comfort": 0.2}, {"handling": 0.3, "comfort": 0.7}]
    })
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_job_killed_mid_run_resumes_with_exactly_the_planned_samples_and_the_same_results() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("crash.db");
    let client = reqwest::Client::new();
    let mut server = start_server(&db).await;
    let id = submit_job(&client, &server.base, &job()).await;
    let done = |j: &Value| j["progress"]["samples_done"].as_i64().unwrap();
    let mut kills = 0;
    // Kill at three points of progress; each time the samples stored so far must survive.
    for threshold in [5, 20, 35] {
        let j = poll_job(&client, &server.base, id, Duration::from_secs(120), |j| {
            done(j) >= threshold || j["status"] == "done"
        })
        .await;
        let done_before_kill = done(&j);
        if done_before_kill >= 60 {
            break;
        }
        server.child.kill().unwrap(); // SIGKILL
        server.child.wait().unwrap();
        kills += 1;
        server = start_server(&db).await;
        let j = get_json(&client, &server.base, &format!("/v1/jobs/{id}")).await;
        assert!(done(&j) >= done_before_kill, "lost samples: {j}");
    }
    assert!(
        kills >= 2,
        "the job finished before the kills; make it slower"
    );
    let j = poll_job(&client, &server.base, id, Duration::from_secs(180), |j| {
        j["status"] == "done"
    })
    .await;
    assert_eq!(done(&j), 60);
    let resumed = results(&client, &server.base, id).await;
    let samples = resumed["samples"]["samples"].as_array().unwrap();
    let idx: Vec<i64> = samples
        .iter()
        .map(|s| s["index"].as_i64().unwrap())
        .collect();
    assert_eq!(idx, (0..60).collect::<Vec<_>>());
    assert!(
        samples
            .iter()
            .all(|s| s["status"] == "done" && s["responses"].as_array().unwrap().len() == 7)
    );
    server.child.kill().unwrap();
    server.child.wait().unwrap();

    // The same job, uninterrupted, in-process.
    let (app, _dir2) = spawn_app().await;
    let (_, j) = app.post_json("/v1/jobs", &job()).await;
    let id2 = j["id"].as_i64().unwrap();
    assert_eq!(
        app.wait_done(id2, Duration::from_secs(180)).await["status"],
        "done"
    );
    let clean = results(&app.client, &app.base, id2).await;
    assert_eq!(resumed, clean);
    app.stop().await;
}

async fn all_jobs(client: &reqwest::Client, base: &str) -> Vec<Value> {
    let mut out = Vec::new();
    loop {
        let page = get_json(
            client,
            base,
            &format!("/v1/jobs?limit=100&offset={}", out.len()),
        )
        .await;
        let jobs = page["jobs"].as_array().unwrap();
        if jobs.is_empty() {
            return out;
        }
        out.extend(jobs.iter().cloned());
    }
}

/// Rounds of the random-kill harness: `SPRUNG_CRASH_ROUNDS` (default 30; the documented longer
/// run uses 300).
fn crash_rounds() -> usize {
    std::env::var("SPRUNG_CRASH_ROUNDS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(30)
}

fn small_job() -> Value {
    json!({
        "model": "ev-cornering",
        "vehicle": {"time_step_s": 2e-5},
        "plan": {"samples": 20, "seed": 99, "iterations": 1000},
        "surrogate": {"starts": 2},
        "ratios": [{"handling": 0.8, "comfort": 0.2}]
    })
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn random_sigkills_never_lose_or_duplicate_samples_and_results_match_an_uninterrupted_run() {
    use rand::Rng;
    use rand_chacha::ChaCha8Rng;
    use rand_chacha::rand_core::SeedableRng;

    let rounds = crash_rounds();
    let mut rng = ChaCha8Rng::seed_from_u64(2026);
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("harness.db");
    let client = reqwest::Client::new();
    let extra = ["--max-queued-jobs", "10000", "--rate-limit-per-s", "10000"];
    let mut server = start_server_with(&db, &extra).await;
    let mut seen: std::collections::HashMap<i64, i64> = std::collections::HashMap::new();
    let mut killed_while_running = 0;
    for round in 0..rounds {
        // One new job per round; the key makes a retry after a kill harmless.
        let r = client
            .post(format!("{}/v1/jobs", server.base))
            .header("idempotency-key", format!("round-{round}"))
            .json(&small_job())
            .send()
            .await
            .unwrap();
        assert_eq!(r.status().as_u16(), 202);
        tokio::time::sleep(Duration::from_millis(rng.random_range(20..400))).await;
        let list: Value = client
            .get(format!("{}/v1/jobs?limit=100", server.base))
            .send()
            .await
            .unwrap()
            .json()
            .await
            .unwrap();
        if list["jobs"]
            .as_array()
            .unwrap()
            .iter()
            .any(|j| j["status"] == "running" || j["status"] == "fitting")
        {
            killed_while_running += 1;
        }
        server.child.kill().unwrap(); // SIGKILL at a random moment
        server.child.wait().unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_sprung"))
            .args(["check", "--db", db.to_str().unwrap()])
            .env("RUST_LOG", "warn")
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "round {round}: check failed: {}",
            String::from_utf8_lossy(&out.stdout)
        );
        server = start_server_with(&db, &extra).await;
        for j in &all_jobs(&client, &server.base).await {
            let (id, done) = (
                j["id"].as_i64().unwrap(),
                j["progress"]["samples_done"].as_i64().unwrap(),
            );
            let before = seen.insert(id, done).unwrap_or(0);
            assert!(
                done >= before,
                "round {round}: job {id} went from {before} to {done} samples"
            );
            assert!(done <= 20);
        }
    }
    assert!(
        killed_while_running * 2 >= rounds,
        "only {killed_while_running} of {rounds} kills hit a running job"
    );
    // Let everything finish.
    let start = Instant::now();
    let ids: Vec<i64> = loop {
        let jobs = all_jobs(&client, &server.base).await;
        assert_eq!(jobs.len(), rounds, "one job per round, none duplicated");
        if jobs.iter().all(|j| j["status"] == "done") {
            break jobs.iter().map(|j| j["id"].as_i64().unwrap()).collect();
        }
        assert!(start.elapsed() < Duration::from_secs(600), "jobs not done");
        tokio::time::sleep(Duration::from_millis(100)).await;
    };
    let (app, _dir2) = spawn_app().await;
    let (_, j) = app.post_json("/v1/jobs", &small_job()).await;
    let clean_id = j["id"].as_i64().unwrap();
    assert_eq!(
        app.wait_done(clean_id, Duration::from_secs(120)).await["status"],
        "done"
    );
    let clean = results(&app.client, &app.base, clean_id).await;
    for id in ids {
        let got = results(&client, &server.base, id).await;
        assert_eq!(got, clean, "job {id} differs from the uninterrupted run");
    }
    app.stop().await;
    server.child.kill().unwrap();
    server.child.wait().unwrap();
    eprintln!(
        "crash harness: {rounds} SIGKILL rounds, {killed_while_running} during running jobs, all results equal"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sigterm_stops_a_running_job_at_a_sample_boundary_and_the_job_resumes() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("term.db");
    let client = reqwest::Client::new();
    let mut server = start_server(&db).await;
    let id = submit_job(&client, &server.base, &job()).await;
    let done = |j: &Value| j["progress"]["samples_done"].as_i64().unwrap();
    poll_job(&client, &server.base, id, Duration::from_secs(120), |j| {
        done(j) >= 4
    })
    .await;
    let pid = server.child.id().to_string();
    let sent = Instant::now();
    assert!(
        Command::new("kill")
            .args(["-TERM", &pid])
            .status()
            .unwrap()
            .success()
    );
    let status = server.child.wait().unwrap();
    let took = sent.elapsed();
    assert!(status.success(), "exit status {status:?}");
    // Documented in README: in-flight requests finish and the runner stops after the samples in
    // progress (tens of ms each here); 10 s is far above that.
    assert!(took < Duration::from_secs(10), "shutdown took {took:?}");
    let mut server = start_server(&db).await;
    let j = get_json(&client, &server.base, &format!("/v1/jobs/{id}")).await;
    assert!(done(&j) >= 4, "{j}");
    let j = poll_job(&client, &server.base, id, Duration::from_secs(120), |j| {
        j["status"] == "done"
    })
    .await;
    assert_eq!(done(&j), 60);
    server.child.kill().unwrap();
    server.child.wait().unwrap();
    eprintln!("SIGTERM shutdown took {took:?}");
}
