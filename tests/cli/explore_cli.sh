#!/usr/bin/env bash
# `simslam explore`: a short closed-loop run on the small apartment (frontier
# policy, SLAM pose) that reaches a stated coverage and records a sequence
# that `simslam slam` and `simslam eval run` accept; a two-seed batch table
# with the oracle; bad input failing with exit 2, one line, and the partial
# run marked incomplete. Usage: explore_cli.sh SIMSLAM_BINARY SOURCE_DIR
set -euo pipefail
simslam=$1
src=$2
source "$(dirname "${BASH_SOURCE[0]}")/lib/common.bash"
config="$src/configs/explore/small_apartment.yaml"
expect_bad() {
  local name="$1" pattern="$2"
  shift 2
  expect_status2 "$name" "$simslam" explore "$@"
  grep -Eq -e "$pattern" "$tmp/stderr" || fail "$name: message '$(cat "$tmp/stderr")' does not match '$pattern'"
}
# A run that failed part-way looks incomplete: the marker, and metrics.json says so.
expect_incomplete() {
  local name="$1" run="$2"
  [ -e "$run/.incomplete" ] || fail "$name: no $run/.incomplete"
  /usr/bin/python3 -c 'import json,sys; m=json.load(open(sys.argv[1])); assert m["complete"] is False and m["reason"], m' \
    "$run/metrics.json" || fail "$name: metrics.json does not say incomplete"
}

# 150 discrete steps cover at least 40 % of the flat (measured 57 %).
"$simslam" explore "$config" --out "$tmp/run" --steps 150 --record -q >"$tmp/stdout"
grep -q "150 steps" "$tmp/stdout" || fail "summary: $(cat "$tmp/stdout")"
for f in metrics.json coverage.csv coverage.png topdown.png report.html timing.json; do
  [ -s "$tmp/run/$f" ] || fail "run folder: $f missing"
done
[ ! -e "$tmp/run/.incomplete" ] || fail "a complete run left .incomplete"
/usr/bin/python3 - "$tmp/run/metrics.json" "$tmp/run/coverage.csv" <<'PY'
import csv, json, sys
m = json.load(open(sys.argv[1]))
assert m["complete"] is True and m["steps"] == 150, m
assert m["coverage"] >= 0.40, m["coverage"]
assert m["explorable_m2"] > 30, m["explorable_m2"]
assert m["ate_rmse_m"] is not None and m["ate_rmse_m"] < 0.2, m["ate_rmse_m"]
assert 0.0 < m["grid_iou"] <= 1.0, m["grid_iou"]
rows = list(csv.DictReader(open(sys.argv[2])))
assert len(rows) == 150 and list(rows[0]) == ["step", "t_s", "coverage_m2", "coverage_pct", "collisions", "path_m"], rows[0]
assert abs(float(rows[-1]["coverage_pct"]) - 100 * m["coverage"]) < 1e-3
PY
grep -q "data:image/png;base64," "$tmp/run/report.html" || fail "report.html does not embed its images"

# The recorded sequence replays offline.
seq="$tmp/run/sequence"
for f in rgb.txt depth.txt groundtruth.txt associations.txt calibration.yaml gt_cloud.ply scene.ply manifest.json; do
  [ -s "$seq/$f" ] || fail "sequence: $f missing"
done
[ "$(ls "$seq/rgb" | wc -l)" -eq 150 ] || fail "sequence: expected 150 rgb images"
grep -q "^camera_height: 0.8 " "$seq/calibration.yaml" || fail "calibration.yaml: not the nominal mount height"
"$simslam" slam "$seq" --out "$tmp/slam" -q >"$tmp/slam.txt" || fail "slam on the recording: $(cat "$tmp/slam.txt")"
"$simslam" eval run "$seq" "$tmp/slam" --out "$tmp/report" >"$tmp/eval.txt" || fail "eval run: $(cat "$tmp/eval.txt")"
/usr/bin/python3 -c 'import json,sys; m=json.load(open(sys.argv[1])); assert m["matched"] >= 100, m["matched"]' \
  "$tmp/report/metrics.json" || fail "eval run: too few matched poses"

# Batch over two scene seeds with the oracle pose: one table.
"$simslam" explore "$config" --seeds 5-6 --steps 20 --pose oracle --out "$tmp/batch" -q >"$tmp/stdout"
[ -s "$tmp/batch/seed_5/metrics.json" ] && [ -s "$tmp/batch/seed_6/metrics.json" ] || fail "batch: runs missing"
grep -q "coverage (%)" "$tmp/batch/table.md" || fail "batch: table.md: $(cat "$tmp/batch/table.md")"
/usr/bin/python3 -c 'import json,sys; t=json.load(open(sys.argv[1])); assert t["seeds"]==[5,6] and t["coverage"]["n"]==2, t' \
  "$tmp/batch/table.json" || fail "batch: table.json"

