#!/usr/bin/env bash
# `simslam eval`: known-answer trajectory, map and view-metric evaluations
# through the command line, the JSON they write, and bad input failing with exit 2 and
# a one-line message. Usage: eval_cli.sh SIMSLAM_BINARY SOURCE_DIR
set -euo pipefail
simslam=$1
source "$(dirname "${BASH_SOURCE[0]}")/lib/common.bash"

# Ground truth: 20 poses, 10 Hz, on a square-ish path; the estimate is the
# same path 0.3 m / 0.4 m off in x / y: ATE 0.5 m without alignment, 0 with SE3.
for i in $(seq 0 19); do
  awk -v i="$i" 'BEGIN { printf "%.6f %.6f %.6f %.6f 0 0 0 1\n", 100 + i / 10, cos(i / 3), sin(i / 2), 0.1 * i }'
done >"$tmp/gt.txt"
awk '{ printf "%s %.6f %.6f %s %s %s %s %s\n", $1, $2 + 0.3, $3 + 0.4, $4, $5, $6, $7, $8 }' "$tmp/gt.txt" >"$tmp/est.txt"

"$simslam" eval traj --gt "$tmp/gt.txt" --est "$tmp/est.txt" --align none --json "$tmp/none.json" >"$tmp/out.txt"
grep -q "matched 20 pairs" "$tmp/out.txt" || fail "matched count not printed: $(cat "$tmp/out.txt")"
grep -Eq "^ATE \[m\] +0\.500000" "$tmp/out.txt" || fail "ATE row: $(cat "$tmp/out.txt")"
/usr/bin/python3 - "$tmp/none.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
assert d["schema"] == "simslam.eval/2", d["schema"]
assert d["matched"] == 20, d["matched"]
assert abs(d["ate"]["rmse"] - 0.5) < 1e-6, d["ate"]
assert d["ate"]["n"] == 20
assert d["alignment"]["type"] == "none"
for key in ("rpe_trans", "rpe_rot_deg", "e_trans", "e_rot_deg_per_m", "kitti"):
    assert key in d, key
PY

"$simslam" eval traj --gt "$tmp/gt.txt" --est "$tmp/est.txt" --align se3 --json "$tmp/se3.json" >/dev/null
/usr/bin/python3 - "$tmp/se3.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
assert d["ate"]["rmse"] < 1e-6, d["ate"]
assert abs(d["alignment"]["t"][0] + 0.3) < 1e-6 and abs(d["alignment"]["t"][1] + 0.4) < 1e-6, d["alignment"]
PY

# Map: a wall and the same wall 2 cm along its normal.
awk 'BEGIN { for (y = 0; y <= 50; y++) for (z = 0; z <= 50; z++) printf "0 %.2f %.2f\n", y / 50, z / 50 }' >"$tmp/gt.xyz"
awk '{ printf "0.02 %s %s\n", $2, $3 }' "$tmp/gt.xyz" >"$tmp/est.xyz"
"$simslam" eval map --gt "$tmp/gt.xyz" --est "$tmp/est.xyz" --json "$tmp/map.json" >/dev/null
/usr/bin/python3 - "$tmp/map.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
assert d["schema"] == "simslam.eval/2"
assert abs(d["ame_nn"]["rmse"] - 0.02) < 1e-6, d["ame_nn"]
assert "ame_nn_no_floor" in d
PY

# View metric: the wall x = 5 as a mesh, exact map points on it, the
# estimated cameras (looking along +x) 0.1 m to the side of the true ones:
# AME 0.1 m, RME 0.
cat >"$tmp/wall.ply" <<'PLY'
ply
format ascii 1.0
element vertex 4
property float x
property float y
property float z
element face 2
property list uchar int vertex_indices
end_header
5 -2 -2
5 2 -2
5 2 2
5 -2 2
3 0 1 2
3 0 2 3
PLY
awk 'BEGIN { for (y = -5; y <= 5; y++) for (z = -5; z <= 5; z++) printf "5 %.1f %.1f\n", y / 10, z / 10 }' >"$tmp/wall_map.xyz"
printf '1 0 0 0 -0.5 0.5 -0.5 0.5\n2 0.5 0 0 -0.5 0.5 -0.5 0.5\n3 1 0 0 -0.5 0.5 -0.5 0.5\n' >"$tmp/view_gt.txt"
printf '1 0 0.1 0 -0.5 0.5 -0.5 0.5\n2 0.5 0.1 0 -0.5 0.5 -0.5 0.5\n3 1 0.1 0 -0.5 0.5 -0.5 0.5\n' >"$tmp/view_est.txt"
"$simslam" eval view --map "$tmp/wall_map.xyz" --est "$tmp/view_est.txt" --gt "$tmp/view_gt.txt" \
  --gt-surface "$tmp/wall.ply" --camera "640 480 525 525 319.5 239.5" --json "$tmp/view.json" >/dev/null
