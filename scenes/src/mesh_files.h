// What the mesh loader reads around a mesh file before and after assimp:
// Habitat scene-dataset metadata (up, front, units), structural checks of
// the formats whose assimp importers crash or hang on broken input, and
// case-insensitive file lookup for texture references.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>

namespace simslam::mesh_files {

// Axes and units a Habitat config gives a render asset.
struct HabitatAxes {
  bool has_axes = false;                                       // up/front given
  Eigen::Matrix3d R_world_file = Eigen::Matrix3d::Identity();  // file up -> +z, file front -> +y
  double units_to_meters = 0.0;                                // 0 = not given
  std::string source;                                          // the config file(s) read, for messages
  std::string up_text;                                         // the file's up vector as written, "[0,0,1]"
};

// Reads X.stage_config.json beside X (or a *.stage_config.json in that folder
// whose render_asset names X) over the stages' default_attributes of a
// *.scene_dataset_config.json in X's folder or up to three above. InputError
// "config: key: problem" for malformed JSON or bad vectors.
HabitatAxes ReadHabitatAxes(const std::string& mesh_path);

// Checks what assimp's importers do not survive: a PLY's header and record
// sizes (core's PLY reader), an OBJ's MTL files (a statement before the
// first newmtl). InputError naming the file and line.
void PrecheckMeshFile(const std::string& path, const std::string& lower_ext);

// `relative` under `dir`, each path component matched exactly or else
// case-insensitively (a .3ds asks for IMAGE2.JPG, the file is IMAGE2.jpg);
// "" when no file matches.
std::string FindFileIgnoringCase(const std::filesystem::path& dir, const std::filesystem::path& relative);

}  // namespace simslam::mesh_files
