// The renderer interface: a Scene uploaded once, then Render(camera,
// T_world_camera) -> Frame for many poses. Backends are created by name.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "simslam/core/camera.h"
#include "simslam/core/image.h"
#include "simslam/core/pose.h"
#include "simslam/scenes/scene.h"

namespace simslam {

// Everything one render produces. Ground-truth channels come from one centre
// ray per pixel and are never filtered; pixels that hit nothing hold 0.
struct Frame {
  ImageF32 rgb_linear;  // 3 channels, linear radiance after exposure, before tone mapping
  ImageRgb8 rgb;        // 3 channels, tone-mapped sRGB, 8-bit
  ImageF32 depth_z;     // metres along the optical axis, 0 = no hit
  ImageF32 range;       // Euclidean metres from the camera centre, 0 = no hit
  ImageF32 normal;      // 3 channels, world-frame unit normal, 0 = no hit
  ImageU16 instance;    // Mesh::instance_id, 0 = no hit
  ImageU16 semantic;    // SemanticClass, 0 = no hit

  // Statistics of this render, for benchmarks and sanity warnings.
  uint64_t rays_traced = 0;  // primary, shadow and occlusion rays together
  float back_face_fraction =
      0.f;  // centre-ray hits on back faces / all hits; near 1 = camera inside geometry
};

// Makes *image width x height x channels, keeping its allocation when it
// already has that many values; the contents are then stale, for backends
// that overwrite every value (Renderer::Render into a reused Frame).
template <typename T>
void ReshapeImage(int width, int height, int channels, Image<T>* image) {
  const size_t size = static_cast<size_t>(width) * height * channels;
  if (image->data.size() != size) image->data.assign(size, T{});
  image->width = width;
  image->height = height;
  image->channels = channels;
}

struct RenderOptions {
  std::string preset = "quality";  // "fast" (1 spp, hard shadows, no AO) or "quality"; fields below override
  int samples_per_pixel = 4;       // stratified jittered RGB supersampling (GT stays 1 centre ray)
  int area_light_samples =
      4;               // shadow rays per area light per pixel, stratified over the supersamples (1 = hard)
  int ao_samples = 4;  // cosine-weighted AO rays per pixel, spread like area samples; 0 = off
  float ao_distance = 0.5f;  // metres; occluders farther away do not darken
  float exposure = 1.0f;     // linear scale before tone mapping
  bool tone_map = true;      // filmic curve before sRGB; false = clamp
  int band_rows = 4;         // image rows per parallel task, which renders them full width (embree rounds
                             // up to whole 4-row packets); wide bands write each image row in order
  uint64_t seed = 0;         // jitter and sampling patterns
  bool gt_only = false;      // skip RGB (rgb and rgb_linear stay empty): GT-only passes run ~3x faster
  bool light_culling =
      true;  // skip lights that a coarse visibility grid (built at upload) shows cannot reach
             // a point, e.g. lamps behind walls; false = reference (every light, every pixel)

  float shadow_patch_size =
      0.025f;  // metres (embree): light visibility precomputed at upload over surface patches of
               // this size, so only patches near shadow edges trace shadow rays; shadow features
               // narrower than a patch can be missed. 0 = trace every light sample (reference)

  // Applies the named preset's values (call before field overrides).
  static RenderOptions Preset(const std::string& name);
  bool IsValid(std::string* why) const;
};

// A renderer is not thread-safe: one Render at a time (it parallelises inside).
class Renderer {
 public:
  virtual ~Renderer() = default;
  virtual Frame Render(const CameraModel& camera, const SE3d& T_world_camera) = 0;
  // The same render into *frame, reusing its images when their sizes already
  // match: a caller that renders many frames skips allocating and
  // page-faulting fresh images every time (~15% of a GT-only frame). Every
  // field of *frame is overwritten. The default only forwards.
  virtual void Render(const CameraModel& camera, const SE3d& T_world_camera, Frame* frame) {
    *frame = Render(camera, T_world_camera);
  }
  virtual std::string name() const = 0;
};

// "embree" (ray tracer, the default) or "osmesa" (rasterizer). The scene is
// uploaded here; throws InputError for an unknown name or invalid options.
std::unique_ptr<Renderer> CreateRenderer(const std::string& name, const Scene& scene,
                                         const RenderOptions& options);

}  // namespace simslam
