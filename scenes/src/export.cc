// Scene export to PLY (vertex colours) and OBJ + MTL + PNG textures, written
// through temporaries and committed last so a failure leaves nothing behind.
#include "simslam/scenes/export.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include "simslam/core/error.h"
#include "simslam/core/fs.h"
#include "simslam/core/image.h"
#include "simslam/core/ply.h"

namespace simslam {
namespace {

namespace fs = std::filesystem;

// Roughness is clamped here before turning it into a Blinn-Phong exponent,
// which diverges at 0; 0.05 is already mirror-like (exponent ~ 3e5).
constexpr float kMinRoughnessForNs = 0.05f;

float SrgbToLinear(float c) { return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f); }
float LinearToSrgb(float c) {
  c = std::clamp(c, 0.f, 1.f);
  return c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.f / 2.4f) - 0.055f;
}
uint8_t ToByte(float c) { return static_cast<uint8_t>(std::lround(std::clamp(c, 0.f, 1.f) * 255.f)); }

// Mean linear colour of a texture: what a surface looks like from afar.
Eigen::Vector3f MeanLinear(const ImageRgb8& image) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  const size_t pixels = static_cast<size_t>(image.width) * image.height;
  if (pixels == 0) return Eigen::Vector3f::Ones();
  for (size_t i = 0; i < pixels; ++i) {
    for (int c = 0; c < 3; ++c) sum[c] += SrgbToLinear(image.data[i * 3 + c] / 255.f);
  }
  return (sum / static_cast<double>(pixels)).cast<float>();
}

// One sRGB colour per material: base colour times its texture's mean.
std::vector<std::array<uint8_t, 3>> MaterialColors(const Scene& scene) {
  std::vector<Eigen::Vector3f> texture_means;
  for (const Texture& t : scene.textures) texture_means.push_back(MeanLinear(t.image));
  std::vector<std::array<uint8_t, 3>> colors;
  for (const Material& m : scene.materials) {
    Eigen::Vector3f linear = m.base_color;
    if (m.texture >= 0) linear = linear.cwiseProduct(texture_means[m.texture]);
    colors.push_back({ToByte(LinearToSrgb(linear.x())), ToByte(LinearToSrgb(linear.y())),
                      ToByte(LinearToSrgb(linear.z()))});
  }
  return colors;
}

// Area-weighted vertex normals for meshes that carry none.
std::vector<Eigen::Vector3f> VertexNormals(const Mesh& mesh) {
  if (!mesh.normals.empty()) return mesh.normals;
  std::vector<Eigen::Vector3f> normals(mesh.positions.size(), Eigen::Vector3f::Zero());
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3f& a = mesh.positions[t[0]];
    const Eigen::Vector3f n = (mesh.positions[t[1]] - a).cross(mesh.positions[t[2]] - a);
    for (int k = 0; k < 3; ++k) normals[t[k]] += n;
  }
  for (Eigen::Vector3f& n : normals)
    n = n.squaredNorm() > 0.f ? Eigen::Vector3f(n.normalized()) : Eigen::Vector3f::UnitZ();
  return normals;
}

// Names go on one line in PLY comments and OBJ/MTL statements.
std::string OneWord(const std::string& name, const std::string& fallback) {
  std::string out;
  for (unsigned char c : name) out += std::isgraph(c) ? static_cast<char>(c) : '_';
  return out.empty() ? fallback : out;
}

void ExportPly(const Scene& scene, const std::string& path) {
  PlyData ply;
  ply.comments = {std::string("simslam ") + SIMSLAM_VERSION, "scene " + OneWord(scene.name, "unnamed"),
                  "world frame z-up, metres; colours sRGB"};
  const std::vector<std::array<uint8_t, 3>> material_colors = MaterialColors(scene);
  ply.positions.reserve(scene.VertexCount());
  ply.colors.reserve(scene.VertexCount());
  ply.normals.reserve(scene.VertexCount());
  ply.faces.reserve(scene.TriangleCount());
  for (const Mesh& mesh : scene.meshes) {
    const int base = static_cast<int>(ply.positions.size());
    ply.positions.insert(ply.positions.end(), mesh.positions.begin(), mesh.positions.end());
    if (!mesh.colors.empty()) {
      ply.colors.insert(ply.colors.end(), mesh.colors.begin(), mesh.colors.end());
    } else {
      ply.colors.insert(ply.colors.end(), mesh.positions.size(), material_colors[mesh.material]);
    }
    const std::vector<Eigen::Vector3f> normals = VertexNormals(mesh);
    ply.normals.insert(ply.normals.end(), normals.begin(), normals.end());
    for (const Eigen::Vector3i& t : mesh.triangles) ply.faces.push_back(t + Eigen::Vector3i::Constant(base));
  }
  EnsureParentDirectory(path);
  WritePly(path, ply);
}

