// The offscreen OpenGL context the rasterizer backend draws with. Everything
// specific to how the context is obtained (OSMesa today) lives behind this
// class: OSMesa was removed in Mesa 25.1 and EGL surfaceless is its
// successor, so a port replaces gl_context.cc and the link line only.
#pragma once

#include <memory>
#include <string>

namespace simslam {

class GlContext {
 public:
  // An OpenGL >= 3.3 core-profile context whose default framebuffer is a
  // 1x1 dummy: callers draw into framebuffer objects of any size. Throws
  // InputError "renderer 'osmesa': cannot create an OpenGL context (...)".
  GlContext();
  ~GlContext();
  GlContext(const GlContext&) = delete;
  GlContext& operator=(const GlContext&) = delete;

  // Binds the context to the calling thread. Contexts are current per
  // thread, so every entry point that issues GL calls must call this first
  // (under the caller's lock: one thread at a time may use the context).
  void MakeCurrent();

  // GL_VERSION and GL_RENDERER, for messages and benchmarks.
  const std::string& description() const { return description_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string description_;
};

}  // namespace simslam
