#!/usr/bin/env bash
# Stored-result reads side by side: the same endpoints of two sprung binaries, each on its own
# copy of tests/fixtures/v0-sprung.db (job 1 is paper 003's study: a 45 KB front, 17 KB of
# recommendations), with wrk at 64 connections on loopback, alternating binaries per endpoint
# so both see the same machine load.
# Usage: bash benches/reads/run.sh BASELINE_BINARY [CANDIDATE_BINARY]
#   (candidate default: target/release/sprung; DURATION seconds per run, default 10;
#    installs wrk from Debian's packages if missing)
set -euo pipefail
cd "$(dirname "$0")/../.."
baseline="$1"
candidate="${2:-target/release/sprung}"
duration="${DURATION:-10}"
command -v wrk >/dev/null || { apt-get update -qq && apt-get install -y -qq wrk; }
tmp="$(mktemp -d)"
pids=()
trap 'for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; rm -rf "$tmp"' EXIT
start() { # name binary: starts a server and sets $url (not in a subshell, so its pid is kept)
  cp tests/fixtures/v0-sprung.db "$tmp/$1.db"
  local port
  port="$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"
  RUST_LOG=warn "$2" serve --addr "127.0.0.1:$port" --db "$tmp/$1.db" --workers 1 \
    --rate-limit-per-s 1000000 >/dev/null 2>&1 &
  pids+=($!)
  for _ in $(seq 100); do curl -fsS "http://127.0.0.1:$port/healthz" >/dev/null 2>&1 && break; sleep 0.1; done
  url="http://127.0.0.1:$port"
}
start baseline "$baseline"; base_url="$url"
start candidate "$candidate"; cand_url="$url"
printf '%-34s %-9s %10s %9s %9s\n' endpoint binary "req/s" "p50" "p99"
for path in /v1/jobs/1/pareto /v1/jobs/1/recommendations /v1/jobs/1 /v1/jobs/1/samples; do
  for which in baseline candidate; do
    url="$base_url"; [ "$which" = candidate ] && url="$cand_url"
    curl -fsS -o /dev/null "$url$path"   # warm the page cache
    out="$(wrk -t2 -c64 -d"${duration}s" --timeout 10s --latency "$url$path")"
    rps="$(awk '/Requests\/sec/ {print $2}' <<<"$out")"
    p50="$(awk '$1 == "50%" {print $2}' <<<"$out")"
    p99="$(awk '$1 == "99%" {print $2}' <<<"$out")"
    errors="$(grep -E 'Non-2xx|Socket errors' <<<"$out" || true)"
    printf '%-34s %-9s %10s %9s %9s %s\n' "$path" "$which" "$rps" "$p50" "$p99" "$errors"
  done
done
