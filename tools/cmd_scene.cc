// `simslam scene CONFIG.yaml|MESH --out scene.ply|.obj`: build or load a
// scene, export it and print its size.
#include <cstdio>
#include <filesystem>
#include <string>

#include "commands.h"
#include "simslam/scenes/export.h"
#include "simslam/scenes/mesh_loader.h"
#include "simslam/scenes/scene_config.h"

namespace simslam::cli {

void RegisterSceneCommand(CLI::App& app) {
  auto* cmd =
      app.add_subcommand("scene", "Build a scene (YAML config or mesh file) and export it as PLY or OBJ");
  auto input = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  cmd->add_option("input", *input,
                  "scene YAML (configs/scenes/*.yaml), a mesh file assimp reads, or 'default'")
      ->required();
  cmd->add_option("--out,-o", *out, "output file: .ply (vertex colours) or .obj (+ .mtl and textures)")
      ->required();
  cmd->callback([input, out] {
    const std::string ext = std::filesystem::path(*input).extension().string();
    const bool mesh_file = *input != "default" && ext != ".yaml" && ext != ".yml";
    MeshLoadReport report;  // mesh files: where the up axis came from
    const Scene scene = !mesh_file ? (*input == "default" ? DefaultScene() : LoadSceneFromPath(*input))
                                   : LoadMeshFile(*input, {}, &report);
    ExportScene(scene, *out);
    const Box3 bounds = scene.Bounds();
    const Eigen::Vector3f size = bounds.Size();
    std::printf(
        "scene '%s': %zu triangles, %zu vertices, %zu objects, %zu rooms, %zu lights, floor area %.1f m^2\n",
        scene.name.c_str(), scene.TriangleCount(), scene.VertexCount(), scene.meshes.size(),
        scene.rooms.size(), scene.lights.size(), scene.FloorArea());
    std::printf("bounds %.2f x %.2f x %.2f m, hash %016llx\nwrote %s\n", size.x(), size.y(), size.z(),
                static_cast<unsigned long long>(scene.Hash()), out->c_str());
    if (mesh_file) std::printf("axes: %s\n", report.axes.c_str());
  });
}

}  // namespace simslam::cli
