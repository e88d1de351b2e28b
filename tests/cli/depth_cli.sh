#!/usr/bin/env bash
# The monocular depth network end to end through the real binary: `simslam
# depth` on held-out frames of both shipped cameras meets a delta1 floor
# (scored by `simslam eval depth`), `simslam slam --depth mono` tracks a
# short sequence, bad models fail with one line and exit 2, and the training
# script's smoke run (2 iterations on 8 frames) exports a model the C++ side
# loads. Usage: depth_cli.sh SIMSLAM_BINARY SOURCE_DIR
set -euo pipefail
simslam=$1
src=$2
source "$(dirname "${BASH_SOURCE[0]}")/lib/common.bash"
model="$src/depth/models/fastdepth_sim.onnx"
# Floors under the shipped model's held-out figures (docs/depth.md) with a
# margin for the few frames scored here; a broken pipeline (wrong scale,
# wrong channel order, no focal rescale) scores far below them.
min_delta1_320=0.75
min_delta1_640=0.70
min_tracked=0.95

# Held-out seeds (never trained on: tools/train_depth.py trains on 1000-1143).
held_out() {  # held_out NAME CAMERA: 8 frames 0.5 s apart
  cat >"$tmp/$1.yaml" <<YAML
scene: {type: procedural, layout: apartment, num_rooms: 3, total_area: 40, furniture_density: 0.5, texture_set: mixed, seed: 5302}
trajectory: {type: tour, rate_hz: 2, max_speed: 0.5, camera_height: 1.4, motion: {model: handheld}, tour: {max_rooms: 3}}
camera: $2
renderer: {preset: fast}
output: {range: false}
seed: 5302
YAML
  "$simslam" generate "$tmp/$1.yaml" --out "$tmp/$1" --frames 8 -q >/dev/null
}
check_delta1() {  # check_delta1 SEQ MIN
  "$simslam" depth "$tmp/$1" --out "$tmp/$1_mono" --model "$model" -q >/dev/null
  [ "$(grep -vc '^#' "$tmp/$1_mono/depth.txt")" -eq 8 ] || fail "$1: depth.txt does not list 8 frames"
  "$simslam" eval depth --gt "$tmp/$1/depth" --est "$tmp/$1_mono/depth" --json "$tmp/$1.json" >/dev/null
  /usr/bin/python3 - "$tmp/$1.json" "$2" "$1" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))
d1 = m["all"]["delta1"]
assert d1 >= float(sys.argv[2]), f"{sys.argv[3]}: delta1 {d1:.3f} < {sys.argv[2]} (AbsRel {m['all']['abs_rel']:.3f})"
PY
}
held_out hfov90 "{width: 320, height: 240, hfov_deg: 90}"
check_delta1 hfov90 "$min_delta1_320"
held_out fr1 "{width: 640, height: 480, fx: 517.3, fy: 516.5, cx: 318.6, cy: 255.3}"
check_delta1 fr1 "$min_delta1_640"

# SLAM on the network's depth: 60 frames at 30 Hz, tracked throughout.
cat >"$tmp/seq.yaml" <<'YAML'
scene: {type: procedural, num_rooms: 2, total_area: 30, texture_set: rich, furniture_density: 0.8, seed: 5301}
trajectory: {type: tour, rate_hz: 30, max_speed: 0.5, camera_height: 1.4, motion: {model: handheld}}
camera: {width: 320, height: 240, hfov_deg: 70}
renderer: {preset: fast}
output: {range: false}
seed: 5301
YAML
"$simslam" generate "$tmp/seq.yaml" --out "$tmp/seq" --frames 60 -q >/dev/null
"$simslam" slam "$tmp/seq" --out "$tmp/run" --depth mono --depth-model "$model" -q >"$tmp/stdout"
/usr/bin/python3 - "$tmp/run/run.json" "$tmp/run/timing.json" "$min_tracked" <<'PY'
import json, sys
run, timing = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
assert run["depth"] == "mono" and run["depth_model"].endswith("fastdepth_sim.onnx"), run
assert run["tracked_fraction"] >= float(sys.argv[3]), run["tracked_fraction"]
assert timing["depth"]["count"] == 60, timing["depth"]
PY

expect_bad() {
  local name="$1" pattern="$2"
  shift 2
  expect_status2 "$name" "$simslam" "$@"
  grep -Fq -e "$pattern" "$tmp/stderr" || fail "$name: message '$(cat "$tmp/stderr")' lacks '$pattern'"
}
expect_bad "mono without a model" "--depth mono: needs --depth-model PATH" slam "$tmp/seq" --out "$tmp/x" --depth mono
[ ! -e "$tmp/x" ] || fail "mono without a model: created the output folder"
expect_bad "missing model" "$tmp/none.onnx: no such model file" \
  slam "$tmp/seq" --out "$tmp/x" --depth mono --depth-model "$tmp/none.onnx"
printf '\377%.0s' {1..4000} >"$tmp/corrupt.onnx"
expect_bad "corrupt model" "$tmp/corrupt.onnx: " depth "$tmp/seq" --out "$tmp/x" --model "$tmp/corrupt.onnx"
expect_bad "wrong input shape" "model input is 1x1x96x128" \
  slam "$tmp/seq" --out "$tmp/x" --depth mono --depth-model "$src/tests/depth/data/wrong_input_shape.onnx"

# The training script's smoke run, when Debian's torch is there (CI installs
# python3-torch python3-onnx python3-opencv through tools/install-deps.sh).
if /usr/bin/python3 -c "import torch, onnx, cv2" 2>/dev/null; then
  /usr/bin/python3 "$src/tools/train_depth.py" --simslam "$simslam" --data "$tmp/train_data" \
    --train-seeds 9000:9001 --heldout-seeds "" --frames 8 --max-iters 2 --batch 4 \
    --out "$tmp/smoke.onnx" --fixtures "$tmp/smoke_fixtures" >"$tmp/train.log" 2>&1 ||
    fail "train_depth.py smoke run: $(tail -3 "$tmp/train.log")"
  grep -q "cv2.dnn vs torch max diff" "$tmp/train.log" || fail "smoke run: no parity check in $(cat "$tmp/train.log")"
  "$simslam" depth "$tmp/hfov90" --out "$tmp/smoke_out" --model "$tmp/smoke.onnx" -q >/dev/null ||
    fail "the C++ side cannot run the smoke model"
else
  echo "depth_cli: training smoke test skipped: /usr/bin/python3 lacks torch, onnx or cv2 (apt-get install python3-torch python3-onnx python3-opencv)"
fi
echo "depth_cli: ok"
