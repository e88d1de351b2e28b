// PLY reading (ASCII, binary little/big endian) and writing (see ply.h).
#include "simslam/core/ply.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <string_view>
#include <utility>

#include "simslam/core/error.h"
#include "simslam/core/fs.h"

namespace simslam {
namespace {

enum class ScalarType { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };
enum class Format { kAscii, kBinaryLittleEndian, kBinaryBigEndian };

struct Property {
  std::string name;
  ScalarType type = ScalarType::kFloat32;  // the item type for lists
  bool is_list = false;
  ScalarType count_type = ScalarType::kUint8;
};

struct Element {
  std::string name;
  size_t count = 0;
  std::vector<Property> properties;
};

struct Header {
  Format format = Format::kAscii;
  std::vector<Element> elements;
  std::vector<std::string> comments;
  size_t body_offset = 0;
};

// Vertex values we keep, by slot: position, colour, normal.
constexpr int kNumSlots = 9;
constexpr int kColorSlot = 3;
constexpr int kNormalSlot = 6;

std::optional<ScalarType> ParseScalarType(std::string_view name) {
  static constexpr std::pair<std::string_view, ScalarType> kNames[] = {
      {"char", ScalarType::kInt8},      {"int8", ScalarType::kInt8},       {"uchar", ScalarType::kUint8},
      {"uint8", ScalarType::kUint8},    {"short", ScalarType::kInt16},     {"int16", ScalarType::kInt16},
      {"ushort", ScalarType::kUint16},  {"uint16", ScalarType::kUint16},   {"int", ScalarType::kInt32},
      {"int32", ScalarType::kInt32},    {"uint", ScalarType::kUint32},     {"uint32", ScalarType::kUint32},
      {"float", ScalarType::kFloat32},  {"float32", ScalarType::kFloat32}, {"double", ScalarType::kFloat64},
      {"float64", ScalarType::kFloat64}};
  for (const auto& [n, type] : kNames) {
    if (n == name) return type;
  }
  return std::nullopt;
}

size_t SizeOf(ScalarType type) {
  switch (type) {
    case ScalarType::kInt8:
    case ScalarType::kUint8:
      return 1;
    case ScalarType::kInt16:
    case ScalarType::kUint16:
      return 2;
    case ScalarType::kInt32:
    case ScalarType::kUint32:
    case ScalarType::kFloat32:
      return 4;
    case ScalarType::kFloat64:
      return 8;
  }
  return 0;
}

bool IsFloat(ScalarType type) { return type == ScalarType::kFloat32 || type == ScalarType::kFloat64; }

template <typename T>
T LoadRaw(const char* p, bool swap) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, p, sizeof(T));
  if (swap) std::reverse(bytes, bytes + sizeof(T));
  T value;
  std::memcpy(&value, bytes, sizeof(T));
  return value;
}

// Every PLY scalar type fits a double exactly, so one conversion serves all.
double LoadAsDouble(const char* p, ScalarType type, bool swap) {
  switch (type) {
    case ScalarType::kInt8:
      return LoadRaw<int8_t>(p, swap);
    case ScalarType::kUint8:
      return LoadRaw<uint8_t>(p, swap);
    case ScalarType::kInt16:
      return LoadRaw<int16_t>(p, swap);
    case ScalarType::kUint16:
      return LoadRaw<uint16_t>(p, swap);
    case ScalarType::kInt32:
      return LoadRaw<int32_t>(p, swap);
    case ScalarType::kUint32:
      return LoadRaw<uint32_t>(p, swap);
    case ScalarType::kFloat32:
      return LoadRaw<float>(p, swap);
    case ScalarType::kFloat64:
      return LoadRaw<double>(p, swap);
  }
  return 0.0;
}

template <typename T>
void StoreLittleEndian(char* p, T value) {
  std::memcpy(p, &value, sizeof(T));
  if constexpr (std::endian::native == std::endian::big) std::reverse(p, p + sizeof(T));
}

// Float colours are 0..1 by convention (Open3D, some scanners); integer ones 0..255.
uint8_t ToColor(double value, ScalarType type) {
  if (IsFloat(type)) value = std::round(value * 255.0);
  if (!(value > 0.0)) return 0;
  return static_cast<uint8_t>(std::min(value, 255.0));
}

