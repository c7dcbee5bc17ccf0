#!/usr/bin/env bash
# Browser tests of the web interface: Debian's Chromium driven by playwright-core (pinned in
# tests/ui/package-lock.json) against the real server binary (target/debug/sprung, built by
# .ci/run). Screenshots land in target/ui-screenshots/.
set -euo pipefail
cd "$(dirname "$0")/.."
if ! command -v chromium >/dev/null; then
  export DEBIAN_FRONTEND=noninteractive
  (apt-get update -qq && apt-get install -y -qq chromium) >/dev/null
fi
cd tests/ui
npm ci --no-audit --no-fund --loglevel=error
SPRUNG_BIN="$PWD/../../target/debug/sprung" node --test --test-concurrency=1 --test-timeout=300000
