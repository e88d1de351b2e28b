// A minimal protobuf wire-format walker over the few ONNX messages that hold
// the graph inputs and the metadata (onnx.proto: ModelProto, GraphProto,
// ValueInfoProto, TypeProto, TensorShapeProto, StringStringEntryProto).
#include "onnx_info.h"

#include <set>
#include <string_view>

#include "simslam/core/error.h"

namespace simslam {
namespace {

// onnx.proto field numbers.
constexpr uint32_t kModelGraph = 7;
constexpr uint32_t kModelMetadata = 14;
constexpr uint32_t kGraphInitializer = 5;
constexpr uint32_t kGraphInput = 11;
constexpr uint32_t kTensorName = 8;
constexpr uint32_t kValueInfoName = 1;
constexpr uint32_t kValueInfoType = 2;
constexpr uint32_t kTypeTensor = 1;
constexpr uint32_t kTensorTypeShape = 2;
constexpr uint32_t kShapeDim = 1;
constexpr uint32_t kDimValue = 1;
constexpr uint32_t kEntryKey = 1;
constexpr uint32_t kEntryValue = 2;

struct Field {
  uint32_t number = 0;
  uint64_t varint = 0;     // wire type 0
  std::string_view bytes;  // wire type 2
};

// Walks one message's fields; any malformation throws the same one line.
class Reader {
 public:
  Reader(std::string_view data, const std::string& path) : data_(data), path_(path) {}

  bool Next(Field* field) {
    if (pos_ >= data_.size()) return false;
    const uint64_t key = Varint();
    field->number = static_cast<uint32_t>(key >> 3);
    switch (key & 7) {
      case 0:
        field->varint = Varint();
        break;
      case 1:
        Skip(8);
        break;
      case 2: {
        const uint64_t n = Varint();
        if (n > data_.size() - pos_) Fail();
        field->bytes = data_.substr(pos_, n);
        pos_ += n;
        break;
      }
      case 5:
        Skip(4);
        break;
      default:  // groups (3, 4) are not used by ONNX; anything else is not protobuf
        Fail();
    }
    return true;
  }

 private:
  uint64_t Varint() {
    uint64_t value = 0;
    for (int shift = 0; shift < 64; shift += 7) {
      if (pos_ >= data_.size()) Fail();
      const auto byte = static_cast<uint8_t>(data_[pos_++]);
      value |= static_cast<uint64_t>(byte & 0x7f) << shift;
      if (!(byte & 0x80)) return value;
    }
    Fail();
  }
  void Skip(size_t n) {
    if (n > data_.size() - pos_) Fail();
    pos_ += n;
  }
  [[noreturn]] void Fail() const { throw InputError(path_ + ": not an ONNX model (corrupt or truncated)"); }

  std::string_view data_;
  size_t pos_ = 0;
  const std::string& path_;
};

std::vector<int64_t> ParseShape(std::string_view type, const std::string& path) {
  std::vector<int64_t> dims;
  Field f;
  for (Reader t(type, path); t.Next(&f);) {
    if (f.number != kTypeTensor) continue;
    for (Reader tensor(f.bytes, path); tensor.Next(&f);) {
      if (f.number != kTensorTypeShape) continue;
      for (Reader shape(f.bytes, path); shape.Next(&f);) {
        if (f.number != kShapeDim) continue;
        int64_t value = -1;  // a dim_param (named, dynamic) or no value at all
        for (Reader dim(f.bytes, path); dim.Next(&f);) {
          if (f.number == kDimValue) value = static_cast<int64_t>(f.varint);
        }
        dims.push_back(value);
      }
    }
  }
  return dims;
}

}  // namespace

OnnxInfo ParseOnnxInfo(const std::string& bytes, const std::string& path) {
  OnnxInfo info;
  bool have_graph = false;
  Field f;
  for (Reader model(bytes, path); model.Next(&f);) {
    if (f.number == kModelMetadata) {
      std::string key, value;
      for (Reader entry(f.bytes, path); entry.Next(&f);) {
        if (f.number == kEntryKey) key = f.bytes;
        if (f.number == kEntryValue) value = f.bytes;
      }
      info.metadata[key] = value;
    } else if (f.number == kModelGraph) {
      have_graph = true;
      // Old exporters list the weights among the inputs too; only inputs
      // without an initializer are fed by the caller.
      std::set<std::string> initializers;
      std::vector<OnnxInput> inputs;
      for (Reader graph(f.bytes, path); graph.Next(&f);) {
        if (f.number == kGraphInitializer) {
          Field g;
          for (Reader tensor(f.bytes, path); tensor.Next(&g);) {
            if (g.number == kTensorName) initializers.insert(std::string(g.bytes));
          }
        } else if (f.number == kGraphInput) {
          OnnxInput input;
          Field g;
          for (Reader value_info(f.bytes, path); value_info.Next(&g);) {
            if (g.number == kValueInfoName) input.name = g.bytes;
            if (g.number == kValueInfoType) input.dims = ParseShape(g.bytes, path);
          }
          inputs.push_back(std::move(input));
        }
      }
      for (OnnxInput& input : inputs) {
        if (!initializers.count(input.name)) info.inputs.push_back(std::move(input));
      }
    }
  }
  if (!have_graph) throw InputError(path + ": not an ONNX model (no graph)");
  return info;
}

}  // namespace simslam