int VertexSlot(std::string_view name) {
  static constexpr std::pair<std::string_view, int> kSlots[] = {{"x", 0},
                                                                {"y", 1},
                                                                {"z", 2},
                                                                {"red", 3},
                                                                {"green", 4},
                                                                {"blue", 5},
                                                                {"diffuse_red", 3},
                                                                {"diffuse_green", 4},
                                                                {"diffuse_blue", 5},
                                                                {"nx", 6},
                                                                {"ny", 7},
                                                                {"nz", 8},
                                                                {"normal_x", 6},
                                                                {"normal_y", 7},
                                                                {"normal_z", 8}};
  for (const auto& [n, slot] : kSlots) {
    if (n == name) return slot;
  }
  return -1;
}

// Read-only view of a whole file. Mapping (pre-faulted, as all of it is read)
// saves zero-filling and copying a large cloud (1M points with colour and
// normals is 27 MB); our writers replace files by rename, so a mapped file
// never shrinks underneath us.
class MappedFile {
 public:
  explicit MappedFile(const std::string& path) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) throw InputError(path + ": cannot read: " + std::strerror(errno));
    struct stat st = {};
    if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
      ::close(fd);
      throw InputError(path + ": cannot read: not a regular file");
    }
    size_ = static_cast<size_t>(st.st_size);
    if (size_ > 0) {
      void* p = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
      if (p == MAP_FAILED) {
        const int error = errno;
        ::close(fd);
        throw InputError(path + ": cannot read: " + std::strerror(error));
      }
      data_ = static_cast<const char*>(p);
    }
    ::close(fd);
  }
  ~MappedFile() {
    if (data_) ::munmap(const_cast<char*>(data_), size_);
  }
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;

  std::string_view bytes() const { return data_ ? std::string_view(data_, size_) : std::string_view(); }

 private:
  const char* data_ = nullptr;
  size_t size_ = 0;
};

std::vector<std::string_view> SplitWhitespace(std::string_view line) {
  std::vector<std::string_view> tokens;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    const size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
    if (i > start) tokens.push_back(line.substr(start, i - start));
  }
  return tokens;
}

Header ParseHeader(const std::string& path, std::string_view bytes) {
  Header header;
  bool have_format = false;
  size_t pos = 0;
  for (int line_number = 1;; ++line_number) {
    const size_t end = bytes.find('\n', pos);
    if (end == std::string_view::npos) {
      throw InputError(path + ": PLY header has no end_header line (truncated or not a PLY file)");
    }
    std::string_view line = bytes.substr(pos, end - pos);
    pos = end + 1;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    const std::string where = path + ":" + std::to_string(line_number);
    if (line_number == 1) {
      if (line != "ply") throw InputError(path + ": not a PLY file (first line is not 'ply')");
      continue;
    }
    const std::vector<std::string_view> tokens = SplitWhitespace(line);
    if (tokens.empty()) continue;
    const std::string_view keyword = tokens[0];
    if (keyword == "comment") {
      header.comments.emplace_back(line.size() > 8 ? line.substr(8) : std::string_view());
    } else if (keyword == "obj_info") {
      continue;
    } else if (keyword == "format") {
      if (tokens.size() != 3) throw InputError(where + ": expected 'format <encoding> 1.0'");
      if (tokens[1] == "ascii") {
        header.format = Format::kAscii;
      } else if (tokens[1] == "binary_little_endian") {
        header.format = Format::kBinaryLittleEndian;
      } else if (tokens[1] == "binary_big_endian") {
        header.format = Format::kBinaryBigEndian;
      } else {
        throw InputError(where + ": unknown PLY format '" + std::string(tokens[1]) + "'");
      }
      have_format = true;
    } else if (keyword == "element") {
      Element element;
      if (tokens.size() != 3) throw InputError(where + ": expected 'element <name> <count>'");
      element.name = tokens[1];
      const auto [ptr, ec] =
          std::from_chars(tokens[2].data(), tokens[2].data() + tokens[2].size(), element.count);
      if (ec != std::errc() || ptr != tokens[2].data() + tokens[2].size()) {
        throw InputError(where + ": bad element count '" + std::string(tokens[2]) + "'");
      }
      header.elements.push_back(std::move(element));
    } else if (keyword == "property") {
      if (header.elements.empty()) throw InputError(where + ": property before any element");
      Property property;
      std::optional<ScalarType> type;
      if (tokens.size() == 5 && tokens[1] == "list") {
        property.is_list = true;
        const std::optional<ScalarType> count_type = ParseScalarType(tokens[2]);
        if (!count_type || IsFloat(*count_type)) {
          throw InputError(where + ": bad list count type '" + std::string(tokens[2]) + "'");
        }
        property.count_type = *count_type;
        type = ParseScalarType(tokens[3]);
        if (!type) throw InputError(where + ": unknown property type '" + std::string(tokens[3]) + "'");
      } else if (tokens.size() == 3) {
        type = ParseScalarType(tokens[1]);
        if (!type) throw InputError(where + ": unknown property type '" + std::string(tokens[1]) + "'");
      } else {
        throw InputError(where +
                         ": expected 'property <type> <name>' or 'property list <type> <type> <name>'");
      }
      property.type = *type;
      property.name = tokens.back();
      header.elements.back().properties.push_back(std::move(property));
    } else if (keyword == "end_header") {
      break;
    } else {
      throw InputError(where + ": unknown PLY header line '" + std::string(line) + "'");
    }
  }
  if (!have_format) throw InputError(path + ": PLY header has no format line");
  header.body_offset = pos;
  return header;
}

