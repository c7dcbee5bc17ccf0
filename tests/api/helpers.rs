//! Starting and stopping the real application for a test.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use serde_json::Value;
use sprung::app::App;
use sprung::config::Config;
use tempfile::TempDir;
use tokio::sync::oneshot;
use tokio::task::JoinHandle;

use crate::contract::{self, Answered, Violations};

pub struct TestApp {
    pub base: String,
    pub client: reqwest::Client,
    pub db_path: PathBuf,
    stop: Option<oneshot::Sender<()>>,
    handle: Option<JoinHandle<anyhow::Result<()>>>,
    /// Responses that broke openapi.yaml (`contract`); the test fails on drop if any.
    violations: Violations,
    /// What the server answered, by route and status (`statuses::check`, on drop).
    answered: Answered,
}

pub async fn spawn_on(db_path: PathBuf) -> TestApp {
    spawn_with(db_path, |_| {}).await
}

/// An app on `db_path` with the test defaults changed by `f`.
pub async fn spawn_with(db_path: PathBuf, f: impl FnOnce(&mut Config)) -> TestApp {
    spawn_wrapped(db_path, f, |r| r).await
}

/// [`spawn_with`] with the router wrapped by `wrap` inside the contract check.
pub async fn spawn_wrapped(
    db_path: PathBuf,
    f: impl FnOnce(&mut Config),
    wrap: impl FnOnce(axum::Router) -> axum::Router + Send + 'static,
) -> TestApp {
    let mut config = Config {
        workers: Some(2),
        ..Config::with("127.0.0.1:0", db_path.clone())
    };
    f(&mut config);
    let app = App::build(config).await.expect("build app");
    let base = format!("http://{}", app.local_addr());
    let (stop, rx) = oneshot::channel();
    let violations = Violations::default();
    let seen = violations.clone();
    let answered = Answered::default();
    let recorded = answered.clone();
    let handle = tokio::spawn(app.run_wrapped(
        move |r| contract::layer(wrap(r), seen, recorded),
        async {
            rx.await.ok();
        },
    ));
    TestApp {
        base,
        client: reqwest::Client::new(),
        db_path,
        stop: Some(stop),
        handle: Some(handle),
        violations,
        answered,
    }
}

/// A fresh app on a fresh database; keep the TempDir alive for the test's duration.
pub async fn spawn_app() -> (TestApp, TempDir) {
    let dir = tempfile::tempdir().unwrap();
    let app = spawn_on(dir.path().join("test.db")).await;
    (app, dir)
}

impl Drop for TestApp {
    fn drop(&mut self) {
        let seen = std::mem::take(&mut *self.violations.lock().unwrap());
        if !seen.is_empty() && !std::thread::panicking() {
            panic!(
                "{} responses broke openapi.yaml:\n{}",
                seen.len(),
                seen.join("\n")
            );
        }
        if !std::thread::panicking() {
            crate::statuses::check(&self.answered);
        }
    }
}

impl TestApp {
    /// The contract violations seen so far, cleared (for the test that provokes one).
    pub fn take_violations(&self) -> Vec<String> {
        std::mem::take(&mut *self.violations.lock().unwrap())
    }

    /// Graceful stop, as on SIGTERM.
    pub async fn stop(mut self) {
        if let Some(s) = self.stop.take() {
            let _ = s.send(());
        }
        if let Some(h) = self.handle.take() {
            h.await.unwrap().unwrap();
        }
    }

    pub fn url(&self, path: &str) -> String {
        format!("{}{}", self.base, path)
    }

    pub async fn get(&self, path: &str) -> (u16, Value) {
        let r = self.client.get(self.url(path)).send().await.unwrap();
        let status = r.status().as_u16();
        (status, r.json().await.unwrap_or(Value::Null))
    }

    pub async fn post_json(&self, path: &str, body: &Value) -> (u16, Value) {
        let r = self
            .client
            .post(self.url(path))
            .json(body)
            .send()
            .await
            .unwrap();
        let status = r.status().as_u16();
        (status, r.json().await.unwrap_or(Value::Null))
    }

    /// Polls a job until it reaches a final state.
    pub async fn wait_done(&self, id: i64, timeout: Duration) -> Value {
        let start = Instant::now();
        loop {
            let (s, job) = self.get(&format!("/v1/jobs/{id}")).await;
            assert_eq!(s, 200, "{job}");
            if ["done", "failed", "cancelled"].contains(&job["status"].as_str().unwrap()) {
                return job;
            }
            assert!(
                start.elapsed() < timeout,
                "job {id} not done after {timeout:?}: {job}"
            );
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    }
}

pub fn example_job() -> Value {
    serde_json::from_str(include_str!("../../examples/ev-cornering.json")).unwrap()
}

/// A job whose samples take tens of milliseconds each (50x finer time step than the paper).
pub fn slow_job(samples: u64, seed: u64) -> Value {
    serde_json::json!({
        "model": "ev-cornering",
        "vehicle": {"time_step_s": 2e-5},
        "plan": {"samples": samples, "seed": seed, "iterations": 2000},
        "surrogate": {"starts": 2}
    })
}

/// Everything except timestamps and ids, which must be identical between two runs with one seed.
pub fn strip_volatile(v: &Value) -> Value {
    match v {
        Value::Object(m) => Value::Object(
            m.iter()
                .filter(|(k, _)| !k.ends_with("_at") && *k != "job_id")
                .map(|(k, v)| (k.clone(), strip_volatile(v)))
                .collect(),
        ),
        Value::Array(a) => Value::Array(a.iter().map(strip_volatile).collect()),
        other => other.clone(),
    }
}

/// GET `base + path` as JSON.
pub async fn get_json(client: &reqwest::Client, base: &str, path: &str) -> Value {
    client
        .get(format!("{base}{path}"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap()
}

/// A job's samples, surrogates, recommendations and front without volatile fields.
pub async fn results(client: &reqwest::Client, base: &str, id: i64) -> Value {
    let mut out = serde_json::Map::new();
    for part in ["samples", "surrogates", "recommendations", "pareto"] {
        let r = client
            .get(format!("{base}/v1/jobs/{id}/{part}"))
            .send()
            .await
            .unwrap();
        assert_eq!(r.status().as_u16(), 200, "{part}");
        out.insert(part.into(), strip_volatile(&r.json().await.unwrap()));
    }
    Value::Object(out)
}

/// Polls a job until `done(job)` holds, failing after `timeout`.
pub async fn poll_job(
    client: &reqwest::Client,
    base: &str,
    id: i64,
    timeout: Duration,
    done: impl Fn(&Value) -> bool,
) -> Value {
    let start = Instant::now();
    loop {
        let j = get_json(client, base, &format!("/v1/jobs/{id}")).await;
        if done(&j) {
            return j;
        }
        assert!(
            start.elapsed() < timeout,
            "job {id} not there after {timeout:?}: {j}"
        );
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
}

/// Runs the `sprung` binary: (success, stdout trimmed, stderr).
pub fn run_cli(args: &[&str]) -> (bool, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_sprung"))
        .args(args)
        .env("RUST_LOG", "warn")
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).trim().to_string(),
        String::from_utf8_lossy(&out.stderr).to_string(),
    )
}

/// Submits a job body and returns its id.
pub async fn submit_job(client: &reqwest::Client, base: &str, body: &Value) -> i64 {
    let created: Value = client
        .post(format!("{base}/v1/jobs"))
        .json(body)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    created["id"]
        .as_i64()
        .unwrap_or_else(|| panic!("no job created: {created}"))
}