expect_bad "unknown policy" "--policy: unknown policy 'teleport'" "$config" --out "$tmp/x" --policy teleport
expect_bad "unknown pose" "--pose: unknown pose source 'gps'" "$config" --out "$tmp/x" --pose gps
expect_bad "external without agent" "needs an agent command" "$config" --out "$tmp/x" --policy external
printf 'scene: {type: procedural, seed: 1}\nrobot: {radius: 0.18, wheels: 2}\n' >"$tmp/key.yaml"
expect_bad "unknown key" "key.yaml:2: .*wheels" "$tmp/key.yaml" --out "$tmp/x"
expect_bad "bad seeds" "--seeds: " "$config" --out "$tmp/x" --seeds 9-3

expect_bad "agent exits" "agent" "$config" --out "$tmp/exits" --steps 5 -q --policy external --agent "exit 0"
expect_incomplete "agent exits" "$tmp/exits"
expect_bad "agent garbage" "agent" "$config" --out "$tmp/garbage" --steps 5 -q --policy external \
  --agent "while read line; do echo 'fly to the moon'; done"
expect_incomplete "agent garbage" "$tmp/garbage"
# Inside the outer west wall (0.12 m thick) of the flat, half-way up: the
# scene's bounds from its exported mesh.
"$simslam" scene "$src/configs/scenes/small_apartment.yaml" --out "$tmp/scene.ply" >/dev/null
start=$(/usr/bin/python3 - "$tmp/scene.ply" <<'PY'
import struct, sys
data = open(sys.argv[1], "rb").read()
end = data.index(b"end_header\n") + len(b"end_header\n")
sizes = {"float": 4, "double": 8, "uchar": 1, "uint8": 1, "int": 4, "uint": 4, "short": 2, "ushort": 2}
count, props, in_vertex = 0, [], False
for line in data[:end].decode().splitlines():
    words = line.split()
    if words[:2] == ["element", "vertex"]:
        count, in_vertex = int(words[2]), True
    elif words[:1] == ["element"]:
        in_vertex = False
    elif words[:1] == ["property"] and in_vertex:
        props.append((words[-1], words[1]))
stride = sum(sizes[t] for _, t in props)
offset = {name: sum(sizes[t] for _, t in props[:i]) for i, (name, _) in enumerate(props)}
xs, ys = [], []
for v in range(count):
    base = end + v * stride
    xs.append(struct.unpack_from("<f", data, base + offset["x"])[0])
    ys.append(struct.unpack_from("<f", data, base + offset["y"])[0])
print(f"{min(xs) + 0.06:.3f}, {0.5 * (min(ys) + max(ys)):.3f}")
PY
)
sed "s/^  camera_height: 0.8 .*/  camera_height: 0.8\n  start: [$start, 0]/" "$config" >"$tmp/wall.yaml"
expect_bad "start in a wall" "robot.start: .*inside" "$tmp/wall.yaml" --out "$tmp/wall" --steps 5 -q
expect_incomplete "start in a wall" "$tmp/wall"
# A config may name its scene's YAML file instead of repeating it: the same
# scene, so the same explorable area and the same oracle run.
/usr/bin/python3 - "$config" "$tmp" <<'PY'
import sys
lines = open(sys.argv[1]).read().splitlines(keepends=True)
start = next(i for i, l in enumerate(lines) if l.startswith("scene:"))
end = next(i for i in range(start + 1, len(lines)) if not lines[i].startswith(" "))
open(sys.argv[2] + "/scene.yaml", "w").write("".join(lines[start:end]))
open(sys.argv[2] + "/named.yaml", "w").write("".join(lines[:start] + ["scene: scene.yaml\n"] + lines[end:]))
PY
"$simslam" explore "$config" --out "$tmp/inline" --steps 10 --pose oracle -q >/dev/null
"$simslam" explore "$tmp/named.yaml" --out "$tmp/named" --steps 10 --pose oracle -q >/dev/null
/usr/bin/python3 - "$tmp/inline/metrics.json" "$tmp/named/metrics.json" <<'PY' || fail "named scene file: not the inline scene"
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:])
assert a["explorable_m2"] == b["explorable_m2"] and a["coverage"] == b["coverage"], (a["explorable_m2"], b["explorable_m2"])
PY

# Monocular depth in the loop: the SLAM and the obstacle layer see the
# shipped network's depth; 60 steps still track and stay near the truth
# (measured: ATE 0.08 m, against 0.006 m with exact depth), and the run
# says which depth.
model="$src/depth/models/fastdepth_sim.onnx"
"$simslam" explore "$config" --out "$tmp/mono" --steps 60 --depth mono --depth-model "$model" -q >"$tmp/stdout"
/usr/bin/python3 - "$tmp/mono/metrics.json" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))
assert m["complete"] is True and m["config"]["depth"] == "mono", m["config"]
assert m["ate_rmse_m"] is not None and m["ate_rmse_m"] < 0.3, m["ate_rmse_m"]
PY
expect_bad "mono without a model" "depth.source: mono needs the network" "$config" --out "$tmp/nomodel" --depth mono -q
expect_bad "sensor without a sensor model" "depth.source: sensor needs a depth sensor model" "$config" \
  --out "$tmp/nosensor" --depth sensor -q
expect_bad "unknown depth source" "depth.source: unknown source 'lidar'" "$config" --out "$tmp/lidar" --depth lidar -q
echo "explore_cli: ok"
