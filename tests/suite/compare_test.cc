// Metric checks against thresholds and baselines (known answers at and just
// past the tolerance), statistics over runs, flattening of metrics.json and
// the baseline file's round trip.
#include "simslam/suite/compare.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "test_support.h"

namespace simslam {
namespace {

using ::testing::HasSubstr;

MetricCheck Lower(double abs, double rel) {
  MetricCheck c;
  c.key = "ate.rmse";
  c.better = Better::kLower;
  c.tolerance = {abs, rel};
  return c;
}

TEST(CheckMetric, ThresholdsComeFirst) {
  MetricCheck c = Lower(0.0, 0.1);
  c.max = 0.05;
  EXPECT_EQ(CheckMetric(c, 0.05, std::nullopt).outcome, Outcome::kPass);  // inclusive
  const MetricVerdict above = CheckMetric(c, 0.0501, 0.01);
  EXPECT_EQ(above.outcome, Outcome::kFailed);
  EXPECT_THAT(above.message, HasSubstr("above its maximum"));
  c.max.reset();
  c.min = 0.9;
  EXPECT_EQ(CheckMetric(c, 0.89, std::nullopt).outcome, Outcome::kFailed);
}

TEST(CheckMetric, BaselineToleranceIsTheLargerOfAbsAndRel) {
  // Baseline 0.010: rel 0.2 allows 0.002, abs 0.001 is smaller.
  const MetricCheck c = Lower(0.001, 0.2);
  const MetricVerdict at = CheckMetric(c, 0.012, 0.010);
  EXPECT_EQ(at.outcome, Outcome::kPass);
  EXPECT_NEAR(at.allowed, 0.002, 1e-15);
  EXPECT_EQ(CheckMetric(c, 0.0121, 0.010).outcome, Outcome::kRegressed);
  EXPECT_EQ(CheckMetric(c, 0.0079, 0.010).outcome, Outcome::kImproved);
  EXPECT_EQ(CheckMetric(c, 0.0081, 0.010).outcome, Outcome::kPass);
  // A baseline of 0 leaves only the absolute tolerance.
  EXPECT_EQ(CheckMetric(c, 0.0009, 0.0).outcome, Outcome::kPass);
  EXPECT_EQ(CheckMetric(c, 0.0011, 0.0).outcome, Outcome::kRegressed);
}

TEST(CheckMetric, HigherIsBetterFlipsTheDirection) {
  MetricCheck c = Lower(0.01, 0.0);
  c.key = "tracked_fraction";
  c.better = Better::kHigher;
  EXPECT_EQ(CheckMetric(c, 0.95, 0.98).outcome, Outcome::kRegressed);
  EXPECT_EQ(CheckMetric(c, 1.0, 0.98).outcome, Outcome::kImproved);
  EXPECT_EQ(CheckMetric(c, 0.975, 0.98).outcome, Outcome::kPass);
}

TEST(Summarize, MeanAndPopulationSpread) {
  const Stat s = Summarize({1.0, 2.0, 3.0, 4.0});
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(s.std, std::sqrt(1.25));
  EXPECT_EQ(s.min, 1.0);
  EXPECT_EQ(s.max, 4.0);
  EXPECT_EQ(s.n, 4);
  EXPECT_EQ(Summarize({0.5}).std, 0.0);
}

TEST(FlattenNumbers, DottedPathsOfNumbersOnly) {
  const auto flat = FlattenNumbers(nlohmann::json::parse(
      R"({"ate": {"rmse": 0.01, "n": 40}, "tracked_fraction": 1, "schema": "x", "ame_nn": null,
          "complete": true, "kitti": {"lengths": [{"n": 3}], "t_err_percent": 1.5}})"));
  EXPECT_EQ(flat.size(), 4u);
  EXPECT_EQ(flat.at("ate.rmse"), 0.01);
  EXPECT_EQ(flat.at("ate.n"), 40.0);
  EXPECT_EQ(flat.at("tracked_fraction"), 1.0);
  EXPECT_EQ(flat.at("kitti.t_err_percent"), 1.5);
}

class BaselineTest : public test::TempDirTest {};

TEST_F(BaselineTest, RoundTrip) {
  Baseline b;
  b.suite = "quick";
  b.version = "9.9";
  b.scenarios["a"]["ate.rmse"] = Summarize({0.004, 0.006});
  b.scenarios["a"]["wall_s"] = Summarize({12.5});
  SaveBaseline(b, Path("base.json"));
  const Baseline r = LoadBaseline(Path("base.json"));
  EXPECT_EQ(r.suite, "quick");
  EXPECT_EQ(r.version, "9.9");
  ASSERT_EQ(r.scenarios.at("a").size(), 2u);
  EXPECT_DOUBLE_EQ(r.scenarios.at("a").at("ate.rmse").mean, 0.005);
  EXPECT_DOUBLE_EQ(r.scenarios.at("a").at("ate.rmse").std, 0.001);
  EXPECT_EQ(r.scenarios.at("a").at("ate.rmse").n, 2);
}

TEST_F(BaselineTest, MalformedFilesAreOneLineErrors) {
  Write("junk.json", "{not json");
  EXPECT_THAT(test::InputErrorMessage([&] { LoadBaseline(Path("junk.json")); }),
              HasSubstr("not a JSON baseline"));
  Write("other.json", R"({"schema": "simslam.eval/2"})");
  EXPECT_THAT(test::InputErrorMessage([&] { LoadBaseline(Path("other.json")); }),
              HasSubstr("--save-baseline"));
  EXPECT_THAT(test::InputErrorMessage([&] { LoadBaseline(Path("missing.json")); }),
              HasSubstr("missing.json"));
}

}  // namespace
}  // namespace simslam
