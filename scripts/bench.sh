#!/usr/bin/env bash
# Benchmark: keyslerp against gltfpack -af on a large rotation asset.
#
#   bash scripts/bench.sh [NODES] [KEYS] [RUNS]
#
# Writes a deterministic asset (NODES nodes x KEYS rotation keys at 24 fps,
# random axes, 10-170 degrees per key, random sign per key; default 200 x
# 2000, 6.5 MB), then times whole processes, RUNS each (default 7), and
# prints the median wall time and peak memory of each tool and their ratio.
# Compare ratios within one run: the machines are shared and noisy.
set -euo pipefail
cd "$(dirname "$0")/.."
nodes=${1:-200}
keys=${2:-2000}
runs=${3:-7}

cargo build --release --quiet --bin keyslerp --example make_large
if [ ! -f bench/node_modules/gltfpack/cli.js ]; then
  (cd bench && npm ci --no-audit --no-fund --loglevel=error)
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
./target/release/examples/make_large "$work/large.glb" "$nodes" "$keys"

# median wall seconds and peak RSS (KB) of a command over $runs runs
measure() {
  local name=$1; shift
  for _ in $(seq "$runs"); do
    /usr/bin/time -f "%e %M" -o "$work/t" "$@" >/dev/null 2>&1
    cat "$work/t"
  done | sort -n | awk -v n="$runs" -v name="$name" '
    { t[NR] = $1; m[NR] = $2 }
    END { printf "%-34s median %.3f s   peak %d KB\n", name, t[int((n + 1) / 2)], m[int((n + 1) / 2)] }'
}

echo "asset: $nodes nodes x $keys keys, $(stat -c %s "$work/large.glb") bytes"
k=$(measure "keyslerp resample --fps 30" ./target/release/keyslerp resample "$work/large.glb" -o "$work/k.glb" -q)
km=$(measure "keyslerp resample --space minkowski" ./target/release/keyslerp resample "$work/large.glb" -o "$work/km.glb" -q --space minkowski --on-invalid euclidean)
g=$(measure "gltfpack -af 30 -noq (node, WASM)" node bench/node_modules/gltfpack/cli.js -i "$work/large.glb" -o "$work/g.glb" -af 30 -noq)
echo "$k"; echo "$km"; echo "$g"
ks=$(echo "$k" | awk '{print $(NF-4)}'); gs=$(echo "$g" | awk '{print $(NF-4)}')
awk -v a="$ks" -v b="$gs" 'BEGIN { printf "keyslerp / gltfpack wall time: %.2f\n", a / b }'
echo "output sizes: keyslerp $(stat -c %s "$work/k.glb") bytes (float32), gltfpack $(stat -c %s "$work/g.glb") bytes (int16)"