// Sequential access to the body, binary or ASCII tokens, with messages that
// name the element and record where the file went wrong.
class BodyReader {
 public:
  BodyReader(const std::string& path, std::string_view body, Format format)
      : path_(path),
        body_(body),
        ascii_(format == Format::kAscii),
        swap_((format == Format::kBinaryBigEndian) != (std::endian::native == std::endian::big)) {}

  bool ascii() const { return ascii_; }
  bool swap() const { return swap_; }
  size_t remaining() const { return body_.size() - pos_; }

  void Begin(const Element& element, size_t record) {
    element_ = &element;
    record_ = record;
  }

  double Read(ScalarType type) {
    if (ascii_) return ReadToken();
    const size_t size = SizeOf(type);
    if (remaining() < size) Truncated();
    const double value = LoadAsDouble(body_.data() + pos_, type, swap_);
    pos_ += size;
    return value;
  }

  // A list length: a non-negative integer.
  size_t ReadCount(ScalarType type) {
    const double n = Read(type);
    if (!std::isfinite(n) || n < 0.0 || n != std::floor(n)) Fail("bad list length " + FormatNumber(n));
    // Each item takes at least a byte, which also keeps the cast below defined.
    if (n > static_cast<double>(remaining())) Truncated();
    return static_cast<size_t>(n);
  }

  void Skip(ScalarType type, size_t n) {
    if (ascii_) {
      for (size_t i = 0; i < n; ++i) ReadToken();
      return;
    }
    const size_t size = SizeOf(type);
    if (n > remaining() / size) Truncated();
    pos_ += n * size;
  }

  // Binary only: `count` records of `record_size` bytes in one bounds check.
  const char* TakeRecords(size_t count, size_t record_size) {
    if (record_size > 0 && count > remaining() / record_size) {
      record_ = remaining() / record_size;
      Truncated();
    }
    const char* start = body_.data() + pos_;
    pos_ += count * record_size;
    return start;
  }

  // Rejects counts no file of this size could hold before anything is
  // allocated for them: every record of a non-empty element takes >= 1 byte.
  void CheckCountFits(const Element& element) {
    if (!element.properties.empty() && element.count > remaining()) {
      element_ = &element;
      record_ = 0;
      Truncated();
    }
  }

  [[noreturn]] void Fail(const std::string& what) const {
    throw InputError(path_ + ": element '" + element_->name + "' record " + std::to_string(record_) + ": " +
                     what);
  }

  static std::string FormatNumber(double v) {
    char buffer[32];
    const auto [end, ec] = std::to_chars(buffer, buffer + sizeof(buffer), v);
    return ec == std::errc() ? std::string(buffer, end) : "?";
  }

 private:
  [[noreturn]] void Truncated() const {
    throw InputError(path_ + ": truncated: element '" + element_->name + "' ends at record " +
                     std::to_string(record_) + " of " + std::to_string(element_->count));
  }

  double ReadToken() {
    const auto is_space = [](char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; };
    while (pos_ < body_.size() && is_space(body_[pos_])) ++pos_;
    const size_t start = pos_;
    while (pos_ < body_.size() && !is_space(body_[pos_])) ++pos_;
    if (pos_ == start) Truncated();
    std::string_view token = body_.substr(start, pos_ - start);
    if (token.size() > 1 && token[0] == '+') token.remove_prefix(1);
    double value = 0.0;
    const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
    if (ec != std::errc() || end != token.data() + token.size()) {
      Fail("bad number '" + std::string(token) + "'");
    }
    return value;
  }

