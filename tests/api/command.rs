//! Simulator commands from the configuration file, run through the real server with the example
//! script `examples/simulators/quarter_car.py` (python3, standard library only).

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use serde_json::{Value, json};

use crate::helpers::{TestApp, run_cli, spawn_with};

fn script() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/simulators/quarter_car.py")
}

/// A configuration file registering the example script as `quarter-car` with these extra
/// environment variables (the script's test hooks), timeout and concurrency.
fn write_config(dir: &Path, env: &[(&str, String)], timeout_s: f64, concurrency: usize) -> PathBuf {
    let env_toml = env
        .iter()
        .map(|(k, v)| format!("{k} = {v:?}"))
        .collect::<Vec<_>>()
        .join(", ");
    let text = format!(
        r#"
[[simulator]]
name = "quarter-car"
command = ["python3", {script:?}]
timeout_s = {timeout_s}
concurrency = {concurrency}
env = {{ {env_toml} }}
parameters = [
  {{ name = "spring_stiffness_n_per_m", unit = "N/m", low = 15000, high = 40000, nominal = 25000 }},
  {{ name = "damping_n_s_per_m", unit = "N s/m", low = 1000, high = 4000 }},
]
responses = [
  {{ name = "sprung_acceleration_rms", unit = "m/s^2" }},
  {{ name = "suspension_travel_rms", unit = "m" }},
  {{ name = "tyre_load_rms", unit = "N" }},
]
[simulator.default_objectives]
handling = [{{ response = "tyre_load_rms", weight = 1, sense = "minimize" }}]
comfort = [{{ response = "sprung_acceleration_rms", weight = 1, sense = "minimize" }}]
"#,
        script = script().display().to_string()
    );
    let path = dir.join("sprung.toml");
    std::fs::write(&path, text).unwrap();
    path
}

async fn spawn_configured(dir: &Path, config: &Path, workers: usize) -> TestApp {
    let config = config.to_path_buf();
    spawn_with(dir.join("test.db"), move |c| {
        let mut n = c.clone().with_config_file(&config).expect("config file");
        n.workers = Some(workers);
        *c = n;
    })
    .await
}

async fn text(app: &TestApp, path: &str) -> String {
    app.client
        .get(app.url(path))
        .send()
        .await
        .unwrap()
        .text()
        .await
        .unwrap()
}

/// Whether a process is gone (or a zombie nobody reaps, which runs nothing).
fn dead(pid: u32) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        Err(_) => true,
        Ok(stat) => stat
            .rsplit(')')
            .next()
            .is_some_and(|rest| matches!(rest.trim_start().chars().next(), Some('Z' | 'X'))),
    }
}

fn child_pids(log: &Path) -> Vec<u32> {
    std::fs::read_dir(log)
        .unwrap()
        .filter_map(|e| {
            let e = e.unwrap();
            let name = e.file_name().into_string().unwrap();
            name.starts_with("child-").then(|| {
                let t = std::fs::read_to_string(e.path()).unwrap();
                t.split_whitespace().nth(1).unwrap().parse().unwrap()
            })
        })
        .collect()
}

/// The most runs in progress at one instant, from the script's `run-*` files (start, end).
fn max_overlap(log: &Path, timeout_s: f64) -> (usize, usize) {
    let mut events: Vec<(f64, i32)> = Vec::new();
    let mut runs = 0;
    for e in std::fs::read_dir(log).unwrap() {
        let e = e.unwrap();
        let name = e.file_name().to_string_lossy().to_string();
        if name.starts_with("hang-") {
            // A hanging run holds its slot from its start until it is killed at the timeout,
            // counted from the spawn, which is before the script's own start time by the
            // interpreter's start-up (up to seconds on a loaded machine). Counting only the
            // first half of the timeout under-counts its end, so it can only hide an overlap,
            // never invent one; the other runs still pass through the other slot meanwhile.
            let t = std::fs::read_to_string(e.path()).unwrap();
            let start: f64 = t.split_whitespace().nth(1).unwrap().parse().unwrap();
            events.push((start, 1));
            events.push((start + 0.5 * timeout_s, -1));
            continue;
        }
        if !name.starts_with("run-") {
            continue;
        }
        let t = std::fs::read_to_string(e.path()).unwrap();
        let v: Vec<f64> = t
            .split_whitespace()
            .skip(1)
            .map(|x| x.parse().unwrap())
            .collect();
        events.push((v[0], 1));
        events.push((v[1], -1));
        runs += 1;
    }
    // Ends before starts at equal times: touching intervals do not overlap.
    events.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let (mut now, mut most) = (0i32, 0i32);
    for (_, d) in events {
        now += d;
        most = most.max(now);
    }
    (most as usize, runs)
}

