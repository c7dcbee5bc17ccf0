//! Assembly: open and migrate the database, start the runner, bind, serve, shut down.

use std::future::Future;
use std::hash::{BuildHasher, Hasher};
use std::net::SocketAddr;
use std::sync::Arc;

use anyhow::Context;
use tokio::net::TcpListener;

use crate::config::Config;
use crate::http::{AppState, HttpSettings, RateLimiter, router};
use crate::runner::Runner;
use crate::runner::command::Simulators;
use crate::store::Db;

/// A bound, migrated, running-runner application, ready to serve.
pub struct App {
    listener: TcpListener,
    runner: Runner,
    state: AppState,
    settings: HttpSettings,
}

/// A seed from the process's random hasher keys (OS entropy), for jobs that give none; the
/// seed used is stored and returned, so the job is still reproducible.
pub fn fresh_seed() -> u64 {
    let mut h = std::collections::hash_map::RandomState::new().build_hasher();
    h.write_u128(
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos()),
    );
    h.finish()
}

impl App {
    /// Opens the database, applies migrations, checks that the address may be served with the
    /// teams defined, starts the runner (resuming unfinished jobs) and binds the listener.
    pub async fn build(config: Config) -> anyhow::Result<Self> {
        let path = config.db_path.clone();
        let max_db = (config.max_db_bytes > 0).then_some(config.max_db_bytes);
        let db = tokio::task::spawn_blocking(move || Db::open_with_limit(&path, max_db))
            .await?
            .with_context(|| format!("opening database {}", config.db_path.display()))?;
        let addr = tokio::net::lookup_host(&config.addr)
            .await
            .with_context(|| format!("resolving --addr {}", config.addr))?
            .next()
            .with_context(|| format!("--addr {} resolves to nothing", config.addr))?;
        let loopback = addr.ip().is_loopback();
        let teams = db.active_teams()?;
        if !loopback && teams == 0 && !config.insecure {
            anyhow::bail!(
                "refusing to serve {addr} without authentication: no team is defined in {}. Add one with `sprung team add NAME --db {}`, bind to 127.0.0.1, or pass --insecure",
                config.db_path.display(),
                config.db_path.display()
            );
        }
        let open_mode_allowed = loopback || config.insecure;
        if teams == 0 {
            tracing::warn!(%addr, "no team is defined: the API is open to anyone who can reach this address (add a team with `sprung team add NAME`)");
        }
        let simulators = Simulators::new(config.simulators.clone());
        for d in simulators.defs() {
            tracing::info!(simulator = %d.name, timeout_s = d.timeout_s, concurrency = d.concurrency, "simulator command registered");
        }
        let dist = match &config.nats {
            None => None,
            Some(url) => {
                let models = crate::core::sim::models()
                    .iter()
                    .map(|m| m.info().name.to_string())
                    .chain(simulators.defs().iter().map(|d| d.name.clone()))
                    .collect();
                Some(
                    crate::dist::dispatch::Dispatcher::start(
                        url,
                        &config.nats_settings,
                        db.clone(),
                        models,
                    )
                    .await?,
                )
            }
        };
        let remote = dist
            .clone()
            .map(|d| d as Arc<dyn crate::runner::RemoteEvaluator>);
        let runner = Runner::start_on(
            db.clone(),
            config.worker_count(),
            simulators.clone(),
            remote,
        )
        .context("starting the job runner")?;
        let listener = TcpListener::bind(addr)
            .await
            .with_context(|| format!("binding {addr}"))?;
        tracing::info!(addr = %listener.local_addr()?, db = %config.db_path.display(), workers = config.worker_count(), teams, "sprung listening");
        let state = AppState {
            db,
            runner: runner.handle(),
            fresh_seed: Arc::new(fresh_seed),
            limits: config.limits(),
            max_queued_jobs: config.max_queued_jobs,
            open_mode_allowed,
            rate: Arc::new(RateLimiter::new(config.rate_limit_per_s)),
            simulators,
            results: Default::default(),
            dist,
        };
        let settings = HttpSettings {
            max_body_bytes: config.max_body_bytes,
            cors_origins: config.cors_origins.clone(),
        };
        Ok(Self {
            listener,
            runner,
            state,
            settings,
        })
    }

    /// The bound address.
    pub fn local_addr(&self) -> SocketAddr {
        self.listener
            .local_addr()
            .expect("bound listener has an address")
    }

    /// Serves until `shutdown` completes: in-flight requests finish, then the runner stops
    /// at the next sample boundary with every evaluated sample stored.
    pub async fn run_until_stopped(
        self,
        shutdown: impl Future<Output = ()> + Send + 'static,
    ) -> anyhow::Result<()> {
        self.run_wrapped(|r| r, shutdown).await
    }

    /// [`Self::run_until_stopped`] with the whole router wrapped by `wrap` (the API tests add
    /// a layer that checks every response against openapi.yaml).
    pub async fn run_wrapped(
        self,
        wrap: impl FnOnce(axum::Router) -> axum::Router,
        shutdown: impl Future<Output = ()> + Send + 'static,
    ) -> anyhow::Result<()> {
        axum::serve(self.listener, wrap(router(self.state, &self.settings)))
            .with_graceful_shutdown(shutdown)
            .await?;
        let runner = self.runner;
        tokio::task::spawn_blocking(move || runner.shutdown()).await?;
        tracing::info!("sprung stopped");
        Ok(())
    }
}

/// Resolves on SIGINT or SIGTERM.
pub async fn shutdown_signal() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let term = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let term = std::future::pending::<()>();
    tokio::select! {
        _ = ctrl_c => {},
        _ = term => {},
    }
    tracing::info!("shutdown signal received");
}