/usr/bin/python3 - "$tmp/view.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
assert d["schema"] == "simslam.eval/2" and d["kind"] == "view"
assert d["never_seen"] == 0 and d["no_hit"] == 0, d
for pick in ("first", "last", "closest", "all"):
    assert d[pick]["n"] == 121, d[pick]
    assert abs(d[pick]["ame"] - 0.1) < 1e-5, d[pick]
    assert d[pick]["rme"] < 1e-5, d[pick]
PY

# The MAOMaps-compatible mode on the same wall: each map point is its own
# 5 cm voxel, and its GT correspondence the wall's voxel on the same ray.
"$simslam" eval view --map "$tmp/wall_map.xyz" --est "$tmp/view_est.txt" --gt "$tmp/view_gt.txt" \
  --gt-surface "$tmp/wall.ply" --camera "640 480 525 525 319.5 239.5" --visibility maomaps \
  --json "$tmp/maomaps.json" >/dev/null
/usr/bin/python3 - "$tmp/maomaps.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
assert d["kind"] == "view_maomaps" and d["est_voxels"] == 121, d
assert d["not_visible"] == 0 and d["all"]["pairs"] >= 121, d
# The estimated cameras are 0.1 m off: the true ray through the same pixel
# meets the wall 0.1 m away, give or take a voxel.
assert abs(d["all"]["abs_mean"] - 0.1) < 0.05, d["all"]
PY

# Bad input: exit 2 and one line on stderr naming the problem.
expect_bad() {
  local pattern=$1
  shift
  expect_status2 "$*" "$simslam" "$@"
  grep -q -- "$pattern" "$tmp/stderr" || fail "message lacks '$pattern': $(cat "$tmp/stderr")"
}
printf '1 0 0 0 0 0 0 1\n2 nan 0 0 0 0 0 1\n' >"$tmp/nan.txt"
expect_bad "nan.txt:2: non-finite" eval traj --gt "$tmp/gt.txt" --est "$tmp/nan.txt"
expect_bad "missing.txt: cannot read" eval traj --gt "$tmp/gt.txt" --est "$tmp/missing.txt"
expect_bad "poses matched" eval traj --gt "$tmp/gt.txt" --est "$tmp/est.txt" --offset 50
expect_bad "unknown alignment" eval traj --gt "$tmp/gt.txt" --est "$tmp/est.txt" --align affine
awk '{ printf "%s %.6f 0 0 0 0 0 1\n", $1, $2 }' "$tmp/gt.txt" >"$tmp/line.txt"
expect_bad "collinear" eval traj --gt "$tmp/line.txt" --est "$tmp/line.txt"
expect_bad "no camera: give --seq" eval view --map "$tmp/wall_map.xyz" --est "$tmp/view_est.txt" \
  --gt "$tmp/view_gt.txt" --gt-surface "$tmp/wall.ply"
expect_bad "unknown mode 'zbuffer'" eval view --map "$tmp/wall_map.xyz" --est "$tmp/view_est.txt" \
  --gt "$tmp/view_gt.txt" --gt-surface "$tmp/wall.ply" --camera "640 480 525 525 319.5 239.5" --visibility zbuffer
expect_bad "unknown point-cloud extension" eval map --gt "$tmp/gt.xyz" --est "$tmp/gt.txt.obj"

# eval run: a dataset (the wall as scene.ply, 20 GT poses looking at it) and
# a run whose world is the GT world moved by (0.3, 0.4, 0), with the map on
# the wall in that world and 2 frames dropped: ATE 0 and view AME 0 after SE3
# alignment, tracked fraction 18 / 20.
seq="$tmp/seq"
run="$tmp/run"
mkdir -p "$seq" "$run"
cp "$tmp/wall.ply" "$seq/scene.ply"
for i in $(seq 0 19); do
  awk -v i="$i" 'BEGIN { printf "%.6f %.6f %.6f %.6f -0.5 0.5 -0.5 0.5\n", 100 + i / 10, i / 10, 0.2 * cos(i / 3), 0.2 * sin(i / 2) }'
done >"$seq/groundtruth.txt"
printf 'width: 640\nheight: 480\nfx: 525\nfy: 525\ncx: 319.5\ncy: 239.5\ndistortion: none\ncoeffs: []\ndepth_scale: 5000\nfloor_z: 0\n' \
  >"$seq/calibration.yaml"
