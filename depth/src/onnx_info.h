// What cv::dnn does not tell: an ONNX model's declared graph inputs (names
// and shapes) and its metadata_props, read from the protobuf directly.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace simslam {

struct OnnxInput {
  std::string name;
  std::vector<int64_t> dims;  // -1 = symbolic (dynamic) dimension
};

struct OnnxInfo {
  std::vector<OnnxInput> inputs;  // graph inputs that are not initializers
  std::map<std::string, std::string> metadata;
};

// InputError "PATH: ..." when the bytes are not a well-formed ONNX model.
OnnxInfo ParseOnnxInfo(const std::string& bytes, const std::string& path);

}  // namespace simslam
