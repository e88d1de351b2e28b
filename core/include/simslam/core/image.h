// Image containers (8-bit RGB, float depth, 16-bit ids) and PNG/EXR I/O
// through OpenImageIO.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace simslam {

// Interleaved, row-major image with `channels` values per pixel.
template <typename T>
struct Image {
  int width = 0;
  int height = 0;
  int channels = 1;
  std::vector<T> data;

  Image() = default;
  Image(int w, int h, int c, T fill = T{})
      : width(w), height(h), channels(c), data(static_cast<size_t>(w) * h * c, fill) {}
  bool empty() const { return data.empty(); }
  T& at(int x, int y, int c = 0) { return data[(static_cast<size_t>(y) * width + x) * channels + c]; }
  const T& at(int x, int y, int c = 0) const {
    return data[(static_cast<size_t>(y) * width + x) * channels + c];
  }
  bool operator==(const Image& other) const = default;
};

using ImageRgb8 = Image<uint8_t>;  // 3 channels, sRGB
using ImageU16 = Image<uint16_t>;  // 1 channel: TUM depth (x kTumDepthScale) or instance ids
using ImageF32 = Image<float>;     // 1 channel depth/range in metres, or 3-channel normals

// Lossless EXR compression of float images: what pays depends on the content.
enum class ExrCompression {
  kZip,   // deflate, level 1: piecewise-constant maps such as normals shrink ~70x
  kNone,  // metric range and depth: their mantissas are noise to deflate (~8% saved at ~15x the time)
};

// Encoders return the bytes of the file `path` names, in the format its
// extension picks (.png, .exr, .pgm, ...), built in memory; the same image
// gives the same bytes. Writers write those atomically (temporary file, then
// rename). Both throw InputError on failure.
std::string EncodeImage(const std::string& path, const ImageRgb8& image);
std::string EncodeImage(const std::string& path, const ImageU16& image);
std::string EncodeImage(const std::string& path, const ImageF32& image,  // EXR: float32
                        ExrCompression compression = ExrCompression::kZip);
void WriteImage(const std::string& path, const ImageRgb8& image);
void WriteImage(const std::string& path, const ImageU16& image);
void WriteImage(const std::string& path, const ImageF32& image,
                ExrCompression compression = ExrCompression::kZip);

// Readers check channel count and bit depth against what the caller expects
// and throw InputError naming the file on mismatch or corruption.
ImageRgb8 ReadImageRgb8(const std::string& path);  // grey and RGBA converted to RGB
ImageU16 ReadImageU16(const std::string& path);    // single-channel 16-bit
ImageF32 ReadImageF32(const std::string& path, int channels = 1);

// TUM RGB-D's depth PNG scale: uint16 units per metre (0.2 mm steps, 13.107 m
// at most). Every default and writer of the scale names this constant.
inline constexpr double kTumDepthScale = 5000.0;

// TUM depth encoding: metres <-> uint16 at `scale` units per metre,
// 0 = no measurement; values beyond 65535/scale clip to 0 (no measurement).
ImageU16 EncodeDepth(const ImageF32& depth_m, double scale = kTumDepthScale);
ImageF32 DecodeDepth(const ImageU16& depth, double scale = kTumDepthScale);

}  // namespace simslam
