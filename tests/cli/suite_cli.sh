#!/usr/bin/env bash
# `simslam suite`: bad suite files (one line, exit 2); an external-command
# scenario whose trajectory is the ground truth with a known noise, so ATE
# and RPE are known in closed form, and a repeated one whose mean and spread
# are; the dataset cache (an unchanged spec is
# not generated again, a changed seed is); JUnit XML parsed back; a
# regression and an improvement against a saved baseline; a run that fails
# and one that times out. Usage: suite_cli.sh SIMSLAM_BINARY SOURCE_DIR
set -euo pipefail
simslam=$1
source "$(dirname "${BASH_SOURCE[0]}")/lib/common.bash"

# A tiny dataset: 12 frames at 64x48 (about a second to generate).
cat >"$tmp/tiny.yaml" <<'YAML'
scene: {type: procedural, layout: apartment, num_rooms: 2, total_area: 24, seed: 1}
trajectory: {type: tour, rate_hz: 10, max_speed: 0.5, camera_height: 1.2, motion: {model: handheld}}
camera: {width: 64, height: 48, hfov_deg: 90}
renderer: {preset: fast}
seed: 1
YAML
# The "SLAM": the ground truth with x moved by +D and -D on alternate frames.
# Without alignment every frame is D off (ATE rmse = D), and consecutive
# frames are 2D off relative to each other (RPE over 1 frame = 2D).
cat >"$tmp/noisy_gt.sh" <<'SH'
#!/bin/sh
awk -v d="$3" '/^#/ || NF < 8 { next } { n++; s = (n % 2) ? d : -d;
  printf "%s %.9f %s %s %s %s %s %s\n", $1, $2 + s, $3, $4, $5, $6, $7, $8 }' "$1/groundtruth.txt" >"$2/noisy.txt"
SH

# Run K of a repeated scenario is K*D off ({out} is .../K/run): two runs give
# ATE D and 2D, mean 1.5D and population spread 0.5D.
cat >"$tmp/noisy_rep.sh" <<SH
#!/bin/sh
k=\$(basename "\$(dirname "\$2")")
sh $tmp/noisy_gt.sh "\$1" "\$2" "\$(awk -v d="\$3" -v k="\$k" 'BEGIN { print d * k }')"
SH

# suite_file NAME NOISE [SEED] [EXTRA SCENARIO LINES]: writes $tmp/NAME.yaml
suite_file() {
  cat >"$tmp/$1.yaml" <<YAML
name: $1
defaults: {tolerance: {abs: 0.0005, rel: 0.2}, eval_args: [--align, none]}
datasets:
  tiny: {config: tiny.yaml, seed: ${3:-1}, frames: 12}
scenarios:
  - name: noisy
    dataset: tiny
    system: {type: command, run: "sh $tmp/noisy_gt.sh {sequence} {out} $2", trajectory: noisy.txt}
    metrics:
      ate.rmse: {max: 0.05}
      rpe_trans.rmse: {max: 0.1}
      tracked_fraction: {min: 0.99}
${4:-}
YAML
}

# --- Bad suite files: one line, exit 2, nothing run.
suite_file bad 0.01
sed 's/^name: bad/name: bad\ncolour: red/' "$tmp/bad.yaml" >"$tmp/bad_key.yaml"
expect_status2 "unknown key" "$simslam" suite "$tmp/bad_key.yaml" --out "$tmp/o_bad" --cache "$tmp/cache"
grep -q "bad_key.yaml:.*colour" "$tmp/stderr" || fail "unknown key message: $(cat "$tmp/stderr")"
sed 's/ate.rmse: {max: 0.05}/ate.rmse: {min: 0.2, max: 0.05}/' "$tmp/bad.yaml" >"$tmp/bad_threshold.yaml"
expect_status2 "min > max" "$simslam" suite "$tmp/bad_threshold.yaml" --out "$tmp/o_bad" --cache "$tmp/cache"
grep -q "bad_threshold.yaml:[0-9]*: .*ate.rmse.*min" "$tmp/stderr" || fail "threshold message: $(cat "$tmp/stderr")"
sed 's/ate.rmse: {max: 0.05}/ate.rmse: {max: low}/' "$tmp/bad.yaml" >"$tmp/bad_number.yaml"
expect_status2 "non-number threshold" "$simslam" suite "$tmp/bad_number.yaml" --out "$tmp/o_bad" --cache "$tmp/cache"
sed 's/ate.rmse:/ate.rsme:/' "$tmp/bad.yaml" >"$tmp/bad_metric.yaml"
expect_status2 "misspelt metric" "$simslam" suite "$tmp/bad_metric.yaml" --out "$tmp/o_bad" --cache "$tmp/cache"
grep -q "ate.rsme" "$tmp/stderr" || fail "metric message: $(cat "$tmp/stderr")"
[ ! -e "$tmp/o_bad" ] || fail "a bad suite file must not create the output folder"
[ ! -e "$tmp/cache" ] || fail "a bad suite file must not create the cache"

