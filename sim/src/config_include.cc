// Config sections named by file (see config_include.h).
#include "config_include.h"

#include <algorithm>
#include <filesystem>

#include "simslam/core/error.h"
#include "simslam/core/fs.h"

namespace simslam::config_include {

bool NamesFile(const ConfigNode& root, const std::string& key) {
  const ConfigNode node = root[key];
  return root.Has(key) && !node.IsNull() && !node.IsMap() && !node.IsSequence();
}

std::string ResolveSectionFile(const ConfigNode& root, const std::string& key) {
  const ConfigNode node = root[key];
  const std::string name = node.As<std::string>();
  std::error_code ec;
  const std::string beside = node.ResolvePath(name);
  if (std::filesystem::is_regular_file(beside, ec)) return beside;
  if (std::filesystem::path(name).is_relative() && std::filesystem::is_regular_file(name, ec)) return name;
  node.Fail("no such file '" + name + "' (looked beside the config, " + beside +
            ", and in the working folder); give a " + key + " map or a YAML file with a top-level '" + key +
            ":'");
}

ConfigNode Section(const ConfigNode& root, const std::string& key, std::string* file_text) {
  if (!NamesFile(root, key)) return root[key];
  const std::string path = ResolveSectionFile(root, key);
  const ConfigNode file = ConfigNode::LoadFile(path);
  if (!file.IsMap() || !file.Has(key)) {
    root[key].Fail("'" + path + "' has no top-level '" + key + ":' map (as configs/" + key + "s/*.yaml do)");
  }
  file.ExpectKeys({key});
  if (!file[key].IsMap()) file[key].Fail("expected a map (a named " + key + " file cannot name another)");
  if (file_text) *file_text = ReadFileBytes(path);
  return file[key];
}

std::string WithNamedFiles(const std::string& text, const ConfigNode& root,
                           std::initializer_list<const char*> keys) {
  std::string out = text;
  for (const char* key : keys) {
    if (!NamesFile(root, key)) continue;
    const std::string path = ResolveSectionFile(root, key);
    if (!out.empty() && out.back() != '\n') out += '\n';
    out += "# " + std::string(key) + ": " + path + " reads:\n";
    const std::string bytes = ReadFileBytes(path);
    size_t begin = 0;
    while (begin < bytes.size()) {
      const size_t end = std::min(bytes.find('\n', begin), bytes.size());
      out += "#| " + bytes.substr(begin, end - begin) + "\n";
      begin = end + 1;
    }
  }
  return out;
}

}  // namespace simslam::config_include
