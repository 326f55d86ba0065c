#!/usr/bin/env bash
# Fuzzes the checked model and resample, report and check (not run by CI).
#   scripts/fuzz.sh [SECONDS]    default 600 per target
# Targets (fuzz/fuzz_targets): `bytes` takes arbitrary bytes as a glTF/GLB
# file, seeded with the samples and every shared GLB; `mutate` mutates the
# samples and shared assets in their JSON and buffers. Each runs with a
# 4 GiB memory limit and a limit per input of 10 s (`mutate`: 60 s). Every
# input that made a target fail is kept in fuzz/regressions/ (a `mutate`
# input as the self-contained .gltf it produced), where
# tests/fuzz_regressions.rs replays it on stable.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-600}"
root="$(pwd)"
shared="$root/../shared/assets"
command -v cargo-fuzz >/dev/null || cargo install cargo-fuzz --locked
export KEYSLERP_FUZZ_ASSETS="$root/samples:$shared"

mkdir -p fuzz/corpus/bytes fuzz/corpus/mutate fuzz/regressions
find samples "$shared" -name '*.glb' -exec cp {} fuzz/corpus/bytes/ \; 2>/dev/null || true
cp samples/pointer-and-extras.gltf fuzz/corpus/bytes/
cp fuzz/regressions/* fuzz/corpus/bytes/ 2>/dev/null || true

cd fuzz
cargo +nightly fuzz build
# Seconds per input: a `mutate` input is a whole shared asset, which this
# sanitised, instrumented build takes up to about 10 s to resample, report,
# check and reduce under every option set (a release build: 0.1 s), and
# libFuzzer stops at the first input over the limit.
for target in bytes:10 mutate:60; do
  timeout="${target#*:}"
  target="${target%:*}"
  echo "fuzz.sh: $target for $seconds s" >&2
  set +e
  cargo +nightly fuzz run "$target" "corpus/$target" -- \
    -max_total_time="$seconds" -rss_limit_mb=4096 -timeout="$timeout" -print_final_stats=1 2>&1 | tail -n 25
  set -e
done

# Keep what failed as regression inputs (crashes, panics, running out of
# memory or time; not the slow units libFuzzer also writes).
for f in artifacts/bytes/*; do
  [ -f "$f" ] || continue
  case "$(basename "$f")" in slow-unit-*) continue ;; esac
  cp "$f" "regressions/bytes-$(basename "$f")"
done
for f in artifacts/mutate/*; do
  [ -f "$f" ] || continue
  case "$(basename "$f")" in slow-unit-*) continue ;; esac
  KEYSLERP_FUZZ_WRITE="regressions/mutate-$(basename "$f").gltf" \
    cargo +nightly fuzz run mutate "$f" -- -runs=1 >/dev/null 2>&1 || true
done
ls regressions
