//! Simulator commands registered by the operator in the configuration file (`[[simulator]]`,
//! never through the API): one process per sample, the parameters as JSON on its stdin, the
//! responses read as JSON from its stdout, a timeout and a concurrency limit per simulator.
//!
//! Protocol (docs/guide/simulators.md): sprung writes
//! `{"job": ID, "sample": INDEX, "parameters": {NAME: VALUE}, "units": {NAME: UNIT}}` and closes
//! stdin; the command prints `{"responses": {NAME: VALUE}}` and exits 0. A non-zero exit (with
//! the tail of its stderr), a timeout (the process group is killed), output that is not that
//! JSON, a missing response or a non-finite value fails that sample with the reason.

use std::collections::BTreeMap;
use std::io::{Read, Write};
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

use serde::Deserialize;

use crate::core::doe::ScaleKind;
use serde_json::{Value, json};

use super::declare::{
    ExternalParamRequest, ExternalResponseRequest, FieldError, ObjectivesSpec, ParamSpec,
    ResponseSpec, declared_parameters, declared_responses,
};

/// Longest accepted stdout of one run; beyond it the sample fails.
pub const MAX_OUTPUT_BYTES: usize = 1 << 20;
/// How much of a failing run's stderr the failure reason quotes (its end).
pub const STDERR_TAIL_CHARS: usize = 400;
/// Longest timeout an operator may configure: one day.
pub const MAX_TIMEOUT_S: f64 = 86_400.0;
/// Default timeout when the entry gives none.
pub const DEFAULT_TIMEOUT_S: f64 = 60.0;
/// Most processes of one simulator an entry may allow at once.
pub const MAX_CONCURRENCY: usize = 256;
/// How often a running process is checked for exit, cancellation and shutdown.
const POLL: Duration = Duration::from_millis(10);
/// How long the output pipes may stay open after the command exits.
const OUTPUT_GRACE: Duration = Duration::from_secs(2);
/// How often the job's cancel flag is read from the store while a process runs.
const CANCEL_POLL: Duration = Duration::from_millis(200);

/// A parameter entry of `[[simulator.parameters]]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParamEntry {
    /// Name (letters, digits, `_`, `-`, `.`).
    pub name: String,
    /// Unit symbol (`1` for a dimensionless index).
    pub unit: Option<String>,
    /// Lower bound.
    pub low: Option<f64>,
    /// Upper bound.
    pub high: Option<f64>,
    /// `linear` (default), `log`, `integer` or `levels`.
    pub scale: Option<ScaleKind>,
    /// The allowed values, strictly increasing.
    pub levels: Option<Vec<f64>>,
    /// Value used when a job does not vary the parameter (default: the middle of the range).
    pub nominal: Option<f64>,
}

/// A `[[simulator]]` entry as written in the file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulatorEntry {
    /// Model name used in jobs.
    pub name: String,
    /// One-line title shown by GET /v1/models.
    pub title: Option<String>,
    /// Program and arguments (no shell).
    pub command: Vec<String>,
    /// Working directory of the process (default: the server's).
    pub working_dir: Option<PathBuf>,
    /// Extra environment variables of the process.
    #[serde(default)]
    pub env: BTreeMap<String, String>,
    /// Seconds one run may take before its process group is killed.
    pub timeout_s: Option<f64>,
    /// Most processes of this simulator at once, across all jobs.
    pub concurrency: Option<usize>,
    /// The parameters the command takes.
    pub parameters: Vec<ParamEntry>,
    /// The responses it prints.
    pub responses: Vec<ExternalResponseRequest>,
    /// Objectives used by jobs that give none.
    pub default_objectives: Option<ObjectivesSpec>,
}

/// A configured parameter: its range and scale, and the value used when not varied.
#[derive(Debug, Clone, PartialEq)]
pub struct SimParam {
    /// Range, unit and scale (what a job varies by default).
    pub spec: ParamSpec,
    /// Value when not varied.
    pub nominal: f64,
}

