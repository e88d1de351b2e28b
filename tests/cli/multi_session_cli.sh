#!/usr/bin/env bash
# Multi-session SLAM: a pair cut from one generated tour (second starts where
# first is half done, so the true inter-session transform is known from the
# GT) must merge with the transform within the issue's 5 cm / 2 deg, checked
# against the GT directly and through `eval run`; --prior-map registers the
# second session against the first's saved run the same way; a pair from two
# different flats (no overlap) must not merge. Usage: multi_session_cli.sh
# SIMSLAM_BINARY SOURCE_DIR
set -euo pipefail
simslam=$1
source "$(dirname "${BASH_SOURCE[0]}")/lib/common.bash"

# The issue's targets for a merge, and what counts as a wrong one.
kMaxTransformErrorM=0.05
kMaxTransformErrorDeg=2.0

# 90 frames (3 s at 30 Hz) of a hand-held tour through a textured flat.
tour() {  # tour SCENE_SEED OUT
  cat >"$tmp/tour$1.yaml" <<YAML
scene: {type: procedural, num_rooms: 2, total_area: 30, texture_set: rich, furniture_density: 0.8, seed: $1}
trajectory: {type: tour, rate_hz: 30, max_speed: 0.5, camera_height: 1.4, motion: {model: handheld}}
camera: {width: 320, height: 240, hfov_deg: 70}
renderer: {preset: fast}
seed: 2
YAML
  "$simslam" generate "$tmp/tour$1.yaml" --out "$2" --frames 90 -q >/dev/null
}

# cut SEQ OUT FIRST END: frames [FIRST, END) of SEQ as a sequence of its own
# (images shared through links, GT poses of those frames only).
cut() {
  mkdir -p "$2"
  for f in rgb depth calibration.yaml gt_cloud.ply gt_grid.pgm gt_grid.yaml scene.ply; do
    [ -e "$1/$f" ] && ln -s "$(realpath "$1/$f")" "$2/$f"
  done
  /usr/bin/python3 - "$1" "$2" "$3" "$4" <<'PY'
import sys
src, dst, a, b = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
rows = [l for l in open(f"{src}/associations.txt") if l.strip() and not l.startswith("#")][a:b]
open(f"{dst}/associations.txt", "w").write("".join(rows))
stamps = {l.split()[0] for l in rows}
gt = [l for l in open(f"{src}/groundtruth.txt") if l.startswith("#") or l.split()[0] in stamps]
open(f"{dst}/groundtruth.txt", "w").write("".join(gt))
PY
}

tour 3 "$tmp/tour3"
mkdir -p "$tmp/pair"
cut "$tmp/tour3" "$tmp/pair/first" 0 60
cut "$tmp/tour3" "$tmp/pair/second" 30 90
ln -s "$tmp/tour3/gt_cloud.ply" "$tmp/pair/gt_cloud_merged.ply"
ln -s "$tmp/tour3/gt_grid.pgm" "$tmp/pair/gt_grid.pgm"
ln -s "$tmp/tour3/gt_grid.yaml" "$tmp/pair/gt_grid_merged.yaml"

"$simslam" slam "$tmp/pair" --out "$tmp/run" -q >"$tmp/stdout"
grep -q "sessions merged by" "$tmp/stdout" || fail "overlapping pair not merged: $(cat "$tmp/stdout")"
for f in run.json merged/map.ply merged/grid.pgm merged/trajectory_first.txt merged/trajectory_second.txt \
  first/run.json first/session_map.bin second/run.json second/session_map.bin; do
  [ -s "$tmp/run/$f" ] || fail "pair run: $f missing"
done
[ ! -e "$tmp/run/run.incomplete" ] || fail "pair run: still marked incomplete"

# The known transform, straight from the GT: each session's frame is where
# its first tracked camera put it, T_gt_session = T_gt_camera0 T_session_camera0^-1.
/usr/bin/python3 - "$tmp/pair" "$tmp/run" "$kMaxTransformErrorM" "$kMaxTransformErrorDeg" <<'PY'
import json, math, sys
pair, run, max_m, max_deg = sys.argv[1], sys.argv[2], float(sys.argv[3]), float(sys.argv[4])
def qmul(a, b):
    ax, ay, az, aw = a; bx, by, bz, bw = b
    return (aw*bx + ax*bw + ay*bz - az*by, aw*by - ax*bz + ay*bw + az*bx,
            aw*bz + ax*by - ay*bx + az*bw, aw*bw - ax*bx - ay*by - az*bz)
def rot(q, v):
    x, y, z, w = qmul(qmul(q, (*v, 0.0)), (-q[0], -q[1], -q[2], q[3]))
    return (x, y, z)
def mul(A, B):
    t = rot(A[1], B[0]); return (tuple(a + b for a, b in zip(t, A[0])), qmul(A[1], B[1]))
def inv(A):
    qi = (-A[1][0], -A[1][1], -A[1][2], A[1][3]); t = rot(qi, A[0]); return ((-t[0], -t[1], -t[2]), qi)
