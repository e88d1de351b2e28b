// Render option presets and validation, and the backend factory by name.
#include "simslam/renderer/renderer.h"

#include <cmath>

#include "backends.h"
#include "simslam/core/error.h"

namespace simslam {
namespace {

// Upper bounds that catch typos (a sample count of 4000 instead of 4) before
// a render silently takes hours.
constexpr int kMaxSamples = 1024;
constexpr int kMaxBandRows = 4096;
constexpr float kMaxShadowPatchSize = 1.f;  // m, the bound IsValid names

bool Fail(std::string* why, const std::string& message) {
  if (why) *why = message;
  return false;
}

}  // namespace

RenderOptions RenderOptions::Preset(const std::string& name) {
  RenderOptions options;
  options.preset = name;
  if (name == "fast") {
    options.samples_per_pixel = 1;
    options.area_light_samples = 1;
    options.ao_samples = 0;
  } else if (name == "quality") {
    options.samples_per_pixel = 4;
    options.area_light_samples = 4;
    options.ao_samples = 4;
  } else {
    throw InputError("render preset '" + name + "': unknown (expected fast or quality)");
  }
  return options;
}

bool RenderOptions::IsValid(std::string* why) const {
  if (preset != "fast" && preset != "quality")
    return Fail(why, "preset: '" + preset + "' is not fast or quality");
  if (samples_per_pixel < 1 || samples_per_pixel > kMaxSamples) {
    return Fail(why, "samples_per_pixel: must be in [1, " + std::to_string(kMaxSamples) + "]");
  }
  if (area_light_samples < 1 || area_light_samples > kMaxSamples) {
    return Fail(why, "area_light_samples: must be in [1, " + std::to_string(kMaxSamples) + "]");
  }
  if (ao_samples < 0 || ao_samples > kMaxSamples) {
    return Fail(why, "ao_samples: must be in [0, " + std::to_string(kMaxSamples) + "]");
  }
  if (!(ao_distance > 0.f) || !std::isfinite(ao_distance))
    return Fail(why, "ao_distance: must be > 0 and finite");
  if (!(exposure > 0.f) || !std::isfinite(exposure)) return Fail(why, "exposure: must be > 0 and finite");
  if (!(shadow_patch_size >= 0.f && shadow_patch_size <= kMaxShadowPatchSize)) {
    return Fail(why, "shadow_patch_size: must be in [0, 1] m (0 = a shadow ray for every light sample)");
  }
  if (band_rows < 1 || band_rows > kMaxBandRows) {
    return Fail(why, "band_rows: must be in [1, " + std::to_string(kMaxBandRows) + "]");
  }
  return true;
}

std::unique_ptr<Renderer> CreateRenderer(const std::string& name, const Scene& scene,
                                         const RenderOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("render options: " + why);
  if (!scene.IsValid(&why)) throw InputError("scene '" + scene.name + "': " + why);
  if (name == "embree") return CreateEmbreeRenderer(scene, options);
  if (name == "osmesa") return CreateOsmesaRenderer(scene, options);
  throw InputError("renderer '" + name + "': unknown (expected embree or osmesa)");
}

}  // namespace simslam
