#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (ASan + UBSan) and runs each for FUZZ_SECONDS
# (default 30) from the corpus in tests/fuzz/corpus/ (copied, so the repository is not changed).
set -euo pipefail
cd "$(dirname "$0")/.."
if ! command -v clang++-14 >/dev/null || [ ! -e /usr/lib/llvm-14/lib/clang/14.0.6/lib/linux/libclang_rt.fuzzer-x86_64.a ]; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get install -y -qq clang-14 libclang-rt-14-dev >/dev/null
fi
CC=clang-14 CXX=clang++-14 cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DREVREPLAY_FUZZ=ON \
  -DREVREPLAY_NATIVE=OFF >/dev/null
cmake --build build-fuzz -j "$(nproc)" --target fuzz_config fuzz_trajectory fuzz_weights fuzz_sweep fuzz_part fuzz_manifest
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for t in config trajectory weights sweep part manifest; do
  mkdir -p "$work/$t"
  cp tests/fuzz/corpus/$t/* "$work/$t/"
  echo "fuzz: $t for ${FUZZ_SECONDS:-30} s" >&2
  if ! build-fuzz/tests/fuzz/fuzz_$t -max_total_time="${FUZZ_SECONDS:-30}" -timeout=10 -rss_limit_mb=2048 \
      -print_final_stats=1 -artifact_prefix="$work/" "$work/$t" > "$work/$t.log" 2>&1; then
    grep -v '^#' "$work/$t.log" | tail -40 >&2
    for a in "$work"/crash-* "$work"/timeout-* "$work"/oom-*; do
      [ -e "$a" ] && { echo "fuzz: failing input $a:" >&2; od -c "$a" | head -20 >&2; }
    done
    echo "fuzz: $t FAILED" >&2
    exit 1
  fi
  tail -3 "$work/$t.log"
done
