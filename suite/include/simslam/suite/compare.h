// What a scenario's numbers mean: statistics over repeated runs, the
// threshold and baseline checks of one metric, and the baseline file
// (`--save-baseline` / `--baseline`, docs/suite.md).
#pragma once

#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "simslam/suite/suite_config.h"

namespace simslam {

// Outcomes from best to worst; a scenario takes the worst of its metrics.
enum class Outcome { kPass, kImproved, kRegressed, kFailed, kFailedToRun };
// "pass", "improved", "regressed", "failed" (a threshold), "failed-to-run".
const char* OutcomeName(Outcome outcome);
bool IsFailure(Outcome outcome);  // regressed, failed, failed-to-run

// Mean and spread of one metric over a scenario's runs.
struct Stat {
  double mean = 0.0;
  double std = 0.0;  // population deviation (÷ n), 0 for one run
  double min = 0.0, max = 0.0;
  int n = 0;
};
Stat Summarize(const std::vector<double>& values);  // values non-empty

// Every number of a metrics.json document by dotted path ("ate.rmse",
// "kitti.t_err_percent"); booleans, strings, nulls and arrays are skipped.
std::map<std::string, double> FlattenNumbers(const nlohmann::json& document);

struct MetricVerdict {
  Outcome outcome = Outcome::kPass;
  std::optional<double> baseline;  // the baseline's mean, when there is one
  double allowed = 0.0;            // max(abs, rel * |baseline|)
  std::string message;             // why it is not a pass; empty for a pass
};
// The threshold check first (a value beyond min/max is kFailed), then the
// baseline: worse by more than `allowed` is kRegressed, better by more is
// kImproved.
MetricVerdict CheckMetric(const MetricCheck& check, double value, std::optional<double> baseline);

// Baseline file: per scenario, every number its metrics.json held (the mean
// over its runs) and wall_s.
struct Baseline {
  std::string suite;
  std::string version;  // simslam's, when it was recorded
  std::map<std::string, std::map<std::string, Stat>> scenarios;
};
// InputError "file: what is wrong" for an unreadable or malformed file.
Baseline LoadBaseline(const std::string& path);
void SaveBaseline(const Baseline& baseline, const std::string& path);  // atomic

}  // namespace simslam
