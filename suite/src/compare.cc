// Statistics, metric checks and baseline files (compare.h).
#include "simslam/suite/compare.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "simslam/core/error.h"
#include "simslam/core/fs.h"

namespace simslam {
namespace {

constexpr const char* kBaselineSchema = "simslam.suite-baseline/1";

void Flatten(const nlohmann::json& j, const std::string& prefix, std::map<std::string, double>* out) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) {
      Flatten(it.value(), prefix.empty() ? it.key() : prefix + "." + it.key(), out);
    }
  } else if (j.is_number() && !prefix.empty()) {
    const double v = j.get<double>();
    if (std::isfinite(v)) (*out)[prefix] = v;
  }
}

std::string Format(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

}  // namespace

const char* OutcomeName(Outcome outcome) {
  switch (outcome) {
    case Outcome::kPass:
      return "pass";
    case Outcome::kImproved:
      return "improved";
    case Outcome::kRegressed:
      return "regressed";
    case Outcome::kFailed:
      return "failed";
    case Outcome::kFailedToRun:
      return "failed-to-run";
  }
  return "?";
}

bool IsFailure(Outcome outcome) {
  return outcome == Outcome::kRegressed || outcome == Outcome::kFailed || outcome == Outcome::kFailedToRun;
}

Stat Summarize(const std::vector<double>& values) {
  SIMSLAM_CHECK(!values.empty());
  Stat s;
  s.n = static_cast<int>(values.size());
  s.min = *std::min_element(values.begin(), values.end());
  s.max = *std::max_element(values.begin(), values.end());
  double sum = 0.0;
  for (double v : values) sum += v;
  s.mean = sum / s.n;
  double sq = 0.0;
  for (double v : values) sq += (v - s.mean) * (v - s.mean);
  s.std = std::sqrt(sq / s.n);
  return s;
}

std::map<std::string, double> FlattenNumbers(const nlohmann::json& document) {
  std::map<std::string, double> out;
  Flatten(document, "", &out);
  return out;
}

MetricVerdict CheckMetric(const MetricCheck& check, double value, std::optional<double> baseline) {
  MetricVerdict v;
  v.baseline = baseline;
  if (check.max && value > *check.max) {
    v.outcome = Outcome::kFailed;
    v.message = check.key + " = " + Format(value) + " is above its maximum " + Format(*check.max);
    return v;
  }
  if (check.min && value < *check.min) {
    v.outcome = Outcome::kFailed;
    v.message = check.key + " = " + Format(value) + " is below its minimum " + Format(*check.min);
    return v;
  }
  if (!baseline) return v;
  v.allowed = std::max(check.tolerance.abs, check.tolerance.rel * std::abs(*baseline));
  const double worse = check.better == Better::kLower ? value - *baseline : *baseline - value;
  const std::string change = check.key + " = " + Format(value) + " against the baseline's " +
                             Format(*baseline) + " (tolerance " + Format(v.allowed) + ", " +
                             (check.better == Better::kLower ? "lower" : "higher") + " is better)";
  if (worse > v.allowed) {
    v.outcome = Outcome::kRegressed;
    v.message = "regressed: " + change;
  } else if (-worse > v.allowed) {
    v.outcome = Outcome::kImproved;
    v.message = "improved: " + change;
  }
  return v;
}

Baseline LoadBaseline(const std::string& path) {
  const std::string bytes = ReadFileBytes(path);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(bytes);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path + ": not a JSON baseline: " + e.what());
  }
  if (!j.is_object() || j.value("schema", "") != kBaselineSchema || !j.contains("scenarios") ||
      !j["scenarios"].is_object()) {
    throw InputError(path + ": not a simslam suite baseline (expected \"schema\": \"" + kBaselineSchema +
                     "\"; write one with --save-baseline)");
  }
  Baseline b;
  b.suite = j.value("suite", "");
  b.version = j.value("simslam_version", "");
  for (auto s = j["scenarios"].begin(); s != j["scenarios"].end(); ++s) {
    if (!s.value().is_object()) throw InputError(path + ": scenarios." + s.key() + ": expected an object");
    for (auto m = s.value().begin(); m != s.value().end(); ++m) {
      const nlohmann::json& stat = m.value();
      if (!stat.is_object() || !stat.contains("mean") || !stat["mean"].is_number()) {
        throw InputError(path + ": scenarios." + s.key() + "." + m.key() +
                         ": expected {\"mean\": number, ...}");
      }
      Stat st;
      st.mean = stat["mean"].get<double>();
      st.std = stat.value("std", 0.0);
      st.min = stat.value("min", st.mean);
      st.max = stat.value("max", st.mean);
      st.n = stat.value("n", 1);
      b.scenarios[s.key()][m.key()] = st;
    }
  }
  return b;
}

void SaveBaseline(const Baseline& baseline, const std::string& path) {
  // One line per metric: a baseline is committed and reviewed in diffs.
  std::string out = "{\n \"schema\": \"" + std::string(kBaselineSchema) +
                    "\",\n \"suite\": " + nlohmann::json(baseline.suite).dump() +
                    ",\n \"simslam_version\": " + nlohmann::json(baseline.version).dump() +
                    ",\n \"scenarios\": {";
  bool first_scenario = true;
  for (const auto& [name, metrics] : baseline.scenarios) {
    out += std::string(first_scenario ? "" : ",") + "\n  " + nlohmann::json(name).dump() + ": {";
    first_scenario = false;
    bool first_metric = true;
    for (const auto& [key, st] : metrics) {
      nlohmann::ordered_json m = {
          {"mean", st.mean}, {"std", st.std}, {"min", st.min}, {"max", st.max}, {"n", st.n}};
      out += std::string(first_metric ? "" : ",") + "\n   " + nlohmann::json(key).dump() + ": " + m.dump();
      first_metric = false;
    }
    out += "\n  }";
  }
  out += "\n }\n}\n";
  WriteFileAtomic(path, out);
}

}  // namespace simslam
