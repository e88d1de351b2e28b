// Mesh files to Scene through assimp: node transforms flattened, up axis and
// units converted to the z-up metric world, materials and textures (files or
// embedded) decoded, every input problem reported as an InputError.
#include "simslam/scenes/mesh_loader.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <assimp/config.h>
#include <assimp/material.h>
#include <assimp/metadata.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <assimp/Importer.hpp>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <numbers>
#include <string>

#include "mesh_files.h"
#include "simslam/core/error.h"

namespace simslam {
namespace {

namespace fs = std::filesystem;

// Vertex normals are smoothed only across edges sharper than this, so boxes
// and rooms keep flat faces while tessellated curves shade smoothly.
constexpr float kSmoothingAngleDeg = 60.f;
// Instance ids are 16-bit (instance images are 16-bit PNGs); 0 is background.
constexpr size_t kMaxObjects = 65535;

// Triangulate and drop points/lines so every face left is a triangle; the
// node hierarchy is flattened by hand (not PreTransformVertices) so every
// object keeps its own mesh, name and instance id.
constexpr unsigned kPostProcess = aiProcess_ValidateDataStructure | aiProcess_Triangulate |
                                  aiProcess_SortByPType | aiProcess_FindInvalidData |
                                  aiProcess_GenSmoothNormals | aiProcess_JoinIdenticalVertices;

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

float LinearToSrgb(float c) {
  c = std::clamp(c, 0.f, 1.f);
  return c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.f / 2.4f) - 0.055f;
}
uint8_t ToByte(float c) { return static_cast<uint8_t>(std::lround(std::clamp(c, 0.f, 1.f) * 255.f)); }

Eigen::Matrix4d ToEigen(const aiMatrix4x4& m) {
  Eigen::Matrix4d out;
  out << m.a1, m.a2, m.a3, m.a4, m.b1, m.b2, m.b3, m.b4, m.c1, m.c2, m.c3, m.c4, m.d1, m.d2, m.d3, m.d4;
  return out;
}

template <typename T>
bool GetMetadata(const aiScene& scene, const char* key, T* value) {
  return scene.mMetaData != nullptr && scene.mMetaData->Get(key, *value);
}

// The file's up axis by its format's convention, as documented in mesh_loader.h.
bool FileIsYUp(const aiScene& scene, const std::string& ext, const MeshLoadOptions& options) {
  if (options.up_axis != "auto") return options.up_axis == "y";
  if (ext == ".fbx") {
    int32_t up_axis = 1;
    if (GetMetadata(scene, "UpAxis", &up_axis)) return up_axis != 2;
    return true;
  }
  return ext == ".gltf" || ext == ".glb" || ext == ".obj" || ext == ".dae";
}

// Metres per file unit when the options leave it to the file: FBX records
// centimetres per unit in UnitScaleFactor; assimp already applies COLLADA's
// <unit>, and the other formats carry no unit (taken as metres).
double FileUnitScale(const aiScene& scene, const std::string& ext) {
  if (ext != ".fbx") return 1.0;
  double factor = 0.0;
  float factor_f = 0.f;
  if (!GetMetadata(scene, "UnitScaleFactor", &factor)) {
    if (GetMetadata(scene, "UnitScaleFactor", &factor_f)) factor = factor_f;
  }
  return factor > 0.0 && std::isfinite(factor) ? factor / 100.0 : 1.0;
}

// Objects named after a semantic class ("floor", "wall_north", "table.001")
// get that class, so a hand-made room mesh yields floor area and classes.
SemanticClass ClassFromName(const std::string& name) {
  const std::string lower = Lower(name);
  for (int c = static_cast<int>(SemanticClass::kFloor); c < static_cast<int>(SemanticClass::kObject); ++c) {
    const std::string cls = SemanticClassName(static_cast<SemanticClass>(c));
    if (lower.compare(0, cls.size(), cls) == 0 &&
        (lower.size() == cls.size() || !std::isalpha(static_cast<unsigned char>(lower[cls.size()])))) {
      return static_cast<SemanticClass>(c);
    }
  }
  return SemanticClass::kObject;
}

// Compressed image bytes (PNG, JPEG, ...) from a GLB/FBX into RGB8. The
// format is picked from the magic bytes, with the loader's hint as fallback.
ImageRgb8 DecodeImageBytes(const unsigned char* bytes, size_t size, const std::string& hint,
                           const std::string& what) {
  std::string ext = hint.empty() ? "png" : hint;
  if (size >= 4 && bytes[0] == 0x89 && bytes[1] == 'P' && bytes[2] == 'N' && bytes[3] == 'G') ext = "png";
  if (size >= 3 && bytes[0] == 0xFF && bytes[1] == 0xD8 && bytes[2] == 0xFF) ext = "jpg";
  OIIO::Filesystem::IOMemReader reader(bytes, size);
  auto input = OIIO::ImageInput::open("embedded." + ext, nullptr, &reader);
  if (!input) throw InputError(what + ": cannot decode: " + OIIO::geterror());
  const OIIO::ImageSpec& spec = input->spec();
  const int channels = spec.nchannels;
  std::vector<uint8_t> pixels(static_cast<size_t>(spec.width) * spec.height * channels);
  if (channels < 1 || !input->read_image(0, 0, 0, channels, OIIO::TypeDesc::UINT8, pixels.data())) {
    throw InputError(what + ": cannot decode: " + input->geterror());
  }
  ImageRgb8 image(spec.width, spec.height, 3);
  for (size_t i = 0; i < static_cast<size_t>(spec.width) * spec.height; ++i) {
    for (int c = 0; c < 3; ++c) {
      // Grey (and grey + alpha) replicate the first channel; alpha is dropped.
      image.data[i * 3 + c] = pixels[i * channels + (channels >= 3 ? c : 0)];
    }
  }
  return image;
}

ImageRgb8 DecodeEmbedded(const aiTexture& texture, const std::string& what) {
  if (texture.mHeight == 0) {
    return DecodeImageBytes(reinterpret_cast<const unsigned char*>(texture.pcData), texture.mWidth,
                            Lower(texture.achFormatHint), what);
  }
  ImageRgb8 image(static_cast<int>(texture.mWidth), static_cast<int>(texture.mHeight), 3);
  for (size_t i = 0; i < static_cast<size_t>(texture.mWidth) * texture.mHeight; ++i) {
    image.data[i * 3 + 0] = texture.pcData[i].r;
    image.data[i * 3 + 1] = texture.pcData[i].g;
    image.data[i * 3 + 2] = texture.pcData[i].b;
  }
  return image;
}

// Loads each referenced texture once; a missing or unreadable one warns once
// and leaves its materials with their base colour.
class TextureLoader {
 public:
  TextureLoader(const aiScene& ai, const std::string& model_path, Scene* scene)
      : ai_(ai), model_path_(model_path), model_dir_(fs::path(model_path).parent_path()), scene_(scene) {}

