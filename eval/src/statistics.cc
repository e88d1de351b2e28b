// Summary statistics (see statistics.h).
#include "simslam/eval/statistics.h"

#include <algorithm>
#include <cmath>

namespace simslam {

ErrorStatistics ComputeErrorStatistics(std::vector<double> values) {
  ErrorStatistics stats;
  stats.n = values.size();
  if (values.empty()) return stats;
  // Long double sums: a million squared errors of mixed magnitude lose digits in double.
  long double sum = 0.0L;
  long double sum_sq = 0.0L;
  stats.min = values.front();
  stats.max = values.front();
  for (const double v : values) {
    sum += v;
    sum_sq += static_cast<long double>(v) * v;
    stats.min = std::min(stats.min, v);
    stats.max = std::max(stats.max, v);
  }
  const long double n = static_cast<long double>(values.size());
  stats.mean = static_cast<double>(sum / n);
  stats.rmse = static_cast<double>(std::sqrt(sum_sq / n));
  long double var = 0.0L;
  for (const double v : values) var += (v - sum / n) * (v - sum / n);
  stats.std = static_cast<double>(std::sqrt(var / n));

  const size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid), values.end());
  stats.median = values[mid];
  if (values.size() % 2 == 0) {
    const double lower = *std::max_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid));
    stats.median = 0.5 * (lower + stats.median);
  }
  return stats;
}

nlohmann::json ErrorStatisticsToJson(const ErrorStatistics& stats, double scale) {
  return {{"rmse", stats.rmse * scale},
          {"mean", stats.mean * scale},
          {"median", stats.median * scale},
          {"std", stats.std * scale},
          {"min", stats.min * scale},
          {"max", stats.max * scale},
          {"n", stats.n}};
}

}  // namespace simslam
