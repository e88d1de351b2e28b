#!/usr/bin/env bash
# `simslam slam`: a short generated sequence end to end (run folder, eval run
# on it), a pair folder (both sequences), and bad input failing with exit 2
# and one line. Usage: slam_cli.sh SIMSLAM_BINARY SOURCE_DIR
set -euo pipefail
simslam=$1
source "$(dirname "${BASH_SOURCE[0]}")/lib/common.bash"
expect_bad() {
  local name="$1" pattern="$2"
  shift 2
  expect_status2 "$name" "$simslam" slam "$@"
  grep -Eq -e "$pattern" "$tmp/stderr" || fail "$name: message '$(cat "$tmp/stderr")' does not match '$pattern'"
}

# 60 frames (2 s at 30 Hz) of a hand-held tour through a textured room.
cat >"$tmp/seq.yaml" <<'YAML'
scene: {type: procedural, num_rooms: 2, total_area: 30, texture_set: rich, furniture_density: 0.8, seed: 3}
trajectory: {type: tour, rate_hz: 30, max_speed: 0.5, camera_height: 1.4, motion: {model: handheld}}
camera: {width: 320, height: 240, hfov_deg: 70}
renderer: {preset: fast}
sensor: {depth: {model: kinect_v1}}
seed: 2
YAML
"$simslam" generate "$tmp/seq.yaml" --out "$tmp/seq" --frames 60 -q >/dev/null

"$simslam" slam "$tmp/seq" --out "$tmp/run" --depth sensor -q >"$tmp/stdout"
grep -q "60 frames, 60 tracked" "$tmp/stdout" || fail "summary: $(cat "$tmp/stdout")"
for f in trajectory.txt keyframes.txt map.ply grid.pgm grid.yaml timing.json run.json; do
  [ -s "$tmp/run/$f" ] || fail "run folder: $f missing"
done
/usr/bin/python3 - "$tmp/run/run.json" "$tmp/run/timing.json" <<'PY'
import json, sys
run, timing = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
assert run["schema"] == "simslam.slam/1" and run["depth"] == "sensor", run
assert run["tracked_fraction"] == 1.0 and run["frames_skipped"] == 0, run
for stage in ("features", "tracking", "local_ba", "loop_detection", "optimization", "frame"):
    assert stage in timing, stage
assert timing["frame"]["count"] == 60 and timing["frame"]["median_ms"] > 0, timing["frame"]
PY
"$simslam" eval run "$tmp/seq" "$tmp/run" --out "$tmp/report" >"$tmp/eval.txt"
/usr/bin/python3 - "$tmp/report/metrics.json" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))
assert m["matched"] == 60, m["matched"]
assert m["ate"]["rmse"] < 0.03, m["ate"]
PY

# A pair folder: both sequences, each into its own run folder.
mkdir -p "$tmp/pair"
cp -r "$tmp/seq" "$tmp/pair/first"
cp -r "$tmp/seq" "$tmp/pair/second"
"$simslam" slam "$tmp/pair" --out "$tmp/pair_run" --frames 20 -q >"$tmp/stdout"
[ -s "$tmp/pair_run/first/run.json" ] && [ -s "$tmp/pair_run/second/run.json" ] || fail "pair: $(cat "$tmp/stdout")"

expect_bad "missing sequence" "nowhere: not a folder" "$tmp/nowhere" --out "$tmp/x"
expect_bad "mono depth" "--depth mono: needs --depth-model PATH" "$tmp/seq" --out "$tmp/x" --depth mono
expect_bad "unknown depth" "--depth: unknown source 'lidar'" "$tmp/seq" --out "$tmp/x" --depth lidar
expect_bad "bad camera" "--camera: fx and fy must be > 0" "$tmp/seq" --out "$tmp/x" --camera "320 240 0 0 160 120"
printf 'tracking:\n  min_inliers: 2\n' >"$tmp/bad.yaml"
expect_bad "bad config" "bad.yaml:[0-9]+: tracking: min_inliers must be >= 6" "$tmp/seq" --out "$tmp/x" -c "$tmp/bad.yaml"
mkdir -p "$tmp/foreign" && echo mine >"$tmp/foreign/notes.txt"
expect_bad "foreign output folder" "holds no SLAM run .*--force" "$tmp/seq" --out "$tmp/foreign"
[ "$(cat "$tmp/foreign/notes.txt")" = mine ] || fail "foreign output folder was touched"
rm -f "$tmp/seq/associations_sensor.txt"
expect_bad "no sensor channel" "--depth sensor needs associations_sensor.txt" "$tmp/seq" --out "$tmp/x" --depth sensor
echo "slam_cli: ok"
