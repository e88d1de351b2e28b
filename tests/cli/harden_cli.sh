#!/usr/bin/env bash
# Readers and limits (issue 16): nanosecond TUM stamps are read (eval traj),
# stamps past int64 nanoseconds and numbers past their documented range are
# one line and exit 2 (never an internal check or minutes of work), and a
# generate config may name its scene and trajectory YAML files instead of
# repeating them. Usage: harden_cli.sh SIMSLAM_BINARY SOURCE_DIR
set -euo pipefail
simslam="$1"
src="$2"
source "$(dirname "${BASH_SOURCE[0]}")/lib/common.bash"

# expect_bad NAME EXPECTED_MESSAGE_REGEX COMMAND...: exit 2, one stderr line matching.
expect_bad() {
  local name="$1" pattern="$2"
  shift 2
  expect_status2 "$name" "$@"
  grep -Eq -e "$pattern" "$tmp/stderr" || fail "$name: message '$(cat "$tmp/stderr")' does not match '$pattern'"
}

# --- TUM stamps in ROS/EuRoC nanoseconds (aborted with exit 134 before).
for i in $(seq 0 9); do
  printf '%d %d 0 0 0 0 0 1\n' $((1403636579763555584 + i * 50000000)) "$i"
done >"$tmp/gt_ns.txt"
awk '{ printf "%s %s 0.3 0 0 0 0 1\n", $1, $2 }' "$tmp/gt_ns.txt" >"$tmp/est_ns.txt"
"$simslam" eval traj --gt "$tmp/gt_ns.txt" --est "$tmp/est_ns.txt" --align none >"$tmp/out.txt" 2>"$tmp/err.txt" ||
  fail "eval traj on nanosecond stamps: exit $?: $(cat "$tmp/err.txt")"
grep -q "matched 10 pairs" "$tmp/out.txt" || fail "nanosecond stamps: $(cat "$tmp/out.txt")"
grep -Eq "^ATE \[m\] +0\.300000" "$tmp/out.txt" || fail "nanosecond ATE: $(cat "$tmp/out.txt")"
grep -q "integer nanoseconds (ROS/EuRoC style)" "$tmp/err.txt" || fail "no note on the unit: $(cat "$tmp/err.txt")"

printf '9300000000.5 0 0 0 0 0 0 1\n9300000000.6 0 0 0 0 0 0 1\n' >"$tmp/far.txt"
expect_bad "stamp past 2262" "far.txt:1: timestamp '9300000000.5' is not a number of seconds in .*nanosecond stamps" \
  "$simslam" eval traj --gt "$tmp/far.txt" --est "$tmp/far.txt"

# --- upper bounds
cat >"$tmp/ok.yaml" <<'YAML'
scene: {type: procedural, num_rooms: 1, total_area: 16, texture_resolution: 16, furniture_density: 0, seed: 2}
trajectory: {type: tour, rate_hz: 10, max_speed: 0.6, camera_height: 1.2}
camera: {width: 32, height: 24, hfov_deg: 80}
renderer: {preset: fast}
YAML
sed 's/rate_hz: 10/rate_hz: 1e5/' "$tmp/ok.yaml" >"$tmp/rate.yaml"
start=$(date +%s)
expect_bad "rate_hz 1e5" "rate.yaml:2: trajectory.rate_hz: 100000 is outside \(0, 1000\] Hz$" \
  "$simslam" generate "$tmp/rate.yaml" --out "$tmp/out_rate" --frames 2
[ $(($(date +%s) - start)) -lt 20 ] || fail "rate_hz 1e5: the refusal took minutes"
sed 's/total_area: 16/total_area: 2147483648/' "$tmp/ok.yaml" >"$tmp/area.yaml"
expect_bad "total_area 2^31" "area.yaml:1: scene.total_area: 2147483648 is outside \(0, 10000\] m\^2$" \
  "$simslam" generate "$tmp/area.yaml" --out "$tmp/out_area" --frames 2
sed 's/width: 32, height: 24/width: 8000, height: 8000/' "$tmp/ok.yaml" >"$tmp/big.yaml"
expect_bad "8000x8000 camera" "big.yaml:3: camera: camera size 8000x8000 is more than 16777216 pixels" \
  "$simslam" generate "$tmp/big.yaml" --out "$tmp/out_big" --frames 2
[ ! -e "$tmp/out_big" ] || fail "8000x8000: output folder created"
expect_bad "--frames 1e9" "--frames: 1000000000 is outside \[0, 10000000\]" \
  "$simslam" generate "$tmp/ok.yaml" --out "$tmp/out_frames" --frames 1000000000

printf 'scene: {type: procedural, num_rooms: 1, total_area: 16, texture_resolution: 16, seed: 2}\n' >"$tmp/room_scene.yaml"
expect_bad "pose at 1e20 m" "^simslam: --pose: x y z must be in \[-1e\+05, 1e\+05\] m$" \
  "$simslam" render "$tmp/room_scene.yaml" --pose "1e20 0 0 0 0 0 1" --camera "32 24 20 20 15.5 11.5" --out "$tmp/far_render"
