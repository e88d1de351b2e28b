#!/usr/bin/env bash
# `make demo`: the main job on the embedded default scene. Each pipeline stage
# extends it (scene, render, generate, SLAM and its scores).
set -euo pipefail
simslam="$1"
out="$2"
mkdir -p "$out"

echo "== scene: the embedded default apartment"
"$simslam" scene default --out "$out/scene.ply"
"$simslam" scene default --out "$out/scene_obj/scene.obj" >/dev/null

echo
echo "== render: three views of the living room, both renderers"
views=(
  "3.2 8.6 1.2 -0.240749 -0.690295 0.644243 0.224688"
  "3.2 8.6 1.2 -0.593147 -0.427369 0.398857 0.553576"
  "3.2 8.6 1.2 0.198727 -0.703545 0.656609 -0.185469"
)
for i in "${!views[@]}"; do
  "$simslam" render default --pose "${views[$i]}" --preset quality --out "$out/render/view$i" >/dev/null
  "$simslam" render default --pose "${views[$i]}" --renderer osmesa --preset fast --out "$out/render_osmesa/view$i" >/dev/null
  echo "  view $i: $out/render/view$i (embree quality), $out/render_osmesa/view$i (osmesa)"
done

echo
echo "== generate: a MAOMaps-like pair of overlapping sequences (configs/demo_pair.yaml)"
"$simslam" generate "$(dirname "$0")/../configs/demo_pair.yaml" --out "$out/pair" --force

echo
echo "== slam: the RGB-D SLAM on both sequences of the pair, scored by eval"
for seq in first second; do
  "$simslam" slam "$out/pair/$seq" --out "$out/slam/$seq" --quiet
  "$simslam" eval run "$out/pair/$seq" "$out/slam/$seq" --out "$out/slam/$seq/report" |
    grep -E "frames tracked|^ATE rmse|^AME_nn  |^AME view \(all\)"
done
echo
echo "== explore: the robot explores the small apartment with the SLAM in the loop (300 steps)"
"$simslam" explore "$(dirname "$0")/../configs/explore/small_apartment.yaml" --out "$out/explore" --steps 300 -q
echo
echo "demo outputs in $(cd "$out" && pwd):"
echo "  scene.ply              the default scene (open in MeshLab, CloudCompare, Open3D)"
echo "  scene_obj/scene.obj    the same with textures (OBJ + MTL + PNG)"
echo "  render/viewN/          rgb.png, depth.png (16-bit, x5000), range.exr, normals.exr, instance.png"
echo "  render_osmesa/viewN/   the same views from the rasterizer"
echo "  pair/first, pair/second  TUM RGB-D sequences (rgb/, depth/, groundtruth.txt, calibration.yaml, gt_cloud.ply, ...)"
echo "  pair/pair.json         overlap IoU, trajectory lengths, point counts; gt_cloud_merged.ply, gt_grid_merged.pgm"
echo "  slam/first, slam/second  SLAM runs: trajectory.txt, map.ply, grid.pgm, timing.json, run.json"
echo "  slam/*/report/         metrics.json and report.html (open in a browser)"
echo "  explore/               metrics.json, coverage.csv, coverage.png, topdown.png (GT grid, explored area, true and SLAM paths, frontiers), report.html"
