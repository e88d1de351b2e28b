// Scene export for MeshLab, CloudCompare and Open3D: PLY (vertex colours) or
// OBJ + MTL + PNG textures.
#pragma once

#include <string>

#include "simslam/scenes/scene.h"

namespace simslam {

// Extension picks the format: .ply (binary, per-vertex sRGB colours from
// material x texture average, normals) or .obj (with .mtl and textures).
// Atomic: nothing is left at `path` if it fails.
void ExportScene(const Scene& scene, const std::string& path);

}  // namespace simslam