expect_bad "render 8000x8000" "--camera: image size 8000x8000 is outside the supported range" \
  "$simslam" render "$tmp/room_scene.yaml" --pose "1 1 1.2 0 0 0 1" --camera "8000 8000 4000 4000 3999.5 3999.5" \
  --out "$tmp/big_render"

# --- one stamp, one spelling: at 30 Hz the stamps need nanoseconds, and
# rgb.txt, depth.txt, associations.txt and the file names wrote 6 decimals
# where groundtruth.txt wrote 9.
sed 's/rate_hz: 10/rate_hz: 30/' "$tmp/ok.yaml" >"$tmp/hz30.yaml"
"$simslam" generate "$tmp/hz30.yaml" --out "$tmp/hz30" --frames 4 >/dev/null 2>&1 || fail "30 Hz generate"
stamps() { grep -v '^#' "$1" | awk '{ print $1 }'; }
stamps "$tmp/hz30/groundtruth.txt" >"$tmp/gt_stamps"
grep -q '\.[0-9]\{9\}$' "$tmp/gt_stamps" || fail "30 Hz stamps were expected to need 9 decimals: $(cat "$tmp/gt_stamps")"
for list in rgb.txt depth.txt associations.txt; do
  stamps "$tmp/hz30/$list" | cmp -s - "$tmp/gt_stamps" || fail "$list stamps differ from groundtruth.txt's"
done
grep -v '^#' "$tmp/hz30/rgb.txt" | awk '{ print $2 }' | sed 's|^rgb/||; s|\.png$||' | cmp -s - "$tmp/gt_stamps" ||
  fail "rgb/ file names differ from groundtruth.txt's stamps"

# --- scene: and trajectory: naming YAML files (relative to the config, or to
# the working folder as the shipped configs/... paths are).
mkdir -p "$tmp/named"
printf '# the scene of ok.yaml\nscene: {type: procedural, num_rooms: 1, total_area: 16, texture_resolution: 16, furniture_density: 0, seed: 2}\n' \
  >"$tmp/named/room.yaml"
printf 'trajectory: {type: tour, rate_hz: 10, max_speed: 0.6, camera_height: 1.2}\n' >"$tmp/traj.yaml"
cat >"$tmp/named/named.yaml" <<YAML
scene: room.yaml
trajectory: $tmp/traj.yaml
camera: {width: 32, height: 24, hfov_deg: 80}
renderer: {preset: fast}
YAML
"$simslam" generate "$tmp/ok.yaml" --out "$tmp/inline" --frames 3 --seed 5 >/dev/null 2>&1 || fail "inline generate"
"$simslam" generate "$tmp/named/named.yaml" --out "$tmp/by_name" --frames 3 --seed 5 >/dev/null 2>"$tmp/err.txt" ||
  fail "generate with named scene/trajectory files: $(cat "$tmp/err.txt")"
cmp -s "$tmp/inline/groundtruth.txt" "$tmp/by_name/groundtruth.txt" || fail "named files: another trajectory"
for f in "$tmp"/inline/rgb/*.png; do
  cmp -s "$f" "$tmp/by_name/rgb/$(basename "$f")" || fail "named files: $(basename "$f") differs"
done
grep -q "room.yaml" "$tmp/by_name/manifest.json" || fail "the manifest does not record the named scene file"

cat >"$tmp/shipped.yaml" <<'YAML'
scene: configs/scenes/small_apartment.yaml
trajectory: {type: tour, rate_hz: 10, max_speed: 0.6, camera_height: 1.2}
camera: {width: 32, height: 24, hfov_deg: 80}
YAML
(cd "$src" && "$simslam" generate "$tmp/shipped.yaml" --out "$tmp/shipped" --frames 1 >/dev/null 2>"$tmp/err.txt") ||
  fail "scene: configs/scenes/small_apartment.yaml from the source folder: $(cat "$tmp/err.txt")"

sed 's/room.yaml/nowhere.yaml/' "$tmp/named/named.yaml" >"$tmp/named/missing.yaml"
expect_bad "missing scene file" "missing.yaml:1: scene: no such file 'nowhere.yaml'" \
  "$simslam" generate "$tmp/named/missing.yaml" --out "$tmp/out_missing"
printf 'trajectory: {type: tour}\n' >"$tmp/named/wrong.yaml"
sed 's/room.yaml/wrong.yaml/' "$tmp/named/named.yaml" >"$tmp/named/wrongkey.yaml"
expect_bad "file without scene:" "wrongkey.yaml:1: scene: '.*wrong.yaml' has no top-level 'scene:' map" \
  "$simslam" generate "$tmp/named/wrongkey.yaml" --out "$tmp/out_wrong"
sed 's/max_speed: 0.6/max_speed: 0/' "$tmp/traj.yaml" >"$tmp/named/slow.yaml"
sed "s|$tmp/traj.yaml|slow.yaml|" "$tmp/named/named.yaml" >"$tmp/named/slowref.yaml"
expect_bad "error inside the named file" "slow.yaml:1: trajectory.max_speed: 0 is outside" \
  "$simslam" generate "$tmp/named/slowref.yaml" --out "$tmp/out_slow"
echo "harden_cli: ok"
