// The slurm backend without a cluster: its options, sbatch's arguments, and
// its batch script run under plain bash (what a Slurm node does with it),
// checked against the local backend running the same jobs. The real cluster
// run is tools/slurm_local.sh (`make test-slurm`).
#include "simslam/suite/backend_slurm.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "shell_job_test.h"

namespace simslam {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

class SlurmBackendTest : public test::ShellJobTest {
 protected:
  // Runs the job's batch script the way slurmd would (in work_dir, output
  // appended to the log) and reads the result back.
  JobResult RunScript(const Job& job) {
    const std::string result = job.log_path + ".result";
    Write(job.name + ".sbatch", SlurmJobScript(job, result));
    const std::string line = "cd '" + job.work_dir + "' && bash '" + Path(job.name + ".sbatch") + "' >>'" +
                             job.log_path + "' 2>&1";
    [[maybe_unused]] const int status = std::system(line.c_str());
    return ReadSlurmResult(job, result, "COMPLETED");
  }
  std::string Read(const std::string& path) {
    std::ifstream in(path);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
  }
};

TEST_F(SlurmBackendTest, OptionsParseAndBadOnesAreOneLine) {
  const SlurmOptions o = ParseSlurmOptions({"partition=gpu", "account=lab", "cpus=4", "mem=8G",
                                            "sbatch=--qos=short", "sbatch=--exclusive", "poll=0.5"});
  EXPECT_EQ(o.partition, "gpu");
  EXPECT_EQ(o.account, "lab");
  EXPECT_EQ(o.cpus_per_task, 4);
  EXPECT_EQ(o.mem, "8G");
  EXPECT_EQ(o.sbatch, (std::vector<std::string>{"--qos=short", "--exclusive"}));
  EXPECT_EQ(o.poll_s, 0.5);
  EXPECT_EQ(test::InputErrorMessage([] { ParseSlurmOptions({"queue=fast"}); }),
            "--backend-option queue=fast: unknown key for the slurm backend (partition, account, cpus, mem, "
            "sbatch, "
            "poll, tool_dir)");
  EXPECT_EQ(test::InputErrorMessage([] { ParseSlurmOptions({"cpus=1.5"}); }),
            "--backend-option cpus=1.5: must be a whole number in [1, 4096]");
  EXPECT_EQ(test::InputErrorMessage([] { ParseSlurmOptions({"poll=soon"}); }),
            "--backend-option poll=soon: 'soon' is not a number");
  EXPECT_EQ(test::InputErrorMessage([] { ParseSlurmOptions({"poll=0"}); }),
            "--backend-option poll: must be in [0.1, 600] seconds");
  EXPECT_EQ(test::InputErrorMessage([] { ParseSlurmOptions({"partition"}); }),
            "--backend-option partition: not KEY=VALUE");
}

TEST_F(SlurmBackendTest, SubmitArgumentsCarryFolderLogAndAMinuteOfSlackOnTheTimeLimit) {
  Job job = ShellJob("slam/demo #2", {"true"}, 61.0);
  SlurmOptions o = ParseSlurmOptions({"partition=debug", "sbatch=--qos=short"});
  EXPECT_EQ(
      SlurmSubmitArgs(job, o),
      (std::vector<std::string>{"--parsable", "--job-name=simslam-slam_demo__2", "--chdir=" + job.work_dir,
                                "--output=" + job.log_path, "--open-mode=append", "--cpus-per-task=1",
                                "--time=3", "--partition=debug", "--qos=short"}));
  job.timeout_s = 0.0;  // no limit: no --time, the partition's own applies
  for (const std::string& a : SlurmSubmitArgs(job, o)) EXPECT_THAT(a, Not(HasSubstr("--time")));
}

TEST_F(SlurmBackendTest, ScriptRunsInOrderAndStopsAtTheFirstFailure) {
  const Job job =
      ShellJob("a", {"echo one > out.txt", "echo said-something", "exit 3", "echo never > never.txt"});
  const JobResult r = RunScript(job);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.exit_status, 3);
  EXPECT_EQ(r.failed_command, 2);
  EXPECT_FALSE(r.timed_out);
  EXPECT_EQ(r.command_wall_s.size(), 3u);
  EXPECT_EQ(r.message, "exit status 3: /bin/sh -c exit 3");
  EXPECT_EQ(Read(Path("out.txt")), "one\n");
  EXPECT_FALSE(std::filesystem::exists(Path("never.txt")));
  const std::string log = Read(job.log_path);
  EXPECT_THAT(log, HasSubstr("$ /bin/sh -c echo said-something\nsaid-something\n"));
  EXPECT_THAT(log, Not(HasSubstr("never")));
}

