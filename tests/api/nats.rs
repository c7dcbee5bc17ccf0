//! Samples evaluated by `sprung worker` processes over NATS JetStream: each test starts its own
//! nats-server (2.9 from Debian: `-js -sd TMP -p PORT -a 127.0.0.1`), a real `sprung serve
//! --nats` process and worker processes, and injects one fault. The simulator is a python3
//! script whose responses are a known function of the parameters and which logs every run
//! (job, sample, pid), so redeliveries and duplicates are counted, not guessed.
//!
//! nats-server is found through SPRUNG_TEST_NATS_SERVER or PATH. Without it the tests skip
//! with a message, except under CI (`CI` set) or when SPRUNG_TEST_NATS_SERVER is set (as .ci/run
//! does, to the installed binary or to nothing), where they fail.

use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::{Value, json};

use crate::helpers::{get_json, poll_job, results, spawn_with, submit_job};

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// The nats-server binary, or `None` (after saying why) when the test should be skipped.
fn nats_server_bin() -> Option<PathBuf> {
    let given = std::env::var_os("SPRUNG_TEST_NATS_SERVER");
    let required = given.is_some() || std::env::var_os("CI").is_some();
    let found = given
        .filter(|p| !p.is_empty())
        .map(PathBuf::from)
        .or_else(|| {
            let path = std::env::var_os("PATH").unwrap_or_default();
            std::env::split_paths(&path)
                .chain([PathBuf::from("/usr/sbin"), PathBuf::from("/usr/bin")])
                .map(|d| d.join("nats-server"))
                .find(|p| p.is_file())
        })
        .filter(|p| p.is_file());
    if found.is_none() {
        assert!(
            !required,
            "nats-server is required in CI and whenever SPRUNG_TEST_NATS_SERVER is set (.ci/run installs it: apt-get install -y nats-server)"
        );
        eprintln!(
            "skipping: nats-server not found (apt-get install nats-server, or set SPRUNG_TEST_NATS_SERVER)"
        );
    }
    found
}

/// A process killed (with its process group) when dropped.
struct Proc(Child);

impl Drop for Proc {
    fn drop(&mut self) {
        kill_group(&self.0);
        let _ = self.0.wait();
    }
}

fn kill_group(c: &Child) {
    let _ = Command::new("kill")
        .args(["-KILL", "--", &format!("-{}", c.id())])
        .stderr(Stdio::null())
        .status();
}

fn alive(pid: u32) -> bool {
    // A zombie (exited, not yet reaped by its parent) counts as ended.
    std::fs::read_to_string(format!("/proc/{pid}/stat"))
        .map(|s| {
            !s.rsplit(')')
                .next()
                .unwrap_or("")
                .trim_start()
                .starts_with('Z')
        })
        .unwrap_or(false)
}

struct Nats {
    bin: PathBuf,
    /// The address it listens on (loopback, or a bridge's address for the namespaced workers).
    host: String,
    port: u16,
    store: PathBuf,
    proc: Option<Proc>,
}

impl Nats {
    fn start(bin: PathBuf, dir: &Path) -> Self {
        Self::start_on(bin, dir, "127.0.0.1")
    }

    fn start_on(bin: PathBuf, dir: &Path, host: &str) -> Self {
        let mut n = Nats {
            bin,
            host: host.into(),
            port: free_port(),
            store: dir.join("jetstream"),
            proc: None,
        };
        n.spawn();
        n
    }

    fn url(&self) -> String {
        format!("nats://{}:{}", self.host, self.port)
    }

