#!/usr/bin/env bash
# Every numeric command-line value of slam, eval and depth, and every numeric
# key of the SLAM config, given values no one means (negative, huge, NaN):
# each run exits 0 or 2, and 2 comes with exactly one stderr line. None may
# crash, abort in an internal check, exit 1 or run past a minute.
# Usage: extreme_values_cli.sh SIMSLAM_BINARY SOURCE_DIR
set -euo pipefail
simslam="$1"
src="$2"
source "$(dirname "${BASH_SOURCE[0]}")/lib/common.bash"

small_config "$tmp/seq.yaml" 80 60
"$simslam" generate "$tmp/seq.yaml" --out "$tmp/seq" --frames 20 -q >/dev/null 2>&1
"$simslam" slam "$tmp/seq" --out "$tmp/run" -q >/dev/null
seq="$tmp/seq"
run="$tmp/run"

# sane_exit LABEL COMMAND...: exit 0, or 2 with one stderr line, within 60 s.
sane_exit() {
  local label="$1" status=0
  shift
  rm -rf "$tmp/o"
  timeout 60 "$@" >/dev/null 2>"$tmp/stderr" || status=$?
  [ "$status" -ne 124 ] || fail "$label: still running after 60 s"
  [ "$status" -eq 0 ] || [ "$status" -eq 2 ] || fail "$label: exit status $status: $(head -c 300 "$tmp/stderr")"
  [ "$status" -eq 0 ] || [ "$(wc -l <"$tmp/stderr")" -eq 1 ] ||
    fail "$label: exit 2 with $(wc -l <"$tmp/stderr") stderr lines: $(cat "$tmp/stderr")"
}

# probe OPTION COMMAND...: the command with OPTION set to each extreme value.
probe() {
  local option="$1" value
  shift
  for value in -1 1e12 nan; do sane_exit "$* $option $value" "$@" "$option" "$value"; done
}

probe --depth-scale "$simslam" slam "$seq" --out "$tmp/o" -q
probe --frames "$simslam" slam "$seq" --out "$tmp/o" -q
for option in --max-diff --offset --min-matched --delta --kitti-step --min-step --kitti-lengths; do
  probe "$option" "$simslam" eval traj --gt "$seq/groundtruth.txt" --est "$run/trajectory.txt"
done
for option in --floor-band --floor-z --floor-support; do
  probe "$option" "$simslam" eval map --gt "$seq/gt_cloud.ply" --est "$run/map.ply"
done
for option in --max-depth --png-scale; do
  probe "$option" "$simslam" eval depth --gt "$seq/depth" --est "$seq/depth_sensor"
done
for option in --max-diff --max-range --map-voxel --gt-voxel; do
  probe "$option" "$simslam" eval view --map "$run/map.ply" --est "$run/trajectory.txt" \
    --gt "$seq/groundtruth.txt" --gt-surface "$seq/scene.ply" --seq "$seq"
done
for option in --max-diff --max-range --map-voxel --gt-voxel --report-points; do
  probe "$option" "$simslam" eval run "$seq" "$run" -o "$tmp/o"
done
probe --frames "$simslam" depth "$seq" --out "$tmp/o" --model "$src/depth/models/fastdepth_sim.onnx"

# The SLAM config: each numeric key of the shipped defaults in turn.
default="$src/configs/slam/default.yaml"
keys=$(grep -nE '^ *[a-z_0-9]+: *-?[0-9.]+([eE][-+]?[0-9]+)? *(#.*)?$' "$default" | cut -d: -f1)
for line in $keys; do
  for value in -1 1000000000 .nan; do
    sed -E "${line}s/^( *[a-z_0-9]+:).*/\\1 ${value}/" "$default" >"$tmp/slam.yaml"
    sane_exit "slam config line $line = $value ($(sed -n "${line}p" "$tmp/slam.yaml" | tr -s ' '))" \
      "$simslam" slam "$seq" --out "$tmp/o" -q --config "$tmp/slam.yaml"
  done
done
echo "extreme_values_cli: ok"
