// libFuzzer target: ConfigNode, the YAML access every config parser goes
// through: parse, walk every node, convert each scalar to each supported type.
#include "fuzz_support.h"
#include "simslam/core/config.h"

namespace {

void Walk(const simslam::ConfigNode& node, int depth) {
  using simslam::fuzz::ExpectReadOrInputError;
  // Aliases make YAML a graph; a bounded depth keeps a "billion laughs" input finite.
  if (depth > 32) return;
  if (node.IsMap()) {
    for (const std::string& key : node.Keys()) Walk(node[key], depth + 1);
    ExpectReadOrInputError([&] { node.ExpectKeys({"width", "height", "fx"}); });
    return;
  }
  if (node.IsSequence()) {
    for (size_t i = 0; i < node.size() && i < 64; ++i) Walk(node[i], depth + 1);
  }
  ExpectReadOrInputError([&] { node.As<double>(); });
  ExpectReadOrInputError([&] { node.As<float>(); });
  ExpectReadOrInputError([&] { node.As<int>(); });
  ExpectReadOrInputError([&] { node.As<int64_t>(); });
  ExpectReadOrInputError([&] { node.As<uint64_t>(); });
  ExpectReadOrInputError([&] { node.As<bool>(); });
  ExpectReadOrInputError([&] { node.As<std::string>(); });
  ExpectReadOrInputError([&] { node.As<std::vector<double>>(); });
  ExpectReadOrInputError([&] { node.As<Eigen::Vector3d>(); });
  ExpectReadOrInputError([&] { node.ResolvePath("x"); });
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace simslam;
  fuzz::ExpectReadOrInputError([&] {
    const ConfigNode root = ConfigNode::LoadString(std::string(fuzz::AsText(data, size)), "fuzz.yaml");
    Walk(root, 0);
  });
  return 0;
}