  int Load(const std::string& reference) {
    if (reference.empty()) return -1;
    auto [it, inserted] = cache_.try_emplace(reference, -1);
    if (!inserted) return it->second;
    Texture texture;
    try {
      if (const aiTexture* embedded = ai_.GetEmbeddedTexture(reference.c_str())) {
        texture.name = model_path_ + "#" + reference;
        texture.image = DecodeEmbedded(*embedded, model_path_ + ": embedded texture '" + reference + "'");
      } else {
        const std::string file = Resolve(reference);
        if (file.empty()) {
          Warn("texture '" + reference + "' not found");
          return -1;
        }
        texture.name = file;
        texture.image = ReadImageRgb8(file);
      }
    } catch (const InputError& e) {
      Warn(std::string("texture '") + reference + "' unreadable (" + e.what() + ")");
      return -1;
    }
    if (texture.image.empty()) {
      Warn("texture '" + reference + "' is empty");
      return -1;
    }
    scene_->textures.push_back(std::move(texture));
    it->second = static_cast<int>(scene_->textures.size()) - 1;
    return it->second;
  }

 private:
  // Relative to the model file; Windows separators and absolute paths from
  // another machine fall back to the bare file name beside the model.
  // Names that differ from the file only in case (models made on Windows)
  // are matched case-insensitively when no exact name exists.
  std::string Resolve(std::string reference) const {
    std::replace(reference.begin(), reference.end(), '\\', '/');
    const fs::path ref(reference);
    for (const fs::path& candidate :
         {ref.is_absolute() ? ref : model_dir_ / ref, model_dir_ / ref.filename()}) {
      std::error_code ec;
      if (fs::is_regular_file(candidate, ec)) return candidate.lexically_normal().string();
    }
    if (!ref.is_absolute()) {
      if (std::string found = mesh_files::FindFileIgnoringCase(model_dir_, ref); !found.empty()) return found;
    }
    return mesh_files::FindFileIgnoringCase(model_dir_, ref.filename());
  }