void Append(std::string* out, float v) {
  char buf[32];
  const auto result = std::to_chars(buf, buf + sizeof buf, v);  // shortest text that reads back exactly
  out->append(buf, result.ptr);
}

void Append3(std::string* out, const char* tag, float a, float b, float c) {
  *out += tag;
  for (float v : {a, b, c}) {
    *out += ' ';
    Append(out, v);
  }
}

// OBJ is y-up by convention (Blender, MeshLab, our loader's "auto"):
// world (x, y, z) is written as (x, z, -y); + 0 turns -0 into 0 for the text.
Eigen::Vector3f ToYUp(const Eigen::Vector3f& p) { return Eigen::Vector3f(p.x(), p.z(), -p.y() + 0.f); }

std::string ObjText(const Scene& scene, const std::string& mtl_file,
                    const std::vector<std::string>& material_names) {
  std::string out = std::string("# simslam ") + SIMSLAM_VERSION + ", scene " +
                    OneWord(scene.name, "unnamed") + " (y-up, metres)\nmtllib " + mtl_file + "\n";
  // Vertex colours use the "v x y z r g b" extension (MeshLab, assimp), and
  // only when every mesh has them: readers, assimp among them, shift or
  // invent colours in files that mix coloured and plain vertices.
  const bool write_colors = std::all_of(scene.meshes.begin(), scene.meshes.end(),
                                        [](const Mesh& mesh) { return !mesh.colors.empty(); });
  size_t v_base = 1, vt_base = 1, vn_base = 1;  // OBJ indices are global and 1-based
  for (size_t m = 0; m < scene.meshes.size(); ++m) {
    const Mesh& mesh = scene.meshes[m];
    out += "o " + OneWord(mesh.name, "mesh_" + std::to_string(m)) + "\n";
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
      const Eigen::Vector3f p = ToYUp(mesh.positions[i]);
      Append3(&out, "v", p.x(), p.y(), p.z());
      if (write_colors) {
        const auto& c = mesh.colors[i];  // sRGB in [0, 1]
        Append3(&out, "", c[0] / 255.f, c[1] / 255.f, c[2] / 255.f);
      }
      out += '\n';
    }
    for (const Eigen::Vector2f& uv : mesh.uvs) {
      out += "vt ";
      Append(&out, uv.x());
      out += ' ';
      Append(&out, uv.y());
      out += '\n';
    }
    for (const Eigen::Vector3f& n : mesh.normals) {
      const Eigen::Vector3f y_up = ToYUp(n);
      Append3(&out, "vn", y_up.x(), y_up.y(), y_up.z());
      out += '\n';
    }
    out += "usemtl " + material_names[mesh.material] + "\n";
    const bool has_uv = !mesh.uvs.empty(), has_normal = !mesh.normals.empty();
    for (const Eigen::Vector3i& t : mesh.triangles) {
      out += 'f';
      for (int k = 0; k < 3; ++k) {
        out += ' ' + std::to_string(v_base + t[k]);
        if (has_uv || has_normal) out += '/';
        if (has_uv) out += std::to_string(vt_base + t[k]);
        if (has_normal) out += '/' + std::to_string(vn_base + t[k]);
      }
      out += '\n';
    }
    v_base += mesh.positions.size();
    vt_base += mesh.uvs.size();
    vn_base += mesh.normals.size();
  }
  return out;
}

std::string MtlText(const Scene& scene, const std::vector<std::string>& material_names,
                    const std::vector<std::string>& texture_files) {
  std::string out = std::string("# simslam ") + SIMSLAM_VERSION + "\n";
  for (size_t i = 0; i < scene.materials.size(); ++i) {
    const Material& m = scene.materials[i];
    out += "\nnewmtl " + material_names[i] + "\n";
    Append3(&out, "Kd", m.base_color.x(), m.base_color.y(), m.base_color.z());
    Append3(&out, "\nKs", m.specular, m.specular, m.specular);
    // Inverse of the loader's roughness = (2 / (Ns + 2))^(1/4).
    const float r = std::clamp(m.roughness, kMinRoughnessForNs, 1.f);
    out += "\nNs ";
    Append(&out, std::max(2.f / (r * r * r * r) - 2.f, 1e-3f));
    out += '\n';
    if (m.emission.squaredNorm() > 0.f) {
      Append3(&out, "Ke", m.emission.x(), m.emission.y(), m.emission.z());
      out += '\n';
    }
    out += "illum 2\n";
    if (m.texture >= 0) out += "map_Kd " + texture_files[m.texture] + "\n";
  }
  return out;
}

