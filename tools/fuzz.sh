#!/usr/bin/env bash
# Builds the libFuzzer targets of fuzz/ with clang (ASan + UBSan) in BUILD
# and runs each for SECONDS on its committed seed corpus, JOBS at a time.
# New inputs go to BUILD/corpus/<target>, crashes and hangs to
# BUILD/artifacts/<target>/; exit 1 on any finding. docs/fuzzing.md.
# Usage: tools/fuzz.sh BUILD SECONDS [JOBS] [TARGET...]
set -euo pipefail
build=${1:?usage: fuzz.sh BUILD SECONDS [JOBS] [TARGET...]}
seconds=${2:?usage: fuzz.sh BUILD SECONDS [JOBS] [TARGET...]}
jobs=${3:-2}
shift $(($# < 3 ? $# : 3))
src=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(ply pgm tum trajectory calibration config png)

if ! command -v clang++ >/dev/null; then
  echo "fuzz.sh: clang++ not found (tools/install-deps.sh installs clang)" >&2
  exit 77  # ctest's skip code for the fuzz label
fi
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
cmake -S "$src/fuzz" -B "$build" -DCMAKE_CXX_COMPILER=clang++ "${launcher[@]}" >/dev/null
cmake --build "$build" -j"$(nproc)" --target $(printf 'fuzz_%s ' "${targets[@]}") >/dev/null

# One target: its figures on one line; the log stays in BUILD/logs.
run_one() {
  local t=$1
  mkdir -p "$build/corpus/$t" "$build/artifacts/$t" "$build/logs"
  local log="$build/logs/$t.log" rc=0
  # -timeout: an input taking > 10 s is a hang; -rss_limit_mb: > 2 GB is a finding
  # (a reader allocating what the file cannot hold).
  ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=0 UBSAN_OPTIONS=print_stacktrace=1 \
    LSAN_OPTIONS=suppressions="$src/fuzz/lsan.supp" \
    nice -n 10 "$build/fuzz_$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
    -max_len=65536 -print_final_stats=1 -artifact_prefix="$build/artifacts/$t/" \
    "$build/corpus/$t" "$src/fuzz/corpus/$t" >"$log" 2>&1 || rc=$?
  local runs cov
  runs=$(grep -Eo 'stat::number_of_executed_units: *[0-9]+' "$log" | grep -Eo '[0-9]+$' || echo "?")
  cov=$(grep -Eo 'cov: [0-9]+ ft: [0-9]+ corp: [0-9]+' "$log" | tail -n1 || true)
  if [ $rc -eq 0 ]; then
    echo "fuzz_$t: ok, ${seconds} s, $runs executions, $cov"
  else
    echo "fuzz_$t: FAILED (exit $rc), see $log and $build/artifacts/$t/" >&2
    grep -E 'ERROR|SUMMARY|deadly signal|timeout|out-of-memory' "$log" | head -n 5 >&2 || true
  fi
  return $rc
}

status=0
pids=()
for t in "${targets[@]}"; do
  run_one "$t" &
  pids+=($!)
  if [ ${#pids[@]} -ge "$jobs" ]; then
    wait "${pids[0]}" || status=1
    pids=("${pids[@]:1}")
  fi
done
for p in "${pids[@]}"; do wait "$p" || status=1; done
exit $status
