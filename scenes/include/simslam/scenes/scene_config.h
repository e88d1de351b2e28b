// Scenes described in YAML: a procedural generator or a mesh file, plus
// lights; or a mesh file given directly.
#pragma once

#include <string>

#include "simslam/core/config.h"
#include "simslam/scenes/scene.h"

namespace simslam {

// Parses the `scene:` map (keys: type procedural|file, procedural options,
// file + mesh load options, lights, ambient). Unknown keys are errors.
Scene LoadScene(const ConfigNode& scene_node);
// A scene YAML (top-level `scene:` map) or any mesh file assimp reads, told
// apart by the extension (.yaml/.yml = config).
Scene LoadSceneFromPath(const std::string& path);
// The embedded default scene (small apartment) used by `make demo`.
Scene DefaultScene();

}  // namespace simslam