// Writes `bytes` to a temporary beside `path` and returns the temporary's name.
std::string WriteTemporary(const std::string& path, const std::string& bytes) {
  const std::string temp = TempPathFor(path);
  std::ofstream out(temp, std::ios::binary | std::ios::trunc);
  if (!out) throw InputError(path + ": cannot write: " + std::strerror(errno));
  errno = 0;
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) {
    const int error = errno;  // ENOSPC on a full disk
    std::error_code ec;
    fs::remove(temp, ec);
    throw InputError(path + ": write failed: " + (error != 0 ? std::strerror(error) : "disk full?"));
  }
  return temp;
}

void ExportObj(const Scene& scene, const std::string& path) {
  const fs::path obj_path(path);
  const std::string stem = obj_path.stem().string();
  const fs::path dir = obj_path.parent_path();
  const std::string mtl_file = stem + ".mtl";
  const std::string texture_dir_name = stem + "_textures";
  const fs::path mtl_path = dir / mtl_file;
  const fs::path texture_dir = dir / texture_dir_name;

  std::vector<std::string> material_names;
  std::set<std::string> taken;
  for (size_t i = 0; i < scene.materials.size(); ++i) {
    std::string name = OneWord(scene.materials[i].name, "material");
    if (!taken.insert(name).second) {
      name += '_';
      name += std::to_string(i);
      taken.insert(name);
    }
    material_names.push_back(name);
  }
  std::vector<bool> used(scene.textures.size(), false);
  for (const Material& m : scene.materials) {
    if (m.texture >= 0) used[m.texture] = true;
  }
  std::vector<std::string> texture_files(scene.textures.size());
  for (size_t t = 0; t < scene.textures.size(); ++t) {
    texture_files[t] = texture_dir_name + "/texture_" + std::to_string(t) + ".png";
  }
  const bool any_texture = std::find(used.begin(), used.end(), true) != used.end();

  EnsureParentDirectory(path);
  const fs::path temp_texture_dir = TempPathFor(texture_dir.string());
  std::vector<std::string> temps;
  std::error_code ec;
  try {
    if (any_texture) {
      fs::create_directories(temp_texture_dir, ec);
      if (ec) throw InputError(temp_texture_dir.string() + ": cannot create directory: " + ec.message());
      for (size_t t = 0; t < scene.textures.size(); ++t) {
        if (used[t])
          WriteImage((temp_texture_dir / fs::path(texture_files[t]).filename()).string(),
                     scene.textures[t].image);
      }
    }
    temps.push_back(WriteTemporary(mtl_path.string(), MtlText(scene, material_names, texture_files)));
    temps.push_back(WriteTemporary(path, ObjText(scene, mtl_file, material_names)));
    // Commit: textures, then the MTL, and the OBJ last, so an OBJ on disk
    // always has everything it refers to. Files already in the texture
    // folder are replaced one by one, never the folder as a whole.
    if (any_texture) {
      if (!fs::exists(texture_dir, ec)) {
        fs::rename(temp_texture_dir, texture_dir, ec);
        if (ec) throw InputError(texture_dir.string() + ": cannot write: " + ec.message());
      } else {
        fs::create_directories(texture_dir, ec);
        for (const auto& entry : fs::directory_iterator(temp_texture_dir)) {
          CommitTempFile(entry.path().string(), (texture_dir / entry.path().filename()).string());
        }
        fs::remove_all(temp_texture_dir, ec);
      }
    }
    CommitTempFile(temps[0], mtl_path.string());
    CommitTempFile(temps[1], path);
  } catch (...) {
    for (const std::string& temp : temps) fs::remove(temp, ec);
    fs::remove_all(temp_texture_dir, ec);
    throw;
  }
}

}  // namespace

void ExportScene(const Scene& scene, const std::string& path) {
  std::string why;
  if (!scene.IsValid(&why)) throw InputError(path + ": cannot export an invalid scene: " + why);
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext == ".ply") return ExportPly(scene, path);
  if (ext == ".obj") return ExportObj(scene, path);
  throw InputError(path + ": unknown scene export format '" + (ext.empty() ? "(no extension)" : ext) +
                   "' (expected .ply or .obj)");
}

}  // namespace simslam
