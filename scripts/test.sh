#!/usr/bin/env bash
# Sets up what the test suite needs on a fresh machine, then runs every test:
#   - Node packages the tests run (the Khronos glTF-Validator, three.js and
#     its KHR_animation_pointer plugin, gltfpack), in tests/js;
#   - make and Debian's ninja-build, which the depfile tests drive;
#   - Debian's Chromium, which renders the report pages to pictures
#     (override with KEYSLERP_CHROMIUM);
#   - Blender as a Python module (PyPI bpy 5.0.1, Python 3.11), in a venv
#     under ~/.cache/keyslerp (override with KEYSLERP_BLENDER_PYTHON).
# Each step is skipped when already done.
set -euo pipefail
cd "$(dirname "$0")/.."

apt_install() {
  if [ -z "${APT_UPDATED:-}" ]; then apt-get update -qq; APT_UPDATED=1; fi
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "$@" >/dev/null
}

if ! command -v node >/dev/null 2>&1; then
  echo "test.sh: installing Node.js" >&2
  apt_install nodejs npm
fi
if [ ! -f tests/js/node_modules/gltf-validator/package.json ] || [ ! -f tests/js/node_modules/three/package.json ] \
  || [ ! -f tests/js/node_modules/@needle-tools/three-animation-pointer/package.json ] \
  || [ ! -f tests/js/node_modules/gltfpack/package.json ] \
  || [ ! -f tests/js/node_modules/@gltf-transform/cli/package.json ]; then
  (cd tests/js && npm ci --no-audit --no-fund --loglevel=error)
fi

# Make and Ninja, which the depfile tests drive.
if ! command -v make >/dev/null 2>&1 || ! command -v ninja >/dev/null 2>&1; then
  echo "test.sh: installing make and ninja-build" >&2
  apt_install make ninja-build
fi

if [ -z "${KEYSLERP_CHROMIUM:-}" ] && [ ! -x /usr/bin/chromium ]; then
  echo "test.sh: installing Chromium" >&2
  apt_install chromium
fi

if [ -z "${KEYSLERP_BLENDER_PYTHON:-}" ]; then
  venv="$HOME/.cache/keyslerp/bpy-5.0.1"
  if ! "$venv/bin/python" -c 'import bpy' >/dev/null 2>&1; then
    echo "test.sh: installing Blender (bpy 5.0.1) into $venv" >&2
    rm -rf "$venv"
    python3.11 -m venv "$venv" 2>/dev/null || python3 -m venv "$venv"
    "$venv/bin/pip" install -q --no-cache-dir bpy==5.0.1
    if ! "$venv/bin/python" -c 'import bpy' >/dev/null 2>&1; then
      # bpy needs the X11/GL client libraries even headless.
      apt_install libx11-6 libxrender1 libxfixes3 libxi6 libxkbcommon0 libsm6 libice6 libgl1
    fi
  fi
  export KEYSLERP_BLENDER_PYTHON="$venv/bin/python"
fi

cargo test --all-targets --locked
cargo test --doc --locked
# The math's tests again, optimised: the compiler makes vector instructions
# only then (the Minkowski plan's two-wide and AVX2 loops, the paired
# sines), and the tests that compare them with one value at a time test
# that code only there. The profile (Cargo.toml) compiles this crate as
# release does.
cargo test --profile math-test --locked --lib math::