TEST_F(SlurmBackendTest, ArgumentsReachTheCommandUnchanged) {
  // Quotes, spaces, $ and a newline must not be touched by the script's shell.
  const std::string tricky = "it's \"$HOME\" `date` \\n\nline two";
  Job job = ShellJob("q", {});
  job.commands.push_back({"/bin/sh", "-c", "printf '%s' \"$1\" > arg.txt", "sh", tricky});
  const JobResult r = RunScript(job);
  EXPECT_TRUE(r.ok) << r.message;
  EXPECT_EQ(Read(Path("arg.txt")), tricky);
}

TEST_F(SlurmBackendTest, TimeoutKillsTheCommandAndSaysSo) {
  const auto start = std::chrono::steady_clock::now();
  const JobResult r = RunScript(ShellJob("t", {"true", "sleep 30", "echo never > never.txt"}, 1.0));
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_FALSE(r.ok);
  EXPECT_TRUE(r.timed_out);
  EXPECT_EQ(r.failed_command, 1);
  EXPECT_EQ(r.exit_status, 124);
  EXPECT_EQ(r.message, "timed out after 1 s: /bin/sh -c sleep 30");
  EXPECT_LT(wall_s, 10.0);
  EXPECT_FALSE(std::filesystem::exists(Path("never.txt")));
}

// The same jobs through the local backend and through the batch script:
// the same verdicts (ok, failing command, exit status, commands run).
TEST_F(SlurmBackendTest, ScriptAgreesWithTheLocalBackend) {
  const std::vector<std::vector<std::string>> jobs = {
      {"true", "echo hi"},                          // ok
      {"true", "exit 7", "true"},                   // a failure in the middle
      {"kill -9 $$"},                               // a signal: 128 + 9
      {"true", "/nonexistent/binary", "echo no"}};  // cannot run: 127
  auto local = CreateBackend("local", {.parallel = 1});
  for (size_t i = 0; i < jobs.size(); ++i) {
    const Job job = ShellJob("job" + std::to_string(i), jobs[i]);
    Job local_job = job;
    local_job.log_path = Path("local" + std::to_string(i) + ".log");
    local->Submit(local_job);
    const JobResult expected = local->WaitAny().second;
    const JobResult r = RunScript(job);
    EXPECT_EQ(r.ok, expected.ok) << i;
    EXPECT_EQ(r.exit_status, expected.exit_status) << i;
    EXPECT_EQ(r.failed_command, expected.failed_command) << i;
    EXPECT_EQ(r.command_wall_s.size(), expected.command_wall_s.size()) << i;
    EXPECT_EQ(r.message, expected.message) << i;
  }
}

TEST_F(SlurmBackendTest, AJobSlurmEndedIsReportedWithItsState) {
  const Job job = ShellJob("k", {"true", "sleep 100"}, 30.0);
  const std::string result = Path("k.result");
  // Never started (cancelled while pending): no result file at all.
  JobResult r = ReadSlurmResult(job, result, "CANCELLED");
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.failed_command, 0);
  EXPECT_EQ(r.message, "Slurm job ended as CANCELLED before it ran (see " + job.log_path + ")");
  // Killed at Slurm's time limit during the second command.
  Write("k.result.tmp", "command 0 0 100.0 100.5\n");
  r = ReadSlurmResult(job, result, "TIMEOUT");
  EXPECT_TRUE(r.timed_out);
  EXPECT_EQ(r.failed_command, 1);
  EXPECT_EQ(r.command_wall_s, (std::vector<double>{0.5}));
  EXPECT_EQ(r.message, "timed out (Slurm time limit) after 30 s: /bin/sh -c sleep 100");
  r = ReadSlurmResult(job, result, "NODE_FAIL");
  EXPECT_FALSE(r.timed_out);
  EXPECT_EQ(r.message, "Slurm job ended as NODE_FAIL during: /bin/sh -c sleep 100");
}

TEST_F(SlurmBackendTest, NoSlurmHereIsOneLine) {
  BackendOptions options;
  options.extra = {"tool_dir=" + Path("no-slurm")};
  EXPECT_EQ(test::InputErrorMessage([&] { CreateBackend("slurm", options); }),
            "--backend slurm: cannot run " + Path("no-slurm") +
                "/sbatch (run the suite where Slurm's commands are, or set --backend-option tool_dir=DIR)");
}

}  // namespace
}  // namespace simslam
