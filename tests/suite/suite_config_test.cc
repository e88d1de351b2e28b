// Suite file parsing: defaults, the direction of a metric, inline SLAM
// options merged over a config file, and the one-line errors for unknown
// keys and bad thresholds.
#include "simslam/suite/suite_config.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "test_support.h"

namespace simslam {
namespace {

using ::testing::HasSubstr;

class SuiteConfigTest : public test::TempDirTest {
 protected:
  void SetUp() override {
    TempDirTest::SetUp();
    Write("gen.yaml", "seed: 1\n");
  }
  // A suite with one slam scenario whose metrics block is `metrics`.
  std::string SuiteWith(const std::string& metrics, const std::string& extra = "") {
    return Write("suite.yaml", "datasets:\n  d: {config: gen.yaml, seed: 4, frames: 20}\n" + extra +
                                   "scenarios:\n  - name: a\n    dataset: d\n    system: {type: slam}\n"
                                   "    metrics:\n" +
                                   metrics);
  }
};

TEST_F(SuiteConfigTest, DefaultsAndDirections) {
  const Suite s =
      LoadSuite(SuiteWith("      ate.rmse: {max: 0.05}\n      tracked_fraction: {min: 0.9}\n"
                          "      matched: {}\n      rpe_trans.rmse: {tolerance: {abs: 0.002}}\n",
                          "defaults: {tolerance: {rel: 0.3}, repeat: 2}\n"));
  EXPECT_EQ(s.name, "suite");
  ASSERT_EQ(s.scenarios.size(), 1u);
  const Scenario& a = s.scenarios[0];
  ASSERT_TRUE(a.dataset.has_value());
  EXPECT_EQ(a.dataset->seed, 4u);
  EXPECT_EQ(a.dataset->frames, 20);
  EXPECT_EQ(a.repeat, 2);
  ASSERT_EQ(a.metrics.size(), 4u);
  // Keys come back in file order; max only -> lower is better, min only -> higher.
  EXPECT_EQ(a.metrics[0].key, "ate.rmse");
  EXPECT_EQ(a.metrics[0].better, Better::kLower);
  EXPECT_EQ(*a.metrics[0].max, 0.05);
  EXPECT_EQ(a.metrics[1].better, Better::kHigher);
  EXPECT_EQ(a.metrics[2].better, Better::kHigher);  // matched: a known higher-is-better key
  EXPECT_EQ(a.metrics[0].tolerance.rel, 0.3);       // the suite's default
  EXPECT_EQ(a.metrics[3].tolerance.abs, 0.002);     // overridden ...
  EXPECT_EQ(a.metrics[3].tolerance.rel, 0.3);       // ... the rest inherited
}

TEST_F(SuiteConfigTest, InlineSlamOptionsMergeOverTheConfigFile) {
  Write("slam.yaml", "features: {num_features: 1000, num_levels: 8}\nloop: {enabled: false}\n");
  Write(
      "suite.yaml",
      "scenarios:\n  - name: a\n    dataset: {config: gen.yaml}\n"
      "    system: {type: slam, depth: sensor, config: slam.yaml, options: {features: {num_features: 100}}}\n"
      "    metrics: {ate.rmse: {max: 1}}\n");
  const Suite s = LoadSuite(Path("suite.yaml"));
  const SystemSpec& sys = s.scenarios[0].system;
  EXPECT_EQ(sys.depth, "sensor");
  const YAML::Node merged = YAML::Load(sys.slam_config_yaml);
  EXPECT_EQ(merged["features"]["num_features"].as<int>(), 100);
  EXPECT_EQ(merged["features"]["num_levels"].as<int>(), 8);
  EXPECT_FALSE(merged["loop"]["enabled"].as<bool>());
}

TEST_F(SuiteConfigTest, CommandAndExploreSystems) {
  Write("explore.yaml", "steps: 10\n");
  Write("suite.yaml",
        "scenarios:\n"
        "  - name: ext\n    dataset: {config: gen.yaml}\n"
        "    system: {type: command, run: 'orb {sequence} {out}', trajectory: CameraTrajectory.txt}\n"
        "    metrics: {ate.rmse: {max: 1}, wall_s: {max: 60}}\n"
        "  - name: exp\n    system: {type: explore, config: explore.yaml, steps: 50, pose: oracle}\n"
        "    metrics: {coverage: {min: 0.5}}\n");
  const Suite s = LoadSuite(Path("suite.yaml"));
  ASSERT_EQ(s.scenarios.size(), 2u);
  EXPECT_EQ(s.scenarios[0].system.type, SystemType::kCommand);
  EXPECT_EQ(s.scenarios[0].system.trajectory, "CameraTrajectory.txt");
  EXPECT_EQ(s.scenarios[1].system.type, SystemType::kExplore);
  EXPECT_EQ(*s.scenarios[1].system.steps, 50);
  EXPECT_FALSE(s.scenarios[1].dataset.has_value());
}

TEST_F(SuiteConfigTest, UnknownKeysAreOneLineErrors) {
  EXPECT_THAT(
      test::InputErrorMessage([&] { LoadSuite(SuiteWith("      ate.rmse: {max: 1}\n", "colour: red\n")); }),
      HasSubstr("colour"));
  EXPECT_THAT(test::InputErrorMessage([&] { LoadSuite(SuiteWith("      ate.rmse: {maximum: 1}\n")); }),
              HasSubstr("maximum"));
  // A misspelt metric is caught before anything runs.
  const std::string typo =
      test::InputErrorMessage([&] { LoadSuite(SuiteWith("      ate.rsme: {max: 1}\n")); });
  EXPECT_THAT(typo, HasSubstr("ate.rsme"));
  EXPECT_THAT(typo, HasSubstr("rmse"));
  EXPECT_THAT(test::InputErrorMessage([&] { LoadSuite(SuiteWith("      atee: {max: 1}\n")); }),
              HasSubstr("not a key of eval run's metrics.json"));
  for (const std::string& m : {typo}) EXPECT_EQ(m.find('\n'), std::string::npos);
}

TEST_F(SuiteConfigTest, BadThresholdsAreOneLineErrors) {
  const std::string inverted =
      test::InputErrorMessage([&] { LoadSuite(SuiteWith("      ate.rmse: {min: 0.5, max: 0.1}\n")); });
  EXPECT_THAT(inverted, HasSubstr("suite.yaml:"));
  EXPECT_THAT(inverted, HasSubstr("min"));
  EXPECT_THAT(test::InputErrorMessage([&] { LoadSuite(SuiteWith("      ate.rmse: {max: small}\n")); }),
              HasSubstr("expected"));
  EXPECT_THAT(test::InputErrorMessage([&] { LoadSuite(SuiteWith("      ate.rmse: {max: .nan}\n")); }),
              HasSubstr("finite"));
  EXPECT_THAT(test::InputErrorMessage(
                  [&] { LoadSuite(SuiteWith("      ate.rmse: {max: 1, tolerance: {rel: -0.1}}\n")); }),
              HasSubstr("must be >= 0"));
  EXPECT_THAT(
      test::InputErrorMessage([&] { LoadSuite(SuiteWith("      ate.rmse: {max: 1, better: up}\n")); }),
      HasSubstr("lower"));
}

TEST_F(SuiteConfigTest, ScenarioErrors) {
  Write("dup.yaml",
        "scenarios:\n  - {name: a, dataset: {config: gen.yaml}, system: {type: slam}, metrics: {ate.rmse: "
        "{}}}\n"
        "  - {name: a, dataset: {config: gen.yaml}, system: {type: slam}, metrics: {ate.rmse: {}}}\n");
  EXPECT_THAT(test::InputErrorMessage([&] { LoadSuite(Path("dup.yaml")); }), HasSubstr("duplicate scenario"));
  Write("nods.yaml", "scenarios:\n  - {name: a, system: {type: slam}, metrics: {ate.rmse: {}}}\n");
  EXPECT_THAT(test::InputErrorMessage([&] { LoadSuite(Path("nods.yaml")); }), HasSubstr("dataset"));
  Write("type.yaml",
        "scenarios:\n  - {name: a, dataset: {config: gen.yaml}, system: {type: orb}, metrics: {ate.rmse: "
        "{}}}\n");
  EXPECT_THAT(test::InputErrorMessage([&] { LoadSuite(Path("type.yaml")); }),
              HasSubstr("unknown system type"));
  Write("ref.yaml",
        "scenarios:\n  - {name: a, dataset: nope, system: {type: slam}, metrics: {ate.rmse: {}}}\n");
  EXPECT_THAT(test::InputErrorMessage([&] { LoadSuite(Path("ref.yaml")); }), HasSubstr("no dataset 'nope'"));
  Write("name.yaml",
        "scenarios:\n  - {name: 'a b', dataset: {config: gen.yaml}, system: {type: slam}, metrics: "
        "{ate.rmse: {}}}\n");
  EXPECT_THAT(test::InputErrorMessage([&] { LoadSuite(Path("name.yaml")); }), HasSubstr("letters"));
}

}  // namespace
}  // namespace simslam
