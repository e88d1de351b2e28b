// Scene export for MeshLab, CloudCompare and Open3D: PLY (vertex colours) or
// OBJ + MTL + PNG textures.
#pragma once

#include <string>

#include "simslam/scenes/scene.h"

namespace simslam {

// Extension picks the format: .ply (binary, z-up, per-vertex sRGB colours
// from material x texture average or the mesh's own, normals) or .obj (y-up
// as OBJ readers expect, with <stem>.mtl and PNG textures in <stem>_textures/
// referenced by relative paths; vertex colours only when every mesh has
// them). Atomic: everything goes to temporaries first and the main file is
// committed last; on failure nothing new is left. InputError for an unknown
// extension or an unwritable path.
void ExportScene(const Scene& scene, const std::string& path);

}  // namespace simslam