/// A validated simulator definition.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulatorDef {
    /// Model name used in jobs.
    pub name: String,
    /// One-line title.
    pub title: String,
    /// Program and arguments; never shown to API clients.
    pub command: Vec<String>,
    /// Working directory.
    pub working_dir: Option<PathBuf>,
    /// Extra environment variables.
    pub env: BTreeMap<String, String>,
    /// Time limit of one run.
    pub timeout_s: f64,
    /// Most processes at once.
    pub concurrency: usize,
    /// Parameters, in order.
    pub parameters: Vec<SimParam>,
    /// Responses, in order.
    pub responses: Vec<ResponseSpec>,
    /// Objectives of jobs that give none.
    pub default_objectives: Option<ObjectivesSpec>,
}

fn field_err<T>(field: String, message: impl Into<String>) -> Result<T, FieldError> {
    Err(FieldError {
        field,
        message: message.into(),
    })
}

/// The middle of a parameter's range: the middle level, the rounded midpoint of an integer
/// range, the geometric mean of a log range, the midpoint otherwise.
fn centre(p: &ParamSpec) -> f64 {
    match (p.scale, &p.levels) {
        (ScaleKind::Levels, Some(l)) => l[(l.len() - 1) / 2],
        (ScaleKind::Integer, _) => ((p.low + p.high) / 2.0).floor(),
        (ScaleKind::Log, _) => (p.low * p.high).sqrt(),
        _ => (p.low + p.high) / 2.0,
    }
}

impl SimulatorEntry {
    /// Validates the entry; fields in errors are relative to the entry (`parameters[1].low`).
    pub fn validate(&self) -> Result<SimulatorDef, FieldError> {
        super::declare::check_name("name", &self.name)?;
        if self.name == super::declare::EXTERNAL_MODEL {
            return field_err("name".into(), "'external' is reserved for ask/tell jobs");
        }
        if crate::core::sim::find_model(&self.name).is_some() {
            return field_err(
                "name".into(),
                format!("'{}' is the name of a built-in model", self.name),
            );
        }
        match self.command.first() {
            None => return field_err("command".into(), "give the program and its arguments"),
            Some(p) if p.is_empty() => {
                return field_err("command[0]".into(), "the program must not be empty");
            }
            Some(_) => {}
        }
        if let Some(d) = &self.working_dir
            && !d.is_dir()
        {
            return field_err(
                "working_dir".into(),
                format!("{} is not a directory", d.display()),
            );
        }
        let timeout_s = self.timeout_s.unwrap_or(DEFAULT_TIMEOUT_S);
        if !(timeout_s.is_finite() && timeout_s > 0.0 && timeout_s <= MAX_TIMEOUT_S) {
            return field_err(
                "timeout_s".into(),
                format!("{timeout_s} is outside the allowed range (0, {MAX_TIMEOUT_S}]"),
            );
        }
        let concurrency = self.concurrency.unwrap_or(1);
        if !(1..=MAX_CONCURRENCY).contains(&concurrency) {
            return field_err(
                "concurrency".into(),
                format!("{concurrency} is outside the allowed range [1, {MAX_CONCURRENCY}]"),
            );
        }
        let requests: Vec<ExternalParamRequest> = self
            .parameters
            .iter()
            .map(|p| ExternalParamRequest {
                name: p.name.clone(),
                unit: p.unit.clone(),
                low: p.low,
                high: p.high,
                scale: p.scale,
                levels: p.levels.clone(),
            })
            .collect();
        if requests.is_empty() {
            return field_err("parameters".into(), "declare at least one parameter");
        }
        let specs = declared_parameters("parameters", &requests)?;
        let mut parameters = Vec::new();
        for (i, (spec, entry)) in specs.into_iter().zip(&self.parameters).enumerate() {
            let nominal = match entry.nominal {
                None => centre(&spec),
                Some(v) => {
                    let f = format!("parameters[{i}].nominal");
                    if !(v.is_finite() && v >= spec.low && v <= spec.high) {
                        return field_err(
                            f,
                            format!("{v} is outside the range [{}, {}]", spec.low, spec.high),
                        );
                    }
                    if spec.levels.as_ref().is_some_and(|l| !l.contains(&v))
                        || (spec.scale == ScaleKind::Integer && v.fract() != 0.0)
                    {
                        return field_err(f, format!("{v} is not a value the parameter takes"));
                    }
                    v
                }
            };
            parameters.push(SimParam { spec, nominal });
        }
        let responses = declared_responses("responses", &self.responses)?;
        if let Some(o) = &self.default_objectives {
            super::declare::check_objectives("default_objectives", o, &responses)?;
        }
        Ok(SimulatorDef {
            name: self.name.clone(),
            title: self
                .title
                .clone()
                .unwrap_or_else(|| format!("simulator command '{}'", self.name)),
            command: self.command.clone(),
            working_dir: self.working_dir.clone(),
            env: self.env.clone(),
            timeout_s,
            concurrency,
            parameters,
            responses,
            default_objectives: self.default_objectives.clone(),
        })
    }
}

