//! Typed configuration from flags and environment variables.

use std::path::PathBuf;

use crate::runner::spec::Limits;

/// Server configuration. Every limit is documented in README.md.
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
    #[arg(long, env = "SPRUNG_MAX_SAMPLES", default_value_t = 200, value_parser = clap::value_parser!(u64).range(3..=1000))]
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
            max_samples: 200,
            max_parameters: 16,
            max_queued_jobs: 20,
            rate_limit_per_s: 100.0,
            max_db_bytes: 0,
        }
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
