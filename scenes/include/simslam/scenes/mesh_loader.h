// Loading mesh files through assimp (OBJ+MTL, PLY, glTF/GLB, FBX, DAE, ...)
// into a Scene in the z-up metric world, with diffuse textures via OpenImageIO.
#pragma once

#include <string>

#include "simslam/scenes/scene.h"

namespace simslam {

struct MeshLoadOptions {
  // Up axis of the file; y-up files turn +90 deg about x (file y -> world z).
  // "auto": glTF/GLB and OBJ are y-up by convention, DAE too (assimp converts
  // COLLADA to y-up), FBX follows its UpAxis metadata (y-up if absent); all
  // others (PLY, STL, OFF, 3DS, ...) are taken as z-up, as scanned indoor
  // datasets (ScanNet, Replica, Matterport) and simslam's own PLY export are.
  // "y" or "z" force it. A Habitat stage config beside the file (see
  // habitat_config) decides before the extension does.
  std::string up_axis = "auto";
  // Metres per file unit; 0 = use the file's unit metadata (FBX/DAE, or a
  // Habitat config's units_to_meters), else 1.
  double unit_scale = 0.0;
  // Extra uniform scale applied after unit conversion.
  double scale = 1.0;
  // Translation applied last (world metres), e.g. to put the floor at z = 0.
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  // Add a sun and an ambient term when the file has no lights.
  bool add_default_lights = true;
  // With up_axis / unit_scale on auto, read the file's Habitat metadata: its
  // "up", "front" and "units_to_meters" from X.stage_config.json beside X.glb
  // (or a stage config whose render_asset names the file), on top of the
  // stages' default_attributes of a *.scene_dataset_config.json in the file's
  // folder or up to three folders above (MP3D, HM3D, Gibson, Replica, HSSD
  // ship these; Habitat's simple_room.glb is z-up inside a y-up glTF).
  bool habitat_config = true;

  bool IsValid(std::string* why) const;
};

// Every assimp mesh becomes one Mesh (instance ids from 1); objects named
// after a semantic class ("floor", "wall_2", "table.001") get that class,
// others kObject. Throws InputError "path: what is wrong" for missing, empty,
// malformed files or NaN vertices; a missing texture warns on stderr once and
// falls back to the base colour.
// `report`, when given, says where the axes came from and what looked wrong.
struct MeshLoadReport {
  std::string axes;  // "stage config simple_room.stage_config.json: up +z", "glTF convention: up +y", ...
  std::string up_axis_hint;  // non-empty: the warning printed (see CheckUpAxis)
};
Scene LoadMeshFile(const std::string& path, const MeshLoadOptions& options = {},
                   MeshLoadReport* report = nullptr);

// Signs of a scene loaded with the wrong up axis: its largest extent is
// vertical, or its lowest large horizontal surface faces down (a ceiling
// where the floor should be). "" when neither; otherwise what was seen.
std::string CheckUpAxis(const Scene& scene);

// Lights added to a loaded scene that has none: a sun from above at an angle
// and one point light under the ceiling near the centre of the bounds.
void AddDefaultLights(Scene* scene);

}  // namespace simslam
