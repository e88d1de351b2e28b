// Scenes made of axis-aligned boxes for the trajectory tests: rooms whose
// distances, ray hits and door gaps can be written down by hand.
#pragma once

#include <Eigen/Core>
#include <string>

#include "simslam/scenes/scene.h"

namespace simslam::testing {

// A closed box (12 triangles) from lo to hi.
inline void AddBox(Scene* scene, const Eigen::Vector3f& lo, const Eigen::Vector3f& hi,
                   const std::string& name) {
  Mesh mesh;
  mesh.name = name;
  for (int i = 0; i < 8; ++i) {
    mesh.positions.emplace_back((i & 1) ? hi.x() : lo.x(), (i & 2) ? hi.y() : lo.y(),
                                (i & 4) ? hi.z() : lo.z());
  }
  // Two triangles per face; winding does not matter for collision queries.
  const int faces[6][4] = {{0, 1, 3, 2}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 3, 7, 5}};
  for (const auto& f : faces) {
    mesh.triangles.emplace_back(f[0], f[1], f[2]);
    mesh.triangles.emplace_back(f[0], f[2], f[3]);
  }
  scene->meshes.push_back(mesh);
}

constexpr float kWall = 0.1f;    // wall, floor and ceiling slab thickness
constexpr float kHeight = 2.5f;  // floor top at z = 0, ceiling underside at z = kHeight

// Closed shell around the interior [x0, x1] x [0, 3] x [0, kHeight].
inline void AddShell(Scene* scene, float x0, float x1) {
  const float y1 = 3.0f;
  AddBox(scene, {x0 - kWall, -kWall, -kWall}, {x1 + kWall, y1 + kWall, 0.f}, "floor");
  AddBox(scene, {x0 - kWall, -kWall, kHeight}, {x1 + kWall, y1 + kWall, kHeight + kWall}, "ceiling");
  AddBox(scene, {x0 - kWall, -kWall, 0.f}, {x0, y1 + kWall, kHeight}, "wall_west");
  AddBox(scene, {x1, -kWall, 0.f}, {x1 + kWall, y1 + kWall, kHeight}, "wall_east");
  AddBox(scene, {x0, -kWall, 0.f}, {x1, 0.f, kHeight}, "wall_south");
  AddBox(scene, {x0, y1, 0.f}, {x1, y1 + kWall, kHeight}, "wall_north");
}

// One empty 4 x 3 m room: interior [0, 4] x [0, 3] x [0, 2.5].
inline Scene BoxRoom() {
  Scene scene;
  scene.name = "box_room";
  AddShell(&scene, 0.f, 4.f);
  scene.rooms.push_back({"room", {0.f, 0.f}, {4.f, 3.f}, kHeight});
  return scene;
}

// Two 4 x 3 m rooms, west [0, 4] and east [4.1, 8.1] in x, split by a wall
// x in [4, 4.1] with a 1 m door (y in [1, 2], 2.1 m high), and a 0.5 m cube of
// furniture in the east room at [6, 6.5] x [0.5, 1] x [0, 0.5].
inline Scene TwoRooms() {
  Scene scene;
  scene.name = "two_rooms";
  AddShell(&scene, 0.f, 8.1f);
  AddBox(&scene, {4.f, 0.f, 0.f}, {4.1f, 1.f, kHeight}, "divider_south");
  AddBox(&scene, {4.f, 2.f, 0.f}, {4.1f, 3.f, kHeight}, "divider_north");
  AddBox(&scene, {4.f, 1.f, 2.1f}, {4.1f, 2.f, kHeight}, "lintel");
  AddBox(&scene, {6.f, 0.5f, 0.f}, {6.5f, 1.f, 0.5f}, "box");
  scene.rooms.push_back({"west", {0.f, 0.f}, {4.f, 3.f}, kHeight});
  scene.rooms.push_back({"east", {4.1f, 0.f}, {8.1f, 3.f}, kHeight});
  Door door;
  door.room_a = 0, door.room_b = 1;
  door.center = {4.05f, 1.5f};
  door.along_x = false;
  door.width = 1.0f;
  door.height = 2.1f;
  scene.doors.push_back(door);
  return scene;
}

}  // namespace simslam::testing
