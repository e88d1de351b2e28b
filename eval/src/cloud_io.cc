// PLY, PCD and XYZ point-cloud readers (see cloud_io.h).
#include "simslam/eval/cloud_io.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>

#include "simslam/core/error.h"
#include "simslam/core/fs.h"
#include "simslam/core/ply.h"

namespace simslam {
namespace {

struct PcdField {
  std::string name;
  char type = 'F';  // F float, I signed, U unsigned
  int size = 4;     // bytes per element
  int count = 1;    // elements per point
  size_t offset = 0;
};

bool ParseDouble(std::string_view token, double* value) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  const auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), *value);
  return ec == std::errc() && ptr == token.data() + token.size();
}

std::vector<std::string_view> Tokens(std::string_view line) {
  std::vector<std::string_view> tokens;
  size_t pos = 0;
  while (true) {
    const size_t start = line.find_first_not_of(" \t\r,", pos);
    if (start == std::string_view::npos) break;
    size_t stop = line.find_first_of(" \t\r,", start);
    if (stop == std::string_view::npos) stop = line.size();
    tokens.push_back(line.substr(start, stop - start));
    pos = stop;
  }
  return tokens;
}

// One binary PCD value as double; the type/size pair was checked in the header.
double ReadBinaryValue(const char* p, char type, int size) {
  switch (type) {
    case 'F':
      if (size == 4) {
        float v;
        std::memcpy(&v, p, 4);
        return v;
      } else {
        double v;
        std::memcpy(&v, p, 8);
        return v;
      }
    case 'I': {
      int64_t v = 0;
      if (size == 1) v = static_cast<int8_t>(*p);
      if (size == 2) {
        int16_t x;
        std::memcpy(&x, p, 2);
        v = x;
      }
      if (size == 4) {
        int32_t x;
        std::memcpy(&x, p, 4);
        v = x;
      }
      if (size == 8) std::memcpy(&v, p, 8);
      return static_cast<double>(v);
    }
    default: {
      uint64_t v = 0;
      if (size == 1) v = static_cast<uint8_t>(*p);
      if (size == 2) {
        uint16_t x;
        std::memcpy(&x, p, 2);
        v = x;
      }
      if (size == 4) {
        uint32_t x;
        std::memcpy(&x, p, 4);
        v = x;
      }
      if (size == 8) std::memcpy(&v, p, 8);
      return static_cast<double>(v);
    }
  }
}

void RequireNonEmpty(const std::vector<Eigen::Vector3f>& points, const std::string& path) {
  if (points.empty()) throw InputError(path + ": the cloud has no points");
}

}  // namespace

