#!/usr/bin/env bash
# Rebuilds ui/vendor/ from the pinned lockfile: `bash ui/vendor-build/rebuild.sh` (needs npm;
# neither `cargo build` nor `cargo test` does). Commit the result with its licence.
set -euo pipefail
cd "$(dirname "$0")"
npm ci --no-audit --no-fund
pkg=node_modules/plotly.js-basic-dist-min
cp "$pkg/plotly-basic.min.js" ../vendor/plotly-basic.min.js
cp "$pkg/LICENSE" ../vendor/LICENSE-plotly.txt
echo "ui/vendor/ rebuilt from plotly.js-basic-dist-min $(node -p "require('./$pkg/package.json').version")"