# --- Known answer: noise 0.01 m, baseline saved; the dataset is generated once.
suite_file noise10 0.01 1 "  - name: repeated
    dataset: tiny
    repeat: 2
    system: {type: command, run: 'sh $tmp/noisy_rep.sh {sequence} {out} 0.01', trajectory: noisy.txt}
    metrics: {ate.rmse: {max: 0.05}}"
"$simslam" suite "$tmp/noise10.yaml" --out "$tmp/o10" --cache "$tmp/cache" --save-baseline "$tmp/base.json" \
  >"$tmp/stdout" 2>"$tmp/progress" || fail "noise 0.01 run: $(cat "$tmp/stdout" "$tmp/progress")"
grep -q "dataset tiny-s1-f12-.*: generated" "$tmp/progress" || fail "progress: $(cat "$tmp/progress")"
grep -q "\[[123]/3\] repeated #2: done" "$tmp/progress" || fail "progress: $(cat "$tmp/progress")"
/usr/bin/python3 - "$tmp/o10/summary.json" "$tmp/base.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
assert s["schema"] == "simslam.suite/1" and s["datasets"] == {"generated": 1, "cached": 0}, s["datasets"]
sc = s["scenarios"][0]
assert sc["status"] == "pass", sc
m = {x["key"]: x for x in sc["metrics"]}
assert abs(m["ate.rmse"]["mean"] - 0.01) < 1e-6, m["ate.rmse"]
assert abs(m["rpe_trans.rmse"]["mean"] - 0.02) < 1e-6, m["rpe_trans.rmse"]
assert m["tracked_fraction"]["mean"] == 1.0, m["tracked_fraction"]
assert sc["runs"][0]["report"] == "runs/noisy/1/report/report.html", sc["runs"][0]
rep = s["scenarios"][1]["metrics"][0]
assert rep["n"] == 2 and abs(rep["mean"] - 0.015) < 1e-6 and abs(rep["std"] - 0.005) < 1e-6, rep
assert abs(rep["min"] - 0.01) < 1e-6 and abs(rep["max"] - 0.02) < 1e-6, rep
assert [r["dir"] for r in s["scenarios"][1]["runs"]] == ["runs/repeated/1", "runs/repeated/2"]
b = json.load(open(sys.argv[2]))
assert b["schema"] == "simslam.suite-baseline/1"
assert abs(b["scenarios"]["noisy"]["ate.rmse"]["mean"] - 0.01) < 1e-6
assert "ate.max" in b["scenarios"]["noisy"] and "wall_s" in b["scenarios"]["noisy"], "every metric is recorded"
PY
[ -s "$tmp/o10/runs/noisy/1/report/report.html" ] || fail "no report.html of the run"
grep -q 'href="runs/noisy/1/report/report.html"' "$tmp/o10/index.html" || fail "index.html links no report"

# --- Regression: noise 0.02 against the baseline (ATE +100 %): exit 1, JUnit failures.
suite_file noise20 0.02
status=0
"$simslam" suite "$tmp/noise20.yaml" --out "$tmp/o20" --cache "$tmp/cache" --baseline "$tmp/base.json" -q \
  >"$tmp/stdout" 2>&1 || status=$?