def poses(path):
    out = {}
    for l in open(path):
        if l.startswith("#") or not l.strip(): continue
        v = l.split(); out[v[0]] = (tuple(map(float, v[1:4])), tuple(map(float, v[4:8])))
    return out
def T_gt_session(s):
    est = poses(f"{run}/{s}/trajectory.txt"); gt = poses(f"{pair}/{s}/groundtruth.txt")
    t0 = min(est, key=float)
    return mul(gt[t0], inv(est[t0]))
truth = mul(inv(T_gt_session("first")), T_gt_session("second"))
j = json.load(open(f"{run}/run.json"))
assert j["schema"] == "simslam.slam_pair/1" and j["inter_session"]["merged"], j
v = j["inter_session"]["T_first_second"]
est = (tuple(v[0:3]), tuple(v[3:7]))
E = mul(inv(truth), est)
t_err = math.sqrt(sum(x * x for x in E[0]))
r_err = math.degrees(2 * math.acos(min(1.0, abs(E[1][3]))))
moved = math.sqrt(sum(x * x for x in truth[0]))
assert moved > 0.2, f"the test pair's sessions start only {moved:.3f} m apart: no test of the transform"
assert t_err < max_m and r_err < max_deg, f"transform off by {t_err:.4f} m, {r_err:.3f} deg ({v} vs {truth})"
assert len(j["inter_session"]["matches"]) >= 3, j["inter_session"]
PY

# eval run scores the same transform against its own reading of the truth.
"$simslam" eval run "$tmp/pair" "$tmp/run" --out "$tmp/report" >"$tmp/eval.txt" 2>"$tmp/eval_err.txt"
/usr/bin/python3 - "$tmp/report/metrics.json" "$kMaxTransformErrorM" "$kMaxTransformErrorDeg" <<'PY'
import json, sys
m = json.load(open(sys.argv[1])); max_m, max_deg = float(sys.argv[2]), float(sys.argv[3])
t = m["inter_session_transform"]
assert t["merged"] and not t["wrong_merge"], t
assert t["translation_error_m"] < max_m and t["rotation_error_deg"] < max_deg, t
assert t["ate_second_merged"]["rmse"] < 0.05, t["ate_second_merged"]
assert m["merged_map"]["source"].startswith("merged/map.ply"), m["merged_map"]
assert m["merged_map"]["ame_nn"]["rmse"] < 0.05, m["merged_map"]
assert m["merged_grid"]["occupied_iou"] > 0.25, m["merged_grid"]
PY

# --prior-map: the second session alone, registered against the first's run.
"$simslam" slam "$tmp/pair/second" --out "$tmp/prior_run" --prior-map "$tmp/run/first" -q >"$tmp/stdout"
/usr/bin/python3 - "$tmp/run/run.json" "$tmp/prior_run/run.json" <<'PY'
import json, math, sys
pair, prior = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
p = prior["prior_map"]
assert p["merged"], p
a, b = pair["inter_session"]["T_first_second"], p["T_first_second"]
# The same sessions (the second re-run gives the same trajectory to within its threads' noise).
assert math.dist(a[:3], b[:3]) < 0.02, (a, b)
PY
[ -s "$tmp/prior_run/merged/map.ply" ] || fail "--prior-map: no merged map"
expect_status2 "prior map not a run" "$simslam" slam "$tmp/pair/second" --out "$tmp/x" --prior-map "$tmp/pair"
grep -q "not a finished SLAM run" "$tmp/stderr" || fail "prior map message: $(cat "$tmp/stderr")"
[ ! -e "$tmp/x" ] || fail "a bad --prior-map left an output folder"

# No overlap: the second session in another flat. It must not merge, and the
# pair is still scored (no transform).
tour 5 "$tmp/tour5"
mkdir -p "$tmp/apart"
cut "$tmp/tour3" "$tmp/apart/first" 0 60
cut "$tmp/tour5" "$tmp/apart/second" 0 60
"$simslam" slam "$tmp/apart" --out "$tmp/apart_run" -q >"$tmp/stdout"
grep -q "sessions not merged" "$tmp/stdout" || fail "pair without overlap merged: $(cat "$tmp/stdout")"
[ ! -e "$tmp/apart_run/merged" ] || fail "pair without overlap: a merged/ folder was written"
"$simslam" eval run "$tmp/apart" "$tmp/apart_run" --out "$tmp/apart_report" >/dev/null 2>&1 ||
  fail "eval run on an unmerged pair failed"
/usr/bin/python3 - "$tmp/apart_run/run.json" "$tmp/apart_report/metrics.json" <<'PY'
import json, sys
run, m = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
assert not run["inter_session"]["merged"] and run["inter_session"]["reason"], run["inter_session"]
assert run["inter_session"]["T_first_second"] is None
assert m["inter_session_transform"]["merged"] is False, m["inter_session_transform"]
PY
echo "multi_session_cli: ok"
