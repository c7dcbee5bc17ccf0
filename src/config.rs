//! Typed configuration from flags and environment variables.

use std::path::PathBuf;

/// Server configuration.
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
}

impl Config {
    /// Worker count, defaulting to the available parallelism.
    pub fn worker_count(&self) -> usize {
        self.workers
            .filter(|w| *w > 0)
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(2, |n| n.get()))
    }
}
