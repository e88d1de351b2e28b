// Factories of the renderer backends, called by CreateRenderer by name.
// Declared here rather than self-registered: static registrars in a static
// library are dropped by the linker when nothing references their object.
#pragma once

#include <memory>

#include "simslam/renderer/renderer.h"

namespace simslam {

// Both expect options already validated by CreateRenderer.
std::unique_ptr<Renderer> CreateEmbreeRenderer(const Scene& scene, const RenderOptions& options);
std::unique_ptr<Renderer> CreateOsmesaRenderer(const Scene& scene, const RenderOptions& options);

}  // namespace simslam
