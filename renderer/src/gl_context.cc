// GlContext on OSMesa: a core-profile context made current on a 1x1 buffer
// owned here (all real rendering goes to framebuffer objects).
#include "gl_context.h"

#include <GL/osmesa.h>

#include <array>
#include <cstdint>

#include "simslam/core/error.h"

namespace simslam {

struct GlContext::Impl {
  OSMesaContext context = nullptr;
  // OSMesa needs a colour buffer to make a context current; FBOs replace it.
  std::array<uint8_t, 4> dummy_buffer{};
};

namespace {

// The first GL version with everything the backend uses (VAOs, integer
// colour attachments, GLSL 3.30); llvmpipe returns 4.5 for this request.
constexpr int kGlMajor = 3;
constexpr int kGlMinor = 3;

[[noreturn]] void ThrowNoContext(const std::string& why) {
  throw InputError("renderer 'osmesa': cannot create an OpenGL context (" + why + ")");
}

}  // namespace

GlContext::GlContext() : impl_(std::make_unique<Impl>()) {
  const int attributes[] = {OSMESA_FORMAT,
                            OSMESA_RGBA,
                            OSMESA_DEPTH_BITS,
                            24,
                            OSMESA_STENCIL_BITS,
                            0,
                            OSMESA_ACCUM_BITS,
                            0,
                            OSMESA_PROFILE,
                            OSMESA_CORE_PROFILE,
                            OSMESA_CONTEXT_MAJOR_VERSION,
                            kGlMajor,
                            OSMESA_CONTEXT_MINOR_VERSION,
                            kGlMinor,
                            0};
  impl_->context = OSMesaCreateContextAttribs(attributes, nullptr);
  if (impl_->context == nullptr) {
    ThrowNoContext("OSMesaCreateContextAttribs refused an OpenGL " + std::to_string(kGlMajor) + "." +
                   std::to_string(kGlMinor) + " core profile");
  }
  if (!OSMesaMakeCurrent(impl_->context, impl_->dummy_buffer.data(), GL_UNSIGNED_BYTE, 1, 1)) {
    OSMesaDestroyContext(impl_->context);
    ThrowNoContext("OSMesaMakeCurrent failed");
  }
  const auto* version = reinterpret_cast<const char*>(glGetString(GL_VERSION));
  const auto* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  description_ = std::string(version ? version : "?") + ", " + (renderer ? renderer : "?");
}

GlContext::~GlContext() { OSMesaDestroyContext(impl_->context); }

void GlContext::MakeCurrent() {
  // Cannot fail for a context that was made current once with the same
  // buffer, short of memory corruption: that is our bug, not the user's.
  SIMSLAM_CHECK(OSMesaMakeCurrent(impl_->context, impl_->dummy_buffer.data(), GL_UNSIGNED_BYTE, 1, 1));
}

}  // namespace simslam
