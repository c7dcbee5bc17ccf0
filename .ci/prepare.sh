#!/usr/bin/env bash
# What CI needs besides the Rust toolchain, installed while the compiler runs (.ci/run starts
# this in the background at once; it needs the network and the disk, hardly the CPU):
#   - Debian packages: Chromium for the browser tests, nats-server 2.9 for the worker tests and
#     for schemathesis with --nats;
#   - schemathesis from PyPI in target/ci-venv;
#   - playwright-core from the npm registry (tests/ui/package-lock.json).
# Each step is skipped when its result is already there, so re-runs cost nothing.
set -euo pipefail
cd "$(dirname "$0")/.."
apt_packages=()
command -v chromium >/dev/null || apt_packages+=(chromium)
command -v nats-server >/dev/null || apt_packages+=(nats-server)
if [ "${#apt_packages[@]}" -gt 0 ]; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq "${apt_packages[@]}" >/dev/null
fi
venv="${SPRUNG_CI_VENV:-target/ci-venv}"
[ -x "$venv/bin/schemathesis" ] || { python3 -m venv "$venv" && "$venv/bin/pip" install --quiet "schemathesis==4.32.5"; }
(cd tests/ui && npm ci --no-audit --no-fund --loglevel=error)
echo "prepared: ${apt_packages[*]:-no apt packages needed}, schemathesis, playwright-core"
