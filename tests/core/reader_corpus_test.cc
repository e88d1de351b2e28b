// The fuzz seed corpora and every input the fuzzers found (tests/data/fuzz/)
// through core's readers, built with the normal compiler: each file must read
// or fail with one InputError line, never crash, hang or abort. The clang
// libFuzzer run (ctest -L fuzz) explores beyond these; this keeps the found
// cases fixed in every build.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "simslam/core/config.h"
#include "simslam/core/error.h"
#include "simslam/core/grid.h"
#include "simslam/core/image.h"
#include "simslam/core/ply.h"
#include "simslam/core/sequence.h"
#include "simslam/core/tum.h"
#include "test_support.h"

namespace simslam {
namespace {

namespace fs = std::filesystem;

// Files of fuzz/corpus/<target> and tests/data/fuzz/<target>.
std::vector<fs::path> Inputs(const std::string& target) {
  std::vector<fs::path> files;
  for (const fs::path& dir : {fs::path(SIMSLAM_SOURCE_DIR) / "fuzz/corpus" / target,
                              fs::path(SIMSLAM_SOURCE_DIR) / "tests/data/fuzz" / target}) {
    if (!fs::is_directory(dir)) continue;
    for (const auto& entry : fs::directory_iterator(dir)) {
      if (entry.is_regular_file()) files.push_back(entry.path());
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

// Reads each input; an InputError must be one line naming the file.
void ExpectReadsOrOneLine(const std::string& target, const std::function<void(const std::string&)>& read) {
  const std::vector<fs::path> files = Inputs(target);
  ASSERT_FALSE(files.empty()) << "no seed corpus for " << target;
  for (const fs::path& file : files) {
    try {
      read(file.string());
    } catch (const InputError& e) {
      const std::string message = e.what();
      EXPECT_EQ(message.find('\n'), std::string::npos) << file << ": " << message;
    }
  }
}

class ReaderCorpusTest : public test::TempDirTest {};

TEST_F(ReaderCorpusTest, Ply) {
  ExpectReadsOrOneLine("ply", [](const std::string& path) {
    try {
      ReadPly(path);
    } catch (const InputError&) {
    }
    CheckPlyStructure(path);
  });
}

TEST_F(ReaderCorpusTest, Pgm) {
  ExpectReadsOrOneLine("pgm", [&](const std::string& path) {
    fs::copy_file(path, dir_ / "map.pgm", fs::copy_options::overwrite_existing);
    ReadMapServerGrid(Write("map.yaml", "image: map.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n"));
  });
}

TEST_F(ReaderCorpusTest, TumAndSequenceLists) {
  ExpectReadsOrOneLine("tum", [&](const std::string& path) {
    try {
      ReadTumTrajectory(path);
    } catch (const InputError&) {
    }
    fs::copy_file(path, dir_ / "associations.txt", fs::copy_options::overwrite_existing);
    ReadSequenceFrames(dir_.string());
  });
}

TEST_F(ReaderCorpusTest, Calibration) { ExpectReadsOrOneLine("calibration", ReadSequenceCalibration); }

TEST_F(ReaderCorpusTest, ConfigYaml) {
  ExpectReadsOrOneLine("config", [](const std::string& path) { ConfigNode::LoadFile(path).Keys(); });
}

TEST_F(ReaderCorpusTest, PngFrames) {
  ExpectReadsOrOneLine("png", [](const std::string& path) {
    try {
      ReadImageRgb8(path);
    } catch (const InputError&) {
    }
    ReadImageU16(path);
  });
}

}  // namespace
}  // namespace simslam
