// 64-bit FNV-1a content hashes: scene and mesh fingerprints for determinism
// checks (not cryptographic).
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

namespace simslam {

inline constexpr uint64_t kFnvOffset = 0xcbf29ce484222325ull;

inline uint64_t Fnv1a64(const void* data, size_t size, uint64_t hash = kFnvOffset) {
  const auto* bytes = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < size; ++i) {
    hash ^= bytes[i];
    hash *= 0x100000001b3ull;
  }
  return hash;
}

template <typename T>
uint64_t HashVector(const std::vector<T>& values, uint64_t hash = kFnvOffset) {
  return Fnv1a64(values.data(), values.size() * sizeof(T), hash);
}

inline std::string HexDigest(uint64_t hash) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(hash));
  return buf;
}

}  // namespace simslam
