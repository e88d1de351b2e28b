// The suite's dataset cache: a generated dataset is kept in a folder named by
// a hash of what determines its bytes (the generate config file's bytes, the
// seed, the frame count and simslam's version), so an unchanged spec is
// generated once and any change to one of them generates a new one.
#pragma once

#include <string>
#include <string_view>

#include "simslam/suite/suite_config.h"

namespace simslam {

// "<config stem>-s<seed>-f<frames>-<16 hex digits>"; the hash covers the
// config file's bytes, seed, frames and `version`. InputError if the config
// cannot be read. (Files the config names, such as a mesh, are not hashed:
// docs/suite.md says to change the config or the seed when they change.)
std::string DatasetCacheKey(const DatasetSpec& spec, std::string_view version);

// The folder of a cached dataset and the temporary folder it is generated
// into (renamed onto the first when generation succeeded, so a folder with
// the key's name is always complete).
std::string CachedDatasetDir(const std::string& cache_dir, const std::string& key);
std::string PendingDatasetDir(const std::string& cache_dir, const std::string& key);

// Whether the dataset of `key` is in the cache (complete).
bool IsCached(const std::string& cache_dir, const std::string& key);

}  // namespace simslam
