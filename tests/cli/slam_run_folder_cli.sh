#!/usr/bin/env bash
# The SLAM run folder is atomic: run.json, written last, marks it complete; an
# interrupted run (run.incomplete, or trajectory.txt without run.json) is
# refused by `eval run` with one line and exit 2 and rerun into by `slam`; a
# SIGKILL at any moment leaves a folder that is either complete or refused;
# paths that are not UTF-8 do not fail the run; a run that tracked nothing
# says why (log and run.json) and `eval run` scores it as 0 % tracked.
# Usage: slam_run_folder_cli.sh SIMSLAM_BINARY SOURCE_DIR
set -euo pipefail
simslam=$1
source "$(dirname "${BASH_SOURCE[0]}")/lib/common.bash"

cat >"$tmp/seq.yaml" <<'YAML'
scene: {type: procedural, num_rooms: 2, total_area: 30, texture_set: rich, furniture_density: 0.8, seed: 3}
trajectory: {type: tour, rate_hz: 30, max_speed: 0.5, camera_height: 1.4, motion: {model: handheld}}
camera: {width: 320, height: 240, hfov_deg: 70}
renderer: {preset: fast}
seed: 2
YAML
"$simslam" generate "$tmp/seq.yaml" --out "$tmp/seq" --frames 30 -q >/dev/null
"$simslam" slam "$tmp/seq" --out "$tmp/run" -q >/dev/null
[ -s "$tmp/run/run.json" ] && [ ! -e "$tmp/run/run.incomplete" ] || fail "complete run: marks wrong"

# Interrupted after the trajectory, before run.json: what a kill leaves.
cp -r "$tmp/run" "$tmp/cut"
rm "$tmp/cut/run.json"
: >"$tmp/cut/run.incomplete"
expect_status2 "eval of an interrupted run" "$simslam" eval run "$tmp/seq" "$tmp/cut" --out "$tmp/r1"
grep -q "cut: an incomplete SLAM run (no run.json" "$tmp/stderr" || fail "message: $(cat "$tmp/stderr")"
[ ! -e "$tmp/r1" ] || fail "eval of an interrupted run wrote a report"
"$simslam" slam "$tmp/seq" --out "$tmp/cut" -q >/dev/null || fail "rerun into an interrupted run refused"
[ -s "$tmp/cut/run.json" ] && [ ! -e "$tmp/cut/run.incomplete" ] || fail "rerun: not marked complete"
"$simslam" eval run "$tmp/seq" "$tmp/cut" --out "$tmp/r1" >/dev/null 2>&1 || fail "eval after the rerun failed"

# A run from before the mark, cut short: trajectory.txt, keyframes.txt, no run.json.
cp -r "$tmp/run" "$tmp/old"
rm "$tmp/old/run.json"
expect_status2 "eval of an old cut run" "$simslam" eval run "$tmp/seq" "$tmp/old" --out "$tmp/r2"
expect_status2 "slam into an old cut run" "$simslam" slam "$tmp/seq" --out "$tmp/old"
grep -q "holds an incomplete SLAM run .*pass --force" "$tmp/stderr" || fail "message: $(cat "$tmp/stderr")"
"$simslam" slam "$tmp/seq" --out "$tmp/old" --force -q >/dev/null || fail "--force into an old cut run"
[ -s "$tmp/old/run.json" ] || fail "--force run: no run.json"

# Killed at whatever moment: complete, or refused with exit 2, never scored.
for delay in 0.5 1.5; do
  rm -rf "$tmp/killed"
  "$simslam" slam "$tmp/seq" --out "$tmp/killed" -q >/dev/null 2>&1 &
  pid=$!
  sleep "$delay"
  kill -KILL "$pid" 2>/dev/null || true
  wait "$pid" 2>/dev/null || true
  [ -d "$tmp/killed" ] || continue
  status=0
  "$simslam" eval run "$tmp/seq" "$tmp/killed" --out "$tmp/r3" >/dev/null 2>"$tmp/stderr" || status=$?
  if [ -e "$tmp/killed/run.json" ]; then
    [ "$status" -eq 0 ] || fail "killed after run.json: eval exit $status: $(cat "$tmp/stderr")"
  else
    [ "$status" -eq 2 ] || fail "killed before run.json (after $delay s): eval exit $status, expected 2"
  fi
done

# Paths that are not UTF-8 (a Linux path is any bytes).
odd="$tmp/run_$(printf '\xff\xfe')"
"$simslam" slam "$tmp/seq" --out "$odd" -q >/dev/null || fail "non-UTF-8 --out failed the run"
/usr/bin/python3 -c 'import json,sys; json.load(open(sys.argv[1]))' "$odd/run.json" || fail "run.json not JSON"
"$simslam" eval run "$tmp/seq" "$odd" --out "$odd/report" >/dev/null 2>&1 || fail "eval of a non-UTF-8 run failed"
[ -s "$odd/report/metrics.json" ] || fail "non-UTF-8 report: no metrics.json"

# Nothing tracked: every depth pixel missing.
cp -r "$tmp/seq" "$tmp/nodepth"
/usr/bin/python3 - "$tmp/nodepth/depth" <<'PY'
import os, struct, sys, zlib
# A 16-bit grey PNG of zeros of each depth image's size.
def chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)
for name in os.listdir(sys.argv[1]):
    path = os.path.join(sys.argv[1], name)
    with open(path, "rb") as f:
        head = f.read(24)
    w, h = struct.unpack(">II", head[16:24])
    raw = b"".join(b"\x00" + b"\x00" * (2 * w) for _ in range(h))
    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 16, 0, 0, 0, 0))
    png += chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b"")
    with open(path, "wb") as f:
        f.write(png)
PY
"$simslam" slam "$tmp/nodepth" --out "$tmp/lost" -q >"$tmp/stdout" || fail "0-tracked run failed"
grep -q "30 of 30 frames not tracked: no valid depth" "$tmp/stdout" || fail "log: $(cat "$tmp/stdout")"
"$simslam" eval run "$tmp/nodepth" "$tmp/lost" --out "$tmp/lost_report" >/dev/null 2>&1 ||
  fail "eval run of a 0-tracked run failed"
/usr/bin/python3 - "$tmp/lost/run.json" "$tmp/lost_report/metrics.json" <<'PY'
import json, sys
run, m = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
assert run["frames_tracked"] == 0 and run["lost_reason"] == "no valid depth", run
assert m["tracked_fraction"] == 0.0 and m["matched"] == 0 and m["ate"] is None, m
assert m["run_lost_reason"] == "no valid depth" and "no valid depth" in m["notes"][0], m
PY
echo "slam_run_folder_cli: ok"