  void Warn(const std::string& message) const {
    std::fprintf(stderr, "simslam: warning: %s: %s; using the base colour\n", model_path_.c_str(),
                 message.c_str());
  }

  const aiScene& ai_;
  const std::string model_path_;
  const fs::path model_dir_;
  Scene* scene_;
  std::map<std::string, int> cache_;  // reference -> texture index, -1 = failed (warned already)
};

Material ConvertMaterial(const aiMaterial& in, TextureLoader* textures) {
  Material m;
  aiString name;
  if (in.Get(AI_MATKEY_NAME, name) == AI_SUCCESS) m.name = name.C_Str();
  aiColor4D color;
  // glTF's base colour factor and MTL's Kd are both linear and multiply the texture.
  const bool has_color = in.Get(AI_MATKEY_BASE_COLOR, color) == AI_SUCCESS ||
                         in.Get(AI_MATKEY_COLOR_DIFFUSE, color) == AI_SUCCESS;
  aiString texture_path;
  if (in.GetTexture(aiTextureType_DIFFUSE, 0, &texture_path) != AI_SUCCESS) {
    in.GetTexture(aiTextureType_BASE_COLOR, 0, &texture_path);
  }
  m.texture = textures->Load(texture_path.C_Str());
  if (has_color) {
    m.base_color = Eigen::Vector3f(color.r, color.g, color.b).cwiseMax(0.f);
  } else if (m.texture >= 0) {
    m.base_color.setOnes();  // the texture alone gives the colour
  }

  float roughness = 0.f, shininess = 0.f, metallic = 0.f;
  if (in.Get(AI_MATKEY_ROUGHNESS_FACTOR, roughness) == AI_SUCCESS) {
    m.roughness = std::clamp(roughness, 0.f, 1.f);
  } else if (in.Get(AI_MATKEY_SHININESS, shininess) == AI_SUCCESS && shininess > 0.f) {
    // Blinn-Phong exponent n ~ 2 / alpha^2 - 2 with alpha = roughness^2;
    // 0 means "not given" in assimp's OBJ and PLY loaders, so it keeps the default.
    m.roughness = std::clamp(std::pow(2.f / (shininess + 2.f), 0.25f), 0.f, 1.f);
  }
  if (in.Get(AI_MATKEY_METALLIC_FACTOR, metallic) == AI_SUCCESS) {
    // Metals reflect their own colour at normal incidence (metallic workflow).
    metallic = std::clamp(metallic, 0.f, 1.f);
    m.specular = (1.f - metallic) * m.specular + metallic * m.base_color.mean();
  }
  aiColor3D emissive;
  if (in.Get(AI_MATKEY_COLOR_EMISSIVE, emissive) == AI_SUCCESS) {
    float strength = 1.f;
    in.Get(AI_MATKEY_EMISSIVE_INTENSITY, strength);
    m.emission = Eigen::Vector3f(emissive.r, emissive.g, emissive.b).cwiseMax(0.f) * std::max(strength, 0.f);
  }
  return m;
}

// Everything needed to walk the node tree into Scene meshes.
struct Converter {
  const aiScene& ai;
  const std::string& path;
  Eigen::Matrix4d world_from_file;  // up axis, units, scale and offset
  bool linear_vertex_colors;        // glTF COLOR_0 is linear, PLY/OBJ colours are sRGB
  Scene* scene;

  void Walk(const aiNode& node, const Eigen::Matrix4d& file_from_node) {
    const Eigen::Matrix4d T = file_from_node * ToEigen(node.mTransformation);
    for (unsigned i = 0; i < node.mNumMeshes; ++i) AddMesh(*ai.mMeshes[node.mMeshes[i]], node, T);
    for (unsigned i = 0; i < node.mNumChildren; ++i) Walk(*node.mChildren[i], T);
  }

  void AddMesh(const aiMesh& in, const aiNode& node, const Eigen::Matrix4d& file_from_node) {
    Mesh mesh;
    mesh.name = in.mName.length > 0 ? in.mName.C_Str() : node.mName.C_Str();
    if (mesh.name.empty()) mesh.name = "mesh_" + std::to_string(scene->meshes.size());
    for (unsigned f = 0; f < in.mNumFaces; ++f) {
      const aiFace& face = in.mFaces[f];
      if (face.mNumIndices == 3) {
        mesh.triangles.emplace_back(face.mIndices[0], face.mIndices[1], face.mIndices[2]);
      }
    }
    if (mesh.triangles.empty()) return;
    if (scene->meshes.size() >= kMaxObjects) {
      throw InputError(path + ": more than " + std::to_string(kMaxObjects) +
                       " objects (instance ids are 16-bit)");
    }

    const Eigen::Matrix4d M = world_from_file * file_from_node;
    const Eigen::Matrix3d L = M.topLeftCorner<3, 3>();
    const Eigen::Matrix3d normal_matrix = L.inverse().transpose();
    if (L.determinant() < 0.0) {
      for (Eigen::Vector3i& t : mesh.triangles) std::swap(t[1], t[2]);  // mirrored: keep outward winding
    }
    mesh.positions.reserve(in.mNumVertices);
    for (unsigned v = 0; v < in.mNumVertices; ++v) {
      const Eigen::Vector3d p(in.mVertices[v].x, in.mVertices[v].y, in.mVertices[v].z);
      mesh.positions.push_back((L * p + M.topRightCorner<3, 1>()).cast<float>());
    }
    if (in.HasNormals()) {
      mesh.normals.reserve(in.mNumVertices);
      for (unsigned v = 0; v < in.mNumVertices; ++v) {
        const Eigen::Vector3d n =
            normal_matrix * Eigen::Vector3d(in.mNormals[v].x, in.mNormals[v].y, in.mNormals[v].z);
        mesh.normals.push_back(n.normalized().cast<float>());
      }
      RepairNormals(&mesh);
    }
    if (in.HasTextureCoords(0)) {
      mesh.uvs.reserve(in.mNumVertices);
      for (unsigned v = 0; v < in.mNumVertices; ++v) {
        mesh.uvs.emplace_back(in.mTextureCoords[0][v].x, in.mTextureCoords[0][v].y);
      }
    }
    if (in.HasVertexColors(0)) {
      mesh.colors.reserve(in.mNumVertices);
      for (unsigned v = 0; v < in.mNumVertices; ++v) {
        const aiColor4D& c = in.mColors[0][v];
        if (linear_vertex_colors) {
          mesh.colors.push_back(
              {ToByte(LinearToSrgb(c.r)), ToByte(LinearToSrgb(c.g)), ToByte(LinearToSrgb(c.b))});
        } else {
          mesh.colors.push_back({ToByte(c.r), ToByte(c.g), ToByte(c.b)});
        }
      }
    }
    mesh.material = static_cast<int>(in.mMaterialIndex);
    mesh.instance_id = static_cast<uint16_t>(scene->meshes.size() + 1);
    mesh.semantic = ClassFromName(mesh.name);
    scene->meshes.push_back(std::move(mesh));
  }

  // Degenerate triangles leave NaN or zero normals in assimp's output; those
  // vertices get the area-weighted normal of their triangles instead.
  static void RepairNormals(Mesh* mesh) {
    const auto bad = [](const Eigen::Vector3f& n) { return !n.allFinite() || n.squaredNorm() < 0.5f; };
    if (std::none_of(mesh->normals.begin(), mesh->normals.end(), bad)) return;
    std::vector<Eigen::Vector3f> accumulated(mesh->positions.size(), Eigen::Vector3f::Zero());
    for (const Eigen::Vector3i& t : mesh->triangles) {
      const Eigen::Vector3f& a = mesh->positions[t[0]];
      const Eigen::Vector3f n = (mesh->positions[t[1]] - a).cross(mesh->positions[t[2]] - a);
      for (int k = 0; k < 3; ++k) accumulated[t[k]] += n;
    }
    for (size_t v = 0; v < mesh->normals.size(); ++v) {
      if (!bad(mesh->normals[v])) continue;
      const float length = accumulated[v].norm();
      mesh->normals[v] = length > 0.f && std::isfinite(length) ? Eigen::Vector3f(accumulated[v] / length)
                                                               : Eigen::Vector3f::UnitZ();
    }
  }

  void AddLights() {
    for (unsigned i = 0; i < ai.mNumLights; ++i) {
      const aiLight& in = *ai.mLights[i];
      Eigen::Matrix4d file_from_light = Eigen::Matrix4d::Identity();
      for (const aiNode* n = ai.mRootNode->FindNode(in.mName); n != nullptr; n = n->mParent) {
        file_from_light = ToEigen(n->mTransformation) * file_from_light;
      }
      const Eigen::Matrix4d M = world_from_file * file_from_light;
      const Eigen::Matrix3d L = M.topLeftCorner<3, 3>();
      Light light;
      switch (in.mType) {
        case aiLightSource_POINT:
          light.type = Light::Type::kPoint;
          break;
        case aiLightSource_SPOT:
          light.type = Light::Type::kSpot;
          break;
        case aiLightSource_DIRECTIONAL:
          light.type = Light::Type::kSun;
          break;
        case aiLightSource_AREA:
          light.type = Light::Type::kArea;
          break;
        default:
          continue;  // ambient and undefined lights: the scene's ambient term covers them
      }
      const Eigen::Vector3d p(in.mPosition.x, in.mPosition.y, in.mPosition.z);
      light.position = (L * p + M.topRightCorner<3, 1>()).cast<float>();
      const Eigen::Vector3d d = L * Eigen::Vector3d(in.mDirection.x, in.mDirection.y, in.mDirection.z);
      if (d.norm() > 0.0) light.direction = d.normalized().cast<float>();
      // assimp folds the intensity into the colour; split it back out.
      const Eigen::Vector3f color(in.mColorDiffuse.r, in.mColorDiffuse.g, in.mColorDiffuse.b);
      light.intensity = std::max(color.maxCoeff(), 0.f);
      light.color = light.intensity > 0.f ? Eigen::Vector3f(color.cwiseMax(0.f) / light.intensity)
                                          : Eigen::Vector3f::Ones();
      if (light.type == Light::Type::kSpot) {
        // assimp gives full cone angles; ours are half-angles.
        light.spot_outer_rad = std::clamp(0.5f * in.mAngleOuterCone, 1e-3f, std::numbers::pi_v<float> / 2);
        light.spot_inner_rad = std::clamp(0.5f * in.mAngleInnerCone, 0.f, light.spot_outer_rad);
      }
      if (light.type == Light::Type::kArea) {
        const Eigen::Vector3d up = L * Eigen::Vector3d(in.mUp.x, in.mUp.y, in.mUp.z);
        const Eigen::Vector3d side = up.cross(light.direction.cast<double>());
        if (up.norm() > 0.0 && side.norm() > 0.0) {
          const double scale = std::cbrt(std::abs(L.determinant()));
          light.area_u = (side.normalized() * 0.5 * in.mSize.x * scale).cast<float>();
          light.area_v = (up.normalized() * 0.5 * in.mSize.y * scale).cast<float>();
        }
      }
      scene->lights.push_back(light);
    }
  }
};

size_t CountPolygonFaces(const aiScene& ai) {
  size_t n = 0;
  for (unsigned m = 0; m < ai.mNumMeshes; ++m) {
    const aiMesh& mesh = *ai.mMeshes[m];
    for (unsigned f = 0; f < mesh.mNumFaces; ++f) n += mesh.mFaces[f].mNumIndices >= 3 ? 1 : 0;
  }
  return n;
}

// Before post-processing, so the index is the loader's own vertex number and
// FindInvalidData cannot quietly drop the mesh.
void CheckFinite(const aiScene& ai, const std::string& path) {
  for (unsigned m = 0; m < ai.mNumMeshes; ++m) {
    const aiMesh& mesh = *ai.mMeshes[m];
    for (unsigned v = 0; v < mesh.mNumVertices; ++v) {
      const aiVector3D& p = mesh.mVertices[v];
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
        const std::string name = mesh.mName.length > 0 ? mesh.mName.C_Str() : "mesh_" + std::to_string(m);
        throw InputError(path + ": vertex " + std::to_string(v) + " of mesh '" + name + "' is not finite");
      }
    }
  }
}

}  // namespace

bool MeshLoadOptions::IsValid(std::string* why) const {
  const auto fail = [why](const std::string& message) {
    if (why) *why = message;
    return false;
  };
  if (up_axis != "auto" && up_axis != "y" && up_axis != "z")
    return fail("up_axis: must be auto, y or z, not '" + up_axis + "'");
  if (!std::isfinite(unit_scale) || unit_scale < 0.0)
    return fail("unit_scale: must be >= 0 (0 = from the file)");
  if (!std::isfinite(scale) || scale <= 0.0) return fail("scale: must be > 0");
  if (!offset.allFinite()) return fail("offset: must be finite");
  return true;
}

Scene LoadMeshFile(const std::string& path, const MeshLoadOptions& options, MeshLoadReport* report) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError(path + ": " + why);
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path + ": no such file");
  if (fs::is_directory(path, ec)) throw InputError(path + ": is a directory, expected a mesh file");
  if (fs::file_size(path, ec) == 0 && !ec) throw InputError(path + ": file is empty");
  const std::string ext = Lower(fs::path(path).extension().string());
  mesh_files::PrecheckMeshFile(path, ext);
  const mesh_files::HabitatAxes habitat =
      options.habitat_config ? mesh_files::ReadHabitatAxes(path) : mesh_files::HabitatAxes{};

  Assimp::Importer importer;
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  importer.SetPropertyFloat(AI_CONFIG_PP_GSN_MAX_SMOOTHING_ANGLE, kSmoothingAngleDeg);
  // Read first and post-process after the checks, so empty and NaN files get
  // our messages rather than assimp's validation wording.
  const aiScene* raw = importer.ReadFile(path, 0);
  if (raw == nullptr) throw InputError(path + ": cannot load mesh: " + importer.GetErrorString());
  if (CountPolygonFaces(*raw) == 0) throw InputError(path + ": contains no triangles");
  CheckFinite(*raw, path);
  const aiScene* ai = importer.ApplyPostProcessing(kPostProcess);
  if (ai == nullptr || ai->mRootNode == nullptr) {
    throw InputError(path + ": malformed mesh: " + importer.GetErrorString());
  }

  // y-up files turn +90 deg about x, so file y becomes world z (written out
  // so that the conversion is exact and an OBJ export reloads bit for bit).
  // A Habitat config's up and front (file up -> +z, front -> +y, which is the
  // same turn for glTF's y-up, -z front) come before the format's convention.
  Eigen::Matrix3d R_world_file = Eigen::Matrix3d::Identity();
  std::string axes;
  if (options.up_axis == "auto" && habitat.has_axes) {
    R_world_file = habitat.R_world_file;
    axes = "up " + habitat.up_text + " from " + habitat.source;
  } else if (FileIsYUp(*ai, ext, options)) {
    R_world_file << 1, 0, 0, 0, 0, -1, 0, 1, 0;
    axes = options.up_axis == "auto" ? "y-up by the " + ext + " convention" : "y-up (up_axis: y)";
  } else {
    axes = options.up_axis == "auto" ? "z-up by the " + ext + " convention" : "z-up (up_axis: z)";
  }
  const double metres_per_unit = options.unit_scale > 0.0        ? options.unit_scale
                                 : habitat.units_to_meters > 0.0 ? habitat.units_to_meters
                                                                 : FileUnitScale(*ai, ext);
  Eigen::Matrix4d world_from_file = Eigen::Matrix4d::Identity();
  world_from_file.topLeftCorner<3, 3>() = options.scale * metres_per_unit * R_world_file;
  world_from_file.topRightCorner<3, 1>() = options.offset;

  Scene scene;
  scene.name = fs::path(path).stem().string();
  TextureLoader textures(*ai, path, &scene);
  for (unsigned i = 0; i < ai->mNumMaterials; ++i) {
    scene.materials.push_back(ConvertMaterial(*ai->mMaterials[i], &textures));
  }
  if (scene.materials.empty()) scene.materials.emplace_back();

  Converter converter{*ai, path, world_from_file, ext == ".gltf" || ext == ".glb", &scene};
  converter.Walk(*ai->mRootNode, Eigen::Matrix4d::Identity());
  if (scene.TriangleCount() == 0) throw InputError(path + ": contains no triangles");
  converter.AddLights();
  if (scene.lights.empty() && options.add_default_lights) AddDefaultLights(&scene);
  if (!scene.IsValid(&why)) throw InputError(path + ": " + why);
  const std::string problem = CheckUpAxis(scene);
  if (!problem.empty()) {
    const char* other = R_world_file(2, 1) != 0.0 ? "z" : "y";  // file y became world z: suggest z, and back
    std::fprintf(stderr,
                 "simslam: warning: %s: %s; the file was read %s, so its up axis is probably another: set "
                 "the scene's up_axis: %s%s\n",
                 path.c_str(), problem.c_str(), axes.c_str(), other,
                 habitat.has_axes ? " (or fix the Habitat config's \"up\")" : "");
  }
  if (report != nullptr) {
    report->axes = axes;
    report->up_axis_hint = problem;
  }
  return scene;
}

