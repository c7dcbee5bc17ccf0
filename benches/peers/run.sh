#!/usr/bin/env bash
# Side-by-side comparison of sprung with scipy, scikit-learn, SMT, pyDOE3, egobox and pymoo.
# Usage: bash benches/peers/run.sh [--quick] [--sprung PATH] [more options: --help]
# Makes target/peers-venv on first use (pinned versions from benches/peers/requirements.txt),
# builds target/release/sprung unless --sprung is given, writes docs/peers/latest.{md,json} and
# the peers section of docs/BENCHMARKS.md (--quick: target/peers/quick.{md,json} only).
set -euo pipefail
cd "$(dirname "$0")/../.."
exec python3 benches/peers/compare.py "$@"