  const std::string& path_;
  std::string_view body_;
  bool ascii_;
  bool swap_;
  size_t pos_ = 0;
  const Element* element_ = nullptr;
  size_t record_ = 0;
};

void ReadVertices(const std::string& path, BodyReader& reader, const Element& element, PlyData* data) {
  std::vector<int> slot_of(element.properties.size(), -1);
  std::array<const Property*, kNumSlots> by_slot{};
  for (size_t p = 0; p < element.properties.size(); ++p) {
    const Property& property = element.properties[p];
    const int slot = VertexSlot(property.name);
    if (slot < 0 || property.is_list) continue;
    slot_of[p] = slot;
    by_slot[slot] = &property;
  }
  const auto has_all = [&](int first) { return by_slot[first] && by_slot[first + 1] && by_slot[first + 2]; };
  if (!has_all(0)) throw InputError(path + ": vertex element lacks x, y and z properties");
  const bool has_color = has_all(kColorSlot);
  const bool has_normal = has_all(kNormalSlot);
  // A partial colour or normal set is ignored like any unknown property.
  for (int& slot : slot_of) {
    const bool is_color = slot >= kColorSlot && slot < kNormalSlot;
    if ((is_color && !has_color) || (slot >= kNormalSlot && !has_normal)) slot = -1;
  }

  reader.CheckCountFits(element);
  const size_t n = element.count;
  data->positions.resize(n);
  if (has_color) data->colors.resize(n);
  if (has_normal) data->normals.resize(n);
  const bool fixed_size = std::none_of(element.properties.begin(), element.properties.end(),
                                       [](const Property& p) { return p.is_list; });
  if (!reader.ascii() && fixed_size) {
    // The common case (every cloud we write): one bounds check, then plain
    // loads at fixed offsets, no per-value stream calls.
    std::array<size_t, kNumSlots> offset{};
    size_t record_size = 0;
    for (size_t p = 0; p < element.properties.size(); ++p) {
      if (slot_of[p] >= 0) offset[slot_of[p]] = record_size;
      record_size += SizeOf(element.properties[p].type);
    }
    const bool swap = reader.swap();
    // Three adjacent properties already in our in-memory type and byte order
    // (how we, PCL, MeshLab and CloudCompare write them) are one memcpy.
    const auto is_direct = [&](int first, ScalarType type) {
      for (int k = 0; k < 3; ++k) {
        const bool adjacent = offset[first + k] == offset[first] + k * SizeOf(type);
        if (by_slot[first + k]->type != type || !adjacent) return false;
      }
      return !swap;
    };
    const bool direct_position = is_direct(0, ScalarType::kFloat32);
    const bool direct_color = has_color && is_direct(kColorSlot, ScalarType::kUint8);
    const bool direct_normal = has_normal && is_direct(kNormalSlot, ScalarType::kFloat32);
    const auto load_float3 = [&](const char* record, int first, bool direct, float* out) {
      if (direct) {
        std::memcpy(out, record + offset[first], 3 * sizeof(float));
        return;
      }
      for (int k = 0; k < 3; ++k) {
        out[k] = static_cast<float>(LoadAsDouble(record + offset[first + k], by_slot[first + k]->type, swap));
      }
    };
    reader.Begin(element, 0);
    const char* base = reader.TakeRecords(n, record_size);
    for (size_t i = 0; i < n; ++i) {
      const char* record = base + i * record_size;
      load_float3(record, 0, direct_position, data->positions[i].data());
      if (direct_color) {
        std::memcpy(data->colors[i].data(), record + offset[kColorSlot], 3);
      } else if (has_color) {
        for (int k = 0; k < 3; ++k) {
          const ScalarType type = by_slot[kColorSlot + k]->type;
          data->colors[i][k] = ToColor(LoadAsDouble(record + offset[kColorSlot + k], type, swap), type);
        }
      }
      if (has_normal) load_float3(record, kNormalSlot, direct_normal, data->normals[i].data());
    }
    return;
  }
  const auto store = [&](size_t i, const double* v) {
    data->positions[i] =
        Eigen::Vector3f(static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2]));
    if (has_color) {
      for (int c = 0; c < 3; ++c) {
        data->colors[i][c] = ToColor(v[kColorSlot + c], by_slot[kColorSlot + c]->type);
      }
    }
    if (has_normal) {
      data->normals[i] =
          Eigen::Vector3f(static_cast<float>(v[kNormalSlot]), static_cast<float>(v[kNormalSlot + 1]),
                          static_cast<float>(v[kNormalSlot + 2]));
    }
  };

  double v[kNumSlots] = {};
  for (size_t i = 0; i < n; ++i) {
    reader.Begin(element, i);
    for (size_t p = 0; p < element.properties.size(); ++p) {
      const Property& property = element.properties[p];
      if (property.is_list) {
        reader.Skip(property.type, reader.ReadCount(property.count_type));
      } else if (slot_of[p] >= 0) {
        v[slot_of[p]] = reader.Read(property.type);
      } else {
        reader.Skip(property.type, 1);
      }
    }
    store(i, v);
  }
}