/// Counts the running processes of one simulator.
#[derive(Debug)]
struct Slots {
    running: Mutex<usize>,
    freed: Condvar,
}

/// One registered simulator and its process slots.
#[derive(Debug)]
pub struct Simulator {
    /// The definition.
    pub def: SimulatorDef,
    slots: Slots,
}

/// The simulators of this server, shared by the HTTP layer (catalogue, validation) and the
/// runner (execution). Cheap to clone.
#[derive(Debug, Clone, Default)]
pub struct Simulators {
    list: Arc<Vec<Simulator>>,
}

impl Simulators {
    /// A registry of validated definitions (names are unique: the configuration loader checks).
    pub fn new(defs: Vec<SimulatorDef>) -> Self {
        Self {
            list: Arc::new(
                defs.into_iter()
                    .map(|def| Simulator {
                        def,
                        slots: Slots {
                            running: Mutex::new(0),
                            freed: Condvar::new(),
                        },
                    })
                    .collect(),
            ),
        }
    }

    /// The definitions, in the file's order.
    pub fn defs(&self) -> Vec<&SimulatorDef> {
        self.list.iter().map(|s| &s.def).collect()
    }

    /// The simulator of this name.
    pub fn find(&self, name: &str) -> Option<&Simulator> {
        self.list.iter().find(|s| s.def.name == name)
    }
}

/// How one run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum RunOutcome {
    /// The responses, in the definition's order.
    Responses(Vec<f64>),
    /// The sample failed, with the reason.
    Failed(String),
    /// Stopped by cancellation or shutdown before it ended; the sample stays pending.
    Aborted,
}

/// Holds one process slot; freed on drop.
struct Slot<'a>(&'a Slots);

impl Drop for Slot<'_> {
    fn drop(&mut self) {
        let mut n = self.0.running.lock().unwrap_or_else(|p| p.into_inner());
        *n -= 1;
        self.0.freed.notify_one();
    }
}

fn tail(bytes: &[u8], chars: usize) -> String {
    let s = String::from_utf8_lossy(bytes);
    let s = s.trim();
    let n = s.chars().count();
    if n <= chars {
        s.to_string()
    } else {
        format!("…{}", s.chars().skip(n - chars).collect::<String>())
    }
}

