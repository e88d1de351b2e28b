// The rasterizer's shaders: Lambert + normalised Blinn-Phong under the
// scene's lights (no shadows), ambient = Scene::ambient, and exact
// ground-truth channels from interpolated attributes.
#include "osmesa_shaders.h"

#include <algorithm>
#include <cstdio>
#include <string>

#include "simslam/core/error.h"

namespace simslam {
namespace {

constexpr const char* kVertexShader = R"glsl(
layout(location = POSITION_ATTRIBUTE) in vec3 position_world;
layout(location = NORMAL_ATTRIBUTE) in vec3 normal_world;
layout(location = UV_ATTRIBUTE) in vec2 uv;
layout(location = COLOR_ATTRIBUTE) in vec3 color_linear;
uniform mat4 T_camera_world;   // OpenCV camera axes
uniform mat4 clip_from_camera;  // pinhole intrinsics, see osmesa_renderer.cc
out vec3 v_position_world;
out vec3 v_normal_world;
out vec2 v_uv;
out vec3 v_color;
out float v_depth_z;
// The colour pass tests depth for equality with the ground-truth pass.
invariant gl_Position;
void main() {
  vec4 p_camera = T_camera_world * vec4(position_world, 1.0);
  v_position_world = position_world;
  v_normal_world = normal_world;
  v_uv = uv;
  v_color = color_linear;
  // Perspective-correct interpolation of the camera-frame z gives the exact
  // depth_z of the visible point at each pixel centre, free of depth-buffer
  // quantisation.
  v_depth_z = p_camera.z;
  gl_Position = clip_from_camera * p_camera;
}
)glsl";

constexpr const char* kFragmentShader = R"glsl(
in vec3 v_position_world;
in vec3 v_normal_world;
in vec2 v_uv;
in vec3 v_color;
in float v_depth_z;
uniform vec3 camera_position_world;
#ifdef WRITE_COLOR
const float kPi = 3.14159265358979;
uniform vec3 base_color;
uniform vec3 emission;
uniform float specular_scale;  // specular * (shininess + 8) / (8 pi): normalised Blinn-Phong
uniform float shininess;
uniform bool has_texture;
uniform sampler2D albedo_texture;  // GL_SRGB8: decoded to linear before filtering
uniform float ambient;
uniform float exposure;
// Lights, branch-free so the SIMD lanes of llvmpipe never diverge:
// direction to the light d = position.xyz - p * position.w (w = 0: a sun,
// whose "position" is the unit direction towards it, so d2 = 1), and the
// emission falloff x = clamp((cos_emit - cone.x) * cone.y, 0, 1), smoothed
// when cone.z = 1 (spot), linear for area lights, 1 for point and sun.
// Each mesh gets only the lights that can reach it (light_count of them,
// chosen at upload): the loop costs most of the colour pass per light.
uniform int light_count;
uniform vec4 light_position[LIGHT_ARRAY_SIZE];
uniform vec3 light_axis[LIGHT_ARRAY_SIZE];   // unit emission direction
uniform vec3 light_power[LIGHT_ARRAY_SIZE];  // colour * intensity (* area for area lights)
uniform vec3 light_cone[LIGHT_ARRAY_SIZE];
layout(location = RADIANCE_OUTPUT) out vec4 out_radiance;
#endif
#ifdef WRITE_GT
uniform uvec2 ids;  // instance id, semantic class
layout(location = NORMAL_DEPTH_OUTPUT) out vec4 out_normal_depth;
layout(location = IDS_OUTPUT) out uvec4 out_ids;  // instance, semantic, back face, unused
#endif
void main() {
  // Meshes are two-sided (walls are seen from inside and out): as in the
  // ray tracer, the normal is turned to the side of the geometric normal
  // that faces the camera (front = right-handed winding towards it).
  vec3 n = normalize(v_normal_world);
  if (!gl_FrontFacing) n = -n;
#ifdef WRITE_GT
  out_normal_depth = vec4(n, v_depth_z);
  out_ids = uvec4(ids, gl_FrontFacing ? 0u : 1u, 0u);
#endif
#ifdef WRITE_COLOR
  vec3 albedo = base_color * v_color;
  // Scene uvs have v up (OBJ/assimp convention); texture row 0 is the top.
  if (has_texture) albedo *= texture(albedo_texture, vec2(v_uv.x, 1.0 - v_uv.y)).rgb;
  vec3 v = normalize(camera_position_world - v_position_world);
  vec3 radiance = albedo * ambient + emission;
  vec3 diffuse = albedo / kPi;
  for (int i = 0; i < light_count; ++i) {
    vec3 d = light_position[i].xyz - v_position_world * light_position[i].w;
    float d2 = max(dot(d, d), 1e-4);
    vec3 l = d * inversesqrt(d2);
    vec3 cone = light_cone[i];
    float x = clamp((dot(-l, light_axis[i]) - cone.x) * cone.y, 0.0, 1.0);
    float falloff = mix(x, x * x * (3.0 - 2.0 * x), cone.z);
    float cos_in = max(dot(n, l), 0.0);
    vec3 h = normalize(l + v);
    float lobe = specular_scale * pow(max(dot(n, h), 0.0), shininess);
    radiance += (diffuse + vec3(lobe)) * light_power[i] * (falloff * cos_in / d2);
  }
  out_radiance = vec4(radiance * exposure, 1.0);
#endif
}
)glsl";

