// Procedural indoor scenes: multi-room apartments and offices from a
// floor-plan grid, furniture from primitives, procedural textures, lights.
#pragma once

#include <cstdint>
#include <string>

#include "simslam/scenes/scene.h"

namespace simslam {

struct ProceduralOptions {
  std::string layout = "apartment";  // "apartment" (rooms off a hall) or "office" (rooms off a long corridor)
  int num_rooms = 4;                 // rooms, not counting the corridor/hall
  double total_area = 60.0;          // target floor area in m^2 (all rooms and corridor)
  double furniture_density = 0.5;    // 0 = empty rooms .. 1 = crowded; keeps a walkable path
  std::string texture_set = "mixed";  // "mixed", "plain" (low texture, stress test), "rich"
  double wall_height_min = 2.5;       // wall heights are drawn per scene in [min, max]
  double wall_height_max = 2.8;
  double wall_thickness = 0.12;  // metres
  double door_width = 0.9;       // door openings in shared walls
  double door_height = 2.1;
  bool windows = true;           // window openings (emissive panes) in outer walls
  int texture_resolution = 256;  // pixels per side of each procedural texture
  uint64_t seed = 1;             // same seed, same scene, byte for byte

  bool IsValid(std::string* why) const;
};

// Rooms come back with rooms[0] the hall or corridor; throws InputError
// ("procedural scene: field: problem") when !options.IsValid().
Scene GenerateProceduralScene(const ProceduralOptions& options);

}  // namespace simslam
