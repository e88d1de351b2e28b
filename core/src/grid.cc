// Occupancy grid geometry and the ROS map_server PGM + YAML format (see grid.h).
#include "simslam/core/grid.h"

#include <yaml-cpp/yaml.h>

#include <Eigen/Geometry>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <string_view>

#include "simslam/core/config.h"
#include "simslam/core/error.h"
#include "simslam/core/fs.h"

namespace simslam {
namespace {

// map_server's trinary pixel values and the thresholds its YAML files carry.
constexpr uint8_t kFreePixel = 254;
constexpr uint8_t kOccupiedPixel = 0;
constexpr uint8_t kUnknownPixel = 205;
constexpr int kMaxVal = 255;
constexpr double kDefaultOccupiedThresh = 0.65;
constexpr double kDefaultFreeThresh = 0.196;

OccupancyGrid::Cell Classify(double p_occupied, double occupied_thresh, double free_thresh) {
  if (p_occupied > occupied_thresh) return OccupancyGrid::kOccupied;
  if (p_occupied < free_thresh) return OccupancyGrid::kFree;
  return OccupancyGrid::kUnknown;
}

// Cells other than -1/0/100 are probabilities in percent; they get the
// thresholds the reader applies, so writing then reading is consistent.
uint8_t PixelFor(int8_t cell) {
  if (cell < 0) return kUnknownPixel;
  switch (Classify(cell / 100.0, kDefaultOccupiedThresh, kDefaultFreeThresh)) {
    case OccupancyGrid::kOccupied:
      return kOccupiedPixel;
    case OccupancyGrid::kFree:
      return kFreePixel;
    default:
      return kUnknownPixel;
  }
}

// Shortest text that reads back as the same double, without an exponent
// (YAML 1.1 readers such as PyYAML take "1e-05" for a string).
std::string FormatNumber(double value) {
  char buffer[400];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof(buffer), value, std::chars_format::fixed);
  SIMSLAM_CHECK(ec == std::errc());
  return std::string(buffer, end);
}

struct Pgm {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> pixels;  // row-major, row 0 at the top of the image
};

bool IsPgmSpace(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f'; }

Pgm ReadPgm(const std::string& path) {
  const std::string bytes = ReadFileBytes(path);
  size_t pos = 0;
  // Header tokens are whitespace separated; '#' starts a comment to end of line.
  const auto next_token = [&]() {
    for (;;) {
      while (pos < bytes.size() && IsPgmSpace(bytes[pos])) ++pos;
      if (pos >= bytes.size() || bytes[pos] != '#') break;
      while (pos < bytes.size() && bytes[pos] != '\n') ++pos;
    }
    const size_t start = pos;
    while (pos < bytes.size() && !IsPgmSpace(bytes[pos]) && bytes[pos] != '#') ++pos;
    return std::string_view(bytes).substr(start, pos - start);
  };
  const auto next_int = [&](const char* what) {
    const std::string_view token = next_token();
    int value = 0;
    const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
    if (token.empty() || ec != std::errc() || end != token.data() + token.size()) {
      throw InputError(path + ": bad PGM " + what + " '" + std::string(token) + "'");
    }
    return value;
  };

  const std::string_view magic = next_token();
  if (magic != "P5" && magic != "P2") {
    throw InputError(path + ": not a PGM image (magic '" + std::string(magic.substr(0, 8)) +
                     "', expected P5 or P2)");
  }
  Pgm pgm;
  pgm.width = next_int("width");
  pgm.height = next_int("height");
  const int maxval = next_int("maxval");
  if (pgm.width <= 0 || pgm.height <= 0) {
    throw InputError(path + ": bad PGM size " + std::to_string(pgm.width) + "x" + std::to_string(pgm.height));
  }
  if (maxval != kMaxVal) {
    throw InputError(path + ": PGM maxval " + std::to_string(maxval) + " not supported (expected 255)");
  }
  const size_t count = static_cast<size_t>(pgm.width) * static_cast<size_t>(pgm.height);
  if (magic == "P5") {
    ++pos;  // the single whitespace byte that ends the header
    if (pos > bytes.size() || bytes.size() - pos < count) {
      throw InputError(path + ": truncated PGM pixel data (expected " + std::to_string(count) + " bytes)");
    }
    pgm.pixels.assign(bytes.begin() + static_cast<std::ptrdiff_t>(pos),
                      bytes.begin() + static_cast<std::ptrdiff_t>(pos + count));
    return pgm;
  }
  // Every ASCII value takes at least one byte: this bounds the allocation.
  if (count > bytes.size() - pos) {
    throw InputError(path + ": truncated PGM pixel data (expected " + std::to_string(count) + " values)");
  }
  pgm.pixels.resize(count);
  for (size_t i = 0; i < count; ++i) {
    const std::string_view token = next_token();
    if (token.empty()) {
      throw InputError(path + ": truncated PGM pixel data (expected " + std::to_string(count) +
                       " values, got " + std::to_string(i) + ")");
    }
    int value = 0;
    const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
    if (ec != std::errc() || end != token.data() + token.size() || value < 0 || value > maxval) {
      throw InputError(path + ": bad PGM pixel value '" + std::string(token) + "'");
    }
    pgm.pixels[i] = static_cast<uint8_t>(value);
  }
  return pgm;
}

double GetUnitInterval(const ConfigNode& root, const std::string& key, double fallback) {
  const double value = root.Get<double>(key, fallback);
  if (!(value >= 0.0 && value <= 1.0)) root[key].Fail("must be in [0, 1]");
  return value;
}

}  // namespace

OccupancyGrid::OccupancyGrid(int w, int h, double res, const Eigen::Vector2d& origin_xy)
    : width(w),
      height(h),
      resolution(res),
      origin(origin_xy.x(), origin_xy.y(), 0.0),
      cells(static_cast<size_t>(w) * static_cast<size_t>(h), kUnknown) {
  SIMSLAM_CHECK(w >= 0 && h >= 0 && res > 0.0);
}

bool OccupancyGrid::WorldToCell(const Eigen::Vector2d& p_world, int* cx, int* cy) const {
  const Eigen::Vector2d p_grid = Eigen::Rotation2Dd(-origin.z()) * (p_world - origin.head<2>());
  const double gx = std::floor(p_grid.x() / resolution);
  const double gy = std::floor(p_grid.y() / resolution);
  // Written so NaN fails too, and checked before the cast, which would be UB.
  if (!(gx >= 0.0 && gx < width && gy >= 0.0 && gy < height)) return false;
  *cx = static_cast<int>(gx);
  *cy = static_cast<int>(gy);
  return true;
}

Eigen::Vector2d OccupancyGrid::CellCenter(int cx, int cy) const {
  const Eigen::Vector2d p_grid((cx + 0.5) * resolution, (cy + 0.5) * resolution);
  return origin.head<2>() + Eigen::Rotation2Dd(origin.z()) * p_grid;
}

void WriteMapServerGrid(const std::string& yaml_path, const OccupancyGrid& grid) {
  SIMSLAM_CHECK(grid.width > 0 && grid.height > 0);
  SIMSLAM_CHECK(grid.cells.size() == static_cast<size_t>(grid.width) * static_cast<size_t>(grid.height));
  const std::filesystem::path yaml(yaml_path);
  SIMSLAM_CHECK(yaml.extension() == ".yaml" || yaml.extension() == ".yml");
  const std::filesystem::path pgm_path = std::filesystem::path(yaml).replace_extension(".pgm");

  std::string pgm = "P5\n" + std::to_string(grid.width) + " " + std::to_string(grid.height) + "\n255\n";
  pgm.reserve(pgm.size() + grid.cells.size());
  // Image rows run top to bottom, grid rows bottom (origin y) to top.
  for (int y = grid.height - 1; y >= 0; --y) {
    for (int x = 0; x < grid.width; ++x) pgm.push_back(static_cast<char>(PixelFor(grid.at(x, y))));
  }
  // The image first: a YAML on disk always has its PGM.
  WriteFileAtomic(pgm_path.string(), pgm);

  YAML::Emitter image_name;  // quotes names YAML would misread
  image_name << pgm_path.filename().string();
  std::string yaml_text = std::string("image: ") + image_name.c_str() + "\n";
  yaml_text += "mode: trinary\n";
  yaml_text += "resolution: " + FormatNumber(grid.resolution) + "\n";
  yaml_text += "origin: [" + FormatNumber(grid.origin.x()) + ", " + FormatNumber(grid.origin.y()) + ", " +
               FormatNumber(grid.origin.z()) + "]\n";
  yaml_text += "negate: 0\n";
  yaml_text += "occupied_thresh: " + FormatNumber(kDefaultOccupiedThresh) + "\n";
  yaml_text += "free_thresh: " + FormatNumber(kDefaultFreeThresh) + "\n";
  WriteFileAtomic(yaml_path, yaml_text);
}

OccupancyGrid ReadMapServerGrid(const std::string& yaml_path) {
  const ConfigNode root = ConfigNode::LoadFile(yaml_path);
  if (!root.IsMap()) root.Fail("expected a map_server map description (a YAML map)");
  root.ExpectKeys({"image", "mode", "resolution", "origin", "negate", "occupied_thresh", "free_thresh"});
  const std::string image = root.Require<std::string>("image");
  const double resolution = root.Require<double>("resolution");
  if (!(resolution > 0.0 && std::isfinite(resolution))) {
    root["resolution"].Fail("must be a finite number > 0");
  }
  const Eigen::Vector3d origin = root.Require<Eigen::Vector3d>("origin");
  if (!origin.allFinite()) root["origin"].Fail("must be finite [x, y, yaw]");
  const int negate = root.Get<int>("negate", 0);
  if (negate != 0 && negate != 1) root["negate"].Fail("must be 0 or 1");
  const double occupied_thresh = GetUnitInterval(root, "occupied_thresh", kDefaultOccupiedThresh);
  const double free_thresh = GetUnitInterval(root, "free_thresh", kDefaultFreeThresh);
  if (free_thresh > occupied_thresh) root["free_thresh"].Fail("must not exceed occupied_thresh");
  const std::string mode = root.Get<std::string>("mode", "trinary");
  if (mode != "trinary") root["mode"].Fail("only 'trinary' is supported, got '" + mode + "'");

  const Pgm pgm = ReadPgm(root.ResolvePath(image));
  OccupancyGrid grid(pgm.width, pgm.height, resolution, origin.head<2>());
  grid.origin.z() = origin.z();
  for (int row = 0; row < pgm.height; ++row) {
    const int y = pgm.height - 1 - row;
    for (int x = 0; x < pgm.width; ++x) {
      const double v = pgm.pixels[static_cast<size_t>(row) * pgm.width + x];
      const double p_occupied = negate ? v / kMaxVal : (kMaxVal - v) / kMaxVal;
      grid.at(x, y) = Classify(p_occupied, occupied_thresh, free_thresh);
    }
  }
  return grid;
}

}  // namespace simslam