std::vector<Eigen::Vector3f> ReadPcd(const std::string& path) {
  const std::string bytes = ReadFileBytes(path);
  std::vector<PcdField> fields;
  size_t points = 0;
  bool have_points = false;
  std::string data_kind;
  size_t pos = 0;
  int line_number = 0;
  while (data_kind.empty()) {
    if (pos >= bytes.size())
      throw InputError(path + ": PCD header has no DATA line (truncated or not a PCD file)");
    size_t end = bytes.find('\n', pos);
    if (end == std::string::npos) end = bytes.size();
    const std::string_view line(bytes.data() + pos, end - pos);
    pos = end + 1;
    ++line_number;
    const std::vector<std::string_view> tokens = Tokens(line);
    if (tokens.empty() || tokens[0].front() == '#') continue;
    const std::string key(tokens[0]);
    const std::string where = path + ":" + std::to_string(line_number) + ": ";
    const size_t n = tokens.size() - 1;
    if (key == "FIELDS") {
      for (size_t i = 1; i < tokens.size(); ++i) fields.push_back({std::string(tokens[i])});
    } else if (key == "SIZE" || key == "TYPE" || key == "COUNT") {
      if (n != fields.size())
        throw InputError(where + key + " has " + std::to_string(n) + " entries for " +
                         std::to_string(fields.size()) + " FIELDS");
      for (size_t i = 0; i < n; ++i) {
        const std::string_view t = tokens[i + 1];
        if (key == "TYPE") {
          if (t.size() != 1 || std::string_view("FIU").find(t[0]) == std::string_view::npos) {
            throw InputError(where + "unknown TYPE '" + std::string(t) + "' (F, I or U)");
          }
          fields[i].type = t[0];
        } else {
          double v = 0;
          if (!ParseDouble(t, &v) || v < 1 || v != std::floor(v))
            throw InputError(where + "bad " + key + " '" + std::string(t) + "'");
          (key == "SIZE" ? fields[i].size : fields[i].count) = static_cast<int>(v);
        }
      }
    } else if (key == "POINTS") {
      double v = 0;
      if (n != 1 || !ParseDouble(tokens[1], &v) || v < 0 || v != std::floor(v))
        throw InputError(where + "bad POINTS count");
      points = static_cast<size_t>(v);
      have_points = true;
    } else if (key == "DATA") {
      if (n != 1) throw InputError(where + "expected 'DATA ascii|binary'");
      data_kind = std::string(tokens[1]);
    } else if (key != "VERSION" && key != "WIDTH" && key != "HEIGHT" && key != "VIEWPOINT") {
      throw InputError(where + "unknown PCD header line '" + key + "'");
    }
  }
  if (!have_points) throw InputError(path + ": PCD header has no POINTS line");
  size_t stride = 0;
  int xyz[3] = {-1, -1, -1};
  for (size_t i = 0; i < fields.size(); ++i) {
    PcdField& f = fields[i];
    if (f.type == 'F' ? (f.size != 4 && f.size != 8)
                      : (f.size != 1 && f.size != 2 && f.size != 4 && f.size != 8)) {
      throw InputError(path + ": field '" + f.name + "' has unsupported SIZE " + std::to_string(f.size));
    }
    f.offset = stride;
    stride += static_cast<size_t>(f.size) * f.count;
    for (int a = 0; a < 3; ++a) {
      if (f.name == std::string(1, static_cast<char>('x' + a))) xyz[a] = static_cast<int>(i);
    }
  }
  if (xyz[0] < 0 || xyz[1] < 0 || xyz[2] < 0) throw InputError(path + ": PCD FIELDS lack x, y and z");

  std::vector<Eigen::Vector3f> cloud;
  cloud.reserve(points);
  if (data_kind == "binary") {
    if (bytes.size() - std::min(pos, bytes.size()) < points * stride) {
      throw InputError(path + ": truncated: " + std::to_string(points) + " points of " +
                       std::to_string(stride) + " bytes announced");
    }
    for (size_t k = 0; k < points; ++k) {
      const char* record = bytes.data() + pos + k * stride;
      Eigen::Vector3f p;
      for (int a = 0; a < 3; ++a) {
        const PcdField& f = fields[xyz[a]];
        p[a] = static_cast<float>(ReadBinaryValue(record + f.offset, f.type, f.size));
      }
      if (p.allFinite()) cloud.push_back(p);
    }
  } else if (data_kind == "ascii") {
    // Column of each coordinate: a field with COUNT k spans k columns.
    size_t columns = 0;
    size_t column_of[3] = {0, 0, 0};
    for (size_t i = 0; i < fields.size(); ++i) {
      for (int a = 0; a < 3; ++a) {
        if (static_cast<int>(i) == xyz[a]) column_of[a] = columns;
      }
      columns += fields[i].count;
    }
    size_t read = 0;
    while (pos < bytes.size() && read < points) {
      size_t end = bytes.find('\n', pos);
      if (end == std::string::npos) end = bytes.size();
      const std::vector<std::string_view> tokens = Tokens(std::string_view(bytes.data() + pos, end - pos));
      pos = end + 1;
      ++line_number;
      if (tokens.empty()) continue;
      const std::string where = path + ":" + std::to_string(line_number) + ": ";
      if (tokens.size() != columns) {
        throw InputError(where + "expected " + std::to_string(columns) + " values, found " +
                         std::to_string(tokens.size()));
      }
      Eigen::Vector3f p;
      for (int a = 0; a < 3; ++a) {
        double v = 0;
        const std::string_view t = tokens[column_of[a]];
        if (!ParseDouble(t, &v)) throw InputError(where + "'" + std::string(t) + "' is not a number");
        p[a] = static_cast<float>(v);
      }
      ++read;
      if (p.allFinite()) cloud.push_back(p);
    }
    if (read < points)
      throw InputError(path + ": truncated: " + std::to_string(read) + " of " + std::to_string(points) +
                       " points");
  } else {
    throw InputError(path + ": PCD DATA '" + data_kind +
                     "' is not supported (ascii or binary; convert with pcl_convert_pcd_ascii_binary)");
  }
  RequireNonEmpty(cloud, path);
  return cloud;
}

std::vector<Eigen::Vector3f> ReadXyz(const std::string& path) {
  const std::string bytes = ReadFileBytes(path);
  std::vector<Eigen::Vector3f> cloud;
  size_t pos = 0;
  int line_number = 0;
  while (pos < bytes.size()) {
    size_t end = bytes.find('\n', pos);
    if (end == std::string::npos) end = bytes.size();
    const std::vector<std::string_view> tokens = Tokens(std::string_view(bytes.data() + pos, end - pos));
    pos = end + 1;
    ++line_number;
    if (tokens.empty() || tokens[0].front() == '#' || tokens[0].front() == '/') continue;
    const std::string where = path + ":" + std::to_string(line_number) + ": ";
    if (tokens.size() < 3)
      throw InputError(where + "expected at least 3 values (x y z), found " + std::to_string(tokens.size()));
    Eigen::Vector3f p;
    for (int a = 0; a < 3; ++a) {
      double v = 0;
      if (!ParseDouble(tokens[a], &v))
        throw InputError(where + "'" + std::string(tokens[a]) + "' is not a number");
      if (!std::isfinite(v))
        throw InputError(where + "non-finite coordinate '" + std::string(tokens[a]) + "'");
      p[a] = static_cast<float>(v);
    }
    cloud.push_back(p);
  }
  RequireNonEmpty(cloud, path);
  return cloud;
}

std::vector<Eigen::Vector3f> ReadPointCloud(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext == ".ply") {
    std::vector<Eigen::Vector3f> cloud = ReadPly(path).positions;
    // As for PCD: a NaN vertex is "no point", not an error.
    std::erase_if(cloud, [](const Eigen::Vector3f& p) { return !p.allFinite(); });
    RequireNonEmpty(cloud, path);
    return cloud;
  }
  if (ext == ".pcd") return ReadPcd(path);
  if (ext == ".xyz" || ext == ".txt" || ext == ".pts" || ext == ".csv") return ReadXyz(path);
  throw InputError(path + ": unknown point-cloud extension '" + ext + "' (use .ply, .pcd or .xyz)");
}

}  // namespace simslam
