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
  // "y" or "z" force it.
  std::string up_axis = "auto";
  // Metres per file unit; 0 = use the file's unit metadata (FBX/DAE), else 1.
  double unit_scale = 0.0;
  // Extra uniform scale applied after unit conversion.
  double scale = 1.0;
  // Translation applied last (world metres), e.g. to put the floor at z = 0.
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  // Add a sun and an ambient term when the file has no lights.
  bool add_default_lights = true;

  bool IsValid(std::string* why) const;
};

// Every assimp mesh becomes one Mesh (instance ids from 1); objects named
// after a semantic class ("floor", "wall_2", "table.001") get that class,
// others kObject. Throws InputError "path: what is wrong" for missing, empty,
// malformed files or NaN vertices; a missing texture warns on stderr once and
// falls back to the base colour.
Scene LoadMeshFile(const std::string& path, const MeshLoadOptions& options = {});

// Lights added to a loaded scene that has none: a sun from above at an angle
// and one point light under the ceiling near the centre of the bounds.
void AddDefaultLights(Scene* scene);

}  // namespace simslam
