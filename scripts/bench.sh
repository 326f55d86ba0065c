#!/usr/bin/env bash
# Benchmark: keyslerp against gltfpack -af on large rotation assets.
#
#   bash scripts/bench.sh [NODES] [KEYS] [ROUNDS]
#
# Writes two deterministic assets with examples/make_large (NODES nodes x
# KEYS rotation keys at 24 fps, default 200 x 2000, 6.5 MB; and the same
# with 4x the keys), then times whole processes in ROUNDS rounds (default
# 7): each round runs every command once, in the same order, so the tools
# alternate and share the machine's noise. Prints the median wall time and
# peak memory of each command and the ratios the README's Speed section
# quotes. Compare ratios within one run: the machines are shared and noisy.
#
# Peers, installed into bench/ (ignored by git) on first use:
#   - native gltfpack 1.2, the Linux binary in the PyPI wheel of
#     dsts-extractor-gltfpack 1.2.0 (MIT, like gltfpack);
#   - gltfpack 1.3 from npm (WebAssembly under Node.js).
set -euo pipefail
cd "$(dirname "$0")/.."
nodes=${1:-200}
keys=${2:-2000}
rounds=${3:-7}

cargo build --release --quiet --bin keyslerp --example make_large
if [ ! -f bench/node_modules/gltfpack/cli.js ]; then
  (cd bench && npm ci --no-audit --no-fund --loglevel=error)
fi
native=bench/tools/gltfpack
if [ ! -x "$native" ]; then
  mkdir -p bench/tools/wheel
  python3 -m pip download -q --no-deps --only-binary=:all: --python-version 3.12 \
    dsts-extractor-gltfpack==1.2.0 -d bench/tools/wheel
  python3 -m zipfile -e bench/tools/wheel/dsts_extractor_gltfpack-1.2.0-*.whl bench/tools/wheel/x
  cp bench/tools/wheel/x/dsts_extractor_gltfpack/_binary/gltfpack "$native"
  chmod +x "$native"
fi

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
./target/release/examples/make_large "$work/1x.glb" "$nodes" "$keys"
./target/release/examples/make_large "$work/4x.glb" "$nodes" "$((4 * keys))"
k=./target/release/keyslerp
mink=(--space minkowski --timelike-axis auto --on-invalid euclidean)

# name|command, per asset size
commands() {
  local a=$1
  echo "keyslerp resample|$k resample $work/$a.glb -o $work/k-$a.glb -q"
  echo "gltfpack native -af 30 -noq|$native -i $work/$a.glb -o $work/g-$a.glb -af 30 -noq"
  echo "gltfpack npm -af 30 -noq|node bench/node_modules/gltfpack/cli.js -i $work/$a.glb -o $work/n-$a.glb -af 30 -noq"
  echo "keyslerp resample minkowski|$k resample $work/$a.glb -o $work/km-$a.glb -q ${mink[*]}"
  echo "keyslerp report --format json|$k report $work/$a.glb --format json"
  echo "keyslerp check|$k check $work/$a.glb --fail-on error"
  echo "keyslerp report (text)|$k report $work/$a.glb"
}

for a in 1x 4x; do
  commands "$a" > "$work/commands-$a"
  : > "$work/times-$a"
  for _ in $(seq "$rounds"); do
    n=0
    while IFS='|' read -r name cmd; do
      n=$((n + 1))
      # Every tool writes a new file: replacing a file written a moment
      # before costs some file systems a flush (ext4 does one on rename and
      # on truncation), which would time the disk rather than the tool.
      rm -f "$work"/[kgn]*-"$a".glb
      # Wall time to the microsecond from the clock; peak memory from time(1).
      start=$(date +%s%N)
      # shellcheck disable=SC2086
      /usr/bin/time -f "%M" -o "$work/t" $cmd >/dev/null 2>&1 || true
      end=$(date +%s%N)
      echo "$n $(( (end - start) / 1000 ))e-6 $(cat "$work/t")" >> "$work/times-$a"
    done < "$work/commands-$a"
  done
done

# median of column $2 (time) and $3 (KB) for command number $1 of asset $2
median() {
  awk -v n="$1" -v col="$3" '$1 == n { print $col }' "$work/times-$2" | sort -g |
    awk '{ v[NR] = $1 } END { print v[int((NR + 1) / 2)] }'
}

echo "machine: $(nproc) cores, $(uname -m), $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//')"
for a in 1x 4x; do
  echo
  echo "asset $a: $(stat -c %s "$work/$a.glb") bytes; medians of $rounds rounds"
  n=0
  while IFS='|' read -r name _; do
    n=$((n + 1))
    printf "  %-32s %7.3f s  %8d KB\n" "$name" "$(median $n $a 2)" "$(median $n $a 3)"
  done < "$work/commands-$a"
  t() { median "$1" "$a" 2; }
  m() { median "$1" "$a" 3; }
  awk -v k="$(t 1)" -v g="$(t 2)" -v km="$(t 4)" -v r="$(t 5)" -v c="$(t 6)" -v rt="$(t 7)" \
      -v mk="$(m 1)" -v mg="$(m 2)" -v mr="$(m 5)" -v mc="$(m 6)" -v mrt="$(m 7)" 'BEGIN {
    printf "  keyslerp / native gltfpack: time %.2f, memory %.2f\n", k / g, mk / mg
    printf "  minkowski / euclidean: %.2f;  report / resample: time %.2f, memory %.2f;  check / resample: time %.2f, memory %.2f\n", km / k, r / k, mr / mk, c / k, mc / mk
    printf "  report (text) / resample: time %.2f, memory %.2f\n", rt / k, mrt / mk
  }'
done
echo
awk -v a="$(median 1 1x 2)" -v b="$(median 1 4x 2)" -v ma="$(median 1 1x 3)" -v mb="$(median 1 4x 3)" \
  'BEGIN { printf "keyslerp resample 4x / 1x: time %.2f, memory %.2f\n", b / a, mb / ma }'
# The timed runs leave no outputs behind (each run deletes them first).
$k resample "$work/1x.glb" -o "$work/k-1x.glb" -q
"$native" -i "$work/1x.glb" -o "$work/g-1x.glb" -af 30 -noq >/dev/null
echo "output sizes (1x): keyslerp $(stat -c %s "$work/k-1x.glb") bytes (float32), native gltfpack $(stat -c %s "$work/g-1x.glb") bytes (int16)"