awk 'NR != 4 && NR != 9 { printf "%s %.6f %.6f %s %s %s %s %s\n", $1, $2 + 0.3, $3 + 0.4, $4, $5, $6, $7, $8 }' \
  "$seq/groundtruth.txt" >"$run/trajectory.txt"
{
  printf 'ply\nformat ascii 1.0\nelement vertex 121\nproperty float x\nproperty float y\nproperty float z\nend_header\n'
  awk '{ printf "%.1f %.1f %s\n", $1 + 0.3, $2 + 0.4, $3 }' "$tmp/wall_map.xyz"
} >"$run/map.ply"
"$simslam" eval run "$seq" "$run" --out "$tmp/report" >"$tmp/out.txt"
grep -q "18 of 20 frames tracked" "$tmp/out.txt" || fail "eval run summary: $(cat "$tmp/out.txt")"
[ -s "$tmp/report/report.html" ] || fail "no report.html"
grep -q "<svg" "$tmp/report/report.html" || fail "report.html has no <svg>"
if grep -Eiq "(src|href)=[\"']?(https?:)?//" "$tmp/report/report.html"; then fail "report.html references an external resource"; fi
/usr/bin/python3 - "$tmp/report/metrics.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
assert d["schema"] == "simslam.eval/2" and d["kind"] == "run", d["kind"]
assert d["matched"] == 18 and abs(d["tracked_fraction"] - 0.9) < 1e-12, d["tracked_fraction"]
assert d["ate"]["rmse"] < 1e-6, d["ate"]
assert d["alignment"]["type"] == "se3"
for pick in ("first", "last", "closest", "all"):
    assert d["ame_view"][pick]["rmse"] < 1e-4 and d["rme_view"][pick]["rmse"] < 1e-4, (pick, d["ame_view"], d["rme_view"])
    assert d["ame_view"][pick]["n"] > 0 and "median" in d["ame_view"][pick], d["ame_view"][pick]
assert d["view"]["never_seen"] == 0 and d["view"]["no_hit"] == 0, d["view"]
assert d["ame_nn"]["rmse"] < 0.01, d["ame_nn"]
assert "scene.ply" in d["map"]["gt_source"], d["map"]
assert d["depth"] is None
PY
# What was scored lies beside the report: the aligned trajectory is the GT
# (ATE 0) and the aligned map lies on the wall x = 5.
[ -s "$tmp/report/trajectory_aligned.txt" ] && [ -s "$tmp/report/map_aligned.ply" ] || fail "no aligned outputs"
"$simslam" eval traj --gt "$seq/groundtruth.txt" --est "$tmp/report/trajectory_aligned.txt" --align none \
  --json "$tmp/aligned.json" >/dev/null
"$simslam" eval map --gt "$tmp/wall_map.xyz" --est "$tmp/report/map_aligned.ply" --no-floor --json "$tmp/aligned_map.json" >/dev/null
/usr/bin/python3 - "$tmp/aligned.json" "$tmp/aligned_map.json" <<'PY'
import json, sys
assert json.load(open(sys.argv[1]))["ate"]["rmse"] < 1e-6
assert json.load(open(sys.argv[2]))["ame_nn"]["rmse"] < 1e-5
PY

# A pair: the same sequence twice as first/ and second/, the wall as the
# merged GT cloud; the run folder holds both runs. Kind "pair", each
# sequence scored as alone, the merged map on the wall's points.
pair="$tmp/pair"
pair_run="$tmp/pair_run"
for s in first second; do
  mkdir -p "$pair/$s" "$pair_run/$s"
  cp "$seq"/* "$pair/$s/"
  printf '# timestamp filename\n' >"$pair/$s/rgb.txt"
  cp "$run"/* "$pair_run/$s/"
done
{
  printf 'ply\nformat ascii 1.0\nelement vertex 121\nproperty float x\nproperty float y\nproperty float z\nend_header\n'
  cat "$tmp/wall_map.xyz"
} >"$pair/gt_cloud_merged.ply"
"$simslam" eval run "$pair" "$pair_run" --out "$tmp/pair_report" >"$tmp/out.txt" 2>"$tmp/stderr"
grep -q "merged map AME_nn" "$tmp/out.txt" || fail "pair summary: $(cat "$tmp/out.txt")"
/usr/bin/python3 - "$tmp/pair_report" <<'PY'
import json, os, sys
d = json.load(open(os.path.join(sys.argv[1], "metrics.json")))
assert d["kind"] == "pair" and sorted(d["sequences"]) == ["first", "second"], d
for s in ("first", "second"):
    assert d["sequences"][s]["ate"]["rmse"] < 1e-6, d["sequences"][s]
    assert os.path.isfile(os.path.join(sys.argv[1], s, "report.html"))
assert d["merged_map"]["ame_nn"]["rmse"] < 0.01, d["merged_map"]
assert d["inter_session_transform"] is None
PY
expect_bad "no run for the pair's sequence 'first'" eval run "$pair" "$tmp/run" --out "$tmp/no_pair_report"

# A run folder without trajectory.txt: exit 2, one line, no report folder.
mkdir -p "$tmp/empty_run"
expect_bad "empty_run: no trajectory.txt (expected the SLAM run's output folder)" \
  eval run "$seq" "$tmp/empty_run" --out "$tmp/no_report"
[ ! -e "$tmp/no_report" ] || fail "a failed eval run created its report folder"
echo "eval_cli: all checks passed"
