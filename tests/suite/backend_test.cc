// The local backend: commands of a job run in order and stop at the first
// failure, output lands in the log, a timeout kills the whole process group,
// and every job comes back once.
#include "simslam/suite/backend.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <set>

#include "shell_job_test.h"
#include "simslam/core/fs.h"

namespace simslam {
namespace {

using ::testing::HasSubstr;

class LocalBackendTest : public test::ShellJobTest {};

TEST_F(LocalBackendTest, RunsInOrderInTheWorkFolderAndStopsAtTheFirstFailure) {
  auto backend = CreateBackend("local", {.parallel = 1});
  backend->Submit(ShellJob("a", {"echo one > out.txt", "pwd >> out.txt; echo said-something", "exit 3",
                                 "echo never > never.txt"}));
  const auto [id, r] = backend->WaitAny();
  EXPECT_EQ(id, 0);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.exit_status, 3);
  EXPECT_EQ(r.failed_command, 2);
  EXPECT_EQ(r.command_wall_s.size(), 3u);
  EXPECT_EQ(ReadFileBytes(Path("out.txt")), "one\n" + dir_.string() + "\n");
  EXPECT_FALSE(std::filesystem::exists(Path("never.txt")));
  EXPECT_THAT(ReadFileBytes(Path("a.log")), HasSubstr("said-something"));
}

TEST_F(LocalBackendTest, TimeoutKillsTheProcessGroup) {
  auto backend = CreateBackend("local", {.parallel = 1});
  // The background sleep would outlive its shell without the group kill.
  const auto start = std::chrono::steady_clock::now();
  backend->Submit(ShellJob("slow", {"(sleep 20; echo late > late.txt) & sleep 20"}, 0.3));
  const auto [id, r] = backend->WaitAny();
  const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_TRUE(r.timed_out);
  EXPECT_FALSE(r.ok);
  EXPECT_THAT(r.message, HasSubstr("timed out"));
  EXPECT_LT(waited, 10.0);
  EXPECT_FALSE(std::filesystem::exists(Path("late.txt")));
}

TEST_F(LocalBackendTest, EveryJobComesBackOnce) {
  auto backend = CreateBackend("local", {.parallel = 3});
  std::set<int> submitted, returned;
  for (int i = 0; i < 7; ++i) {
    submitted.insert(backend->Submit(ShellJob("j" + std::to_string(i), {i % 2 ? "true" : "exit 1"})));
  }
  for (int i = 0; i < 7; ++i) {
    const auto [id, r] = backend->WaitAny();
    EXPECT_EQ(r.ok, id % 2 == 1);
    EXPECT_TRUE(returned.insert(id).second);
  }
  EXPECT_EQ(submitted, returned);
}

TEST_F(LocalBackendTest, MissingProgramIsAFailureNotACrash) {
  auto backend = CreateBackend("local", {.parallel = 1});
  Job job = ShellJob("x", {});
  job.commands = {{"/nonexistent/program"}};
  backend->Submit(job);
  const auto [id, r] = backend->WaitAny();
  EXPECT_EQ(r.exit_status, 127);
  EXPECT_THAT(ReadFileBytes(Path("x.log")), HasSubstr("cannot execute /nonexistent/program"));
}

TEST(CreateBackend, UnknownNameListsTheKnownOnes) {
  EXPECT_THAT(test::InputErrorMessage([] { CreateBackend("condor", {}); }), HasSubstr("local"));
  EXPECT_THAT(test::InputErrorMessage([] { CreateBackend("local", {.parallel = 0}); }), HasSubstr("-j"));
}

}  // namespace
}  // namespace simslam
