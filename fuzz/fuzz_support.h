// Shared by the libFuzzer targets: the readers take paths, so each input is
// written to a per-process scratch file first; InputError is the readers'
// expected answer to bad bytes, anything else escaping is a finding.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include "simslam/core/error.h"

namespace simslam::fuzz {

// A scratch folder of this process, made once (tmpfs when there is one).
inline const std::filesystem::path& ScratchDir() {
  static const std::filesystem::path dir = [] {
    const std::filesystem::path base =
        std::filesystem::exists("/dev/shm") ? "/dev/shm" : std::filesystem::temp_directory_path();
    std::filesystem::path d = base / ("simslam_fuzz_" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

// Writes `bytes` to ScratchDir()/name and returns the path.
inline std::string WriteScratch(const std::string& name, std::string_view bytes) {
  const std::filesystem::path path = ScratchDir() / name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return path.string();
}

inline std::string_view AsText(const uint8_t* data, size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

// Runs `read`; a clean InputError is a correct rejection.
template <typename F>
void ExpectReadOrInputError(F&& read) {
  try {
    read();
  } catch (const InputError&) {
  }
}

}  // namespace simslam::fuzz
