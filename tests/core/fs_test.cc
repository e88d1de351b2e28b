// Tests for the file helpers: atomic writes (whole or in pieces) leave only the finished file, and
// read errors are clean InputErrors.
#include "simslam/core/fs.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "simslam/core/error.h"

namespace simslam {
namespace {

class FsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::path(::testing::TempDir()) / ("simslam_fs_test_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::vector<std::string> Listing(const std::filesystem::path& dir) const {
    std::vector<std::string> names;
    for (const auto& entry : std::filesystem::directory_iterator(dir))
      names.push_back(entry.path().filename());
    return names;
  }

  std::filesystem::path dir_;
};

TEST(TempPathFor, KeepsTheExtensionBesideTheTarget) {
  EXPECT_EQ(TempPathFor("dir/name.png"), "dir/.name.tmp" + std::to_string(::getpid()) + ".png");
}

TEST_F(FsTest, AtomicWriteCreatesParentsAndLeavesNoTempFile) {
  const std::filesystem::path path = dir_ / "seq" / "depth" / "0001.bin";
  // Embedded NUL and high bytes: the write is binary, not text.
  const std::string bytes("a\0b\xff\n\r", 6);
  WriteFileAtomic(path.string(), bytes);
  EXPECT_EQ(ReadFileBytes(path.string()), bytes);
  EXPECT_EQ(Listing(path.parent_path()), std::vector<std::string>{"0001.bin"});
}

TEST_F(FsTest, AtomicWriteReplacesAnExistingFile) {
  const std::string path = (dir_ / "manifest.json").string();
  WriteFileAtomic(path, "a much longer first version");
  WriteFileAtomic(path, "v2");
  EXPECT_EQ(ReadFileBytes(path), "v2");
  EXPECT_EQ(Listing(dir_), std::vector<std::string>{"manifest.json"});
}

TEST_F(FsTest, FailedCommitRemovesTheTempFile) {
  std::filesystem::create_directories(dir_);
  const std::string temp = (dir_ / ".x.tmp.bin").string();
  std::ofstream(temp) << "partial";
  const std::string target = (dir_ / "missing_dir" / "x.bin").string();
  try {
    CommitTempFile(temp, target);
    FAIL() << "commit into a missing directory succeeded";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(target + ": cannot write: ", 0), 0u) << e.what();
  }
  EXPECT_TRUE(Listing(dir_).empty());
}

TEST_F(FsTest, PiecewiseWriterShowsTheFileOnlyWhenCommitted) {
  const std::string path = (dir_ / "map.bin").string();
  WriteFileAtomic(path, "old");
  {
    AtomicFileWriter out(path);
    out.Write("new ");
    out.Write(std::string("pieces\0", 7));
    // Until the commit the old file is what a reader sees.
    EXPECT_EQ(ReadFileBytes(path), "old");
    out.Commit();
  }
  EXPECT_EQ(ReadFileBytes(path), std::string("new pieces\0", 11));
  EXPECT_EQ(Listing(dir_), std::vector<std::string>{"map.bin"});
  // A writer abandoned half way (an exception on the way) leaves the old
  // file and no temporary one.
  {
    AtomicFileWriter out(path);
    out.Write("half");
  }
  EXPECT_EQ(ReadFileBytes(path), std::string("new pieces\0", 11));
  EXPECT_EQ(Listing(dir_), std::vector<std::string>{"map.bin"});
}

TEST_F(FsTest, ReadingAMissingFileIsAnInputError) {
  const std::string path = (dir_ / "absent.txt").string();
  try {
    ReadFileBytes(path);
    FAIL() << "reading a missing file succeeded";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), path + ": cannot read: no such file");
  }
}

TEST_F(FsTest, ReadsAnEmptyFileAsEmpty) {
  const std::string path = (dir_ / "empty.txt").string();
  WriteFileAtomic(path, "");
  EXPECT_EQ(ReadFileBytes(path), "");
}

}  // namespace
}  // namespace simslam