/// Reads a pipe to its end, keeping at most `limit` bytes (and whether there was more).
fn read_capped(mut r: impl Read, limit: usize, keep_tail: bool) -> (Vec<u8>, bool) {
    let mut out = Vec::new();
    let mut buf = [0u8; 8192];
    let mut over = false;
    loop {
        match r.read(&mut buf) {
            Ok(0) | Err(_) => break,
            Ok(k) => {
                out.extend_from_slice(&buf[..k]);
                if out.len() > limit {
                    over = true;
                    if keep_tail {
                        let cut = out.len() - limit;
                        out.drain(..cut);
                    } else {
                        out.truncate(limit);
                    }
                }
            }
        }
    }
    (out, over)
}

fn kill_group(child: &std::process::Child) {
    // The child leads its own process group (`process_group(0)`), so this also kills what it
    // started. Called before the child is reaped, so the group id cannot have been reused.
    if let Some(pid) = rustix::process::Pid::from_raw(child.id() as i32) {
        let _ = rustix::process::kill_process_group(pid, rustix::process::Signal::KILL);
    }
}

/// Parses a run's stdout into the declared responses, or says what is wrong with it.
pub fn parse_output(stdout: &[u8], responses: &[ResponseSpec]) -> Result<Vec<f64>, String> {
    let text = std::str::from_utf8(stdout).map_err(|_| "output is not UTF-8".to_string())?;
    let v: Value = serde_json::from_str(text.trim()).map_err(|e| {
        if text.trim().is_empty() {
            "output is empty: expected {\"responses\": {...}} on stdout".to_string()
        } else {
            format!(
                "output is not JSON ({e}); it starts with: {}",
                text.trim().chars().take(120).collect::<String>()
            )
        }
    })?;
    let Some(map) = v.get("responses").and_then(Value::as_object) else {
        return Err("output has no \"responses\" object".into());
    };
    responses
        .iter()
        .map(|r| match map.get(&r.name) {
            None => Err(format!("output lacks response '{}'", r.name)),
            Some(x) => match x.as_f64() {
                Some(f) if f.is_finite() => Ok(f),
                _ => Err(format!("response '{}' is {x}, not a finite number", r.name)),
            },
        })
        .collect()
}

