// The JSON schema of `simslam eval`: keys, units and the schema version.
#include "simslam/eval/report_json.h"

#include <gtest/gtest.h>

#include <numbers>

namespace simslam {
namespace {

constexpr double kExact = 1e-12;

TEST(ReportJsonTest, TrajectoryKeysAndDegrees) {
  TrajectoryEvalResult result;
  result.matched = 42;
  result.alignment.type = AlignmentType::kSim3;
  result.alignment.S_gt_est = Sim3d(2.0, SE3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(1, 2, 3)));
  result.rpe_rot = ComputeErrorStatistics({std::numbers::pi / 180.0});
  result.kitti_overall.t_err = 0.02;
  const nlohmann::json json = TrajectoryResultToJson(result, TrajectoryEvalOptions{});
  EXPECT_EQ(json["schema"], "simslam.eval/2");
  for (const char* key :
       {"ate", "rpe_trans", "rpe_rot_deg", "matched", "alignment", "e_trans", "e_rot_deg_per_m", "kitti"}) {
    EXPECT_TRUE(json.contains(key)) << key;
  }
  for (const char* key : {"rmse", "mean", "median", "std", "min", "max", "n"})
    EXPECT_TRUE(json["ate"].contains(key)) << key;
  EXPECT_EQ(json["matched"], 42);
  EXPECT_EQ(json["alignment"]["type"], "sim3");
  EXPECT_EQ(json["alignment"]["scale"], 2.0);
  EXPECT_EQ(json["alignment"]["t"][2], 3.0);
  EXPECT_EQ(json["alignment"]["R"][1][1], 1.0);
  EXPECT_NEAR(json["rpe_rot_deg"]["max"].get<double>(), 1.0, kExact);
  EXPECT_NEAR(json["kitti"]["t_err_percent"].get<double>(), 2.0, kExact);
}

TEST(ReportJsonTest, MapWithoutFloorResultIsNull) {
  MapEvalResult result;
  result.ame_nn = ComputeErrorStatistics({0.5});
  const nlohmann::json json = MapResultToJson(result, MapEvalOptions{});
  EXPECT_EQ(json["schema"], "simslam.eval/2");
  EXPECT_EQ(json["ame_nn"]["rmse"], 0.5);
  EXPECT_TRUE(json["ame_nn_no_floor"].is_null());
}

TEST(ReportJsonTest, ViewNamesTheRmeFormAndTheFourPicks) {
  ViewMetricResult result;
  result.never_seen = 3;
  result.all.ame = 0.25;
  const nlohmann::json json = ViewResultToJson(result, ViewMetricOptions{});
  EXPECT_EQ(json["schema"], "simslam.eval/2");
  EXPECT_EQ(json["rme_form"], "estimated_orientation");
  EXPECT_EQ(json["never_seen"], 3);
  for (const char* pick : {"first", "last", "closest", "all"})
    EXPECT_TRUE(json[pick].contains("rme_literal")) << pick;
  EXPECT_EQ(json["all"]["ame"], 0.25);
}

}  // namespace
}  // namespace simslam
