#!/usr/bin/env bash
# `simslam generate`: bad input exits 2 with one stderr line (unknown key with
# file:line, a folder that is not a dataset, speed 0, a bad --shard); a run
# killed with SIGKILL mid-way and resumed equals an uninterrupted run byte
# for byte; the shipped demo pair lands in its IoU range.
# Usage: generate_cli.sh SIMSLAM_BINARY SOURCE_DIR
set -euo pipefail
simslam="$1"
src="$2"
source "$(dirname "${BASH_SOURCE[0]}")/lib/common.bash"


# A small, fast sequence: 80x60 at 10 Hz.
small_config "$tmp/ok.yaml" 80 60

# expect_bad NAME EXPECTED_MESSAGE_REGEX ARGS...: exit 2, exactly one stderr line matching.
expect_bad() {
  local name="$1" pattern="$2"
  shift 2
  expect_status2 "$name" "$simslam" generate "$@"
  grep -Eq -e "$pattern" "$tmp/stderr" || fail "$name: message '$(cat "$tmp/stderr")' does not match '$pattern'"
}

# --- bad input
sed 's/^renderer:/rendrer:/' "$tmp/ok.yaml" >"$tmp/unknown.yaml"
expect_bad "unknown key" "unknown.yaml:4: rendrer: unknown key \(did you mean 'renderer'\?\)$" \
  "$tmp/unknown.yaml" --out "$tmp/out_unknown"
[ ! -e "$tmp/out_unknown" ] || fail "unknown key: output folder created"

sed 's/max_speed: 0.6/max_speed: 0/' "$tmp/ok.yaml" >"$tmp/speed0.yaml"
expect_bad "speed 0" "speed0.yaml:2: trajectory.max_speed: 0 is outside \(0, 100\] m/s$" "$tmp/speed0.yaml" --out "$tmp/out_speed"

mkdir -p "$tmp/photos" && echo holiday >"$tmp/photos/beach.jpg"
expect_bad "foreign folder" "photos: exists and is not a simslam dataset \(use --force to write into it\)$" \
  "$tmp/ok.yaml" --out "$tmp/photos" --frames 5
[ "$(ls "$tmp/photos")" = "beach.jpg" ] || fail "foreign folder: something was written"

expect_bad "bad shard" "--shard: need 0 <= i < N, got '2/2'$" "$tmp/ok.yaml" --out "$tmp/out_shard" --shard 2/2
expect_bad "missing config" "nope.yaml: cannot open config file \(no such file\)$" "$tmp/nope.yaml" --out "$tmp/o"

# --- killed mid-way (SIGKILL, no chance to clean up) and resumed == uninterrupted
"$simslam" generate "$tmp/ok.yaml" --out "$tmp/full" -q >/dev/null
"$simslam" generate "$tmp/ok.yaml" --out "$tmp/killed" -q >/dev/null 2>&1 &
pid=$!
for _ in $(seq 1 600); do  # until a few frames are committed, at most 60 s
  [ "$(ls "$tmp/killed/.simslam/frames" 2>/dev/null | wc -l)" -ge 8 ] && break
  sleep 0.1
done
kill -KILL "$pid" 2>/dev/null || true
wait "$pid" 2>/dev/null || true
[ ! -e "$tmp/killed/manifest.json" ] || fail "kill: the run finished before it was killed (make it longer)"
expect_bad "interrupted without --resume" "holds an interrupted run" "$tmp/ok.yaml" --out "$tmp/killed"
"$simslam" generate "$tmp/ok.yaml" --out "$tmp/killed" --resume -q >"$tmp/stdout"
grep -Eq "verified on disk" "$tmp/stdout" || fail "resume: $(cat "$tmp/stdout")"
diff -r "$tmp/full" "$tmp/killed" >/dev/null || fail "resumed dataset differs: $(diff -rq "$tmp/full" "$tmp/killed" | head -3)"
expect_bad "complete without --resume" "already holds a complete dataset" "$tmp/ok.yaml" --out "$tmp/full"

# --- the demo pair: IoU in range, both sequences and the merged files
"$simslam" generate "$src/configs/demo_pair.yaml" --out "$tmp/pair" -q >"$tmp/stdout"
for f in first/rgb.txt first/gt_cloud.ply second/groundtruth.txt gt_cloud_merged.ply gt_grid_merged.pgm \
  gt_grid_merged.yaml pair.json manifest.json; do
  [ -s "$tmp/pair/$f" ] || fail "demo pair: $f missing"
done
python3 - "$tmp/pair/pair.json" <<'PY' || fail "demo pair: $(cat "$tmp/pair/pair.json")"
import json, sys
p = json.load(open(sys.argv[1]))
assert p["iou_in_range"] and p["iou_min"] <= p["iou"] <= p["iou_max"], p
PY
echo "generate_cli: ok"
