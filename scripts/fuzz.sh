#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (ASan + UBSan) and runs each for a bounded time, seeded
# with fuzz/corpus/<target>/ and the regression inputs fuzz/regressions/<target>/.
# Usage: scripts/fuzz.sh [SECONDS_PER_TARGET (default 60)] [BUILD_DIR (default build-fuzz)]
# A crash, leak, timeout or out-of-memory fails the run; the input is left in
# BUILD_DIR/findings/<target>/: fix the bug, then copy the input into fuzz/regressions/<target>/.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
build=${2:-build-fuzz}
PROPDUNE_DEPS_FUZZ=1 bash scripts/install-deps.sh
cmake -S . -B "$build" -G Ninja -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPROPDUNE_FUZZ=ON -DPROPDUNE_SANITIZE=ON \
  -DPROPDUNE_BUILD_TESTS=OFF -DPROPDUNE_BUILD_BENCH=OFF >/dev/null
targets=()
for f in fuzz/fuzz_*.cpp; do targets+=("$(basename "$f" .cpp)"); done
cmake --build "$build" --target "${targets[@]}"
status=0
for t in "${targets[@]}"; do
  work="$build/corpus/$t" findings="$build/findings/$t"
  mkdir -p "$work" "$findings"
  seeds=()
  for d in "fuzz/corpus/$t" "fuzz/regressions/$t"; do [[ -d $d ]] && seeds+=("$d"); done
  echo "fuzz: $t for $seconds s"
  if ! ASAN_OPTIONS=detect_leaks=1 "$build/bin/$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
      -artifact_prefix="$findings/" -print_final_stats=1 "$work" "${seeds[@]}" >"$build/$t.log" 2>&1; then
    echo "fuzz: $t FAILED; the input is in $findings/ (log: $build/$t.log)" >&2
    tail -40 "$build/$t.log" >&2
    status=1
  else
    grep -E '^stat::number_of_executed_units|^#[0-9]+.*DONE' "$build/$t.log" | tail -2 || true
  fi
done
exit $status
