#!/usr/bin/env bash
# Prints the README's tables comparing keyslerp's reduction with
# glTF-Transform's `resample` on the shared assets, measured by the
# independent checker of tests/common/players.rs (tests/compare_reducers.rs).
set -euo pipefail
cd "$(dirname "$0")/.."
if [ ! -x tests/js/node_modules/.bin/gltf-transform ]; then
  (cd tests/js && npm ci --no-audit --no-fund --loglevel=error)
fi
cargo test --release --locked --test compare_reducers -- --nocapture 2>&1 | grep -E '^\||^keys in all'
