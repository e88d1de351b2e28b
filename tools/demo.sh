#!/usr/bin/env bash
# `make demo`: the main job on the embedded default scene. Stages are added
# here as the pipeline grows (render, generate, slam, eval).
set -euo pipefail
simslam="$1"
out="$2"
mkdir -p "$out"
echo "== scene: the embedded default apartment"
"$simslam" scene default --out "$out/scene.ply"
"$simslam" scene default --out "$out/scene_obj/scene.obj" >/dev/null
echo
echo "demo outputs in $(cd "$out" && pwd):"
echo "  scene.ply            the default scene (open in MeshLab, CloudCompare, Open3D)"
echo "  scene_obj/scene.obj  the same with textures (OBJ + MTL + PNG)"
