// The dataset cache: the key changes with the config's bytes, the seed, the
// frame count and the version and with nothing else; and a suite run
// generates a dataset only when its key is not cached (driven through
// RunSuite with a stand-in simslam script that logs how it was called).
#include "simslam/suite/dataset_cache.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <sstream>

#include "simslam/core/fs.h"
#include "simslam/suite/run_suite.h"
#include "test_support.h"

namespace simslam {
namespace {

class DatasetCacheTest : public test::TempDirTest {
 protected:
  void SetUp() override {
    TempDirTest::SetUp();
    Write("gen.yaml", "seed: 1\ncamera: {width: 32}\n");
    // Stands in for simslam: `generate` writes a GT file, `eval run` a
    // metrics.json; every call is logged.
    Write("fake_simslam",
          "#!/bin/sh\necho \"$1\" >> " + Path("calls.txt") +
              "\ncase \"$1\" in\n"
              "  generate) mkdir -p \"$4\"; echo '1.0 0 0 0 0 0 0 1' > \"$4/groundtruth.txt\" ;;\n"
              "  eval) mkdir -p \"$6\"; echo '{\"ate\": {\"rmse\": 0.25}}' > \"$6/metrics.json\" ;;\n"
              "esac\n");
    std::filesystem::permissions(Path("fake_simslam"), std::filesystem::perms::owner_all);
  }
  DatasetSpec Spec() const {
    DatasetSpec d;
    d.config_path = Path("gen.yaml");
    d.seed = 3;
    d.frames = 10;
    return d;
  }
  // Runs a one-scenario suite with dataset seed `seed`; returns how many
  // times `generate` ran so far.
  int RunWith(uint64_t seed, const std::string& version) {
    Write("suite.yaml",
          "scenarios:\n  - name: a\n    dataset: {config: gen.yaml, seed: " + std::to_string(seed) +
              ", frames: 10}\n    system: {type: command, run: 'echo 1.0 0 0 0 0 0 0 1 > "
              "trajectory.txt'}\n    metrics: {ate.rmse: {max: 1}}\n");
    SuiteOptions o;
    o.out_dir = Path("out");
    o.cache_dir = Path("cache");
    o.simslam_path = Path("fake_simslam");
    o.version = version;
    o.progress = false;
    const SuiteResult r = RunSuite(LoadSuite(Path("suite.yaml")), o);
    EXPECT_EQ(r.scenarios.at(0).status, Outcome::kPass) << r.scenarios.at(0).message;
    EXPECT_DOUBLE_EQ(r.scenarios.at(0).metrics.at(0).value.mean, 0.25);
    int generates = 0;
    std::istringstream calls(ReadFileBytes(Path("calls.txt")));
    for (std::string line; std::getline(calls, line);) generates += line == "generate" ? 1 : 0;
    return generates;
  }
};

TEST_F(DatasetCacheTest, KeyChangesWithEachInputAndNothingElse) {
  const std::string base = DatasetCacheKey(Spec(), "1.0");
  EXPECT_EQ(DatasetCacheKey(Spec(), "1.0"), base);
  EXPECT_THAT(base, ::testing::StartsWith("gen-s3-f10-"));
  DatasetSpec seed = Spec();
  seed.seed = 4;
  DatasetSpec frames = Spec();
  frames.frames = 11;
  DatasetSpec sequence = Spec();
  sequence.sequence = "first";  // which folder is scored: the same dataset
  EXPECT_NE(DatasetCacheKey(seed, "1.0"), base);
  EXPECT_NE(DatasetCacheKey(frames, "1.0"), base);
  EXPECT_NE(DatasetCacheKey(Spec(), "1.1"), base);
  EXPECT_EQ(DatasetCacheKey(sequence, "1.0"), base);
  Write("gen.yaml", "seed: 1\ncamera: {width: 33}\n");
  EXPECT_NE(DatasetCacheKey(Spec(), "1.0"), base);
}

TEST_F(DatasetCacheTest, SuiteGeneratesOnlyWhatIsNotCached) {
  EXPECT_EQ(RunWith(3, "1.0"), 1);
  EXPECT_EQ(RunWith(3, "1.0"), 1);  // unchanged: from the cache
  EXPECT_EQ(RunWith(4, "1.0"), 2);  // a changed seed
  EXPECT_EQ(RunWith(4, "2.0"), 3);  // a changed version
  EXPECT_EQ(RunWith(3, "1.0"), 3);  // the first one is still cached
  // Only complete datasets are left in the cache (no pending folders).
  int folders = 0;
  for (const auto& e : std::filesystem::directory_iterator(Path("cache"))) {
    EXPECT_EQ(e.path().filename().string().rfind(".pending", 0), std::string::npos);
    ++folders;
  }
  EXPECT_EQ(folders, 3);
}

TEST_F(DatasetCacheTest, FailedGenerationLeavesNothingCached) {
  Write("fake_simslam",
        "#!/bin/sh\n[ \"$1\" = generate ] && { mkdir -p \"$4\"; echo 'gen.yaml:1: bad' >&2; exit 2; }\n");
  Write("suite.yaml",
        "scenarios:\n  - name: a\n    dataset: {config: gen.yaml}\n    system: {type: command, run: 'true'}\n"
        "    metrics: {ate.rmse: {max: 1}}\n");
  SuiteOptions o;
  o.out_dir = Path("out");
  o.cache_dir = Path("cache");
  o.simslam_path = Path("fake_simslam");
  o.progress = false;
  const SuiteResult r = RunSuite(LoadSuite(Path("suite.yaml")), o);
  EXPECT_EQ(r.scenarios.at(0).status, Outcome::kFailedToRun);
  EXPECT_THAT(r.scenarios.at(0).message, ::testing::HasSubstr("gen.yaml:1: bad"));
  EXPECT_EQ(SuiteExitStatus(r), 1);
  EXPECT_TRUE(std::filesystem::is_empty(Path("cache")));
}

}  // namespace
}  // namespace simslam
