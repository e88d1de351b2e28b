// PNG/EXR image I/O through OpenImageIO and the TUM depth encoding (see image.h).
#include "simslam/core/image.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <memory>
#include <string_view>

#include "simslam/core/error.h"
#include "simslam/core/fs.h"

namespace simslam {
namespace {

// The largest value a TUM depth PNG can hold; anything beyond clips to "no measurement".
constexpr double kMaxDepthUnits = 65535.0;

// Format names (OpenImageIO's) that store `type` without loss; writing a
// metric depth map to an 8-bit format would silently destroy it.
bool FormatHolds(std::string_view format_name, OIIO::TypeDesc type) {
  const auto any_of = [&](std::initializer_list<std::string_view> names) {
    for (std::string_view n : names) {
      if (n == format_name) return true;
    }
    return false;
  };
  if (type == OIIO::TypeDesc::UINT8) return true;
  if (type == OIIO::TypeDesc::UINT16) return any_of({"png", "tiff", "pnm"});
  return any_of({"openexr", "tiff"});
}

// OpenImageIO reports one line per layer (ours, libpng's); our errors are one line.
std::string OneLine(std::string message) {
  while (!message.empty() && message.back() == '\n') message.pop_back();
  for (size_t at = message.find('\n'); at != std::string::npos; at = message.find('\n', at)) {
    message.replace(at, 1, "; ");
  }
  return message;
}

constexpr const char* kFixedDateTime = "2000:01:01 00:00:00";
// zlib level 1: ~3x faster than the default 6 for ~10% larger files, and
// dataset generation is bound by PNG encoding.
constexpr int kPngCompressionLevel = 1;
// Every row filtered "up" (minus the row above) instead of libpng's per-row
// trial of all five: RGB frames encode a third faster at the same size,
// depth and id maps 2-3x faster (depth ~25% larger, still ~12 KB at 640x480).
constexpr int kPngFilterUp = 0x20;  // libpng's PNG_FILTER_UP

const char* ExrCompressionName(ExrCompression compression) {
  switch (compression) {
    case ExrCompression::kNone:
      return "none";
    case ExrCompression::kZip:
      break;
  }
  return "zip:1";  // deflate level 1, as for PNG
}

// Where OpenImageIO writes a file in memory: straight into the string the
// encoder returns, not a vector copied out afterwards.
class StringOutput final : public OIIO::Filesystem::IOProxy {
 public:
  explicit StringOutput(std::string* bytes) : IOProxy("", Write), bytes_(bytes) {}
  const char* proxytype() const override { return "simslam_string"; }
  size_t write(const void* data, size_t size) override {
    pwrite(data, size, m_pos);
    m_pos += static_cast<int64_t>(size);
    return size;
  }
  size_t pwrite(const void* data, size_t size, int64_t offset) override {
    const auto at = static_cast<size_t>(offset);
    if (at + size > bytes_->size()) bytes_->resize(at + size);
    std::memcpy(bytes_->data() + at, data, size);
    return size;
  }
  size_t size() const override { return bytes_->size(); }

