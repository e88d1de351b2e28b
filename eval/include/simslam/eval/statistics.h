// Summary statistics of a list of errors, the one shape every metric reports.
#pragma once

#include <cstddef>
#include <nlohmann/json.hpp>
#include <vector>

namespace simslam {

struct ErrorStatistics {
  double rmse = 0.0;
  double mean = 0.0;
  double median = 0.0;  // mean of the two middle values for an even count
  double std = 0.0;     // population standard deviation (divides by n), as evo
  double min = 0.0;
  double max = 0.0;
  size_t n = 0;  // number of values; all fields are 0 when n == 0
};

// Statistics of `values` (copied: the median needs a partial sort).
ErrorStatistics ComputeErrorStatistics(std::vector<double> values);

// {"rmse", "mean", "median", "std", "min", "max", "n"}, each value times
// `scale` (n excepted): degrees from radians, percent from fractions.
nlohmann::json ErrorStatisticsToJson(const ErrorStatistics& stats, double scale = 1.0);

}  // namespace simslam
