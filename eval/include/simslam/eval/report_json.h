// The JSON documents `simslam eval` writes (schema "simslam.eval/2",
// documented in docs/eval.md): one builder per result kind.
#pragma once

#include <nlohmann/json.hpp>

#include "simslam/eval/depth_metric.h"
#include "simslam/eval/maomaps_metric.h"
#include "simslam/eval/map_metric.h"
#include "simslam/eval/trajectory.h"
#include "simslam/eval/view_metric.h"

namespace simslam {

// Bumped on any change a reader of the JSON would notice.
inline constexpr const char* kEvalJsonSchema = "simslam.eval/2";

// Angles in degrees, KITTI t_err in percent, everything else SI.
nlohmann::json TrajectoryResultToJson(const TrajectoryEvalResult& result,
                                      const TrajectoryEvalOptions& options);
nlohmann::json MapResultToJson(const MapEvalResult& result, const MapEvalOptions& options);
nlohmann::json DepthResultToJson(const DepthEvalResult& result, const DepthEvalOptions& options);
nlohmann::json ViewResultToJson(const ViewMetricResult& result, const ViewMetricOptions& options);
nlohmann::json MaoMapsResultToJson(const MaoMapsResult& result, const MaoMapsOptions& options);

}  // namespace simslam