    fn spawn(&mut self) {
        let child = Command::new(&self.bin)
            .args(["-js", "-sd"])
            .arg(&self.store)
            .args(["-p", &self.port.to_string(), "-a", &self.host])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .process_group(0)
            .spawn()
            .expect("start nats-server");
        let t = Instant::now();
        while std::net::TcpStream::connect((self.host.as_str(), self.port)).is_err() {
            assert!(
                t.elapsed() < Duration::from_secs(10),
                "nats-server did not start"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
        self.proc = Some(Proc(child));
    }

    /// SIGKILL, then a new server on the same port and store.
    fn restart(&mut self) {
        self.proc = None;
        std::thread::sleep(Duration::from_millis(500));
        self.spawn();
    }
}

/// The test simulator: responses a = (x - 0.3)² + y, b = (y - 0.6)² + x (as products); every run appends
/// "job sample pid" to RUNLOG, then sleeps SLEEP_S. GARBAGE=1 prints garbage instead of JSON;
/// CRASH_SAMPLE=i kills the worker that runs sample i (as a dying machine would). HOLD_SAMPLE=i
/// holds the first run of sample i for HOLD_S seconds, after writing "worker-pid host-name" to
/// HOLD_FILE: while that file names it, a worker is provably mid-task, which a fault test
/// needs (later runs of sample i find the file and go on as any other).
const SIMULATOR: &str = r#"
import json, os, socket, sys, time
d = json.load(sys.stdin)
with open(os.environ["RUNLOG"], "a") as f:
    f.write("%d %d %d\n" % (d["job"], d["sample"], os.getpid()))
if os.environ.get("CRASH_SAMPLE") == str(d["sample"]):
    os.kill(os.getppid(), 9)
    sys.exit(1)
hold = os.environ.get("HOLD_FILE", "")
if os.environ.get("HOLD_SAMPLE") == str(d["sample"]) and not os.path.exists(hold):
    with open(hold + ".tmp", "w") as f:
        f.write("%d %s\n" % (os.getppid(), socket.gethostname()))
    os.rename(hold + ".tmp", hold)
    time.sleep(float(os.environ["HOLD_S"]))
time.sleep(float(os.environ.get("SLEEP_S", "0")))
if os.environ.get("GARBAGE"):
    print("Segmentation fault (core dumped) -- garbage, not JSON")
    sys.exit(0)
x, y = d["parameters"]["x"], d["parameters"]["y"]
print(json.dumps({"responses": {"a": (x - 0.3) * (x - 0.3) + y, "b": (y - 0.6) * (y - 0.6) + x}}))
"#;

struct Setup {
    dir: tempfile::TempDir,
    runlog: PathBuf,
    hold: PathBuf,
}

impl Setup {
    fn new() -> Self {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("sim.py"), SIMULATOR).unwrap();
        let runlog = dir.path().join("runs.log");
        std::fs::write(&runlog, "").unwrap();
        let hold = dir.path().join("held");
        Setup { dir, runlog, hold }
    }

    /// A configuration file with the `sim` simulator (its extra environment `env`), the NATS
    /// settings of the fault tests, and nothing else.
    fn config(&self, name: &str, env: &str, with_sim: bool) -> PathBuf {
        let sim = if with_sim {
            format!(
                r#"
[[simulator]]
name = "sim"
command = ["python3", "sim.py"]
timeout_s = 60
concurrency = 4
env = {{ RUNLOG = "{}", HOLD_FILE = "{}"{env} }}
parameters = [
  {{ name = "x", unit = "1", low = 0, high = 1 }},
  {{ name = "y", unit = "1", low = 0, high = 1 }},
]
responses = [{{ name = "a", unit = "1" }}, {{ name = "b", unit = "1" }}]
default_objectives = {{ handling = [{{ response = "a", weight = 1, sense = "minimize" }}], comfort = [{{ response = "b", weight = 1, sense = "minimize" }}] }}
"#,
                self.runlog.display(),
                self.hold.display()
            )
        } else {
            String::new()
        };
        let path = self.dir.path().join(format!("{name}.toml"));
        std::fs::write(
            &path,
            format!("[nats]\nack_wait_s = 2\nmax_deliver = 3\n{sim}"),
        )
        .unwrap();
        path
    }

    /// The (worker pid, host name) holding HOLD_SAMPLE's first run, once it has started.
    async fn held(&self) -> (u32, String) {
        let t = Instant::now();
        loop {
            if let Ok(text) = std::fs::read_to_string(&self.hold) {
                let (pid, host) = text.trim().split_once(' ').unwrap();
                return (pid.parse().unwrap(), host.to_string());
            }
            assert!(
                t.elapsed() < Duration::from_secs(30),
                "the held sample never started"
            );
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    }

    /// (job, sample, pid) of every run so far.
    fn runs(&self) -> Vec<(i64, i64, u32)> {
        std::fs::read_to_string(&self.runlog)
            .unwrap()
            .lines()
            .filter_map(|l| {
                let v: Vec<&str> = l.split(' ').collect();
                Some((
                    v.first()?.parse().ok()?,
                    v.get(1)?.parse().ok()?,
                    v.get(2)?.parse().ok()?,
                ))
            })
            .collect()
    }
}

struct Server {
    proc: Proc,
    base: String,
}

async fn start_server(db: &Path, nats: &str, config: &Path) -> Server {
    let client = reqwest::Client::new();
    for _ in 0..5 {
        let port = free_port();
        let child = Command::new(env!("CARGO_BIN_EXE_sprung"))
            .args(["serve", "--addr", &format!("127.0.0.1:{port}"), "--db"])
            .arg(db)
            .args(["--nats", nats, "--config"])
            .arg(config)
            .env("RUST_LOG", "warn")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .process_group(0)
            .spawn()
            .expect("start sprung");
        let mut server = Server {
            proc: Proc(child),
            base: format!("http://127.0.0.1:{port}"),
        };
        let t = Instant::now();
        while t.elapsed() < Duration::from_secs(20) {
            if let Ok(r) = client.get(format!("{}/healthz", server.base)).send().await
                && r.status().is_success()
            {
                return server;
            }
            if server.proc.0.try_wait().unwrap().is_some() {
                break;
            }
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    }
    panic!("sprung serve --nats did not start");
}

fn start_worker(nats: &str, config: &Path, name: &str) -> Proc {
    start_worker_with(
        Command::new(env!("CARGO_BIN_EXE_sprung")),
        nats,
        config,
        name,
    )
}

/// `sprung worker` run by `cmd` (the binary itself, or a wrapper that execs it).
fn start_worker_with(mut cmd: Command, nats: &str, config: &Path, name: &str) -> Proc {
    Proc(
        cmd.args(["worker", "--nats", nats, "--name", name, "--config"])
            .arg(config)
            .env("RUST_LOG", "warn")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .process_group(0)
            .spawn()
            .expect("start sprung worker"),
    )
}

/// Waits until the server lists these workers as connected.
async fn wait_workers(base: &str, names: &[&str]) {
    let client = reqwest::Client::new();
    let t = Instant::now();
    loop {
        let w = get_json(&client, base, "/v1/workers").await;
        let ids: Vec<&str> = w["workers"]
            .as_array()
            .unwrap()
            .iter()
            .filter_map(|x| x["id"].as_str())
            .collect();
        if names.iter().all(|n| ids.contains(n)) {
            return;
        }
        assert!(
            t.elapsed() < Duration::from_secs(20),
            "workers {names:?} not connected: {w}"
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

fn sim_job(samples: u64) -> Value {
    json!({
        "model": "sim",
        "plan": {"samples": samples, "seed": 11, "iterations": 200},
        "surrogate": {"starts": 2},
        "ratios": [{"handling": 0.5, "comfort": 0.5}]
    })
}

/// Every sample done exactly once: the indices 0..n, each with its two responses equal to the
/// simulator's formula at its parameters.
fn assert_stored_once(samples: &Value, n: usize) {
    let s = samples["samples"].as_array().unwrap();
    assert_eq!(
        s.iter()
            .map(|x| x["index"].as_i64().unwrap())
            .collect::<Vec<_>>(),
        (0..n as i64).collect::<Vec<_>>()
    );
    for x in s {
        assert_eq!(x["status"], "done", "{x}");
        let r = x["responses"].as_array().unwrap();
        assert_eq!(r.len(), 2, "{x}");
        let (px, py) = (
            x["params"]["x"].as_f64().unwrap(),
            x["params"]["y"].as_f64().unwrap(),
        );
        // The script's formula; 1e-14 relative: serde_json's default parser (reading the
        // script's output, and these parameters) may be one ulp off.
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-14 * b.abs().max(1.0);
        assert!(
            close(
                r[0]["value"].as_f64().unwrap(),
                (px - 0.3) * (px - 0.3) + py
            ),
            "{x}"
        );
        assert!(
            close(
                r[1]["value"].as_f64().unwrap(),
                (py - 0.6) * (py - 0.6) + px
            ),
            "{x}"
        );
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_worker_killed_mid_sample_loses_nothing_and_the_results_equal_an_in_process_run() {
    let Some(bin) = nats_server_bin() else { return };
    let s = Setup::new();
    let nats = Nats::start(bin, s.dir.path());
    // Sample 4's first run holds its worker until the test kills it.
    let cfg = s.config(
        "slow",
        ", SLEEP_S = \"0.2\", HOLD_SAMPLE = \"4\", HOLD_S = \"60\"",
        true,
    );
    let server = start_server(&s.dir.path().join("db.sqlite"), &nats.url(), &cfg).await;
    let mut workers: Vec<Option<Proc>> = ["w1", "w2", "w3"]
        .iter()
        .map(|n| Some(start_worker(&nats.url(), &cfg, n)))
        .collect();
    wait_workers(&server.base, &["w1", "w2", "w3"]).await;
    let client = reqwest::Client::new();
    let id = submit_job(&client, &server.base, &sim_job(12)).await;
    // Kill the worker that is running sample 4 (its simulator is still sleeping).
    let (pid, _) = s.held().await;
    let k = workers
        .iter()
        .position(|w| w.as_ref().is_some_and(|w| w.0.id() == pid))
        .expect("the held sample's worker is one of ours");
    let killed = workers[k].take().unwrap();
    drop(killed); // SIGKILL to the worker and its simulator
    let j = poll_job(&client, &server.base, id, Duration::from_secs(60), |j| {
        j["status"] != "running" && j["status"] != "queued" && j["status"] != "fitting"
    })
    .await;
    assert_eq!(j["status"], "done", "{j}");
    let got = results(&client, &server.base, id).await;
    assert_stored_once(&got["samples"], 12);
    // The killed sample ran twice (redelivered after the ack wait).
    let runs = s.runs();
    let runs_of_4 = runs.iter().filter(|r| r.1 == 4).count();
    assert_eq!(runs_of_4, 2, "sample 4 not redelivered once: {runs:?}");
    let w = get_json(&client, &server.base, "/v1/workers").await;
    assert_eq!(w["results_stored"], 12, "{w}");

    // The same job in-process (no NATS), same seed: same samples and recommendations.
    let dir2 = tempfile::tempdir().unwrap();
    let plain = s.config("plain", ", SLEEP_S = \"0\"", true);
    let app = spawn_with(dir2.path().join("p.db"), |c| {
        let file = sprung::config::load_file(&plain).unwrap();
        c.apply_file(file, &|_| false);
    })
    .await;
    let (_, j2) = app.post_json("/v1/jobs", &sim_job(12)).await;
    let id2 = j2["id"].as_i64().unwrap();
    assert_eq!(
        app.wait_done(id2, Duration::from_secs(60)).await["status"],
        "done"
    );
    let clean = results(&app.client, &app.base, id2).await;
    assert_eq!(got["samples"], clean["samples"]);
    assert_eq!(got["recommendations"], clean["recommendations"]);
    app.stop().await;
    drop(workers);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_sample_past_the_delivery_limit_fails_with_the_reason() {
    let Some(bin) = nats_server_bin() else { return };
    let s = Setup::new();
    let nats = Nats::start(bin, s.dir.path());
    // Sample 2 kills every worker that runs it; max_deliver is 3.
    let cfg = s.config("crash", ", CRASH_SAMPLE = \"2\"", true);
    let server = start_server(&s.dir.path().join("db.sqlite"), &nats.url(), &cfg).await;
    let names = ["c1", "c2", "c3", "c4"];
    let mut workers: Vec<Proc> = names
        .iter()
        .map(|n| start_worker(&nats.url(), &cfg, n))
        .collect();
    wait_workers(&server.base, &names).await;
    let client = reqwest::Client::new();
    let id = submit_job(&client, &server.base, &sim_job(6)).await;
    let j = poll_job(&client, &server.base, id, Duration::from_secs(60), |j| {
        j["status"] == "done" || j["status"] == "failed"
    })
    .await;
    let samples = get_json(&client, &server.base, &format!("/v1/jobs/{id}/samples")).await;
    let failed: Vec<&Value> = samples["samples"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|x| x["status"] == "failed")
        .collect();
    assert_eq!(failed.len(), 1, "{samples}");
    assert_eq!(failed[0]["index"], 2);
    let why = failed[0]["error"].as_str().unwrap();
    assert!(
        why.starts_with("no worker finished this sample: it was delivered 3 times"),
        "{why}"
    );
    assert!(why.contains("ack wait of 2 s"), "{why}");
    // Exactly three workers died on it and it ran three times.
    let runs_of_2 = s.runs().iter().filter(|r| r.1 == 2).count();
    assert_eq!(runs_of_2, 3);
    let dead = workers
        .iter_mut()
        .map(|w| w.0.try_wait().unwrap().is_some())
        .filter(|d| *d)
        .count();
    assert_eq!(dead, 3);
    assert_eq!(j["progress"]["samples_done"], 5, "{j}");
    assert_eq!(j["status"], "done", "{j}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_nats_server_restarted_mid_job_loses_nothing() {
    let Some(bin) = nats_server_bin() else { return };
    let s = Setup::new();
    let mut nats = Nats::start(bin, s.dir.path());
    let cfg = s.config("slow", ", SLEEP_S = \"0.2\"", true);
    let server = start_server(&s.dir.path().join("db.sqlite"), &nats.url(), &cfg).await;
    let names = ["n1", "n2", "n3"];
    let _workers: Vec<Proc> = names
        .iter()
        .map(|n| start_worker(&nats.url(), &cfg, n))
        .collect();
    wait_workers(&server.base, &names).await;
    let client = reqwest::Client::new();
    let id = submit_job(&client, &server.base, &sim_job(24)).await;
    poll_job(&client, &server.base, id, Duration::from_secs(30), |j| {
        j["progress"]["samples_done"].as_i64().unwrap() >= 4
    })
    .await;
    nats.restart(); // SIGKILL mid-job
    let j = poll_job(&client, &server.base, id, Duration::from_secs(60), |j| {
        j["status"] == "done" || j["status"] == "failed"
    })
    .await;
    assert_eq!(j["status"], "done", "{j}");
    let got = results(&client, &server.base, id).await;
    assert_stored_once(&got["samples"], 24);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_sprung_server_killed_mid_job_resumes_without_duplicates() {
    let Some(bin) = nats_server_bin() else { return };
    let s = Setup::new();
    let nats = Nats::start(bin, s.dir.path());
    let cfg = s.config("slow", ", SLEEP_S = \"0.2\"", true);
    let db = s.dir.path().join("db.sqlite");
    let server = start_server(&db, &nats.url(), &cfg).await;
    let names = ["s1", "s2", "s3"];
    let _workers: Vec<Proc> = names
        .iter()
        .map(|n| start_worker(&nats.url(), &cfg, n))
        .collect();
    wait_workers(&server.base, &names).await;
    let client = reqwest::Client::new();
    let id = submit_job(&client, &server.base, &sim_job(24)).await;
    poll_job(&client, &server.base, id, Duration::from_secs(30), |j| {
        j["progress"]["samples_done"].as_i64().unwrap() >= 4
    })
    .await;
    drop(server); // SIGKILL; the workers go on, their results wait in the result stream
    tokio::time::sleep(Duration::from_millis(800)).await;
    let server = start_server(&db, &nats.url(), &cfg).await;
    let j = poll_job(&client, &server.base, id, Duration::from_secs(60), |j| {
        j["status"] == "done" || j["status"] == "failed"
    })
    .await;
    assert_eq!(j["status"], "done", "{j}");
    let got = results(&client, &server.base, id).await;
    assert_stored_once(&got["samples"], 24);
    // The resumed server published only the samples without a task: nothing ran twice.
    let runs = s.runs();
    let mut seen = std::collections::HashSet::new();
    let twice: Vec<_> = runs.iter().filter(|r| !seen.insert(r.1)).collect();
    assert!(twice.is_empty(), "samples run twice: {twice:?}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_worker_printing_garbage_fails_its_samples_with_the_reason() {
    let Some(bin) = nats_server_bin() else { return };
    let s = Setup::new();
    let nats = Nats::start(bin, s.dir.path());
    let good = s.config("good", ", SLEEP_S = \"0.2\"", true);
    let bad = s.config("bad", ", SLEEP_S = \"0.2\", GARBAGE = \"1\"", true);
    let server = start_server(&s.dir.path().join("db.sqlite"), &nats.url(), &good).await;
    let _w = [
        start_worker(&nats.url(), &good, "good"),
        start_worker(&nats.url(), &bad, "garbage"),
    ];
    wait_workers(&server.base, &["good", "garbage"]).await;
    let client = reqwest::Client::new();
    let id = submit_job(&client, &server.base, &sim_job(10)).await;
    poll_job(&client, &server.base, id, Duration::from_secs(60), |j| {
        j["progress"]["samples_pending"] == 0
    })
    .await;
    let samples = get_json(&client, &server.base, &format!("/v1/jobs/{id}/samples")).await;
    let list = samples["samples"].as_array().unwrap();
    let failed: Vec<&Value> = list.iter().filter(|x| x["status"] == "failed").collect();
    assert!(
        !failed.is_empty(),
        "the garbage worker took no sample: {samples}"
    );
    for f in &failed {
        let why = f["error"].as_str().unwrap();
        assert!(
            why.starts_with("worker garbage: unreadable simulator output: output is not JSON"),
            "{why}"
        );
        assert!(why.contains("Segmentation fault"), "{why}");
    }
    assert_eq!(list.len(), 10);
    assert!(
        list.iter()
            .all(|x| x["status"] == "failed" || x["status"] == "done")
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_worker_without_the_simulator_never_takes_its_tasks() {
    let Some(bin) = nats_server_bin() else { return };
    let s = Setup::new();
    let nats = Nats::start(bin, s.dir.path());
    let with = s.config("with", "", true);
    let without = s.config("without", "", false);
    let server = start_server(&s.dir.path().join("db.sqlite"), &nats.url(), &with).await;
    let _other = start_worker(&nats.url(), &without, "builtin-only");
    wait_workers(&server.base, &["builtin-only"]).await;
    let client = reqwest::Client::new();
    let id = submit_job(&client, &server.base, &sim_job(6)).await;
    // Only the worker without the simulator is connected: nothing is taken.
    tokio::time::sleep(Duration::from_secs(2)).await;
    let j = get_json(&client, &server.base, &format!("/v1/jobs/{id}")).await;
    assert_eq!(j["progress"]["samples_done"], 0, "{j}");
    let w = get_json(&client, &server.base, "/v1/workers").await;
    let sim_queue = w["queue"]["by_model"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["model"] == "sim")
        .unwrap()
        .clone();
    assert_eq!(sim_queue["pending"], 6, "{w}");
    let _sim = start_worker(&nats.url(), &with, "with-sim");
    let j = poll_job(&client, &server.base, id, Duration::from_secs(60), |j| {
        j["status"] == "done"
    })
    .await;
    assert_eq!(j["progress"]["samples_done"], 6);
    let w = get_json(&client, &server.base, "/v1/workers").await;
    let done_by = |name: &str| {
        w["workers"]
            .as_array()
            .unwrap()
            .iter()
            .find(|x| x["id"] == name)
            .map(|x| x["tasks_done"].as_i64().unwrap())
    };
    assert_eq!(done_by("builtin-only"), Some(0), "{w}");
    assert_eq!(done_by("with-sim"), Some(6), "{w}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_cancel_ends_the_simulator_processes_on_the_workers() {
    let Some(bin) = nats_server_bin() else { return };
    let s = Setup::new();
    let nats = Nats::start(bin, s.dir.path());
    let cfg = s.config("long", ", SLEEP_S = \"60\"", true);
    let server = start_server(&s.dir.path().join("db.sqlite"), &nats.url(), &cfg).await;
    let names = ["k1", "k2", "k3"];
    let _workers: Vec<Proc> = names
        .iter()
        .map(|n| start_worker(&nats.url(), &cfg, n))
        .collect();
    wait_workers(&server.base, &names).await;
    let client = reqwest::Client::new();
    let id = submit_job(&client, &server.base, &sim_job(9)).await;
    let t = Instant::now();
    while s.runs().len() < 3 {
        assert!(
            t.elapsed() < Duration::from_secs(20),
            "runs: {:?}",
            s.runs()
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let j = get_json(&client, &server.base, &format!("/v1/jobs/{id}")).await;
    assert_eq!(j["progress"]["samples_in_flight"], 3, "{j}");
    let pids: Vec<u32> = s.runs().iter().map(|r| r.2).collect();
    assert!(pids.iter().all(|p| alive(*p)));
    let r = client
        .post(format!("{}/v1/jobs/{id}/cancel", server.base))
        .send()
        .await
        .unwrap();
    assert!(r.status().is_success());
    let t = Instant::now();
    while pids.iter().any(|p| alive(*p)) {
        assert!(
            t.elapsed() < Duration::from_secs(10),
            "simulators still running after the cancel"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let j = poll_job(&client, &server.base, id, Duration::from_secs(10), |j| {
        j["status"] == "cancelled"
    })
    .await;
    assert_eq!(j["status"], "cancelled");
    // The queued tasks were purged: no worker starts another of the job's samples.
    tokio::time::sleep(Duration::from_secs(1)).await;
    assert_eq!(s.runs().len(), 3, "{:?}", s.runs());
}

/// Regression (issue 13): a worker ignored SIGTERM while NATS was unreachable. Now it ends
/// promptly whether NATS went away mid-run (its simulator killed, the task left to the ack
/// wait) or was never there.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_worker_stops_on_sigterm_while_nats_is_unreachable() {
    let Some(bin) = nats_server_bin() else { return };
    let s = Setup::new();
    let mut nats = Nats::start(bin, s.dir.path());
    let cfg = s.config("long", ", SLEEP_S = \"60\"", true);
    let server = start_server(&s.dir.path().join("db.sqlite"), &nats.url(), &cfg).await;
    let mut worker = start_worker(&nats.url(), &cfg, "t1");
    wait_workers(&server.base, &["t1"]).await;
    let client = reqwest::Client::new();
    submit_job(&client, &server.base, &sim_job(3)).await;
    let t = Instant::now();
    while s.runs().is_empty() {
        assert!(t.elapsed() < Duration::from_secs(20), "no run started");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let simulator = s.runs()[0].2;
    nats.proc = None; // SIGKILL: NATS unreachable from here on
    tokio::time::sleep(Duration::from_millis(300)).await;
    assert_stops_on_sigterm(&mut worker, "mid-run").await;
    assert!(!alive(simulator), "the simulator outlived its worker");

    // A worker whose NATS is not there at all.
    let nowhere = format!("nats://127.0.0.1:{}", free_port());
    let mut lonely = start_worker(&nowhere, &cfg, "t2");
    tokio::time::sleep(Duration::from_millis(1500)).await;
    assert!(
        lonely.0.try_wait().unwrap().is_none(),
        "a worker without NATS should wait for it, not exit"
    );
    assert_stops_on_sigterm(&mut lonely, "never connected").await;
}

/// SIGTERM, then the worker must exit with success within 5 s (its shutdown grace is 10 s, but
/// with NATS away nothing is left to wait for: the simulator is killed at once and the result
/// never computed).
async fn assert_stops_on_sigterm(w: &mut Proc, when: &str) {
    let pid = w.0.id();
    let sent = Command::new("kill")
        .args(["-TERM", &pid.to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    let t = Instant::now();
    loop {
        if let Some(status) = w.0.try_wait().unwrap() {
            assert!(status.success(), "{when}: worker exited with {status}");
            return;
        }
        assert!(
            t.elapsed() < Duration::from_secs(5),
            "{when}: the worker ignored SIGTERM for 5 s"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

/// Separate hosts on one machine: each worker in its own network namespace (and host name, a
/// UTS namespace), joined by a veth pair to a bridge in the test's namespace, where nats-server
/// listens on the bridge's address. A worker reaches NATS only through its veth, so setting
/// that link down partitions it from the rest while its process goes on. Needs root and
/// iproute2's `ip` (as on the CI machine); `None`, with the reason, otherwise.
struct Hosts {
    /// Subnet number: 10.213.<k>.0/24, the bridge is .1, host i is .(10 + i).
    k: u32,
    n: usize,
}

impl Hosts {
    fn create(n: usize) -> Option<Self> {
        let k = 20 + std::process::id() % 200;
        let h = Hosts { k, n };
        let mut steps: Vec<Vec<String>> = vec![
            h.ip(&format!("link add {} type bridge", h.bridge())),
            h.ip(&format!("addr add 10.213.{k}.1/24 dev {}", h.bridge())),
            h.ip(&format!("link set {} up", h.bridge())),
        ];
        for i in 0..n {
            let (ns, outer, inner) = (h.ns(i), h.outer(i), format!("spw{k}x{i}"));
            steps.push(h.ip(&format!("netns add {ns}")));
            steps.push(h.ip(&format!("link add {outer} type veth peer name {inner}")));
            steps.push(h.ip(&format!("link set {inner} netns {ns}")));
            steps.push(h.ip(&format!("link set {outer} master {}", h.bridge())));
            steps.push(h.ip(&format!("link set {outer} up")));
            for cmd in [
                format!("addr add 10.213.{k}.{}/24 dev {inner}", 10 + i),
                format!("link set {inner} up"),
                "link set lo up".to_string(),
            ] {
                let mut v = h.ip(&format!("netns exec {ns} ip"));
                v.extend(cmd.split(' ').map(String::from));
                steps.push(v);
            }
        }
        for step in steps {
            let out = Command::new(&step[0]).args(&step[1..]).output();
            match out {
                Ok(o) if o.status.success() => {}
                Ok(o) => {
                    eprintln!(
                        "skipping: cannot set up network namespaces ({}: {})",
                        step.join(" "),
                        String::from_utf8_lossy(&o.stderr).trim()
                    );
                    return None; // `h` is dropped: whatever was created is removed
                }
                Err(e) => {
                    eprintln!("skipping: cannot run `ip` ({e})");
                    return None;
                }
            }
        }
        Some(h)
    }

    fn ip(&self, args: &str) -> Vec<String> {
        std::iter::once("ip".to_string())
            .chain(args.split(' ').map(String::from))
            .collect()
    }

    fn bridge(&self) -> String {
        format!("spb{}", self.k)
    }

    fn ns(&self, i: usize) -> String {
        format!("sprung-{}-{i}", self.k)
    }

    /// The host side of host i's veth pair.
    fn outer(&self, i: usize) -> String {
        format!("sph{}x{i}", self.k)
    }

    fn nats_host(&self) -> String {
        format!("10.213.{}.1", self.k)
    }

    /// A command running the sprung binary on host i, named `host-i`.
    fn sprung_on(&self, i: usize) -> Command {
        let mut c = Command::new("ip");
        c.args(["netns", "exec", &self.ns(i), "unshare", "--uts", "sh", "-c"])
            .arg(format!(
                "echo host-{i} > /proc/sys/kernel/hostname && exec \"$0\" \"$@\""
            ))
            .arg(env!("CARGO_BIN_EXE_sprung"));
        c
    }

    /// Cuts host i off the network (or joins it again).
    fn link(&self, i: usize, up: bool) {
        let st = Command::new("ip")
            .args([
                "link",
                "set",
                &self.outer(i),
                if up { "up" } else { "down" },
            ])
            .status()
            .unwrap();
        assert!(st.success());
    }
}

impl Drop for Hosts {
    fn drop(&mut self) {
        // Deleting a namespace deletes its end of the veth pair, and with it the other end.
        for i in 0..self.n {
            let _ = Command::new("ip")
                .args(["netns", "del", &self.ns(i)])
                .stderr(Stdio::null())
                .status();
        }
        let _ = Command::new("ip")
            .args(["link", "del", &self.bridge()])
            .stderr(Stdio::null())
            .status();
    }
}

/// Three workers as three hosts (own network namespace and host name, NATS reached over veth).
/// One is cut off the network mid-sample: its in-progress acknowledgements stop reaching NATS, so
/// after the ack wait its task goes to another host; every sample is stored exactly once, and
/// when the link comes back the cut-off worker reports its late result, which changes nothing
/// (JetStream drops it by its message id, the result of that sample being in the stream
/// already, or the server drops it as a duplicate).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn workers_on_separate_hosts_survive_a_network_partition_of_one() {
    let Some(bin) = nats_server_bin() else { return };
    let Some(hosts) = Hosts::create(3) else {
        return;
    };
    let s = Setup::new();
    let nats = Nats::start_on(bin, s.dir.path(), &hosts.nats_host());
    // Sample 3's first run holds its worker for 8 s: four ack waits, time enough to cut it off
    // while it runs, and to see its task redelivered before its own result is ready.
    let cfg = s.config(
        "slow",
        ", SLEEP_S = \"0.2\", HOLD_SAMPLE = \"3\", HOLD_S = \"8\"",
        true,
    );
    let server = start_server(&s.dir.path().join("db.sqlite"), &nats.url(), &cfg).await;
    let names = ["h0", "h1", "h2"];
    let _workers: Vec<Proc> = (0..3)
        .map(|i| start_worker_with(hosts.sprung_on(i), &nats.url(), &cfg, names[i]))
        .collect();
    wait_workers(&server.base, &names).await;
    let client = reqwest::Client::new();
    let w = get_json(&client, &server.base, "/v1/workers").await;
    let mut seen_hosts: Vec<&str> = w["workers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x["host"].as_str().unwrap())
        .collect();
    seen_hosts.sort();
    assert_eq!(seen_hosts, ["host-0", "host-1", "host-2"], "{w}");

    let id = submit_job(&client, &server.base, &sim_job(12)).await;
    // Cut off the host whose worker runs sample 3 (its simulator is still sleeping).
    let (_, host) = s.held().await;
    let k: usize = host.strip_prefix("host-").unwrap().parse().unwrap();
    let (victim, sample) = (names[k].to_string(), 3);
    // Its count of tasks done from the first heartbeat that shows it running sample 3, so that
    // the count is not older than the task.
    let t = Instant::now();
    let done_before = loop {
        let w = get_json(&client, &server.base, "/v1/workers").await;
        let done = w["workers"].as_array().unwrap().iter().find_map(|x| {
            let on_it = x["id"] == victim.as_str()
                && x["running"]
                    .as_array()?
                    .iter()
                    .any(|r| r["sample"] == sample);
            if on_it {
                x["tasks_done"].as_u64()
            } else {
                None
            }
        });
        if let Some(d) = done {
            break d;
        }
        assert!(
            t.elapsed() < Duration::from_secs(6),
            "{victim}'s heartbeat never showed sample {sample}: {w}"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    };
    hosts.link(k, false);
    let j = poll_job(&client, &server.base, id, Duration::from_secs(60), |j| {
        j["status"] != "running" && j["status"] != "queued" && j["status"] != "fitting"
    })
    .await;
    assert_eq!(j["status"], "done", "{j}");
    let got = results(&client, &server.base, id).await;
    assert_stored_once(&got["samples"], 12);
    let runs_of_victim = s.runs().iter().filter(|r| r.1 == sample).count();
    assert!(
        runs_of_victim >= 2,
        "sample {sample} ran {runs_of_victim} times"
    );

    // Joined again: the worker comes back and reports the task it was cut off with; nothing
    // is stored twice.
    hosts.link(k, true);
    let t = Instant::now();
    loop {
        let w = get_json(&client, &server.base, "/v1/workers").await;
        let reported = w["workers"]
            .as_array()
            .unwrap()
            .iter()
            .find(|x| x["id"] == victim.as_str())
            .is_some_and(|x| x["tasks_done"].as_u64().unwrap() > done_before);
        if reported {
            tokio::time::sleep(Duration::from_millis(500)).await;
            let w = get_json(&client, &server.base, "/v1/workers").await;
            assert_eq!(w["results_stored"], 12, "{w}");
            break;
        }
        assert!(
            t.elapsed() < Duration::from_secs(30),
            "{victim} not back, or its late result not reported: {w}"
        );
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
    let again = results(&client, &server.base, id).await;
    assert_eq!(again["samples"], got["samples"]);
}