void ReadFaces(const std::string& path, BodyReader& reader, const Element& element, size_t vertex_count,
               PlyData* data) {
  const Property* indices = nullptr;
  for (const Property& property : element.properties) {
    if (property.is_list && (property.name == "vertex_indices" || property.name == "vertex_index")) {
      indices = &property;
    }
  }
  if (!indices) throw InputError(path + ": face element has no vertex_indices list");
  reader.CheckCountFits(element);
  data->faces.reserve(data->faces.size() + element.count);
  // Faces hold int indices; a vertex beyond INT_MAX could not be named anyway.
  const double max_index =
      std::min(static_cast<double>(vertex_count), static_cast<double>(std::numeric_limits<int>::max()) + 1.0);
  std::vector<int> polygon;
  for (size_t i = 0; i < element.count; ++i) {
    reader.Begin(element, i);
    for (const Property& property : element.properties) {
      if (!property.is_list) {
        reader.Skip(property.type, 1);
        continue;
      }
      const size_t n = reader.ReadCount(property.count_type);
      if (&property != indices) {
        reader.Skip(property.type, n);
        continue;
      }
      polygon.clear();
      for (size_t k = 0; k < n; ++k) {
        const double index = reader.Read(property.type);
        if (!(index >= 0.0 && index < max_index) || index != std::floor(index)) {
          reader.Fail("vertex index " + BodyReader::FormatNumber(index) + " out of range (" +
                      std::to_string(vertex_count) + " vertices)");
        }
        polygon.push_back(static_cast<int>(index));
      }
    }
    // Fans keep convex polygons (the quads scanners write) intact; lines and
    // points in a face list have no area and are dropped.
    for (size_t k = 1; k + 1 < polygon.size(); ++k) {
      data->faces.emplace_back(polygon[0], polygon[k], polygon[k + 1]);
    }
  }
}

void SkipElement(BodyReader& reader, const Element& element) {
  const bool fixed_size = std::none_of(element.properties.begin(), element.properties.end(),
                                       [](const Property& p) { return p.is_list; });
  reader.Begin(element, 0);
  if (!reader.ascii() && fixed_size) {
    size_t record_size = 0;
    for (const Property& property : element.properties) record_size += SizeOf(property.type);
    reader.TakeRecords(element.count, record_size);
    return;
  }
  reader.CheckCountFits(element);
  for (size_t i = 0; i < element.count; ++i) {
    reader.Begin(element, i);
    for (const Property& property : element.properties) {
      reader.Skip(property.type, property.is_list ? reader.ReadCount(property.count_type) : 1);
    }
  }
}

void AppendFloat(std::string* out, float value) {
  char buffer[32];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof(buffer), value);
  SIMSLAM_CHECK(ec == std::errc());
  out->append(buffer, end);
}

}  // namespace

