#!/usr/bin/env bash
# Before and after: one keyslerp command timed with the binary of an
# earlier revision and with the working tree's, alternately.
#
#   bash scripts/ab.sh REV [ROUNDS] -- ARGS...
#
# Builds REV (any git revision) in a temporary worktree and the working
# tree, then runs `keyslerp ARGS...` ROUNDS times with each (default 21),
# one after the other, so that both share the machine's noise, and prints
# the median wall time of each and their ratio. An output named `-o PATH`
# is removed before every run (replacing a file written a moment before
# costs ext4 a flush). Alternating runs of two binaries are steadier than
# the ratios of separate runs; the README's Speed section quotes some.
#
#   bash scripts/ab.sh HEAD~1 -- resample big.glb -o /tmp/out.glb -q
set -euo pipefail
cd "$(dirname "$0")/.."
rev=${1:?usage: scripts/ab.sh REV [ROUNDS] -- ARGS...}
shift
rounds=21
if [ "${1:-}" != "--" ]; then
  rounds=$1
  shift
fi
[ "${1:-}" = "--" ] || { echo "usage: scripts/ab.sh REV [ROUNDS] -- ARGS..." >&2; exit 2; }
shift

work=$(mktemp -d)
cleanup() {
  git worktree remove --force "$work/tree" 2>/dev/null || true
  git worktree prune
  rm -rf "$work"
}
trap cleanup EXIT
git worktree add --quiet --detach "$work/tree" "$rev"
# Both built by this checkout's toolchain and profile; the old one in a
# target folder of its own, kept between runs.
CARGO_TARGET_DIR="$PWD/target/ab" cargo build --release --quiet --manifest-path "$work/tree/Cargo.toml" --bin keyslerp
cargo build --release --quiet --bin keyslerp
cp target/ab/release/keyslerp "$work/before"
cp target/release/keyslerp "$work/after"

out=
args=("$@")
for i in "${!args[@]}"; do
  if [ "${args[$i]}" = "-o" ] && [ $((i + 1)) -lt ${#args[@]} ]; then
    out=${args[$((i + 1))]}
  fi
done

: > "$work/times"
for _ in $(seq "$rounds"); do
  for which in before after; do
    [ -z "$out" ] || rm -f "$out"
    start=$(date +%s%N)
    "$work/$which" "${args[@]}" > /dev/null 2>&1 || true
    end=$(date +%s%N)
    echo "$which $(( (end - start) / 1000 ))" >> "$work/times"
  done
done

median() {
  awk -v w="$1" '$1 == w { print $2 }' "$work/times" | sort -n |
    awk '{ v[NR] = $1 } END { print v[int((NR + 1) / 2)] / 1000 }'
}
before=$(median before)
after=$(median after)
echo "keyslerp ${args[*]}"
echo "  $rev: $before ms;  working tree: $after ms;  medians of $rounds alternating runs"
awk -v b="$before" -v a="$after" 'BEGIN { printf "  after / before: %.3f\n", a / b }'
