// Embree device, error policy and the triangle scene (see embree_scene.h).
#include "simslam/raycast/embree_scene.h"

#include <algorithm>
#include <cstring>
#include <limits>

namespace simslam {
namespace {

constexpr float kInfinity = std::numeric_limits<float>::infinity();

const char* ErrorName(RTCError error) {
  switch (error) {
    case RTC_ERROR_NONE:
      return "no error";
    case RTC_ERROR_UNKNOWN:
      return "unknown error";
    case RTC_ERROR_INVALID_ARGUMENT:
      return "invalid argument";
    case RTC_ERROR_INVALID_OPERATION:
      return "invalid operation";
    case RTC_ERROR_OUT_OF_MEMORY:
      return "out of memory";
    case RTC_ERROR_UNSUPPORTED_CPU:
      return "unsupported CPU (Embree needs SSE2)";
    case RTC_ERROR_CANCELLED:
      return "cancelled";
  }
  return "unknown error";
}

}  // namespace

void CheckEmbree(RTCDevice device, const std::string& what) {
  const RTCError error = rtcGetDeviceError(device);
  if (error != RTC_ERROR_NONE) throw EmbreeError("embree: " + what + ": " + ErrorName(error));
}

RTCDevice NewEmbreeDevice() {
  RTCDevice device = rtcNewDevice(nullptr);
  // Without a device the error is kept thread-locally under the null device.
  if (!device)
    throw EmbreeError(std::string("embree: cannot create a device: ") +
                      ErrorName(rtcGetDeviceError(nullptr)) +
                      " (is libembree3 installed and the CPU x86-64 with SSE2?)");
  return device;
}

EmbreeScene::EmbreeScene(const EmbreeSceneOptions& options) : device_(NewEmbreeDevice()) {
  scene_ = rtcNewScene(device_);
  if (options.robust) rtcSetSceneFlags(scene_, RTC_SCENE_FLAG_ROBUST);
  if (options.high_quality) rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_HIGH);
  try {
    CheckEmbree(device_, "cannot create a scene");
  } catch (...) {
    rtcReleaseScene(scene_);
    rtcReleaseDevice(device_);
    throw;
  }
}

EmbreeScene::~EmbreeScene() {
  if (scene_) rtcReleaseScene(scene_);
  if (device_) rtcReleaseDevice(device_);
}

void EmbreeScene::AddTriangles(unsigned id, const std::vector<Eigen::Vector3f>& positions,
                               const std::vector<Eigen::Vector3i>& triangles, unsigned mask) {
  for (size_t f = 0; f < triangles.size(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int v = triangles[f][k];
      if (v < 0 || static_cast<size_t>(v) >= positions.size())
        throw EmbreeError("embree: mesh " + std::to_string(id) + " face " + std::to_string(f) +
                          " refers to vertex " + std::to_string(v) + " of " +
                          std::to_string(positions.size()));
    }
  }
  RTCGeometry geometry = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(
      geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), positions.size()));
  auto* indices = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(
      geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(uint32_t), triangles.size()));
  if (!vertices || !indices) {
    rtcReleaseGeometry(geometry);
    CheckEmbree(device_, "cannot allocate mesh " + std::to_string(id));
  }
  for (size_t i = 0; i < positions.size(); ++i) std::memcpy(vertices + 3 * i, positions[i].data(), 12);
  for (size_t f = 0; f < triangles.size(); ++f) {
    for (int k = 0; k < 3; ++k) indices[3 * f + k] = static_cast<uint32_t>(triangles[f][k]);
  }
  rtcSetGeometryMask(geometry, mask);
  rtcCommitGeometry(geometry);
  rtcAttachGeometryByID(scene_, geometry, id);
  rtcReleaseGeometry(geometry);
  CheckEmbree(device_, "cannot add mesh " + std::to_string(id));
}

void EmbreeScene::Commit() {
  rtcCommitScene(scene_);
  CheckEmbree(device_, "cannot build the BVH");
}

std::optional<float> EmbreeScene::Cast(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction,
                                       float t_far) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rayhit{};
  rayhit.ray.org_x = origin.x();
  rayhit.ray.org_y = origin.y();
  rayhit.ray.org_z = origin.z();
  rayhit.ray.dir_x = direction.x();
  rayhit.ray.dir_y = direction.y();
  rayhit.ray.dir_z = direction.z();
  rayhit.ray.tnear = 0.0f;
  rayhit.ray.tfar = t_far;
  rayhit.ray.mask = ~0u;
  rayhit.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(scene_, &context, &rayhit);
  if (rayhit.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::nullopt;
  return rayhit.ray.tfar;
}

void EmbreeScene::CastFrom(const Eigen::Vector3f& origin, const Eigen::Vector3f* directions, size_t count,
                           float* distances) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  for (size_t begin = 0; begin < count; begin += 16) {
    const size_t lanes = std::min<size_t>(16, count - begin);
    alignas(64) int valid[16];
    alignas(64) RTCRayHit16 packet;
    for (size_t k = 0; k < 16; ++k) {
      const bool on = k < lanes;
      valid[k] = on ? -1 : 0;
      const Eigen::Vector3f& d = directions[begin + (on ? k : 0)];
      packet.ray.org_x[k] = origin.x();
      packet.ray.org_y[k] = origin.y();
      packet.ray.org_z[k] = origin.z();
      packet.ray.dir_x[k] = d.x();
      packet.ray.dir_y[k] = d.y();
      packet.ray.dir_z[k] = d.z();
      packet.ray.tnear[k] = 0.0f;
      packet.ray.tfar[k] = kInfinity;
      packet.ray.mask[k] = ~0u;
      packet.ray.time[k] = 0.0f;
      packet.ray.flags[k] = 0;
      packet.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
    }
    rtcIntersect16(valid, scene_, &context, &packet);
    for (size_t k = 0; k < lanes; ++k)
      distances[begin + k] = packet.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID ? kInfinity : packet.ray.tfar[k];
  }
}

}  // namespace simslam
