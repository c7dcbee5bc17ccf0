#!/usr/bin/env bash
# Load test (loopback only, bounded, stops by itself): 16 connections submitting jobs and 48
# polling them for DURATION seconds (default 60) against a release server on a temporary
# database, then waits for every job to finish and checks that none was lost.
# Usage: bash benches/load/run.sh   (installs wrk from Debian's packages if missing)
set -euo pipefail
cd "$(dirname "$0")/../.."
duration="${DURATION:-60}"
command -v wrk >/dev/null || { apt-get update -qq && apt-get install -y -qq wrk; }
cargo build --release --locked --bin sprung
tmp="$(mktemp -d)"
port="$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"
base="http://127.0.0.1:$port"
RUST_LOG=warn target/release/sprung serve --addr "127.0.0.1:$port" --db "$tmp/load.db" \
  --rate-limit-per-s 1000000 --max-queued-jobs 1000000 &
pid=$!
trap 'kill "$pid" 2>/dev/null || true; rm -rf "$tmp"' EXIT
for _ in $(seq 100); do curl -fsS "$base/healthz" >/dev/null 2>&1 && break; sleep 0.1; done
curl -fsS -X POST "$base/v1/jobs" -H 'content-type: application/json' --data @examples/ev-cornering.json >/dev/null
wrk -t1 -c16 -d"${duration}s" --timeout 10s -s benches/load/post.lua "$base/v1/jobs" > "$tmp/post.txt" &
wpid=$!
wrk -t1 -c48 -d"${duration}s" --timeout 10s --latency -s benches/load/read.lua "$base" > "$tmp/read.txt"
wait "$wpid"
echo "== writers (POST /v1/jobs)"; cat "$tmp/post.txt"
echo "== readers (GET job, list, samples, models)"; cat "$tmp/read.txt"
posted=$(awk '/requests in/ {print $1}' "$tmp/post.txt")
count() { curl -fsS "$base/v1/jobs?limit=1$1" | python3 -c 'import json,sys; print(json.load(sys.stdin)["total"])'; }
# Requests still in flight when wrk stopped may create jobs a moment later: wait until every
# stored job has ended and the total no longer moves.
sleep 2
for _ in $(seq 600); do
  total=$(count '')
  ended=$(( $(count '&status=done') + $(count '&status=failed') + $(count '&status=cancelled') ))
  [ "$ended" = "$total" ] && [ "$(count '')" = "$total" ] && break
  sleep 1
done
done_jobs=$(count '&status=done')
total=$(count '')
echo "== posted $posted jobs (+1 seed job); stored $total; done $done_jobs; failed $(count '&status=failed'): $(curl -fsS "$base/v1/jobs?status=failed&limit=3" | python3 -c 'import json,sys; print([j["error"] for j in json.load(sys.stdin)["jobs"]])')"
RUST_LOG=warn target/release/sprung check --db "$tmp/load.db"
# wrk does not count the requests still in flight when it stops (at most one per connection),
# so the store may hold up to 16 more jobs than wrk reports, never fewer.
if [ "$total" -lt "$((posted + 1))" ] || [ "$total" -gt "$((posted + 17))" ] || [ "$done_jobs" != "$total" ]; then
  echo "LOST OR UNFINISHED JOBS"; exit 1
fi
if grep -q "Non-2xx\|Socket errors" "$tmp/post.txt" "$tmp/read.txt"; then echo "ERRORS SEEN"; exit 1; fi
echo "load test passed"
