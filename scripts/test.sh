#!/usr/bin/env bash
# Sets up what the test suite needs on a fresh machine (the Node packages it
# runs: the Khronos glTF-Validator) and runs every test.
set -euo pipefail
cd "$(dirname "$0")/.."

if ! command -v node >/dev/null 2>&1; then
  echo "test.sh: installing Node.js" >&2
  apt-get update -qq && apt-get install -y -qq nodejs npm >/dev/null
fi
if [ ! -f tests/js/node_modules/gltf-validator/package.json ]; then
  (cd tests/js && npm ci --no-audit --no-fund --loglevel=error)
fi

cargo test --all-targets --locked
cargo test --doc --locked
