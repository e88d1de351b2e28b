// Config helpers shared by the generate and explore parsers: IsValid's
// failure helper, checked reads of finite numbers, and an options struct's
// IsValid message mapped back onto the key it names, so the error carries
// that key's line.
#pragma once

#include <cmath>
#include <string>

#include "simslam/core/config.h"

namespace simslam::config_checks {

// For IsValid implementations: sets *why (when given) and returns false.
inline bool Fail(std::string* why, const std::string& message) {
  if (why) *why = message;
  return false;
}

inline double Number(const ConfigNode& node, const std::string& key, double fallback) {
  const double value = node.Get<double>(key, fallback);
  if (!std::isfinite(value)) node[key].Fail("must be finite");
  return value;
}

template <typename Options>
void Validate(const ConfigNode& node, const Options& options) {
  std::string why;
  if (options.IsValid(&why)) return;
  const size_t colon = why.find(": ");
  const std::string field = why.substr(0, colon);
  if (colon != std::string::npos && node.Has(field)) node[field].Fail(why.substr(colon + 2));
  node.Fail(why);
}

}  // namespace simslam::config_checks
