//! Typed configuration from flags, environment variables and an optional TOML file.
//!
//! Precedence, highest first: a flag on the command line, its `SPRUNG_*` environment variable,
//! the file's `[server]` table, the built-in default. Simulator commands (`[[simulator]]`)
//! exist only in the file, never in the API.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::runner::command::{SimulatorDef, SimulatorEntry};
use crate::runner::spec::{Limits, MAX_SAMPLES, MAX_SAMPLES_CEILING, MIN_SAMPLES};

/// Server configuration. Every limit is documented in docs/guide/configuration.md.
#[derive(Debug, Clone, PartialEq, clap::Args)]
pub struct Config {
    /// Address to listen on (host:port; port 0 picks a free one).
    #[arg(long, env = "SPRUNG_ADDR", default_value = "127.0.0.1:8080")]
    pub addr: String,
    /// SQLite database file, created and migrated on first start.
    #[arg(long = "db", env = "SPRUNG_DB", default_value = "sprung.db")]
    pub db_path: PathBuf,
    /// Worker threads evaluating samples (default: the number of CPUs).
    #[arg(long, env = "SPRUNG_WORKERS")]
    pub workers: Option<usize>,
    /// Allow serving a non-loopback address without any team (no authentication at all).
    #[arg(long, env = "SPRUNG_INSECURE", default_value_t = false)]
    pub insecure: bool,
    /// Browser origins allowed by CORS, comma-separated (default: none, same origin only).
    #[arg(
        long = "cors-origin",
        env = "SPRUNG_CORS_ORIGINS",
        value_delimiter = ','
    )]
    pub cors_origins: Vec<String>,
    /// Largest request body in bytes (413 beyond).
    #[arg(long, env = "SPRUNG_MAX_BODY_BYTES", default_value_t = 262_144)]
    pub max_body_bytes: usize,
    /// Most samples per job (422 beyond), at most 1000.
    #[arg(long, env = "SPRUNG_MAX_SAMPLES", default_value_t = MAX_SAMPLES, value_parser = clap::value_parser!(u64).range(MIN_SAMPLES..=MAX_SAMPLES_CEILING))]
    pub max_samples: u64,
    /// Most varied parameters per job (422 beyond).
    #[arg(long, env = "SPRUNG_MAX_PARAMETERS", default_value_t = 16)]
    pub max_parameters: usize,
    /// Most queued or running jobs per team (429 beyond).
    #[arg(long, env = "SPRUNG_MAX_QUEUED_JOBS", default_value_t = 20)]
    pub max_queued_jobs: i64,
    /// Requests per second per API key (per server in open mode), bursts of twice that (429 beyond).
    #[arg(long, env = "SPRUNG_RATE_LIMIT", default_value_t = 100.0)]
    pub rate_limit_per_s: f64,
    /// Largest database file in bytes (0: no limit); writes beyond it are refused as on a full disk.
    #[arg(long, env = "SPRUNG_MAX_DB_BYTES", default_value_t = 0)]
    pub max_db_bytes: u64,
    /// Configuration file (TOML): `[server]` values for the flags above (a flag or its
    /// environment variable wins) and `[[simulator]]` commands.
    #[arg(long = "config", env = "SPRUNG_CONFIG")]
    pub config_file: Option<PathBuf>,
    /// Simulator commands read from the configuration file by [`Config::apply_file`].
    #[arg(skip)]
    pub simulators: Vec<SimulatorDef>,
    /// NATS server URL (nats://HOST:4222): samples are published as tasks for `sprung worker`
    /// processes instead of being evaluated here (docs/SCALING.md). Default: no NATS.
    #[arg(long, env = "SPRUNG_NATS")]
    pub nats: Option<String>,
    /// The configuration file's `[nats]` table: credentials, TLS, ack wait, delivery limit.
    #[arg(skip)]
    pub nats_settings: Box<crate::dist::NatsSection>,
}

