# docker compose -f docker/compose.yaml up --build
#
# nats (JetStream, file storage on a volume), the sprung server and two workers
# (docs/SCALING.md). The API is published on the HOST'S LOOPBACK ONLY (127.0.0.1:8080).
#
# Why it serves without a team: inside its container sprung must listen on 0.0.0.0 to be
# reachable through the published port, and sprung refuses a non-loopback address without a
# team unless told `SPRUNG_INSECURE=true`. Publishing on 127.0.0.1 makes the result the same as
# `sprung serve` on a laptop (open mode on loopback): only processes on this machine reach it.
# Before publishing it on another address, add a team and drop SPRUNG_INSECURE:
#   docker compose -f docker/compose.yaml run --rm sprung team add NAME
# NATS is not published at all: only the containers of this file reach it.
services:
  nats:
    image: nats:2.9-alpine
    command: ["-js", "-sd", "/data", "-m", "8222"]
    volumes:
      - nats-data:/data
    healthcheck:
      test: ["CMD", "wget", "-qO-", "http://127.0.0.1:8222/healthz?js-enabled-only=true"]
      interval: 5s
      timeout: 3s
      retries: 10
    restart: unless-stopped

  sprung:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: sprung:local
    command: ["serve", "--config", "/usr/share/sprung/examples/sprung.toml"]
    ports:
      - "127.0.0.1:8080:8080"
    environment:
      SPRUNG_ADDR: "0.0.0.0:8080"
      SPRUNG_INSECURE: "true"
      SPRUNG_NATS: "nats://nats:4222"
      RUST_LOG: "sprung=info,tower_http=info"
    volumes:
      - sprung-data:/data
    depends_on:
      nats:
        condition: service_healthy
    stop_grace_period: 30s
    restart: unless-stopped

  worker-1: &worker
    image: sprung:local
    command: ["worker", "--config", "/usr/share/sprung/examples/sprung.toml", "--models", "all"]
    environment:
      SPRUNG_NATS: "nats://nats:4222"
      SPRUNG_WORKER_NAME: "worker-1"
      RUST_LOG: "sprung=info"
    depends_on:
      nats:
        condition: service_healthy
      sprung:
        condition: service_started
    stop_grace_period: 30s
    restart: unless-stopped

  worker-2:
    <<: *worker
    environment:
      SPRUNG_NATS: "nats://nats:4222"
      SPRUNG_WORKER_NAME: "worker-2"
      RUST_LOG: "sprung=info"

volumes:
  sprung-data:
  nats-data:
