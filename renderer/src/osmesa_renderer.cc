// The "osmesa" backend: an OpenGL rasterizer (OSMesa / llvmpipe, no GPU
// needed), an independent second renderer that cross-checks the Embree ray
// tracer's geometry and renders fast previews.
//
// - Projection: pinhole intrinsics go straight into the clip matrix with
//   OpenCV camera axes (no GL axis flip in the view matrix): window x = u +
//   0.5, window y = v + 0.5, so GL samples pixel centres at integer OpenCV
//   coordinates and glReadPixels row 0 is image row 0 (no flip on readback).
// - Distorted cameras are rejected with an InputError: a rasterizer cannot
//   bend rays per pixel. Render them with embree.
// - depth_z is the perspective-correct interpolated camera-frame z written
//   to a float target, so it carries no depth-buffer quantisation. The 24-bit
//   depth buffer only resolves visibility: with near = kNearPlane and far >>
//   near its step is z^2 / (near * 2^24), 0.03 mm at 5 m, so surfaces 1 mm
//   apart (a picture on a wall) never fight. Geometry nearer than kNearPlane
//   is clipped (embree would see it).
// - Ids and normals come from the same pass (multiple render targets: an
//   RGBA16UI target read back exactly, an RGBA32F target for normal + depth),
//   and so does single-sample RGB: interpolation and the fragment loop are
//   paid once.
//   Front faces are the right-handed ones seen from the camera (clockwise in
//   the y-mirrored window); normals turn towards the camera as in embree.
// - RGB: Lambert + normalised Blinn-Phong from every scene light (area
//   lights as a one-sided point at their centre; no shadows, no AO), plus
//   Scene::ambient * albedo and emission, times exposure, then the shared
//   ToneMapToSrgb8. With light_culling each triangle is lit only by the
//   lights that the Embree light grid (built once at upload) lets reach its
//   bounds, so lamps in other rooms neither cost time nor shine through
//   walls. The shading passes run after a depth-only pass with an
//   equal-depth test, so each visible fragment is shaded once whatever the
//   overdraw. samples_per_pixel > 1 renders RGB with that many MSAA samples
//   (capped by GL_MAX_SAMPLES) in a pass of its own; area_light_samples,
//   ao_*, band_rows and seed do not apply (the output is deterministic), and
//   Frame::rays_traced stays 0. gt_only skips the lighting.
#include <embree3/rtcore.h>
#include <tbb/parallel_for.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <memory>
#include <mutex>
#include <numbers>
#include <string>
#include <vector>

#include "backends.h"
#include "embree_light_grid.h"
#include "embree_mesh.h"
#include "gl_context.h"
#include "osmesa_shaders.h"
#include "shading.h"
#include "simslam/core/error.h"
#include "simslam/raycast/embree_scene.h"
#include "simslam/renderer/sensor.h"

namespace simslam {
namespace {

constexpr double kNearPlane = 0.05;  // metres; see the file comment for the depth step it gives
constexpr double kFarPlane = 100.0;  // metres; beyond any indoor scene

// One interleaved vertex as the shaders read it.
struct OsmesaVertex {
  float position[3];
  float normal[3];
  float uv[2];
  float color[3];  // linear; (1, 1, 1) without vertex colours
};

// A run of a mesh's index buffer whose triangles the same lights may reach.
struct LightRange {
  GLsizei first_index = 0;
  GLsizei index_count = 0;
  uint64_t light_mask = ~0ull;  // bit l set = scene light l may reach these triangles
};

struct GpuMesh {
  GLuint vao = 0;
  GLuint vertex_buffer = 0;
  GLuint index_buffer = 0;
  GLsizei index_count = 0;
  int material = 0;
  bool has_uvs = false;    // a texture without uvs is not applied, as in embree
  GLuint ids[2] = {0, 0};  // instance id, semantic class
  // Triangles sorted by light mask: a wall or floor mesh spans every room,
  // and its own bounds would light each pixel of it with every lamp.
  std::vector<LightRange> light_ranges;
};

// The lights as the colour shader's uniform arrays encode them.
struct LightUniforms {
  std::vector<Eigen::Vector4f> position;
  std::vector<Eigen::Vector3f> axis, power, cone;
};

// Framebuffers for one image size: the single-sample MRT target and, for
// supersampled RGB, a multisampled colour target resolved into it.
struct Targets {
  int width = 0;
  int height = 0;
  int samples = 1;
  GLuint fbo = 0;
  GLuint renderbuffers[4] = {0, 0, 0, 0};  // colour attachments by output location, then depth
  GLuint msaa_fbo = 0;
  GLuint msaa_renderbuffers[2] = {0, 0};  // radiance (attachment kRadianceOutput), depth
};

float SrgbToLinear(uint8_t value) {
  const float c = value / 255.0f;
  return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

// Vertices of one mesh; meshes without normals are un-indexed so each
// triangle gets its geometric normal (flat shading, as a ray tracer's Ng).
void BuildVertices(const Mesh& mesh, std::vector<OsmesaVertex>* vertices, std::vector<uint32_t>* indices) {
  auto make_vertex = [&](int i) {
    OsmesaVertex v{};
    for (int k = 0; k < 3; ++k) v.position[k] = mesh.positions[i][k];
    if (!mesh.normals.empty()) {
      for (int k = 0; k < 3; ++k) v.normal[k] = mesh.normals[i][k];
    }
    if (!mesh.uvs.empty()) {
      v.uv[0] = mesh.uvs[i].x();
      v.uv[1] = mesh.uvs[i].y();
    }
    for (int k = 0; k < 3; ++k) v.color[k] = mesh.colors.empty() ? 1.0f : SrgbToLinear(mesh.colors[i][k]);
    return v;
  };
  if (!mesh.normals.empty()) {
    for (size_t i = 0; i < mesh.positions.size(); ++i) vertices->push_back(make_vertex(static_cast<int>(i)));
    for (const Eigen::Vector3i& t : mesh.triangles) {
      for (int k = 0; k < 3; ++k) indices->push_back(static_cast<uint32_t>(t[k]));
    }
    return;
  }
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3f n = (mesh.positions[t[1]] - mesh.positions[t[0]])
                                  .cross(mesh.positions[t[2]] - mesh.positions[t[0]])
                                  .normalized();
    for (int k = 0; k < 3; ++k) {
      OsmesaVertex v = make_vertex(t[k]);
      for (int j = 0; j < 3; ++j) v.normal[j] = n[j];
      indices->push_back(static_cast<uint32_t>(vertices->size()));
      vertices->push_back(v);
    }
  }
}

// Normalised Blinn-Phong exponent equivalent to a Beckmann roughness alpha =
// roughness^2, capped where the lobe is narrower than a pixel anyway.
float Shininess(float roughness) {
  const float alpha = std::max(roughness * roughness, 1e-3f);
  return std::min(2.0f / (alpha * alpha) - 2.0f, 1e4f);
}

// Clip coordinates from OpenCV camera coordinates (x right, y down, z
// forward): x_ndc = 2 (u + 0.5) / W - 1 with u = fx X / Z + cx, likewise y
// (so NDC y = -1 is the top image row), and GL's [-1, 1] depth over [near, far].
Eigen::Matrix4f ClipFromCamera(const CameraModel& camera) {
  const double w = camera.width;
  const double h = camera.height;
  Eigen::Matrix4d P = Eigen::Matrix4d::Zero();
  P(0, 0) = 2.0 * camera.fx / w;
  P(0, 2) = 2.0 * (camera.cx + 0.5) / w - 1.0;
  P(1, 1) = 2.0 * camera.fy / h;
  P(1, 2) = 2.0 * (camera.cy + 0.5) / h - 1.0;
  P(2, 2) = (kFarPlane + kNearPlane) / (kFarPlane - kNearPlane);
  P(2, 3) = -2.0 * kFarPlane * kNearPlane / (kFarPlane - kNearPlane);
  P(3, 2) = 1.0;
  return P.cast<float>();
}

// The light grid of the scene's lights. It needs a BVH, so the
// non-emissive meshes (the occluders, as in the ray tracer) go into a
// throwaway Embree scene; only the grid's cells are kept. EmbreeError when
// Embree cannot start (an empty grid would silently light everything).
LightGrid BuildLightGrid(const Scene& scene) {
  RTCDevice device = NewEmbreeDevice();
  RTCScene bvh = rtcNewScene(device);
  rtcSetSceneFlags(bvh, RTC_SCENE_FLAG_ROBUST);
  for (const Mesh& mesh : scene.meshes) {
    if (mesh.triangles.empty() || scene.materials[mesh.material].emission.maxCoeff() > 0.f) continue;
    RTCGeometry geometry = NewTriangleGeometry(device, mesh);
    rtcCommitGeometry(geometry);
    rtcAttachGeometry(bvh, geometry);
    rtcReleaseGeometry(geometry);
  }
  rtcCommitScene(bvh);
  try {
    CheckEmbree(device, "cannot build the light grid's BVH");
  } catch (const EmbreeError&) {
    rtcReleaseScene(bvh);
    rtcReleaseDevice(device);
    throw;
  }
  std::vector<shading::LightShape> lights;
  for (const Light& light : scene.lights) lights.emplace_back(light);
  LightGrid grid(bvh, ~0u, lights, scene.Bounds());
  rtcReleaseScene(bvh);
  rtcReleaseDevice(device);
  return grid;
}

bool SameIntrinsics(const CameraModel& a, const CameraModel& b) {
  return a.width == b.width && a.height == b.height && a.fx == b.fx && a.fy == b.fy && a.cx == b.cx &&
         a.cy == b.cy;
}

class OsmesaRenderer final : public Renderer {
 public:
  // GL objects are not deleted one by one: destroying the context frees them.
  OsmesaRenderer(const Scene& scene, const RenderOptions& options);
  Frame Render(const CameraModel& camera, const SE3d& T_world_camera) override;
  void Render(const CameraModel& camera, const SE3d& T_world_camera, Frame* frame) override;
  std::string name() const override { return "osmesa"; }

 private:
  void UploadScene(const Scene& scene);
  void SetLightUniforms(const Scene& scene);
  // Uploads the lights of `mask` to the colour program, unless they are
  // the ones uploaded last.
  void UploadLights(uint64_t mask);
  void EnsureTargets(int width, int height);
  void DeleteTargets();
  void DrawMeshes(GLuint program, bool bind_materials);
  void ReadBack(const CameraModel& camera, Frame* frame);

  RenderOptions options_;
  float ambient_ = 0.0f;
  std::vector<Material> materials_;
  std::mutex mutex_;  // one thread at a time in the (per-thread current) context
  GlContext context_;
  int samples_ = 1;           // per pixel of the radiance target
  GLuint depth_program_ = 0;  // visibility only, for the pre-passes
  GLuint gt_program_ = 0;     // ground truth
  GLuint color_program_ = 0;  // radiance, and ground truth too when samples_ = 1
  std::vector<GpuMesh> meshes_;
  LightUniforms lights_;          // every scene light
  LightUniforms mesh_lights_;     // the subset of the last UploadLights, compacted
  uint64_t uploaded_lights_ = 0;  // its mask
  bool lights_uploaded_ = false;
  std::vector<GLuint> textures_;
  Targets targets_;
  int max_samples_ = 1;
  std::vector<float> radiance_readback_, normal_depth_readback_;  // RGBA per pixel
  std::vector<uint16_t> ids_readback_;
  CameraModel ray_camera_;  // the camera rays_ was built for
  RayTable rays_;
};

OsmesaRenderer::OsmesaRenderer(const Scene& scene, const RenderOptions& options)
    : options_(options), ambient_(scene.ambient), materials_(scene.materials) {
  if (scene.lights.size() > static_cast<size_t>(kMaxOsmesaLights)) {
    throw InputError("renderer 'osmesa': scene '" + scene.name + "' has " +
                     std::to_string(scene.lights.size()) + " lights, at most " +
                     std::to_string(kMaxOsmesaLights) + " are supported");
  }
  std::lock_guard lock(mutex_);
  context_.MakeCurrent();
  glGetIntegerv(GL_MAX_SAMPLES, &max_samples_);
  samples_ = std::clamp(options_.samples_per_pixel, 1, std::max(max_samples_, 1));
  depth_program_ = BuildOsmesaProgram(false, false, 0);
  gt_program_ = BuildOsmesaProgram(false, true, 0);
  color_program_ = BuildOsmesaProgram(true, samples_ == 1, static_cast<int>(scene.lights.size()));
  UploadScene(scene);
  SetLightUniforms(scene);
  glEnable(GL_DEPTH_TEST);
  glDisable(GL_CULL_FACE);  // meshes are two-sided, as for the ray tracer
  glFrontFace(GL_CW);       // the clip matrix mirrors y, see the file comment
}

void OsmesaRenderer::UploadScene(const Scene& scene) {
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  for (const Texture& texture : scene.textures) {
    GLuint id = 0;
    glGenTextures(1, &id);
    glBindTexture(GL_TEXTURE_2D, id);
    // GL_SRGB8 decodes to linear before filtering and mipmapping, which is
    // what averaging light requires.
    glTexImage2D(GL_TEXTURE_2D, 0, GL_SRGB8, texture.image.width, texture.image.height, 0, GL_RGB,
                 GL_UNSIGNED_BYTE, texture.image.data.data());
    glGenerateMipmap(GL_TEXTURE_2D);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_REPEAT);
    textures_.push_back(id);
  }
  std::vector<OsmesaVertex> vertices;
  std::vector<uint32_t> indices;
  const bool cull_lights = options_.light_culling && !options_.gt_only;
  const LightGrid grid = cull_lights ? BuildLightGrid(scene) : LightGrid();
  std::vector<uint64_t> masks;
  std::vector<uint32_t> order, sorted_indices;
  for (size_t m = 0; m < scene.meshes.size(); ++m) {
    const Mesh& mesh = scene.meshes[m];
    if (mesh.triangles.empty()) continue;
    vertices.clear();
    indices.clear();
    BuildVertices(mesh, &vertices, &indices);
    GpuMesh gpu;
    if (!cull_lights) {
      gpu.light_ranges.push_back({0, static_cast<GLsizei>(indices.size()), ~0ull});
    } else {
      masks.clear();
      for (size_t i = 0; i < indices.size(); i += 3) {
        Box3 bounds;
        for (int k = 0; k < 3; ++k) bounds.Extend(Eigen::Vector3f(vertices[indices[i + k]].position));
        masks.push_back(grid.MaskInBox(bounds));
      }
      order.resize(masks.size());
      for (size_t t = 0; t < order.size(); ++t) order[t] = static_cast<uint32_t>(t);
      std::stable_sort(order.begin(), order.end(),
                       [&](uint32_t a, uint32_t b) { return masks[a] < masks[b]; });
      sorted_indices.clear();
      for (uint32_t t : order) {
        const auto first = static_cast<GLsizei>(sorted_indices.size());
        for (int k = 0; k < 3; ++k) sorted_indices.push_back(indices[3 * t + k]);
        if (gpu.light_ranges.empty() || gpu.light_ranges.back().light_mask != masks[t]) {
          gpu.light_ranges.push_back({first, 0, masks[t]});
        }
        gpu.light_ranges.back().index_count += 3;
      }
      indices.swap(sorted_indices);
    }
    gpu.index_count = static_cast<GLsizei>(indices.size());
    gpu.material = mesh.material;
    gpu.has_uvs = !mesh.uvs.empty();
    gpu.ids[0] = mesh.instance_id;
    gpu.ids[1] = static_cast<GLuint>(mesh.semantic);
    glGenVertexArrays(1, &gpu.vao);
    glBindVertexArray(gpu.vao);
    glGenBuffers(1, &gpu.vertex_buffer);
    glBindBuffer(GL_ARRAY_BUFFER, gpu.vertex_buffer);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(vertices.size() * sizeof(OsmesaVertex)),
                 vertices.data(), GL_STATIC_DRAW);
    glGenBuffers(1, &gpu.index_buffer);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, gpu.index_buffer);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(indices.size() * sizeof(uint32_t)),
                 indices.data(), GL_STATIC_DRAW);
    auto attribute = [](GLuint location, int size, size_t offset) {
      glEnableVertexAttribArray(location);
      glVertexAttribPointer(location, size, GL_FLOAT, GL_FALSE, sizeof(OsmesaVertex),
                            reinterpret_cast<const void*>(offset));
    };
    attribute(kPositionAttribute, 3, offsetof(OsmesaVertex, position));
    attribute(kNormalAttribute, 3, offsetof(OsmesaVertex, normal));
    attribute(kUvAttribute, 2, offsetof(OsmesaVertex, uv));
    attribute(kColorAttribute, 3, offsetof(OsmesaVertex, color));
    meshes_.push_back(gpu);
  }
  glBindVertexArray(0);
}

void OsmesaRenderer::SetLightUniforms(const Scene& scene) {
  // See the shader for the encoding; falloffs follow shading::SampleLight.
  std::vector<Eigen::Vector4f>& position = lights_.position;
  std::vector<Eigen::Vector3f>&axis = lights_.axis, &power = lights_.power, &cone = lights_.cone;
  for (const Light& light : scene.lights) {
    const Eigen::Vector3f direction = light.direction.normalized();
    Eigen::Vector3f rgb = light.color * light.intensity;
    Eigen::Vector3f falloff(-2.0f, 1.0f, 0.0f);  // clamp((cos + 2) * 1) = 1: no falloff
    switch (light.type) {
      case Light::Type::kPoint:
        break;
      case Light::Type::kSpot: {
        const float cos_inner = std::cos(light.spot_inner_rad), cos_outer = std::cos(light.spot_outer_rad);
        falloff = {cos_outer, 1.0f / std::max(cos_inner - cos_outer, 1e-6f), 1.0f};
        break;
      }
      case Light::Type::kArea:
        rgb *= 4.0f * light.area_u.cross(light.area_v).norm();  // radiance * area of centre +- u +- v
        falloff = {0.0f, 1.0f, 0.0f};                           // one-sided cosine
        break;
      case Light::Type::kSun:
        break;
    }
    if (light.type == Light::Type::kSun) {
      position.emplace_back(-direction.x(), -direction.y(), -direction.z(), 0.0f);
    } else {
      position.emplace_back(light.position.x(), light.position.y(), light.position.z(), 1.0f);
    }
    axis.push_back(direction);
    power.push_back(rgb);
    cone.push_back(falloff);
  }
  glUseProgram(color_program_);
  glUniform1f(glGetUniformLocation(color_program_, "ambient"), ambient_);
  glUniform1f(glGetUniformLocation(color_program_, "exposure"), options_.exposure);
  glUniform1i(glGetUniformLocation(color_program_, "albedo_texture"), 0);
}

void OsmesaRenderer::UploadLights(uint64_t mask) {
  if (lights_uploaded_ && mask == uploaded_lights_) return;
  lights_uploaded_ = true;
  uploaded_lights_ = mask;
  LightUniforms& out = mesh_lights_;
  out.position.clear();
  out.axis.clear();
  out.power.clear();
  out.cone.clear();
  for (size_t l = 0; l < lights_.position.size(); ++l) {
    if (!((mask >> l) & 1)) continue;
    out.position.push_back(lights_.position[l]);
    out.axis.push_back(lights_.axis[l]);
    out.power.push_back(lights_.power[l]);
    out.cone.push_back(lights_.cone[l]);
  }
  const auto count = static_cast<GLsizei>(out.position.size());
  glUniform1i(glGetUniformLocation(color_program_, "light_count"), count);
  if (count == 0) return;
  glUniform4fv(glGetUniformLocation(color_program_, "light_position"), count, out.position[0].data());
  glUniform3fv(glGetUniformLocation(color_program_, "light_axis"), count, out.axis[0].data());
  glUniform3fv(glGetUniformLocation(color_program_, "light_power"), count, out.power[0].data());
  glUniform3fv(glGetUniformLocation(color_program_, "light_cone"), count, out.cone[0].data());
}

void OsmesaRenderer::DeleteTargets() {
  glDeleteFramebuffers(1, &targets_.fbo);
  glDeleteRenderbuffers(4, targets_.renderbuffers);
  glDeleteFramebuffers(1, &targets_.msaa_fbo);
  glDeleteRenderbuffers(2, targets_.msaa_renderbuffers);
  targets_ = Targets{};
}

void OsmesaRenderer::EnsureTargets(int width, int height) {
  if (targets_.width == width && targets_.height == height && targets_.samples == samples_) return;
  DeleteTargets();
  targets_.width = width;
  targets_.height = height;
  targets_.samples = samples_;
  GLenum formats[4];
  formats[kRadianceOutput] = GL_RGBA32F;
  formats[kNormalDepthOutput] = GL_RGBA32F;
  formats[kIdsOutput] = GL_RGBA16UI;
  formats[3] = GL_DEPTH_COMPONENT24;
  glGenFramebuffers(1, &targets_.fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, targets_.fbo);
  glGenRenderbuffers(4, targets_.renderbuffers);
  for (int i = 0; i < 4; ++i) {
    glBindRenderbuffer(GL_RENDERBUFFER, targets_.renderbuffers[i]);
    glRenderbufferStorage(GL_RENDERBUFFER, formats[i], width, height);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, i < 3 ? GL_COLOR_ATTACHMENT0 + i : GL_DEPTH_ATTACHMENT,
                              GL_RENDERBUFFER, targets_.renderbuffers[i]);
  }
  SIMSLAM_CHECK(glCheckFramebufferStatus(GL_FRAMEBUFFER) == GL_FRAMEBUFFER_COMPLETE);
  if (samples_ > 1) {
    glGenFramebuffers(1, &targets_.msaa_fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, targets_.msaa_fbo);
    glGenRenderbuffers(2, targets_.msaa_renderbuffers);
    glBindRenderbuffer(GL_RENDERBUFFER, targets_.msaa_renderbuffers[0]);
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples_, GL_RGBA32F, width, height);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER,
                              targets_.msaa_renderbuffers[0]);
    glBindRenderbuffer(GL_RENDERBUFFER, targets_.msaa_renderbuffers[1]);
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples_, GL_DEPTH_COMPONENT24, width, height);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER,
                              targets_.msaa_renderbuffers[1]);
    SIMSLAM_CHECK(glCheckFramebufferStatus(GL_FRAMEBUFFER) == GL_FRAMEBUFFER_COMPLETE);
  }
}

void OsmesaRenderer::DrawMeshes(GLuint program, bool bind_materials) {
  glUseProgram(program);
  const GLint ids_location = glGetUniformLocation(program, "ids");
  const GLint base_color = glGetUniformLocation(program, "base_color");
  const GLint emission = glGetUniformLocation(program, "emission");
  const GLint specular_scale = glGetUniformLocation(program, "specular_scale");
  const GLint shininess = glGetUniformLocation(program, "shininess");
  const GLint has_texture = glGetUniformLocation(program, "has_texture");
  for (const GpuMesh& mesh : meshes_) {
    if (ids_location >= 0) glUniform2ui(ids_location, mesh.ids[0], mesh.ids[1]);
    if (bind_materials) {
      const Material& material = materials_[mesh.material];
      glUniform3fv(base_color, 1, material.base_color.data());
      glUniform3fv(emission, 1, material.emission.data());
      const float exponent = Shininess(material.roughness);
      glUniform1f(specular_scale, material.specular * (exponent + 8.0f) / (8.0f * std::numbers::pi_v<float>));
      glUniform1f(shininess, exponent);
      const bool textured = material.texture >= 0 && mesh.has_uvs;
      glUniform1i(has_texture, textured);
      if (textured) glBindTexture(GL_TEXTURE_2D, textures_[material.texture]);
    }
    glBindVertexArray(mesh.vao);
    if (!bind_materials) {
      glDrawElements(GL_TRIANGLES, mesh.index_count, GL_UNSIGNED_INT, nullptr);
      continue;
    }
    for (const LightRange& range : mesh.light_ranges) {
      UploadLights(range.light_mask);
      glDrawElements(GL_TRIANGLES, range.index_count, GL_UNSIGNED_INT,
                     reinterpret_cast<const void*>(range.first_index * sizeof(uint32_t)));
    }
  }
  glBindVertexArray(0);
}

Frame OsmesaRenderer::Render(const CameraModel& camera, const SE3d& T_world_camera) {
  Frame frame;
  Render(camera, T_world_camera, &frame);
  return frame;
}

void OsmesaRenderer::Render(const CameraModel& camera, const SE3d& T_world_camera, Frame* frame) {
  std::string why;
  if (!camera.IsValid(&why)) throw InputError("renderer 'osmesa': camera: " + why);
  if (camera.distortion != DistortionModel::kNone) {
    throw InputError(std::string("renderer 'osmesa': distortion '") + DistortionModelName(camera.distortion) +
                     "' is not supported by the rasterizer; use renderer 'embree'");
  }
  if (!T_world_camera.Matrix().allFinite()) throw InputError("renderer 'osmesa': T_world_camera: not finite");
  std::lock_guard lock(mutex_);
  context_.MakeCurrent();
  EnsureTargets(camera.width, camera.height);
  if (rays_.directions.empty() || !SameIntrinsics(ray_camera_, camera)) {
    rays_ = RayTable::Build(camera);
    ray_camera_ = camera;
  }

  const Eigen::Matrix4f T_camera_world = T_world_camera.Inverse().Matrix().cast<float>();
  const Eigen::Matrix4f clip_from_camera = ClipFromCamera(camera);
  const Eigen::Vector3f camera_position_world = T_world_camera.translation().cast<float>();
  const bool with_color = !options_.gt_only;
  const bool supersample = with_color && targets_.samples > 1;
  for (GLuint program : {depth_program_, gt_program_, color_program_}) {
    glUseProgram(program);
    glUniformMatrix4fv(glGetUniformLocation(program, "T_camera_world"), 1, GL_FALSE, T_camera_world.data());
    glUniformMatrix4fv(glGetUniformLocation(program, "clip_from_camera"), 1, GL_FALSE,
                       clip_from_camera.data());
    glUniform3fv(glGetUniformLocation(program, "camera_position_world"), 1, camera_position_world.data());
  }
  glViewport(0, 0, camera.width, camera.height);
  glActiveTexture(GL_TEXTURE0);
  const float sky_value = ambient_ * options_.exposure;
  const float sky[4] = {sky_value, sky_value, sky_value, 1.0f};
  const float zero[4] = {0.0f, 0.0f, 0.0f, 0.0f};
  const GLuint zero_ids[4] = {0, 0, 0, 0};
  const GLenum radiance_buffer = GL_COLOR_ATTACHMENT0 + kRadianceOutput;

  glBindFramebuffer(GL_FRAMEBUFFER, targets_.fbo);
  glDepthFunc(GL_LESS);
  glDepthMask(GL_TRUE);
  glClear(GL_DEPTH_BUFFER_BIT);
  if (with_color) {
    // Visibility first, with a shader that writes nothing; the shading
    // passes then test depth for equality, which invariant gl_Position
    // makes exact, so they run once per visible fragment whatever the
    // overdraw (2.5 fragments per pixel from inside the default apartment).
    // The ground-truth shader alone is cheaper than this pre-pass.
    glDrawBuffer(GL_NONE);
    DrawMeshes(depth_program_, false);
    glDepthFunc(GL_EQUAL);
    glDepthMask(GL_FALSE);
  }

  // Ground truth, and single-sample radiance in the same pass. No-hit
  // pixels keep the clear values: 0 in every channel, the ambient sky
  // radiance in RGB.
  const bool merged = with_color && !supersample;
  GLenum buffers[3];
  buffers[kRadianceOutput] = merged ? radiance_buffer : GL_NONE;
  buffers[kNormalDepthOutput] = GL_COLOR_ATTACHMENT0 + kNormalDepthOutput;
  buffers[kIdsOutput] = GL_COLOR_ATTACHMENT0 + kIdsOutput;
  glDrawBuffers(3, buffers);
  glClearBufferfv(GL_COLOR, kNormalDepthOutput, zero);
  glClearBufferuiv(GL_COLOR, kIdsOutput, zero_ids);
  if (merged) glClearBufferfv(GL_COLOR, kRadianceOutput, sky);
  DrawMeshes(merged ? color_program_ : gt_program_, merged);

  if (supersample) {
    glBindFramebuffer(GL_FRAMEBUFFER, targets_.msaa_fbo);
    glDrawBuffer(GL_NONE);
    glDepthFunc(GL_LESS);
    glDepthMask(GL_TRUE);
    glClear(GL_DEPTH_BUFFER_BIT);
    DrawMeshes(depth_program_, false);
    glDrawBuffers(1, &radiance_buffer);
    glClearBufferfv(GL_COLOR, 0, sky);
    glDepthFunc(GL_EQUAL);
    glDepthMask(GL_FALSE);
    DrawMeshes(color_program_, true);
    // Resolve the samples into the single-sample radiance target.
    glBindFramebuffer(GL_READ_FRAMEBUFFER, targets_.msaa_fbo);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, targets_.fbo);
    glDrawBuffers(1, &radiance_buffer);
    glBlitFramebuffer(0, 0, camera.width, camera.height, 0, 0, camera.width, camera.height,
                      GL_COLOR_BUFFER_BIT, GL_NEAREST);
  }
  ReadBack(camera, frame);
}

void OsmesaRenderer::ReadBack(const CameraModel& camera, Frame* frame) {
  const int w = camera.width;
  const int h = camera.height;
  const size_t n = static_cast<size_t>(w) * h;
  const bool with_color = !options_.gt_only;
  // Kept between frames: fresh buffers would page-fault in every frame.
  std::vector<float>& radiance = radiance_readback_;
  std::vector<float>& normal_depth = normal_depth_readback_;
  std::vector<uint16_t>& ids = ids_readback_;
  radiance.resize(with_color ? n * 4 : 0);
  normal_depth.resize(n * 4);
  ids.resize(n * 4);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, targets_.fbo);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  if (with_color) {
    glReadBuffer(GL_COLOR_ATTACHMENT0 + kRadianceOutput);
    glReadPixels(0, 0, w, h, GL_RGBA, GL_FLOAT, radiance.data());
  }
  glReadBuffer(GL_COLOR_ATTACHMENT0 + kNormalDepthOutput);
  glReadPixels(0, 0, w, h, GL_RGBA, GL_FLOAT, normal_depth.data());
  glReadBuffer(GL_COLOR_ATTACHMENT0 + kIdsOutput);
  glReadPixels(0, 0, w, h, GL_RGBA_INTEGER, GL_UNSIGNED_SHORT, ids.data());

  // Every value is written below, so a reused frame needs no clearing.
  if (with_color) {
    ReshapeImage(w, h, 3, &frame->rgb_linear);
  } else {
    frame->rgb_linear = ImageF32();
    frame->rgb = ImageRgb8();
  }
  ReshapeImage(w, h, 1, &frame->depth_z);
  ReshapeImage(w, h, 1, &frame->range);
  ReshapeImage(w, h, 3, &frame->normal);
  ReshapeImage(w, h, 1, &frame->instance);
  ReshapeImage(w, h, 1, &frame->semantic);
  frame->rays_traced = 0;
  std::vector<int> row_hits(h, 0), row_back_faces(h, 0);
  tbb::parallel_for(0, h, [&](int y) {
    for (size_t i = static_cast<size_t>(y) * w; i < static_cast<size_t>(y + 1) * w; ++i) {
      if (with_color) {
        for (int k = 0; k < 3; ++k) frame->rgb_linear.data[i * 3 + k] = radiance[i * 4 + k];
      }
      const float depth_z = normal_depth[i * 4 + 3];
      if (depth_z <= 0.0f) {  // cleared: no hit, 0 in every channel
        for (int k = 0; k < 3; ++k) frame->normal.data[i * 3 + k] = 0.0f;
        frame->depth_z.data[i] = 0.0f;
        frame->range.data[i] = 0.0f;
        frame->instance.data[i] = 0;
        frame->semantic.data[i] = 0;
        continue;
      }
      for (int k = 0; k < 3; ++k) frame->normal.data[i * 3 + k] = normal_depth[i * 4 + k];
      frame->depth_z.data[i] = depth_z;
      frame->range.data[i] = depth_z / rays_.z_over_range[i];
      frame->instance.data[i] = ids[i * 4];
      frame->semantic.data[i] = ids[i * 4 + 1];
      ++row_hits[y];
      row_back_faces[y] += ids[i * 4 + 2];
    }
  });
  long hits = 0, back_faces = 0;
  for (int y = 0; y < h; ++y) hits += row_hits[y], back_faces += row_back_faces[y];
  frame->back_face_fraction = hits > 0 ? static_cast<float>(back_faces) / static_cast<float>(hits) : 0.0f;
  if (with_color) frame->rgb = ToneMapToSrgb8(frame->rgb_linear, options_.tone_map);
}

}  // namespace

std::unique_ptr<Renderer> CreateOsmesaRenderer(const Scene& scene, const RenderOptions& options) {
  return std::make_unique<OsmesaRenderer>(scene, options);
}

}  // namespace simslam