/// The `[server]` table: the same settings as the flags, by the flags' names with `_`.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ServerSection {
    /// `--addr`.
    pub addr: Option<String>,
    /// `--db`.
    pub db: Option<PathBuf>,
    /// `--workers`.
    pub workers: Option<usize>,
    /// `--insecure`.
    pub insecure: Option<bool>,
    /// `--cors-origin`, as a list.
    pub cors_origins: Option<Vec<String>>,
    /// `--max-body-bytes`.
    pub max_body_bytes: Option<usize>,
    /// `--max-samples`.
    pub max_samples: Option<u64>,
    /// `--max-parameters`.
    pub max_parameters: Option<usize>,
    /// `--max-queued-jobs`.
    pub max_queued_jobs: Option<i64>,
    /// `--rate-limit-per-s`.
    pub rate_limit_per_s: Option<f64>,
    /// `--max-db-bytes`.
    pub max_db_bytes: Option<u64>,
    /// `--nats`.
    pub nats: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    #[serde(default)]
    server: ServerSection,
    #[serde(default)]
    simulator: Vec<SimulatorEntry>,
    #[serde(default)]
    nats: crate::dist::NatsSection,
}

/// A read and validated configuration file.
#[derive(Debug, Clone, PartialEq)]
pub struct FileConfig {
    /// Server settings.
    pub server: ServerSection,
    /// Simulator commands, in the file's order, with unique names.
    pub simulators: Vec<SimulatorDef>,
    /// The `[nats]` table, checked.
    pub nats: crate::dist::NatsSection,
}

/// Why a configuration file was refused: the file, and the entry and field at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("configuration file {}: {message}", path.display())]
pub struct ConfigFileError {
    /// The file.
    pub path: PathBuf,
    /// What is wrong, starting with the entry and field (e.g. `simulator[0] 'quarter-car':
    /// timeout_s: ...`).
    pub message: String,
}

/// Reads and validates a configuration file. Relative paths in an entry (`working_dir`, and a
/// program path containing `/`) are relative to the file's directory, which is also the
/// default working directory.
pub fn load_file(path: &Path) -> Result<FileConfig, ConfigFileError> {
    let fail = |message: String| ConfigFileError {
        path: path.to_path_buf(),
        message,
    };
    let text = std::fs::read_to_string(path).map_err(|e| fail(format!("cannot be read: {e}")))?;
    parse_file(&text, path.parent().unwrap_or(Path::new("."))).map_err(fail)
}

/// Parses and validates a configuration file's text; `base` resolves relative paths.
pub fn parse_file(text: &str, base: &Path) -> Result<FileConfig, String> {
    let raw: RawFile = toml::from_str(text).map_err(|e| e.to_string().trim().to_string())?;
    if let Some(n) = raw.server.max_samples
        && !(MIN_SAMPLES..=MAX_SAMPLES_CEILING).contains(&n)
    {
        return Err(format!(
            "server.max_samples: {n} is outside the allowed range [{MIN_SAMPLES}, {MAX_SAMPLES_CEILING}]"
        ));
    }
    let mut simulators: Vec<SimulatorDef> = Vec::new();
    for (i, mut entry) in raw.simulator.into_iter().enumerate() {
        let at = format!("simulator[{i}] '{}'", entry.name);
        let wd = base.join(
            entry
                .working_dir
                .take()
                .unwrap_or_else(|| PathBuf::from(".")),
        );
        if let Some(program) = entry.command.first_mut()
            && program.contains('/')
            && Path::new(program.as_str()).is_relative()
        {
            *program = wd.join(&*program).to_string_lossy().into_owned();
        }
        entry.working_dir = Some(wd);
        let def = entry.validate().map_err(|e| format!("{at}: {e}"))?;
        if let Some(j) = simulators.iter().position(|d| d.name == def.name) {
            return Err(format!(
                "{at}: name: '{}' is already defined by simulator[{j}]",
                def.name
            ));
        }
        if def.command[0].contains('/') && !Path::new(&def.command[0]).is_file() {
            return Err(format!(
                "{at}: command[0]: {} is not a file",
                def.command[0]
            ));
        }
        simulators.push(def);
    }
    Ok(FileConfig {
        server: raw.server,
        simulators,
        nats: raw.nats.validated(base)?,
    })
}

