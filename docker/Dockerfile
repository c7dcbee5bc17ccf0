# Multi-stage build of the sprung server and worker (python3 runs the example simulator).
# Build from the repository root:
#   docker build -f docker/Dockerfile -t sprung .
FROM rust:1.95-bookworm AS build
WORKDIR /src
COPY Cargo.toml Cargo.lock ./
COPY src src
COPY migrations migrations
COPY benches benches
COPY examples examples
RUN cargo build --release --locked --bin sprung

FROM debian:bookworm-slim
RUN apt-get update \
    && apt-get install -y --no-install-recommends curl python3 \
    && rm -rf /var/lib/apt/lists/* \
    && useradd --system --uid 10001 --user-group --home-dir /data sprung \
    && mkdir -p /data && chown sprung:sprung /data
COPY --from=build /src/target/release/sprung /usr/local/bin/sprung
COPY examples /usr/share/sprung/examples
USER sprung
WORKDIR /data
ENV SPRUNG_ADDR=0.0.0.0:8080 \
    SPRUNG_DB=/data/sprung.db \
    RUST_LOG=sprung=info,tower_http=info
VOLUME ["/data"]
EXPOSE 8080
HEALTHCHECK --interval=30s --timeout=3s --start-period=5s --retries=3 \
    CMD curl -fsS http://127.0.0.1:8080/healthz || exit 1
# SIGTERM from `docker stop` shuts down gracefully: running jobs stop at a sample boundary.
STOPSIGNAL SIGTERM
ENTRYPOINT ["sprung"]
CMD ["serve"]
