#!/usr/bin/env bash
# `simslam info`, `preview` and `export` on a real generated pair: info
# passes a complete pair and lists each problem of a tampered one (exit 2);
# every export format writes its layout; bad input (an unknown format, an
# incomplete dataset) is one line and exit 2 with nothing left behind.
# Usage: dataset_cli.sh SIMSLAM_BINARY SOURCE_DIR
set -euo pipefail
simslam="$1"
source "$(dirname "${BASH_SOURCE[0]}")/lib/common.bash"

small_config "$tmp/pair.yaml" 64 48 "pair: {iou_min: 0.01, iou_max: 0.99, attempts: 30}"
"$simslam" generate "$tmp/pair.yaml" --out "$tmp/pair" --frames 6 -q >/dev/null 2>&1 || fail "generate failed"

# --- info on the complete pair
"$simslam" info "$tmp/pair" >"$tmp/info.txt" 2>"$tmp/info.err" || fail "info: complete pair exits non-zero: $(cat "$tmp/info.err")"
for want in "MAOMaps-like pair" "IoU " "first/:" "second/:" "frames: 6" "camera: 64x48" "depth sensor model: model kinect_v1" \
  "GT cloud: " "complete: every file"; do
  grep -q -F "$want" "$tmp/info.txt" || fail "info: no '$want' in: $(cat "$tmp/info.txt")"
done

# --- every export
bags=1
for format in kitti euroc orbslam rtabmap maomaps; do
  if ! "$simslam" export "$format" "$tmp/pair" --out "$tmp/export_$format" >"$tmp/stdout" 2>"$tmp/stderr"; then
    # A build without librosbag-dev (SIMSLAM_ROSBAG=OFF) says so in one line.
    if [ "$format" = maomaps ] && grep -q "built without librosbag-dev" "$tmp/stderr"; then
      bags=0
      continue
    fi
    fail "export $format: $(cat "$tmp/stderr")"
  fi
  grep -q "2 sequences, 12 frames" "$tmp/stdout" || fail "export $format: summary '$(cat "$tmp/stdout")'"
done
[ "$(grep -vc '^#' "$tmp/export_kitti/poses/01.txt")" -eq 6 ] || fail "kitti: poses/01.txt is not 6 lines"
[ "$(ls "$tmp/export_euroc/first/mav0/cam0/data" | wc -l)" -eq 6 ] || fail "euroc: cam0/data is not 6 images"
[ "$(tail -n +2 "$tmp/export_euroc/second/mav0/state_groundtruth_estimate0/data.csv" | wc -l)" -eq 6 ] || fail "euroc: ground truth rows"
grep -q "^DepthMapFactor: 5000$" "$tmp/export_orbslam/first/orbslam_rgbd.yaml" || fail "orbslam: DepthMapFactor"
grep -q "rgbd_tum Vocabulary/ORBvoc.txt" "$tmp/export_orbslam/README.md" || fail "orbslam: README command"
[ -s "$tmp/export_rtabmap/second/calibration.yaml" ] || fail "rtabmap: calibration.yaml"
if [ "$bags" = 1 ]; then
  for f in first.bag second.bag gt_points_first.txt gt_colors_second.txt gt_poses_first.txt gt_poses_first_timestamps.txt \
    start_pose_second.txt gt_points_merged.txt gt_points_merged.pcd; do
    [ -s "$tmp/export_maomaps/$f" ] || fail "maomaps: $f missing"
  done
  [ "$(wc -l <"$tmp/export_maomaps/gt_poses_second.txt")" -eq 6 ] || fail "maomaps: gt_poses_second.txt is not 6 lines"
  if command -v rosbag >/dev/null; then
    rosbag info "$tmp/export_maomaps/first.bag" >"$tmp/rosbag.txt"
    for topic in /habitat/rgb/image /habitat/depth/image /habitat/rgb/camera_info /true_pose; do
      grep -q "$topic .*6 msgs" "$tmp/rosbag.txt" || fail "rosbag info: no 6 messages on $topic: $(cat "$tmp/rosbag.txt")"
    done
  fi
fi

# --- preview
"$simslam" preview "$tmp/pair" --out "$tmp/sheet.png" --mp4 "$tmp/video.mp4" --tiles 4 --columns 2 --tile-width 64 >"$tmp/stdout"
# 2 columns of 2 x 64 px; 2 sequences x 2 rows of (18 px label + 48 px)
grep -q "sheet.png: 256x264 contact sheet" "$tmp/stdout" || fail "preview: $(cat "$tmp/stdout")"
grep -q "video.mp4: 12 frames 128x48" "$tmp/stdout" || fail "preview video: $(cat "$tmp/stdout")"
[ -s "$tmp/video.mp4" ] || fail "preview: no video"

# --- bad input
expect_status2 "unknown format" "$simslam" export colmap "$tmp/pair" --out "$tmp/export_colmap"
grep -q "unknown export format 'colmap' (one of maomaps, orbslam, rtabmap, euroc, kitti)$" "$tmp/stderr" || fail "unknown format: $(cat "$tmp/stderr")"
[ ! -e "$tmp/export_colmap" ] || fail "unknown format: output written"

# --- a tampered pair: one frame deleted, one flipped byte in a same-size file
first_rgb="$(ls "$tmp/pair/first/rgb" | head -1)"
rm "$tmp/pair/first/rgb/$first_rgb"
printf 'X' | dd of="$tmp/pair/second/rgb.txt" bs=1 seek=3 conv=notrunc status=none
status=0
"$simslam" info "$tmp/pair" >"$tmp/info.txt" 2>"$tmp/info.err" || status=$?
[ "$status" -eq 2 ] || fail "info: tampered pair exits $status, expected 2"
[ "$(wc -l <"$tmp/info.err")" -eq 2 ] || fail "info: expected 2 problem lines, got: $(cat "$tmp/info.err")"
grep -q "first/rgb/$first_rgb: missing$" "$tmp/info.err" || fail "info: missing frame not named: $(cat "$tmp/info.err")"
grep -q "second/rgb.txt: content differs from the manifest" "$tmp/info.err" || fail "info: altered file not named"
grep -q "INCOMPLETE: 2 problems" "$tmp/info.txt" || fail "info: summary does not say incomplete"
expect_status2 "incomplete export" "$simslam" export kitti "$tmp/pair" --out "$tmp/export_bad"
grep -q "incomplete dataset: first/rgb/$first_rgb: missing; \`simslam info" "$tmp/stderr" || fail "incomplete: $(cat "$tmp/stderr")"
[ ! -e "$tmp/export_bad" ] || fail "incomplete export: output written"
echo "dataset_cli: ok"