GLuint CompileShader(GLenum type, const std::string& source) {
  const GLuint shader = glCreateShader(type);
  const char* text = source.c_str();
  glShaderSource(shader, 1, &text, nullptr);
  glCompileShader(shader);
  GLint ok = GL_FALSE;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (ok != GL_TRUE) {
    char log[4096];
    glGetShaderInfoLog(shader, sizeof(log), nullptr, log);
    std::fprintf(stderr, "osmesa shader compile error:\n%s\n", log);
    SIMSLAM_CHECK(ok == GL_TRUE);
  }
  return shader;
}

}  // namespace

GLuint BuildOsmesaProgram(bool write_color, bool write_gt, int light_count) {
  std::string header = "#version 330 core\n";
  if (write_color) header += "#define WRITE_COLOR\n";
  if (write_gt) header += "#define WRITE_GT\n";
  auto define = [&header](const char* name, unsigned value) {
    header += std::string("#define ") + name + " " + std::to_string(value) + "\n";
  };
  define("POSITION_ATTRIBUTE", kPositionAttribute);
  define("NORMAL_ATTRIBUTE", kNormalAttribute);
  define("UV_ATTRIBUTE", kUvAttribute);
  define("COLOR_ATTRIBUTE", kColorAttribute);
  define("RADIANCE_OUTPUT", kRadianceOutput);
  define("NORMAL_DEPTH_OUTPUT", kNormalDepthOutput);
  define("IDS_OUTPUT", kIdsOutput);
  define("LIGHT_ARRAY_SIZE", static_cast<unsigned>(std::max(light_count, 1)));  // GLSL has no empty arrays
  const GLuint vertex = CompileShader(GL_VERTEX_SHADER, header + kVertexShader);
  const GLuint fragment = CompileShader(GL_FRAGMENT_SHADER, header + kFragmentShader);
  const GLuint program = glCreateProgram();
  glAttachShader(program, vertex);
  glAttachShader(program, fragment);
  glLinkProgram(program);
  glDeleteShader(vertex);
  glDeleteShader(fragment);
  GLint ok = GL_FALSE;
  glGetProgramiv(program, GL_LINK_STATUS, &ok);
  if (ok != GL_TRUE) {
    char log[4096];
    glGetProgramInfoLog(program, sizeof(log), nullptr, log);
    std::fprintf(stderr, "osmesa program link error:\n%s\n", log);
    SIMSLAM_CHECK(ok == GL_TRUE);
  }
  return program;
}

}  // namespace simslam
