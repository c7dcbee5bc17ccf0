//! The `sprung` binary: parse the command line, set up tracing, hand over to `cli::run`.

fn main() -> anyhow::Result<()> {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| "sprung=info,tower_http=info".into()),
        )
        .with_writer(std::io::stderr)
        .init();
    sprung::cli::run()
}