 private:
  std::string* bytes_;
};

template <typename T>
std::string EncodeWithOiio(const std::string& path, const Image<T>& image, OIIO::TypeDesc type,
                           ExrCompression compression = ExrCompression::kZip) {
  SIMSLAM_CHECK(image.width > 0 && image.height > 0 && image.channels > 0);
  SIMSLAM_CHECK(image.data.size() == static_cast<size_t>(image.width) * image.height * image.channels);
  std::string bytes;
  StringOutput memory(&bytes);  // outlives the writer, which may still touch it when destroyed
  std::unique_ptr<OIIO::ImageOutput> out = OIIO::ImageOutput::create(path);
  if (!out) {
    OIIO::geterror();  // consumed, so it cannot surface in a later message
    throw InputError(path + ": cannot write image: unknown image format '" +
                     std::filesystem::path(path).extension().string() + "'");
  }
  const std::string format = out->format_name();
  if (!FormatHolds(format, type)) {
    throw InputError(path + ": format '" + format + "' cannot store " + type.c_str() +
                     " pixels without loss");
  }
  if (!out->supports("ioproxy") || !out->set_ioproxy(&memory)) {
    throw InputError(path + ": cannot write image: format '" + format + "' cannot be encoded in memory");
  }
  OIIO::ImageSpec spec(image.width, image.height, image.channels, type);
  // OpenImageIO stamps the wall-clock time into EXR/TIFF headers; a fixed
  // value keeps same-input-same-bytes.
  spec.attribute("DateTime", kFixedDateTime);
  spec.attribute("png:compressionLevel", kPngCompressionLevel);
  spec.attribute("png:filter", kPngFilterUp);
  if (format == "openexr") spec.attribute("compression", ExrCompressionName(compression));
  if (!(out->open(path, spec) && out->write_image(type, image.data.data()) && out->close())) {
    throw InputError(path + ": cannot write image: " + OneLine(out->geterror()));
  }
  return bytes;
}

std::string DescribeSpec(const OIIO::ImageSpec& spec) {
  return std::to_string(spec.format.size() * 8) + "-bit" +
         (spec.format.is_floating_point() ? " float " : " ") + std::to_string(spec.nchannels) + "-channel";
}

// Largest image read: frames are at most kMaxCameraPixels, but mesh textures
// of 8192x8192 are common; 8192^2 RGB floats are 800 MB.
constexpr int kMaxReadSide = 16384;
constexpr int64_t kMaxReadPixels = int64_t{8192} * 8192;

// A PNG's chunks must fit in the file: libpng allocates and clears what a
// chunk's length field claims before reading it, so a 317-byte file with a
// tEXt chunk "of 1 GB" cost a gigabyte and tens of seconds. Walks the chunk
// headers (8 bytes each) and throws for a length past the end of the file.
void CheckPngChunks(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char signature[8] = {};
  if (!in.read(signature, sizeof signature) || std::memcmp(signature, "\x89PNG\r\n\x1a\n", 8) != 0) return;
  std::error_code ec;
  const uint64_t size = std::filesystem::file_size(path, ec);
  if (ec) return;  // OpenImageIO reports what is wrong with the file
  uint64_t offset = 8;
  while (offset + 8 <= size) {
    unsigned char header[8];
    in.seekg(static_cast<std::streamoff>(offset));
    if (!in.read(reinterpret_cast<char*>(header), sizeof header)) return;
    const uint64_t length = (uint64_t{header[0]} << 24) | (uint64_t{header[1]} << 16) |
                            (uint64_t{header[2]} << 8) | uint64_t{header[3]};
    const std::string type(reinterpret_cast<const char*>(header + 4), 4);
    if (offset + 12 + length > size) {
      throw InputError(path + ": corrupt PNG: chunk at byte " + std::to_string(offset) + " claims " +
                       std::to_string(length) + " bytes, the file has " + std::to_string(size - offset - 8) +
                       " left");
    }
    if (type == "IEND") return;
    offset += 12 + length;
  }
}

struct OpenedImage {
  std::unique_ptr<OIIO::ImageInput> input;
  OIIO::ImageSpec spec;
};

OpenedImage OpenImage(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw InputError(path + ": cannot read image: no such file");
  // PNG readers premultiply RGBA by default; we want the stored colours.
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  CheckPngChunks(path);
  OpenedImage opened;
  opened.input = OIIO::ImageInput::open(path, &config);
  if (!opened.input) throw InputError(path + ": cannot read image: " + OneLine(OIIO::geterror()));
  opened.spec = opened.input->spec();
  if (opened.spec.width <= 0 || opened.spec.height <= 0 || opened.spec.depth != 1) {
    throw InputError(path + ": not a 2D image");
  }
  // A 100-byte PNG header can claim 2^31 x 2^31 pixels: refuse before allocating.
  if (opened.spec.width > kMaxReadSide || opened.spec.height > kMaxReadSide ||
      int64_t{opened.spec.width} * opened.spec.height > kMaxReadPixels) {
    throw InputError(path + ": image size " + std::to_string(opened.spec.width) + "x" +
                     std::to_string(opened.spec.height) + " is beyond what simslam reads (sides up to " +
                     std::to_string(kMaxReadSide) + ", " + std::to_string(kMaxReadPixels) +
                     " pixels: 8192x8192)");
  }
  return opened;
}

template <typename T>
void ReadPixels(const std::string& path, OpenedImage& opened, OIIO::TypeDesc type, Image<T>* image) {
  const OIIO::ImageSpec& spec = opened.spec;
  *image = Image<T>(spec.width, spec.height, spec.nchannels);
  if (!opened.input->read_image(0, 0, 0, spec.nchannels, type, image->data.data())) {
    throw InputError(path + ": corrupt image: " + OneLine(opened.input->geterror()));
  }
}

}  // namespace

std::string EncodeImage(const std::string& path, const ImageRgb8& image) {
  SIMSLAM_CHECK(image.channels == 3);
  return EncodeWithOiio(path, image, OIIO::TypeDesc::UINT8);
}

std::string EncodeImage(const std::string& path, const ImageU16& image) {
  SIMSLAM_CHECK(image.channels == 1);
  return EncodeWithOiio(path, image, OIIO::TypeDesc::UINT16);
}

std::string EncodeImage(const std::string& path, const ImageF32& image, ExrCompression compression) {
  return EncodeWithOiio(path, image, OIIO::TypeDesc::FLOAT, compression);
}

void WriteImage(const std::string& path, const ImageRgb8& image) {
  WriteFileAtomic(path, EncodeImage(path, image));
}

void WriteImage(const std::string& path, const ImageU16& image) {
  WriteFileAtomic(path, EncodeImage(path, image));
}

void WriteImage(const std::string& path, const ImageF32& image, ExrCompression compression) {
  WriteFileAtomic(path, EncodeImage(path, image, compression));
}

ImageRgb8 ReadImageRgb8(const std::string& path) {
  OpenedImage opened = OpenImage(path);
  const int channels = opened.spec.nchannels;
  if (opened.spec.format != OIIO::TypeDesc::UINT8 || channels < 1 || channels > 4) {
    throw InputError(path + ": expected an 8-bit grey, RGB or RGBA image, got " + DescribeSpec(opened.spec));
  }
  ImageRgb8 stored;
  ReadPixels(path, opened, OIIO::TypeDesc::UINT8, &stored);
  if (channels == 3) return stored;
  // Grey (+alpha) replicates the grey value; alpha is dropped, not composited,
  // because the renderer's images have no meaningful background to blend with.
  const bool grey = channels <= 2;
  ImageRgb8 rgb(stored.width, stored.height, 3);
  for (int y = 0; y < stored.height; ++y) {
    for (int x = 0; x < stored.width; ++x) {
      for (int c = 0; c < 3; ++c) rgb.at(x, y, c) = stored.at(x, y, grey ? 0 : c);
    }
  }
  return rgb;
}

ImageU16 ReadImageU16(const std::string& path) {
  OpenedImage opened = OpenImage(path);
  if (opened.spec.format != OIIO::TypeDesc::UINT16 || opened.spec.nchannels != 1) {
    throw InputError(path + ": expected a 16-bit single-channel image, got " + DescribeSpec(opened.spec));
  }
  ImageU16 image;
  ReadPixels(path, opened, OIIO::TypeDesc::UINT16, &image);
  return image;
}

ImageF32 ReadImageF32(const std::string& path, int channels) {
  SIMSLAM_CHECK(channels > 0);
  OpenedImage opened = OpenImage(path);
  // Half floats widen to float exactly, so EXRs from other tools are accepted;
  // integer images are refused because their units are not metres.
  if (!opened.spec.format.is_floating_point() || opened.spec.nchannels != channels) {
    throw InputError(path + ": expected a float " + std::to_string(channels) + "-channel image, got " +
                     DescribeSpec(opened.spec));
  }
  ImageF32 image;
  ReadPixels(path, opened, OIIO::TypeDesc::FLOAT, &image);
  return image;
}

ImageU16 EncodeDepth(const ImageF32& depth_m, double scale) {
  SIMSLAM_CHECK(depth_m.channels == 1 && scale > 0.0);
  ImageU16 encoded(depth_m.width, depth_m.height, 1);
  for (size_t i = 0; i < depth_m.data.size(); ++i) {
    const double d = depth_m.data[i];
    if (!std::isfinite(d) || d <= 0.0) continue;
    const double units = std::round(d * scale);
    if (units <= kMaxDepthUnits) encoded.data[i] = static_cast<uint16_t>(units);
  }
  return encoded;
}

ImageF32 DecodeDepth(const ImageU16& depth, double scale) {
  SIMSLAM_CHECK(depth.channels == 1 && scale > 0.0);
  ImageF32 decoded(depth.width, depth.height, 1);
  for (size_t i = 0; i < depth.data.size(); ++i) {
    decoded.data[i] = static_cast<float>(depth.data[i] / scale);
  }
  return decoded;
}

}  // namespace simslam
