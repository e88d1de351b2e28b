// A config's `scene:` or `trajectory:` may name a YAML file instead of
// repeating it inline (`scene: configs/scenes/large_apartment.yaml`): the
// file's own top-level key of that name is the section. Shared by the
// generate and explore parsers and BuildScene.
#pragma once

#include <initializer_list>
#include <string>

#include "simslam/core/config.h"

namespace simslam::config_include {

// True when root[key] is a file name rather than an inline map.
bool NamesFile(const ConfigNode& root, const std::string& key);

// The file root[key] names: relative to the config's folder, else (for the
// shipped `configs/...` paths) to the working folder. InputError at the key's
// line when neither exists.
std::string ResolveSectionFile(const ConfigNode& root, const std::string& key);

// The section's map: root[key] when inline, else the named file's `key`
// (errors then point into that file). `file_text`, when given, gets the
// bytes of the file the section came from (the config's own when inline).
ConfigNode Section(const ConfigNode& root, const std::string& key, std::string* file_text = nullptr);

// `text` with each named file's bytes appended as YAML comments, so the
// dataset hash and the manifest cover every byte that decides the output
// while the config's own lines keep their numbers.
std::string WithNamedFiles(const std::string& text, const ConfigNode& root,
                           std::initializer_list<const char*> keys);

}  // namespace simslam::config_include
