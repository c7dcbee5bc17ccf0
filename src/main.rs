//! The `sprung` binary: set up tracing, hand over to `cli::run`, report a failure in one line.

fn main() {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| "sprung=info,tower_http=info".into()),
        )
        .with_writer(std::io::stderr)
        .init();
    if let Err(e) = sprung::cli::run() {
        // `{:#}` prints the whole context chain ("opening database x: ...") on one line.
        eprintln!("sprung: {e:#}");
        std::process::exit(1);
    }
}
