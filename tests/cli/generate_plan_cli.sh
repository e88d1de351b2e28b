#!/usr/bin/env bash
# `simslam generate --dry-run`: writes the plan image and plan.txt without
# rendering a dataset (no --out needed, nothing in --out); the image is the
# size plan.txt states; --frames 0 is an error, not "all"; a --frames that
# cuts a closed tour says the loop no longer closes; and a generate that
# failed on a bad config leaves nothing that refuses the fixed config.
# Usage: generate_plan_cli.sh SIMSLAM_BINARY SOURCE_DIR
set -euo pipefail
simslam="$1"
source "$(dirname "${BASH_SOURCE[0]}")/lib/common.bash"

cat >"$tmp/ok.yaml" <<'YAML'
scene: {type: procedural, num_rooms: 2, total_area: 30, texture_resolution: 32, seed: 4}
trajectory: {type: tour, rate_hz: 10, max_speed: 0.6, tour: {close_loop: true}}
camera: {width: 80, height: 60, hfov_deg: 80}
renderer: {preset: fast}
YAML

"$simslam" generate "$tmp/ok.yaml" --dry-run --plan "$tmp/plan" >"$tmp/stdout" 2>"$tmp/stderr" ||
  fail "dry run: $(cat "$tmp/stderr")"
[ -s "$tmp/plan/plan.png" ] || fail "no plan.png"
cmp -s "$tmp/stdout" <(cat "$tmp/plan/plan.txt"; echo "wrote $tmp/plan/plan.txt and 1 plan image(s)") ||
  fail "stdout is not plan.txt: $(cat "$tmp/stdout")"
size="$(grep -Eo 'plan.png \([0-9]+x[0-9]+\)' "$tmp/plan/plan.txt" | grep -Eo '[0-9]+x[0-9]+')"
[ -n "$size" ] || fail "plan.txt names no image size: $(cat "$tmp/plan/plan.txt")"
iinfo "$tmp/plan/plan.png" | grep -Eq "${size/x/ x +}, 3 channel, uint8" ||
  fail "plan.png is not $size: $(iinfo "$tmp/plan/plan.png")"
grep -Eq '^  trajectory: [1-9][0-9]* frames, .*, ends at its start' "$tmp/plan/plan.txt" ||
  fail "the closed tour does not end at its start: $(cat "$tmp/plan/plan.txt")"
grep -Eq '^estimated disk: .* per frame' "$tmp/plan/plan.txt" || fail "no disk estimate"
grep -Eq '^estimated render time: ' "$tmp/plan/plan.txt" || fail "no time estimate"

"$simslam" generate "$tmp/ok.yaml" --dry-run --plan "$tmp/plan_cut" --frames 10 >"$tmp/stdout" 2>&1 ||
  fail "dry run --frames 10: $(cat "$tmp/stdout")"
grep -qF "note: trajectory: --frames 10 keeps 10 of" "$tmp/stdout" || fail "cut not noted: $(cat "$tmp/stdout")"
grep -qF "the tour's loop no longer closes" "$tmp/stdout" || fail "open loop not said: $(cat "$tmp/stdout")"

expect_status2 "frames 0" "$simslam" generate "$tmp/ok.yaml" --out "$tmp/out0" --frames 0
grep -qF -- "--frames: must be >= 1, got 0 (leave it out for all frames)" "$tmp/stderr" ||
  fail "frames 0: $(cat "$tmp/stderr")"
[ ! -e "$tmp/out0" ] || fail "frames 0: output folder created"
expect_status2 "no out" "$simslam" generate "$tmp/ok.yaml"
grep -qF -- "--out: required" "$tmp/stderr" || fail "no out: $(cat "$tmp/stderr")"

# Regression: a config that fails after the folder checks (a start room the
# flat does not have) left .simslam/state.json, and the fixed config was then
# refused as "generated from a different config".
sed 's/close_loop: true/start_room: attic/' "$tmp/ok.yaml" >"$tmp/bad.yaml"
expect_status2 "bad start room" "$simslam" generate "$tmp/bad.yaml" --out "$tmp/out" --frames 4 -q
grep -qF "attic" "$tmp/stderr" || fail "bad start room: $(cat "$tmp/stderr")"
[ ! -e "$tmp/out" ] || fail "bad start room: left $(ls -A "$tmp/out")"
"$simslam" generate "$tmp/ok.yaml" --out "$tmp/out" --frames 4 -q >"$tmp/stdout" 2>"$tmp/stderr" ||
  fail "fixed config refused: $(cat "$tmp/stderr")"
[ -s "$tmp/out/manifest.json" ] || fail "fixed config: no manifest"
echo "generate_plan_cli: all checks passed"
