#!/usr/bin/env bash
# Property-based API tests: schemathesis (from PyPI, in a virtual environment) against
# openapi.yaml and the real server (open mode on loopback, a temporary database).
# Checks: no 5xx, and every status code, content type, header and body matches openapi.yaml;
# schema-violating requests must be refused. `positive_data_acceptance` is left out: the server
# also validates what a schema cannot say (parameter names per model, low < high, ratios that
# sum to 1), so a schema-valid request may rightly get 422; see docs/RELIABILITY.md.
set -euo pipefail
cd "$(dirname "$0")/.."
venv="${SPRUNG_CI_VENV:-target/ci-venv}"
[ -x "$venv/bin/schemathesis" ] || { python3 -m venv "$venv" && "$venv/bin/pip" install --quiet "schemathesis==4.32.5"; }
bin="${SPRUNG_BIN:-target/debug/sprung}"
[ -x "$bin" ] || cargo build --locked --bin sprung
tmp="$(mktemp -d)"
port="$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"
# With SPRUNG_CI_NATS (set by .ci/run) the server sends samples to NATS (GET /v1/workers reports it).
RUST_LOG=warn "$bin" serve --addr "127.0.0.1:$port" --db "$tmp/st.db" --rate-limit-per-s 100000 --max-queued-jobs 100000 ${SPRUNG_CI_NATS:+--nats "$SPRUNG_CI_NATS"} &
pid=$!
trap 'kill "$pid" 2>/dev/null || true; rm -rf "$tmp"' EXIT
for _ in $(seq 100); do
  python3 -c "import urllib.request; urllib.request.urlopen('http://127.0.0.1:$port/healthz')" 2>/dev/null && break
  sleep 0.1
done
# One worker: hypothesis trips over a CPython 3.11 AST race with several. A 60 s request timeout:
# an extension of a large generated job fits surrogates and took over 10 s on a loaded 2-core machine.
"$venv/bin/schemathesis" run openapi.yaml --url "http://127.0.0.1:$port" \
  --checks not_a_server_error,status_code_conformance,content_type_conformance,response_headers_conformance,response_schema_conformance,negative_data_rejection \
  --max-examples "${SPRUNG_SCHEMATHESIS_EXAMPLES:-100}" --workers 1 --seed 1 --request-timeout 60 | tee "$tmp/st.log"
grep -E "[0-9]+ generated" "$tmp/st.log" | sed "s/^ */schemathesis: /"