impl Config {
    /// Defaults for a server on `addr` with database `db_path` (used by tests and `run`).
    pub fn with(addr: &str, db_path: PathBuf) -> Self {
        Self {
            addr: addr.into(),
            db_path,
            workers: None,
            insecure: false,
            cors_origins: Vec::new(),
            max_body_bytes: 262_144,
            max_samples: MAX_SAMPLES,
            max_parameters: 16,
            max_queued_jobs: 20,
            rate_limit_per_s: 100.0,
            max_db_bytes: 0,
            config_file: None,
            simulators: Vec::new(),
            nats: None,
            nats_settings: Default::default(),
        }
    }

    /// Applies a configuration file: each `[server]` value replaces the setting unless
    /// `explicit(id)` says the flag or its environment variable gave it (`id` is the field
    /// name, e.g. `db_path`); the simulators are taken as they are.
    pub fn apply_file(&mut self, file: FileConfig, explicit: &dyn Fn(&str) -> bool) {
        let s = file.server;
        macro_rules! take {
            ($field:ident, $value:expr) => {
                if let Some(v) = $value
                    && !explicit(stringify!($field))
                {
                    self.$field = v;
                }
            };
        }
        take!(addr, s.addr);
        take!(db_path, s.db);
        take!(workers, s.workers.map(Some));
        take!(insecure, s.insecure);
        take!(cors_origins, s.cors_origins);
        take!(max_body_bytes, s.max_body_bytes);
        take!(max_samples, s.max_samples);
        take!(max_parameters, s.max_parameters);
        take!(max_queued_jobs, s.max_queued_jobs);
        take!(rate_limit_per_s, s.rate_limit_per_s);
        take!(max_db_bytes, s.max_db_bytes);
        take!(nats, s.nats.map(Some));
        self.simulators = file.simulators;
        *self.nats_settings = file.nats;
    }

    /// This configuration with the file at `path` applied over every setting (as when no
    /// flag is given); for tests and embedding.
    pub fn with_config_file(mut self, path: &Path) -> Result<Self, ConfigFileError> {
        let file = load_file(path)?;
        self.config_file = Some(path.to_path_buf());
        self.apply_file(file, &|_| false);
        Ok(self)
    }