std::string CheckUpAxis(const Scene& scene) {
  const Box3 bounds = scene.Bounds();
  if (bounds.Empty()) return "";
  const Eigen::Vector3f size = bounds.Size();
  char text[256];
  // A building or room is wider than it is tall; a few centimetres of slack
  // keep a cube-shaped object from tripping it.
  constexpr float kExtentSlack = 1.05f;
  if (size.z() > kExtentSlack * std::max(size.x(), size.y())) {
    std::snprintf(text, sizeof text, "its largest extent is vertical (%.2f x %.2f x %.2f m)", size.x(),
                  size.y(), size.z());
    return text;
  }
  // Horizontal triangle area by height, split by facing: the lowest height
  // bin that holds a large share of it should face up (a floor).
  constexpr float kHorizontalCos = 0.95f;  // |n.z| of a horizontal triangle (18 deg)
  constexpr float kBinHeight = 0.05f;      // m
  constexpr double kLargeShare = 0.2;      // of all horizontal area
  constexpr double kDownMajority = 2.0;    // down-facing over up-facing area in that bin
  const int bins = std::max(1, static_cast<int>(std::ceil(size.z() / kBinHeight)) + 1);
  std::vector<double> up(static_cast<size_t>(bins), 0.0), down(static_cast<size_t>(bins), 0.0);
  double total = 0.0;
  for (const Mesh& mesh : scene.meshes) {
    for (const Eigen::Vector3i& t : mesh.triangles) {
      const Eigen::Vector3f& a = mesh.positions[t[0]];
      const Eigen::Vector3f n = (mesh.positions[t[1]] - a).cross(mesh.positions[t[2]] - a);
      const float area2 = n.norm();
      if (!(area2 > 0.f) || std::abs(n.z()) < kHorizontalCos * area2) continue;
      const float z = (a.z() + mesh.positions[t[1]].z() + mesh.positions[t[2]].z()) / 3.f;
      const int bin = std::clamp(static_cast<int>((z - bounds.min.z()) / kBinHeight), 0, bins - 1);
      (n.z() > 0.f ? up : down)[static_cast<size_t>(bin)] += 0.5 * area2;
      total += 0.5 * area2;
    }
  }
  if (total <= 0.0) return "";
  for (int b = 0; b < bins; ++b) {
    const double area = up[static_cast<size_t>(b)] + down[static_cast<size_t>(b)];
    if (area < kLargeShare * total) continue;
    if (down[static_cast<size_t>(b)] > kDownMajority * up[static_cast<size_t>(b)]) {
      std::snprintf(text, sizeof text,
                    "its lowest large horizontal surface (%.1f m^2 at z = %.2f m) faces down, like a ceiling",
                    area, bounds.min.z() + (b + 0.5f) * kBinHeight);
      return text;
    }
    return "";
  }
  return "";
}

void AddDefaultLights(Scene* scene) {
  const Box3 bounds = scene->Bounds();
  Light sun;
  sun.type = Light::Type::kSun;
  // A late-morning sun, so shadows do not fall straight down.
  sun.direction = Eigen::Vector3f(-0.3f, -0.2f, -1.f).normalized();
  sun.color = Eigen::Vector3f(1.f, 0.96f, 0.9f);
  sun.intensity = 3.f;
  scene->lights.push_back(sun);

  Light lamp;
  lamp.type = Light::Type::kPoint;
  if (!bounds.Empty()) {
    const Eigen::Vector3f center = 0.5f * (bounds.min + bounds.max);
    const float height = bounds.Size().z();
    lamp.position = Eigen::Vector3f(center.x(), center.y(), bounds.max.z() - std::min(0.3f, 0.2f * height));
    // The default intensity suits a 2.5 m room; taller scenes need the same
    // irradiance at the floor, which falls off with the distance squared.
    const float ratio = std::max(1.f, height / 2.5f);
    lamp.intensity *= ratio * ratio;
  }
  scene->lights.push_back(lamp);
}

}  // namespace simslam