void WritePly(const std::string& path, const PlyData& data, PlyEncoding encoding) {
  const size_t n = data.positions.size();
  const bool has_color = !data.colors.empty();
  const bool has_normal = !data.normals.empty();
  SIMSLAM_CHECK(!has_color || data.colors.size() == n);
  SIMSLAM_CHECK(!has_normal || data.normals.size() == n);
  for (const Eigen::Vector3i& face : data.faces) {
    SIMSLAM_CHECK(face.minCoeff() >= 0 && static_cast<size_t>(face.maxCoeff()) < n);
  }

  std::string out = "ply\nformat ";
  out += encoding == PlyEncoding::kAscii ? "ascii" : "binary_little_endian";
  out += " 1.0\n";
  for (const std::string& comment : data.comments) {
    // A newline would end the comment and corrupt the header; one line each.
    std::string_view rest(comment);
    do {
      const size_t newline = std::min(rest.find('\n'), rest.size());
      out += "comment ";
      out += rest.substr(0, newline);
      out += '\n';
      rest.remove_prefix(std::min(newline + 1, rest.size()));
    } while (!rest.empty());
  }
  out += "element vertex " + std::to_string(n) + "\n";
  out += "property float x\nproperty float y\nproperty float z\n";
  if (has_color) out += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  if (has_normal) out += "property float nx\nproperty float ny\nproperty float nz\n";
  if (!data.faces.empty()) {
    out += "element face " + std::to_string(data.faces.size()) + "\n";
    out += "property list uchar int vertex_indices\n";
  }
  out += "end_header\n";

  if (encoding == PlyEncoding::kAscii) {
    for (size_t i = 0; i < n; ++i) {
      for (int k = 0; k < 3; ++k) {
        if (k > 0) out += ' ';
        AppendFloat(&out, data.positions[i][k]);
      }
      if (has_color) {
        for (int k = 0; k < 3; ++k) out += ' ' + std::to_string(data.colors[i][k]);
      }
      if (has_normal) {
        for (int k = 0; k < 3; ++k) {
          out += ' ';
          AppendFloat(&out, data.normals[i][k]);
        }
      }
      out += '\n';
    }
    for (const Eigen::Vector3i& face : data.faces) {
      out += "3 " + std::to_string(face[0]) + " " + std::to_string(face[1]) + " " + std::to_string(face[2]) +
             "\n";
    }
  } else {
    const size_t record_size = 12 + (has_color ? 3 : 0) + (has_normal ? 12 : 0);
    constexpr size_t kFaceRecordSize = 1 + 3 * sizeof(int32_t);
    size_t pos = out.size();
    out.resize(pos + n * record_size + data.faces.size() * kFaceRecordSize);
    char* p = out.data() + pos;
    for (size_t i = 0; i < n; ++i) {
      for (int k = 0; k < 3; ++k, p += 4) StoreLittleEndian(p, data.positions[i][k]);
      if (has_color) {
        std::memcpy(p, data.colors[i].data(), 3);
        p += 3;
      }
      if (has_normal) {
        for (int k = 0; k < 3; ++k, p += 4) StoreLittleEndian(p, data.normals[i][k]);
      }
    }
    for (const Eigen::Vector3i& face : data.faces) {
      *p++ = 3;
      for (int k = 0; k < 3; ++k, p += 4) StoreLittleEndian(p, static_cast<int32_t>(face[k]));
    }
    pos = static_cast<size_t>(p - out.data());
    SIMSLAM_CHECK(pos == out.size());
  }
  WriteFileAtomic(path, out);
}

PlyData ReadPly(const std::string& path) {
  const MappedFile file(path);
  const std::string_view bytes = file.bytes();
  const Header header = ParseHeader(path, bytes);
  PlyData data;
  data.comments = header.comments;
  size_t vertex_count = 0;
  bool have_vertices = false;
  for (const Element& element : header.elements) {
    if (element.name == "vertex") {
      if (have_vertices) throw InputError(path + ": more than one vertex element");
      have_vertices = true;
      vertex_count = element.count;
    }
  }
  if (!have_vertices) throw InputError(path + ": no vertex element");

  BodyReader reader(path, std::string_view(bytes).substr(header.body_offset), header.format);
  bool faces_read = false;
  for (const Element& element : header.elements) {
    if (element.name == "vertex") {
      ReadVertices(path, reader, element, &data);
    } else if (element.name == "face" && !faces_read) {
      ReadFaces(path, reader, element, vertex_count, &data);
      faces_read = true;
    } else {
      SkipElement(reader, element);
    }
  }
  return data;
}

void CheckPlyStructure(const std::string& path) {
  const MappedFile file(path);
  const std::string_view bytes = file.bytes();
  const Header header = ParseHeader(path, bytes);
  BodyReader reader(path, bytes.substr(header.body_offset), header.format);
  for (const Element& element : header.elements) {
    // Records without properties take no bytes, so no file size bounds them.
    if (element.properties.empty() && element.count > 0) {
      throw InputError(path + ": element '" + element.name + "' has " + std::to_string(element.count) +
                       " records but no properties");
    }
    SkipElement(reader, element);
  }
}

}  // namespace simslam
