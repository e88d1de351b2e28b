// GLSL sources and program building for the rasterizer backend: one vertex
// shader, one fragment shader compiled in variants that write the lit
// colour, the ground-truth channels, both (multiple render targets), or
// nothing (the depth-only pre-pass).
#pragma once

#define GL_GLEXT_PROTOTYPES
#include <GL/gl.h>

namespace simslam {

// Fragment outputs (locations match the framebuffer's colour attachments).
inline constexpr GLuint kRadianceOutput = 0;     // RGBA32F linear radiance after exposure
inline constexpr GLuint kNormalDepthOutput = 1;  // RGBA32F world normal xyz, depth_z in w
inline constexpr GLuint kIdsOutput = 2;          // RGBA16UI instance id, semantic class, back-face flag

// Vertex attribute locations, interleaved as OsmesaVertex in the renderer.
inline constexpr GLuint kPositionAttribute = 0;
inline constexpr GLuint kNormalAttribute = 1;
inline constexpr GLuint kUvAttribute = 2;
inline constexpr GLuint kColorAttribute = 3;

// Lights are uniform arrays sized at compile time, of which each draw uses
// the first `light_count`; scenes with more are rejected with an InputError
// (the procedural apartments have one or two per room).
inline constexpr int kMaxOsmesaLights = 64;

// Compiles and links the program; write_color and write_gt select the
// outputs (neither: depth only), light_count sizes the light arrays. A
// compile or link error is our bug (the sources are fixed), so it aborts
// with the GL info log.
GLuint BuildOsmesaProgram(bool write_color, bool write_gt, int light_count);

}  // namespace simslam
