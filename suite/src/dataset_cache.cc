// The suite's dataset cache keys and folders (dataset_cache.h).
#include "simslam/suite/dataset_cache.h"

#include <unistd.h>

#include <filesystem>

#include "simslam/core/fs.h"
#include "simslam/core/hash.h"

namespace simslam {

std::string DatasetCacheKey(const DatasetSpec& spec, std::string_view version) {
  const std::string bytes = ReadFileBytes(spec.config_path);
  // Fields are length-prefixed so that no two different specs hash the same text.
  uint64_t hash = kFnvOffset;
  auto add = [&hash](std::string_view field) {
    const uint64_t size = field.size();
    hash = Fnv1a64(&size, sizeof size, hash);
    hash = Fnv1a64(field.data(), field.size(), hash);
  };
  add("simslam-suite-dataset/1");
  add(bytes);
  add(std::to_string(spec.seed));
  add(std::to_string(spec.frames));
  add(version);
  const std::string stem = std::filesystem::path(spec.config_path).stem().string();
  return stem + "-s" + std::to_string(spec.seed) + "-f" + std::to_string(spec.frames) + "-" + HexDigest(hash);
}

std::string CachedDatasetDir(const std::string& cache_dir, const std::string& key) {
  return (std::filesystem::path(cache_dir) / key).string();
}

std::string PendingDatasetDir(const std::string& cache_dir, const std::string& key) {
  return (std::filesystem::path(cache_dir) / (".pending-" + key + "-" + std::to_string(getpid()))).string();
}

bool IsCached(const std::string& cache_dir, const std::string& key) {
  return std::filesystem::is_directory(CachedDatasetDir(cache_dir, key));
}

}  // namespace simslam