/// RMS responses of the linear quarter car from its frequency response: for road harmonics
/// A_k cos(w_k t + phi_k), orthogonal over the script's averaging window, the steady-state RMS
/// of a linear output y is sqrt(sum_k |H_y(j w_k)|^2 A_k^2 / 2). This is the closed form the
/// script's RK4 time integration must reproduce (masses and tyre rate from its header).
fn frequency_response_rms(ks: f64, cs: f64, freqs_hz: &[f64], amps_m: &[f64]) -> [f64; 3] {
    let (ms, mu, kt) = (300.0, 40.0, 200_000.0);
    let mut sums = [0.0; 3];
    for (f, a) in freqs_hz.iter().zip(amps_m) {
        let w = 2.0 * std::f64::consts::PI * f;
        // Complex arithmetic on (re, im) pairs, s = j w.
        let mul = |x: (f64, f64), y: (f64, f64)| (x.0 * y.0 - x.1 * y.1, x.0 * y.1 + x.1 * y.0);
        let div = |x: (f64, f64), y: (f64, f64)| {
            let d = y.0 * y.0 + y.1 * y.1;
            ((x.0 * y.0 + x.1 * y.1) / d, (x.1 * y.0 - x.0 * y.1) / d)
        };
        let link = (ks, cs * w); // c s + k
        let p = (ks - ms * w * w, cs * w); // m_s s^2 + c s + k
        let q = (ks + kt - mu * w * w, cs * w); // m_u s^2 + c s + k + k_t
        let pq = mul(p, q);
        let ll = mul(link, link);
        let det = (pq.0 - ll.0, pq.1 - ll.1);
        let zs = div((link.0 * kt, link.1 * kt), det); // Z_s / Z_r
        let zu = div((p.0 * kt, p.1 * kt), det); // Z_u / Z_r
        let acc = (-w * w * zs.0, -w * w * zs.1);
        let travel = (zs.0 - zu.0, zs.1 - zu.1);
        let tyre = (kt * (zu.0 - 1.0), kt * zu.1);
        for (k, h) in [acc, travel, tyre].into_iter().enumerate() {
            sums[k] += (h.0 * h.0 + h.1 * h.1) * a * a / 2.0;
        }
    }
    sums.map(f64::sqrt)
}