[ "$status" -eq 1 ] || fail "a regression must exit 1, got $status: $(cat "$tmp/stdout")"
grep -q "noisy: regressed" "$tmp/stdout" || fail "regression not reported: $(cat "$tmp/stdout")"
/usr/bin/python3 - "$tmp/o20/junit.xml" "$tmp/o20/summary.json" <<'PY'
import json, sys, xml.etree.ElementTree as ET
root = ET.parse(sys.argv[1]).getroot()
assert root.tag == "testsuites", root.tag
suites = root.findall("testsuite")
assert len(suites) == 1 and suites[0].get("name") == "noise20.noisy", [s.get("name") for s in suites]
cases = {c.get("name"): c for c in suites[0].findall("testcase")}
assert set(cases) == {"ate.rmse", "rpe_trans.rmse", "tracked_fraction"}, set(cases)
assert all(c.get("classname") == "noise20.noisy" for c in cases.values())
for name in ("ate.rmse", "rpe_trans.rmse"):
    f = cases[name].find("failure")
    assert f is not None and f.get("type") == "regressed", name
assert cases["tracked_fraction"].find("failure") is None
assert root.get("tests") == "3" and root.get("failures") == "2" and root.get("errors") == "0", root.attrib
s = json.load(open(sys.argv[2]))
assert s["datasets"] == {"generated": 0, "cached": 1}, s["datasets"]  # unchanged spec: from the cache
assert s["scenarios"][0]["status"] == "regressed"
PY

# --- Improvement: noise 0.005 (ATE -50 %): reported, exit 0.
suite_file noise05 0.005
"$simslam" suite "$tmp/noise05.yaml" --out "$tmp/o05" --cache "$tmp/cache" --baseline "$tmp/base.json" -q \
  >"$tmp/stdout" 2>&1 || fail "an improvement must exit 0: $(cat "$tmp/stdout")"
grep -q "noisy: improved" "$tmp/stdout" || fail "improvement not reported: $(cat "$tmp/stdout")"
grep -q "ate.rmse = 0.005 .* baseline 0.01 (-50.0 %)  improved" "$tmp/stdout" || fail "table: $(cat "$tmp/stdout")"

# --- A changed seed generates a new dataset; the old one stays cached.
suite_file seed2 0.01 2
"$simslam" suite "$tmp/seed2.yaml" --out "$tmp/o_seed2" --cache "$tmp/cache" -q >/dev/null || fail "seed 2 run"
grep -q '"generated": 1' "$tmp/o_seed2/summary.json" || fail "a changed seed must regenerate"
[ "$(ls "$tmp/cache" | wc -l)" -eq 2 ] || fail "cache: $(ls -a "$tmp/cache")"

# --- A system that fails and one that hangs: failed-to-run, JUnit errors, exit 1.
suite_file broken 0.01 1 "  - name: crashes
    dataset: tiny
    system: {type: command, run: 'echo segfault-ish >&2; exit 3'}
    metrics: {ate.rmse: {max: 1}}
  - name: hangs
    dataset: tiny
    timeout_s: 1
    system: {type: command, run: 'sleep 60'}
    metrics: {ate.rmse: {max: 1}}"
status=0
"$simslam" suite "$tmp/broken.yaml" --out "$tmp/o_broken" --cache "$tmp/cache" -j 3 -q >"$tmp/stdout" 2>&1 ||
  status=$?
[ "$status" -eq 1 ] || fail "failed runs must exit 1, got $status"
grep -q "crashes: failed-to-run (runs/crashes/1: exit status 3: .*segfault-ish)" "$tmp/stdout" ||
  fail "failure reason: $(cat "$tmp/stdout")"
grep -q "hangs: failed-to-run (runs/hangs/1: timed out after 1 s" "$tmp/stdout" || fail "timeout: $(cat "$tmp/stdout")"
grep -q "noisy: pass" "$tmp/stdout" || fail "the good scenario must still pass: $(cat "$tmp/stdout")"
/usr/bin/python3 - "$tmp/o_broken/junit.xml" <<'PY'
import sys, xml.etree.ElementTree as ET
root = ET.parse(sys.argv[1]).getroot()
assert root.get("errors") == "2" and root.get("failures") == "0", root.attrib
errs = [c for s in root for c in s.findall("testcase") if c.find("error") is not None]
assert sorted(c.get("classname") for c in errs) == ["broken.crashes", "broken.hangs"]
PY

# --- The output folder: an unrelated non-empty folder is refused.
mkdir -p "$tmp/other" && echo x >"$tmp/other/file"
expect_status2 "foreign out folder" "$simslam" suite "$tmp/noise10.yaml" --out "$tmp/other" --cache "$tmp/cache"
grep -q "not a suite's output folder" "$tmp/stderr" || fail "out folder message: $(cat "$tmp/stderr")"
echo "suite CLI: all checks passed"