impl Simulator {
    /// Waits for a process slot; `None` when `abort` said stop first.
    fn acquire(&self, abort: &dyn Fn() -> bool) -> Option<Slot<'_>> {
        let mut n = self.slots.running.lock().unwrap_or_else(|p| p.into_inner());
        while *n >= self.def.concurrency {
            if abort() {
                return None;
            }
            n = self
                .slots
                .freed
                .wait_timeout(n, CANCEL_POLL)
                .unwrap_or_else(|p| p.into_inner())
                .0;
        }
        *n += 1;
        Some(Slot(&self.slots))
    }

    /// The JSON written to the process's stdin: all parameters by name, their units, the job
    /// and the sample index.
    pub fn input_json(&self, job: i64, sample: i64, values: &BTreeMap<String, f64>) -> Value {
        let params: serde_json::Map<String, Value> = self
            .def
            .parameters
            .iter()
            .map(|p| (p.spec.name.clone(), json!(values.get(&p.spec.name))))
            .collect();
        let units: serde_json::Map<String, Value> = self
            .def
            .parameters
            .iter()
            .map(|p| (p.spec.name.clone(), json!(p.spec.unit)))
            .collect();
        json!({"job": job, "sample": sample, "parameters": params, "units": units})
    }

    /// Runs the command once for one sample (waiting for a slot first). `abort` is polled
    /// while waiting and running: when it says stop, the process group is killed and the run
    /// ends [`RunOutcome::Aborted`].
    pub fn run(&self, input: &Value, abort: &dyn Fn() -> bool) -> RunOutcome {
        let Some(_slot) = self.acquire(abort) else {
            return RunOutcome::Aborted;
        };
        let def = &self.def;
        let mut cmd = Command::new(&def.command[0]);
        cmd.args(&def.command[1..])
            .envs(&def.env)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped());
        if let Some(d) = &def.working_dir {
            cmd.current_dir(d);
        }
        {
            use std::os::unix::process::CommandExt;
            cmd.process_group(0);
        }
        let started = Instant::now();
        let mut child = match cmd.spawn() {
            Ok(c) => c,
            Err(e) => {
                return RunOutcome::Failed(format!("the simulator could not be started: {e}"));
            }
        };
        let stdin = child.stdin.take();
        let body = input.to_string();
        let writer = std::thread::spawn(move || {
            if let Some(mut s) = stdin {
                // A command that exits without reading its input gets a broken pipe: its exit
                // status and output say what happened, not this write.
                let _ = s.write_all(body.as_bytes());
            }
        });
        let (out_tx, out_rx) = std::sync::mpsc::channel();
        if let Some(o) = child.stdout.take() {
            std::thread::spawn(move || out_tx.send(read_capped(o, MAX_OUTPUT_BYTES, false)));
        }
        let (err_tx, err_rx) = std::sync::mpsc::channel();
        if let Some(e) = child.stderr.take() {
            std::thread::spawn(move || err_tx.send(read_capped(e, 64 * 1024, true)));
        }
        let timeout = Duration::from_secs_f64(def.timeout_s);
        let mut last_abort_check = Instant::now();
        let ended = loop {
            match child.try_wait() {
                Ok(Some(status)) => break Ok(status),
                Ok(None) => {}
                Err(e) => break Err(format!("waiting for the simulator failed: {e}")),
            }
            if started.elapsed() >= timeout {
                kill_group(&child);
                let _ = child.wait();
                break Err(format!(
                    "timed out after {} s: the simulator was killed",
                    def.timeout_s
                ));
            }
            if last_abort_check.elapsed() >= CANCEL_POLL {
                last_abort_check = Instant::now();
                if abort() {
                    kill_group(&child);
                    let _ = child.wait();
                    let _ = writer.join();
                    return RunOutcome::Aborted;
                }
            }
            std::thread::sleep(POLL);
        };
        let _ = writer.join();
        let status = match ended {
            Ok(s) => s,
            Err(reason) => return RunOutcome::Failed(reason),
        };
        // A background process the command left behind may hold the pipes open: after a
        // grace period its group is killed (the group outlives its leader while it has
        // members, so its id cannot have been reused).
        let collect = |rx: &std::sync::mpsc::Receiver<(Vec<u8>, bool)>| {
            rx.recv_timeout(OUTPUT_GRACE).or_else(|_| {
                kill_group(&child);
                rx.recv_timeout(OUTPUT_GRACE)
            })
        };
        let Ok((stdout, too_long)) = collect(&out_rx) else {
            return RunOutcome::Failed(
                "the simulator exited but its output stayed open (a process it started outlived it)".into(),
            );
        };
        let (stderr, _) = collect(&err_rx).unwrap_or_default();
        if !status.success() {
            let how = match status.code() {
                Some(c) => format!("exited with status {c}"),
                None => {
                    use std::os::unix::process::ExitStatusExt;
                    format!("was killed by signal {}", status.signal().unwrap_or(0))
                }
            };
            let t = tail(&stderr, STDERR_TAIL_CHARS);
            return RunOutcome::Failed(if t.is_empty() {
                format!("the simulator {how} (no stderr)")
            } else {
                format!("the simulator {how}; stderr: {t}")
            });
        }
        if too_long {
            return RunOutcome::Failed(format!(
                "the simulator's output is longer than {MAX_OUTPUT_BYTES} bytes"
            ));
        }
        match parse_output(&stdout, &def.responses) {
            Ok(v) => RunOutcome::Responses(v),
            Err(e) => RunOutcome::Failed(format!("unreadable simulator output: {e}")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn responses() -> Vec<ResponseSpec> {
        vec![
            ResponseSpec {
                name: "a".into(),
                unit: "m".into(),
            },
            ResponseSpec {
                name: "b".into(),
                unit: "1".into(),
            },
        ]
    }

    #[test]
    fn output_with_every_finite_response_is_read_in_declared_order() {
        let out = br#"{"responses": {"b": 2.5, "a": -1e-3, "extra": 7}}"#;
        assert_eq!(parse_output(out, &responses()), Ok(vec![-1e-3, 2.5]));
    }

    #[test]
    fn missing_non_numeric_and_non_json_outputs_say_what_is_wrong() {
        let r = responses();
        assert!(
            parse_output(br#"{"responses": {"a": 1}}"#, &r)
                .unwrap_err()
                .contains("lacks response 'b'")
        );
        assert!(
            parse_output(br#"{"responses": {"a": 1, "b": "x"}}"#, &r)
                .unwrap_err()
                .contains("'b' is \"x\", not a finite number")
        );
        assert!(
            parse_output(br#"{"responses": {"a": 1, "b": null}}"#, &r)
                .unwrap_err()
                .contains("not a finite number")
        );
        assert!(parse_output(b"hello", &r).unwrap_err().contains("not JSON"));
        assert!(parse_output(b"  \n", &r).unwrap_err().contains("empty"));
        assert!(
            parse_output(br#"{"a": 1}"#, &r)
                .unwrap_err()
                .contains("no \"responses\"")
        );
    }

    fn sim(command: &[&str], timeout_s: f64, concurrency: usize) -> Simulators {
        Simulators::new(vec![SimulatorDef {
            name: "t".into(),
            title: "t".into(),
            command: command.iter().map(|s| s.to_string()).collect(),
            working_dir: None,
            env: BTreeMap::new(),
            timeout_s,
            concurrency,
            parameters: vec![],
            responses: responses(),
            default_objectives: None,
        }])
    }

    #[test]
    fn a_shell_command_is_run_and_its_failures_are_reasons() {
        let ok = sim(
            &[
                "sh",
                "-c",
                r#"cat >/dev/null; echo '{"responses":{"a":1,"b":2}}'"#,
            ],
            10.0,
            1,
        );
        let s = ok.find("t").unwrap();
        assert_eq!(
            s.run(&json!({}), &|| false),
            RunOutcome::Responses(vec![1.0, 2.0])
        );
        let bad = sim(&["sh", "-c", "echo boom >&2; exit 3"], 10.0, 1);
        let RunOutcome::Failed(why) = bad.find("t").unwrap().run(&json!({}), &|| false) else {
            panic!("expected a failure")
        };
        assert_eq!(why, "the simulator exited with status 3; stderr: boom");
        let missing = sim(&["/nonexistent/simulator"], 10.0, 1);
        let RunOutcome::Failed(why) = missing.find("t").unwrap().run(&json!({}), &|| false) else {
            panic!("expected a failure")
        };
        assert!(why.contains("could not be started"), "{why}");
    }

    #[test]
    fn a_timeout_kills_the_whole_process_group_quickly() {
        // The shell starts a background sleeper and waits: both must die at the timeout.
        let s = sim(&["sh", "-c", "sleep 30 & wait"], 0.3, 1);
        let t = Instant::now();
        let RunOutcome::Failed(why) = s.find("t").unwrap().run(&json!({}), &|| false) else {
            panic!("expected a timeout")
        };
        assert!(why.starts_with("timed out after 0.3 s"), "{why}");
        // The readers return only once every holder of the pipes (the sleeper too) is gone.
        assert!(t.elapsed() < Duration::from_secs(5), "{:?}", t.elapsed());
    }

    #[test]
    fn abort_kills_a_running_process_and_leaves_the_sample_pending() {
        let s = sim(&["sleep", "30"], 60.0, 1);
        let t = Instant::now();
        let out = s
            .find("t")
            .unwrap()
            .run(&json!({}), &|| t.elapsed() > Duration::from_millis(300));
        assert_eq!(out, RunOutcome::Aborted);
        assert!(t.elapsed() < Duration::from_secs(5));
    }
}
