//! A real server process killed with SIGKILL mid-job resumes and finishes with exactly the
//! planned samples and the results of an uninterrupted run.

use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::{Value, json};

use crate::helpers::spawn_app;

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

fn strip(v: &Value) -> Value {
    match v {
        Value::Object(m) => Value::Object(
            m.iter()
                .filter(|(k, _)| !k.ends_with("_at") && *k != "job_id")
                .map(|(k, v)| (k.clone(), strip(v)))
                .collect(),
        ),
        Value::Array(a) => Value::Array(a.iter().map(strip).collect()),
        o => o.clone(),
    }
}

async fn results(client: &reqwest::Client, base: &str, id: i64) -> Value {
    let mut out = serde_json::Map::new();
    for part in ["samples", "surrogates", "recommendations", "pareto"] {
        let v: Value = client
            .get(format!("{base}/v1/jobs/{id}/{part}"))
            .send()
            .await
            .unwrap()
            .json()
            .await
            .unwrap();
        out.insert(part.into(), strip(&v));
    }
    Value::Object(out)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_job_killed_mid_run_resumes_with_exactly_the_planned_samples_and_the_same_results() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("crash.db");
    let client = reqwest::Client::new();
    let mut server = start_server(&db).await;
    let created: Value = client
        .post(format!("{}/v1/jobs", server.base))
        .json(&job())
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let id = created["id"].as_i64().unwrap();
    let mut kills = 0;
    // Kill at three points of progress; each time the samples stored so far must survive.
    for threshold in [5, 20, 35] {
        let start = Instant::now();
        let done_before_kill = loop {
            let j: Value = client
                .get(format!("{}/v1/jobs/{id}", server.base))
                .send()
                .await
                .unwrap()
                .json()
                .await
                .unwrap();
            let done = j["progress"]["samples_done"].as_i64().unwrap();
            if done >= threshold || j["status"] == "done" {
                break done;
            }
            assert!(
                start.elapsed() < Duration::from_secs(120),
                "no progress: {j}"
            );
            tokio::time::sleep(Duration::from_millis(10)).await;
        };
        if done_before_kill >= 60 {
            break;
        }
        server.child.kill().unwrap(); // SIGKILL
        server.child.wait().unwrap();
        kills += 1;
        server = start_server(&db).await;
        let j: Value = client
            .get(format!("{}/v1/jobs/{id}", server.base))
            .send()
            .await
            .unwrap()
            .json()
            .await
            .unwrap();
        assert!(
            j["progress"]["samples_done"].as_i64().unwrap() >= done_before_kill,
            "lost samples: {j}"
        );
    }
    assert!(
        kills >= 2,
        "the job finished before the kills; make it slower"
    );
    let start = Instant::now();
    loop {
        let j: Value = client
            .get(format!("{}/v1/jobs/{id}", server.base))
            .send()
            .await
            .unwrap()
            .json()
            .await
            .unwrap();
        if j["status"] == "done" {
            assert_eq!(j["progress"]["samples_done"], 60);
            break;
        }
        assert!(start.elapsed() < Duration::from_secs(180), "not done: {j}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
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
