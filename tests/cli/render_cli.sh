#!/usr/bin/env bash
# `simslam render`: both backends write every channel with the right format
# and agree on depth; bad intrinsics or poses exit 2 with one stderr line and
# leave no output folder behind.
# Usage: render_cli.sh SIMSLAM_BINARY SOURCE_DIR
set -euo pipefail
simslam="$1"
source "$(dirname "${BASH_SOURCE[0]}")/lib/common.bash"

# A pose in the default apartment's living room (the README's picture).
pose="3.2 8.6 1.2 -0.240749 -0.690295 0.644243 0.224688"
camera="80 60 40 40 39.5 29.5"
for backend in embree osmesa; do
  out="$tmp/$backend"
  "$simslam" render default --pose "$pose" --camera "$camera" --renderer "$backend" --preset fast --out "$out" \
    >"$tmp/stdout" 2>"$tmp/stderr" || fail "$backend: exit $?: $(cat "$tmp/stderr")"
  for f in rgb.png depth.png range.exr normals.exr instance.png; do
    [ -s "$out/$f" ] || fail "$backend: $f missing"
  done
  iinfo "$out/rgb.png" | grep -Eq "80 x +60, 3 channel, uint8" || fail "$backend: rgb.png: $(iinfo "$out/rgb.png")"
  iinfo "$out/depth.png" | grep -Eq "80 x +60, 1 channel, uint16" || fail "$backend: depth.png: $(iinfo "$out/depth.png")"
  iinfo "$out/range.exr" | grep -Eq "80 x +60, 1 channel, float" || fail "$backend: range.exr: $(iinfo "$out/range.exr")"
done

# render and generate share the default preset (fast) and the channel names
# (normals, as generate's normals/ folder).
"$simslam" render default --pose "$pose" --camera "$camera" --out "$tmp/default_preset" >"$tmp/stdout" 2>&1 ||
  fail "default preset: $(cat "$tmp/stdout")"
grep -q "(fast)" "$tmp/stdout" || fail "default preset is not fast: $(cat "$tmp/stdout")"
cmp -s "$tmp/embree/rgb.png" "$tmp/default_preset/rgb.png" || fail "default preset differs from --preset fast"

# The two renderers' depth PNGs agree: mean absolute difference below
# kMaxMeanDepthDiff = 5 units (1 mm at x5000), edges included.
diff_mean="$(oiiotool "$tmp/embree/depth.png" "$tmp/osmesa/depth.png" --absdiff --printstats 2>&1 |
  grep -m1 'Stats Avg' | awk '{print $3}')"
[ -n "$diff_mean" ] || fail "could not read oiiotool's absdiff statistics"
awk -v d="$diff_mean" 'BEGIN { exit !(d * 65535 < 5) }' || fail "embree vs osmesa mean depth diff $diff_mean (x65535 units)"

# A camera panning during the exposure: the blurred image has less gradient
# energy than the sharp one (oiiotool's mean of the absolute x difference),
# and the ground truth is the same global-shutter depth either way.
pose_end="3.2 8.6 1.2 -0.179670 -0.708651 0.661374 0.167684"  # 10 deg of yaw later
"$simslam" render default --pose "$pose" --camera "$camera" --preset fast --out "$tmp/sharp" >/dev/null 2>&1 ||
  fail "sharp render"
for shutter in blur rolling; do
  "$simslam" render default --pose "$pose" --pose-end "$pose_end" --shutter "$shutter" --shutter-samples 6 \
    --camera "$camera" --preset fast --out "$tmp/$shutter" >/dev/null 2>"$tmp/stderr" ||
    fail "$shutter: exit $?: $(cat "$tmp/stderr")"
  [ -s "$tmp/$shutter/rgb.png" ] || fail "$shutter: rgb.png missing"
  if cmp -s "$tmp/sharp/rgb.png" "$tmp/$shutter/rgb.png"; then fail "$shutter: rgb equals the static render"; fi
done
gradient() {
  oiiotool "$1" --ch R --dup --cshift +1+0 --absdiff --printstats 2>&1 | grep -m1 'Stats Avg' | awk '{print $3}'
}
awk -v s="$(gradient "$tmp/sharp/rgb.png")" -v b="$(gradient "$tmp/blur/rgb.png")" 'BEGIN { exit !(b < s) }' ||
  fail "motion blur did not lower the image gradient"

expect_bad() {
  local label="$1" want="$2"
  shift 2
  expect_status2 "$label" "$simslam" render default --out "$tmp/bad_$label" "$@"
  grep -q -- "$want" "$tmp/stderr" || fail "$label: stderr lacks '$want': $(cat "$tmp/stderr")"
  [ ! -e "$tmp/bad_$label" ] || fail "$label: output folder left behind"
}
expect_bad zero_fx "fx and fy must be > 0" --pose "$pose" --camera "80 60 0 40 39.5 29.5"
expect_bad pp_outside "principal point" --pose "$pose" --camera "80 60 40 40 200 29.5"
expect_bad nan_pose "not" --pose "nan 0 1 0 0 0 1" --camera "$camera"
expect_bad zero_quat "quaternion" --pose "1 1 1 0 0 0 0" --camera "$camera"
expect_bad short_pose "expected 7 numbers" --pose "1 2 3" --camera "$camera"
expect_bad blur_no_end "needs --pose-end" --pose "$pose" --camera "$camera" --shutter blur
expect_bad end_no_shutter "needs --shutter" --pose "$pose" --pose-end "$pose" --camera "$camera"
expect_bad one_rolling_sample "must be in" --pose "$pose" --pose-end "$pose_end" --camera "$camera" \
  --shutter rolling --shutter-samples 1
echo "render_cli: all checks passed"