    /// Worker count, defaulting to the available parallelism.
    pub fn worker_count(&self) -> usize {
        self.workers
            .filter(|w| *w > 0)
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(2, |n| n.get()))
    }

    /// Limits applied when validating a job.
    pub fn limits(&self) -> Limits {
        Limits {
            max_samples: self.max_samples,
            max_parameters: self.max_parameters,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"
[server]
workers = 3
max_samples = 50

[[simulator]]
name = "q"
command = ["sh", "-c", "cat"]
timeout_s = 5
concurrency = 2
parameters = [
  { name = "k_n_per_m", unit = "N/m", low = 1000, high = 3000 },
  { name = "knob", unit = "1", scale = "integer", low = 1, high = 12, nominal = 4 },
  { name = "spring", unit = "1", levels = [1, 2, 3, 4] },
]
responses = [{ name = "a", unit = "m/s^2" }]
default_objectives = { handling = [{ response = "a", weight = 1, sense = "minimize" }], comfort = [{ response = "a", weight = 1, sense = "maximize" }] }
"#;

    fn parse(text: &str) -> Result<FileConfig, String> {
        parse_file(text, Path::new("."))
    }

    /// The error for GOOD with `from` replaced by `to`.
    fn error_with(from: &str, to: &str) -> String {
        assert!(GOOD.contains(from), "{from}");
        parse(&GOOD.replacen(from, to, 1)).unwrap_err()
    }

    #[test]
    fn a_good_file_gives_validated_simulators_with_defaults_filled() {
        let f = parse(GOOD).unwrap();
        assert_eq!(f.server.workers, Some(3));
        let d = &f.simulators[0];
        assert_eq!((d.timeout_s, d.concurrency), (5.0, 2));
        // Nominals: the middle of a linear range, the given knob position, the middle level.
        let nominals: Vec<f64> = d.parameters.iter().map(|p| p.nominal).collect();
        assert_eq!(nominals, vec![2000.0, 4.0, 2.0]);
        assert_eq!(
            d.parameters[2].spec.scale,
            crate::core::doe::ScaleKind::Levels
        );
        assert_eq!(d.working_dir.as_deref(), Some(Path::new("./.")));
    }

    #[test]
    fn bad_entries_are_refused_naming_the_entry_and_the_field() {
        let cases = [
            (
                "timeout_s = 5",
                "timeout_s = 0",
                "simulator[0] 'q': timeout_s: 0 is outside",
            ),
            (
                "concurrency = 2",
                "concurrency = 0",
                "simulator[0] 'q': concurrency: 0 is outside",
            ),
            (
                "low = 1000",
                "low = 4000",
                "simulator[0] 'q': parameters[0].low: low (4000) must be below high (3000)",
            ),
            (
                "nominal = 4",
                "nominal = 4.5",
                "simulator[0] 'q': parameters[1].nominal: 4.5 is not a value",
            ),
            (
                "nominal = 4",
                "nominal = 40",
                "parameters[1].nominal: 40 is outside the range [1, 12]",
            ),
            (
                "unit = \"m/s^2\"",
                "unit = \"\"",
                "simulator[0] 'q': responses[0].unit",
            ),
            (
                "response = \"a\", weight = 1, sense = \"minimize\"",
                "response = \"b\", weight = 1, sense = \"minimize\"",
                "default_objectives.handling[0].response: unknown response 'b'",
            ),
            (
                "name = \"q\"",
                "name = \"ev-cornering\"",
                "simulator[0] 'ev-cornering': name: 'ev-cornering' is the name of a built-in model",
            ),
            (
                "name = \"q\"",
                "name = \"external\"",
                "name: 'external' is reserved",
            ),
            (
                "command = [\"sh\", \"-c\", \"cat\"]",
                "command = []",
                "simulator[0] 'q': command: give the program",
            ),
            (
                "command = [\"sh\", \"-c\", \"cat\"]",
                "command = [\"./no/such/program\"]",
                "no/such/program is not a file",
            ),
            (
                "max_samples = 50",
                "max_samples = 5000",
                "server.max_samples: 5000 is outside",
            ),
        ];
        for (from, to, expected) in cases {
            let e = error_with(from, to);
            assert!(e.contains(expected), "{to}: {e}");
        }
        // Unknown keys and wrong types are TOML errors that name the key.
        let e = error_with("timeout_s = 5", "timout_s = 5");
        assert!(e.contains("unknown field `timout_s`"), "{e}");
        let e = error_with("workers = 3", "workers = \"three\"");
        assert!(e.contains("workers"), "{e}");
    }

    #[test]
    fn duplicate_simulator_names_are_refused() {
        let two = format!("{GOOD}\n{}", &GOOD[GOOD.find("[[simulator]]").unwrap()..]);
        let e = parse(&two).unwrap_err();
        assert!(
            e.contains("simulator[1] 'q': name: 'q' is already defined by simulator[0]"),
            "{e}"
        );
    }

    #[test]
    fn a_flag_or_its_environment_variable_wins_over_the_file() {
        let mut c = Config::with("127.0.0.1:0", PathBuf::from("given.db"));
        c.workers = Some(8);
        let mut file = parse(GOOD).unwrap();
        file.server.db = Some(PathBuf::from("file.db"));
        // workers came from the command line; db and max_samples were defaults.
        c.apply_file(file, &|id| id == "workers");
        assert_eq!(c.workers, Some(8));
        assert_eq!(c.db_path, PathBuf::from("file.db"));
        assert_eq!(c.max_samples, 50);
        assert_eq!(c.simulators.len(), 1);
    }

    #[test]
    fn a_missing_file_is_named_in_the_error() {
        let e = load_file(Path::new("/no/such/sprung.toml")).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("configuration file /no/such/sprung.toml: cannot be read"),
            "{e}"
        );
    }
}
