#!/usr/bin/env bash
# `make bench`: runs every Google Benchmark binary and prints its table.
set -euo pipefail
build="$1"
for b in "$build"/bin/bench_*; do
  [ -x "$b" ] || continue
  echo "== $(basename "$b")"
  "$b" --benchmark_min_time=0.2
done