/// Checks every done sample's stored responses against the closed form and returns how many
/// were checked.
fn assert_closed_form(samples: &[Value]) -> usize {
    // Every stored response is the script's time integration, which must match the closed-form
    // frequency response within 1 % (RK4 at w dt <= 0.38 errs ~1e-4; the transient left after
    // the 5 s settling is below e^-8 of the start).
    let road = std::process::Command::new("python3")
        .arg(script())
        .arg("--describe-road")
        .output()
        .unwrap();
    let road: Value = serde_json::from_slice(&road.stdout).unwrap();
    let nums = |k: &str| -> Vec<f64> {
        road[k]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect()
    };
    let (freqs, amps) = (nums("frequencies_hz"), nums("amplitudes_m"));
    let mut checked = 0;
    for s in samples.iter().filter(|s| s["status"] == "done") {
        let ks = s["params"]["spring_stiffness_n_per_m"].as_f64().unwrap();
        let cs = s["params"]["damping_n_s_per_m"].as_f64().unwrap();
        let expected = frequency_response_rms(ks, cs, &freqs, &amps);
        for (k, name) in [
            "sprung_acceleration_rms",
            "suspension_travel_rms",
            "tyre_load_rms",
        ]
        .iter()
        .enumerate()
        {
            let got = s["responses"]
                .as_array()
                .unwrap()
                .iter()
                .find(|r| r["name"] == *name)
                .unwrap()["value"]
                .as_f64()
                .unwrap();
            let rel = (got - expected[k]).abs() / expected[k];
            assert!(
                rel < 0.01,
                "sample {}: {name} {got} vs {} ({rel})",
                s["index"],
                expected[k]
            );
        }
        checked += 1;
    }
    checked
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_job_on_the_example_script_finishes_with_a_timed_out_and_a_failed_sample() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("log");
    std::fs::create_dir(&log).unwrap();
    let config = write_config(
        dir.path(),
        &[
            ("QUARTER_CAR_SLEEP_SAMPLES", "2".into()),
            ("QUARTER_CAR_FAIL_SAMPLES", "5".into()),
            ("QUARTER_CAR_LOG_DIR", log.display().to_string()),
            ("QUARTER_CAR_EXTRA_S", "0.3".into()),
        ],
        // Long enough for a normal run on a loaded two-core machine (0.2 s of CPU each).
        15.0,
        2,
    );
    // Four workers against a limit of two processes: the limit, not the pool, must hold.
    let app = spawn_configured(dir.path(), &config, 4).await;

    let models = text(&app, "/v1/models").await;
    let listed: Value = serde_json::from_str(&models).unwrap();
    let qc = listed["models"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["name"] == "quarter-car")
        .expect("the configured simulator is listed");
    assert_eq!(qc["kind"], "command");
    assert_eq!(
        qc["parameters"][1]["nominal"], 2500.0,
        "default nominal: mid-range"
    );
    assert_eq!(listed["models"][0]["kind"], "builtin");

    let (s, job) = app
        .post_json(
            "/v1/jobs",
            &json!({"model": "quarter-car", "plan": {"samples": 12, "seed": 7, "iterations": 500}}),
        )
        .await;
    assert_eq!(s, 202, "{job}");
    let id = job["id"].as_i64().unwrap();
    let started = Instant::now();
    let job = app.wait_done(id, Duration::from_secs(180)).await;
    let elapsed = started.elapsed();
    assert_eq!(job["status"], "done", "{job}");
    assert_eq!(job["progress"]["samples_done"], 10, "{job}");
    assert_eq!(job["progress"]["samples_failed"], 2, "{job}");

    let (_, samples) = app.get(&format!("/v1/jobs/{id}/samples")).await;
    let samples = samples["samples"].as_array().unwrap().clone();
    let err = |i: usize| samples[i]["error"].as_str().unwrap_or("").to_string();
    assert_eq!(samples[2]["status"], "failed");
    assert!(err(2).starts_with("timed out after 15 s"), "{}", err(2));
    assert_eq!(samples[5]["status"], "failed");
    assert!(err(5).contains("exited with status 3"), "{}", err(5));
    assert!(
        err(5).contains("deliberate failure for sample 5"),
        "stderr tail: {}",
        err(5)
    );
    // The hanging run's own child died with its process group.
    let children = child_pids(&log);
    assert_eq!(children.len(), 1);
    assert!(
        dead(children[0]),
        "child {} of the timed-out run survived",
        children[0]
    );

    assert_eq!(assert_closed_form(&samples), 10);

    // Surrogates, recommendations and the front, from the ten successful samples.
    let (s, sur) = app.get(&format!("/v1/jobs/{id}/surrogates")).await;
    assert_eq!(s, 200, "{sur}");
    assert!(sur.to_string().contains("\"n_samples\":10"), "{sur}");
    let (s, recs) = app.get(&format!("/v1/jobs/{id}/recommendations")).await;
    assert_eq!(s, 200, "{recs}");
    let recs = recs["recommendations"].as_array().unwrap().clone();
    assert_eq!(recs.len(), 9, "the paper's nine ratios by default");
    for r in &recs {
        assert!(r["verification"].is_null());
        assert!(
            r["verification_note"]
                .as_str()
                .unwrap()
                .starts_with("simulator command")
        );
        let k = r["parameters"][0]["value"].as_f64().unwrap();
        assert!((15_000.0..=40_000.0).contains(&k), "{r}");
    }
    let (s, front) = app.get(&format!("/v1/jobs/{id}/pareto")).await;
    assert_eq!(s, 200, "{front}");
    assert!(!front["points"].as_array().unwrap().is_empty());

    // Concurrency: at most two runs at once, and two did overlap (four workers were asking;
    // the hanging run holds one slot for most of the 15 s, so the others overlap it).
    let (most, runs) = max_overlap(&log, 15.0);
    assert_eq!(runs, 10);
    assert!(most <= 2, "{most} runs overlapped with concurrency = 2");
    assert_eq!(
        most, 2,
        "the limit was never reached: runs did not run in parallel"
    );
    // 10 runs of >= 0.3 s two at a time plus the 15 s timeout: not serialised behind the hang.
    assert!(elapsed < Duration::from_secs(120), "{elapsed:?}");

    // The command line never reaches a client.
    let body = format!(
        "{models}{}{}{}",
        text(&app, &format!("/v1/jobs/{id}")).await,
        text(&app, &format!("/v1/jobs/{id}/samples")).await,
        text(&app, "/v1/models/quarter-car").await,
    );
    // Sample 5's reason quotes the script's own stderr, which names its hook: that is the
    // simulator speaking, so only the configured command line and paths are checked.
    for secret in ["quarter_car.py", "python3", dir.path().to_str().unwrap()] {
        assert!(!body.contains(secret), "'{secret}' shown to a client");
    }
    app.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cancelling_a_command_job_kills_its_running_processes() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("log");
    std::fs::create_dir(&log).unwrap();
    let all: Vec<String> = (0..6).map(|i| i.to_string()).collect();
    let config = write_config(
        dir.path(),
        &[
            ("QUARTER_CAR_SLEEP_SAMPLES", all.join(",")),
            ("QUARTER_CAR_LOG_DIR", log.display().to_string()),
        ],
        600.0,
        2,
    );
    let app = spawn_configured(dir.path(), &config, 2).await;
    let (s, job) = app
        .post_json(
            "/v1/jobs",
            &json!({"model": "quarter-car", "plan": {"samples": 6, "seed": 1, "iterations": 100}}),
        )
        .await;
    assert_eq!(s, 202, "{job}");
    let id = job["id"].as_i64().unwrap();
    let start = Instant::now();
    while child_pids(&log).len() < 2 {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the runs never started"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let (s, _) = app
        .post_json(&format!("/v1/jobs/{id}/cancel"), &json!({}))
        .await;
    assert!(s == 200 || s == 202, "{s}");
    let cancelled = Instant::now();
    let job = app.wait_done(id, Duration::from_secs(30)).await;
    assert_eq!(job["status"], "cancelled", "{job}");
    // Polled every 0.2 s: well before the 600 s timeout.
    assert!(
        cancelled.elapsed() < Duration::from_secs(10),
        "{:?}",
        cancelled.elapsed()
    );
    for pid in child_pids(&log) {
        assert!(dead(pid), "process {pid} survived the cancel");
    }
    let (_, samples) = app.get(&format!("/v1/jobs/{id}/samples")).await;
    for s in samples["samples"].as_array().unwrap() {
        assert_eq!(
            s["status"], "pending",
            "a killed run is not a failed sample: {s}"
        );
    }
    app.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn jobs_on_a_command_are_validated_against_its_configured_parameters() {
    let dir = tempfile::tempdir().unwrap();
    let config = write_config(dir.path(), &[], 30.0, 1);
    let app = spawn_configured(dir.path(), &config, 1).await;
    for (body, field) in [
        (
            json!({"model": "quarter-car", "parameters": [{"name": "mass_kg"}]}),
            "parameters[0].name",
        ),
        (
            json!({"model": "quarter-car", "parameters": [{"name": "damping_n_s_per_m", "low": 500, "high": 3000}]}),
            "parameters[0].low",
        ),
        (
            json!({"model": "quarter-car", "vehicle": {"x": 1}}),
            "vehicle",
        ),
        (json!({"model": "quarter-kar"}), "model"),
    ] {
        let (s, p) = app.post_json("/v1/jobs", &body).await;
        assert_eq!(s, 422, "{body}: {p}");
        assert_eq!(p["field"], field, "{p}");
    }
    let (s, p) = app
        .post_json("/v1/jobs", &json!({"model": "quarter-kar"}))
        .await;
    assert!(
        p["detail"].as_str().unwrap().contains("quarter-car"),
        "{s} {p}"
    );
    // A narrowed range and a pinned parameter are stored with the nominal of the other.
    let (s, job) = app
        .post_json(
            "/v1/jobs",
            &json!({"model": "quarter-car", "plan": {"samples": 3, "iterations": 10},
                     "parameters": [{"name": "damping_n_s_per_m", "low": 1500, "high": 2500}]}),
        )
        .await;
    assert_eq!(s, 202, "{job}");
    assert_eq!(job["request"]["fixed"]["spring_stiffness_n_per_m"], 25000.0);
    assert_eq!(job["request"]["simulator"]["kind"], "command");
    // Single runs are for built-in models: the refusal says so instead of "no model".
    let (s, p) = app
        .post_json("/v1/models/quarter-car/simulate", &json!({}))
        .await;
    assert_eq!(s, 404, "{p}");
    assert!(
        p["detail"].as_str().unwrap().contains("simulator command"),
        "{p}"
    );
    app.stop().await;
}

#[test]
fn the_server_refuses_to_start_with_a_bad_configuration_file_and_names_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.toml");
    std::fs::write(
        &path,
        "[[simulator]]\nname = \"q\"\ncommand = [\"python3\"]\ntimeout_s = -1\nparameters = [{ name = \"k\", unit = \"N/m\", low = 1, high = 2 }]\nresponses = [{ name = \"a\", unit = \"m\" }]\n",
    )
    .unwrap();
    let db = dir.path().join("x.db");
    let (ok, _, err) = run_cli(&[
        "serve",
        "--addr",
        "127.0.0.1:0",
        "--db",
        db.to_str().unwrap(),
        "--config",
        path.to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(err.contains("bad.toml"), "{err}");
    assert!(
        err.contains("simulator[0] 'q': timeout_s: -1 is outside"),
        "{err}"
    );
}

/// `sprung run` reads a job file as the server reads a body (regression: it skipped
/// `check_shapes`, so serde read a struct from an array): the same field and message as
/// the 422 of `POST /v1/jobs`.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sprung_run_refuses_what_the_server_refuses_with_the_same_field_and_message() {
    let body = serde_json::json!({"model": "ev-cornering", "plan": [12, 7]});
    let (app, _dir) = crate::helpers::spawn_app().await;
    let (status, problem) = app.post_json("/v1/jobs", &body).await;
    assert_eq!(status, 422, "{problem}");
    let expected = format!(
        "{}: {}",
        problem["field"].as_str().unwrap(),
        problem["detail"].as_str().unwrap()
    );
    app.stop().await;
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("job.json");
    std::fs::write(&file, body.to_string()).unwrap();
    let (ok, _, err) = run_cli(&["run", file.to_str().unwrap()]);
    assert!(!ok);
    assert!(
        err.contains(&format!("job.json: {expected}")),
        "{expected} / {err}"
    );
}

#[test]
fn sprung_run_takes_the_simulators_of_a_configuration_file() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let job = root.join("examples/quarter-car.json");
    let config = root.join("examples/sprung.toml");
    // Without the file the model is unknown, and the error says which models there are.
    let (ok, _, err) = run_cli(&["run", job.to_str().unwrap()]);
    assert!(!ok);
    assert!(err.contains("model: unknown model 'quarter-car'"), "{err}");
    assert!(err.contains("known: ev-cornering"), "{err}");
    // With it, the newcomer's example runs to the end: every sample the script's closed form,
    // a recommendation per ratio, the config's `[server]` limits applied.
    let dir = tempfile::tempdir().unwrap();
    let db_path = dir.path().join("run.db");
    let (ok, out, err) = run_cli(&[
        "run",
        job.to_str().unwrap(),
        "--config",
        config.to_str().unwrap(),
        "--db",
        db_path.to_str().unwrap(),
        "--json",
    ]);
    assert!(ok, "{err}");
    let out: Value = serde_json::from_str(&out).unwrap();
    let recs = out["recommendations"].as_array().unwrap();
    assert_eq!(recs.len(), 3, "{out}");
    let db = sprung::store::Db::open(&db_path).unwrap();
    let job_id = out["job"].as_i64().unwrap();
    let samples: Vec<Value> = db
        .samples(job_id, None)
        .unwrap()
        .iter()
        .map(|s| serde_json::to_value(s).unwrap())
        .collect();
    assert_eq!(assert_closed_form(&samples), 12);
    assert!(err.contains("12 samples"), "{err}");
}
