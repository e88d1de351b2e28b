// The `slurm` backend (docs/slurm.md): each job becomes a batch script
// submitted with sbatch; WaitAny polls squeue (one call for all of them) and
// reads what the script recorded in its result file, so exit codes and
// per-command times need no accounting database; sacct, then scontrol, only
// name the state of a job that Slurm ended itself (time limit, scancel).
#include "simslam/suite/backend_slurm.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include "simslam/core/error.h"

extern char** environ;

namespace simslam {
namespace {

namespace fs = std::filesystem;

// Slurm's terminal job states; anything else squeue shows is still going.
bool IsTerminal(const std::string& state) {
  static const char* const kTerminal[] = {"COMPLETED", "FAILED",    "CANCELLED",     "TIMEOUT",
                                          "NODE_FAIL", "PREEMPTED", "OUT_OF_MEMORY", "BOOT_FAIL",
                                          "DEADLINE",  "REVOKED",   "SPECIAL_EXIT"};
  return std::any_of(std::begin(kTerminal), std::end(kTerminal), [&](const char* s) { return state == s; });
}

std::string ShellQuote(const std::string& text) {
  std::string quoted = "'";
  for (char c : text) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

std::string CommandLine(const std::vector<std::string>& argv) {
  std::string line;
  for (const std::string& a : argv) line += (line.empty() ? "" : " ") + a;
  return line;
}

std::string Trim(std::string text) {
  const auto not_space = [](unsigned char c) { return !std::isspace(c); };
  text.erase(text.begin(), std::find_if(text.begin(), text.end(), not_space));
  text.erase(std::find_if(text.rbegin(), text.rend(), not_space).base(), text.end());
  return text;
}

std::string FirstLine(const std::string& text) {
  const std::string trimmed = Trim(text);
  return trimmed.substr(0, trimmed.find('\n'));
}

// Runs argv (no shell), stdout and stderr captured; the exit status, or -1
// when it could not start.
struct ToolRun {
  int status = -1;
  std::string out, err;
};
ToolRun RunTool(const std::vector<std::string>& argv) {
  ToolRun run;
  int out_pipe[2], err_pipe[2];
  if (pipe(out_pipe) != 0) return run;
  if (pipe(err_pipe) != 0) {
    close(out_pipe[0]);
    close(out_pipe[1]);
    return run;
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, out_pipe[1], 1);
  posix_spawn_file_actions_adddup2(&actions, err_pipe[1], 2);
  for (int fd : {out_pipe[0], out_pipe[1], err_pipe[0], err_pipe[1]})
    posix_spawn_file_actions_addclose(&actions, fd);
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = 0;
  const int spawned = posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  close(out_pipe[1]);
  close(err_pipe[1]);
  const auto drain = [](int fd, std::string* into) {
    char buffer[4096];
    ssize_t n;
    while ((n = read(fd, buffer, sizeof buffer)) > 0 || (n < 0 && errno == EINTR)) {
      if (n > 0) into->append(buffer, static_cast<size_t>(n));
    }
    close(fd);
  };
  // The tools print a few lines at most: well inside a pipe's buffer, so
  // reading one pipe after the other cannot stall the child.
  drain(out_pipe[0], &run.out);
  drain(err_pipe[0], &run.err);
  if (spawned != 0) return run;
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  run.status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return run;
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return "";
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

class SlurmBackend final : public Backend {
 public:
  explicit SlurmBackend(SlurmOptions options) : options_(std::move(options)) {
    const ToolRun version = RunTool({Tool("sbatch"), "--version"});
    if (version.status != 0) {
      throw InputError("--backend slurm: cannot run " + Tool("sbatch") +
                       " (run the suite where Slurm's commands are, or set --backend-option tool_dir=DIR)");
    }
  }
  ~SlurmBackend() override {
    // Jobs the suite no longer waits for (it stopped early) must not run on.
    std::vector<std::string> argv = {Tool("scancel")};
    for (const auto& [id, job] : pending_) argv.push_back(job.slurm_id);
    if (argv.size() > 1) RunTool(argv);
  }

  int Submit(Job job) override {
    const int id = next_id_++;
    Pending pending;
    pending.result_path = job.log_path + ".result";
    const std::string script_path = job.log_path + ".sbatch";
    std::error_code ec;
    fs::remove(pending.result_path, ec);
    fs::remove(pending.result_path + ".tmp", ec);
    {
      std::ofstream script(script_path, std::ios::binary | std::ios::trunc);
      script << SlurmJobScript(job, pending.result_path);
      if (!script.flush()) {
        Fail(id, job, "cannot write the batch script " + script_path);
        return id;
      }
    }
    std::vector<std::string> argv = SlurmSubmitArgs(job, options_);
    argv.insert(argv.begin(), Tool("sbatch"));
    argv.push_back(script_path);
    const ToolRun run = RunTool(argv);
    // --parsable prints "jobid" or "jobid;cluster".
    const std::string slurm_id = Trim(run.out).substr(0, Trim(run.out).find(';'));
    if (run.status != 0 || slurm_id.empty() ||
        !std::all_of(slurm_id.begin(), slurm_id.end(), [](unsigned char c) { return std::isdigit(c); })) {
      Fail(id, job, "sbatch failed: " + FirstLine(run.err.empty() ? run.out : run.err));
      return id;
    }
    pending.slurm_id = slurm_id;
    pending.job = std::move(job);
    pending_.emplace(id, std::move(pending));
    return id;
  }

  std::pair<int, JobResult> WaitAny() override {
    while (finished_.empty()) {
      SIMSLAM_CHECK(!pending_.empty());
      Poll();
      if (finished_.empty()) std::this_thread::sleep_for(std::chrono::duration<double>(options_.poll_s));
    }
    std::pair<int, JobResult> next = std::move(finished_.front());
    finished_.erase(finished_.begin());
    return next;
  }

  std::string Name() const override { return "slurm"; }

 private:
  struct Pending {
    std::string slurm_id;
    std::string result_path;
    Job job;
  };

  std::string Tool(const std::string& name) const {
    return options_.tool_dir.empty() ? name : (fs::path(options_.tool_dir) / name).string();
  }

  void Fail(int id, const Job& job, const std::string& message) {
    JobResult r;
    r.exit_status = 127;
    r.failed_command = 0;
    r.message = message;
    std::ofstream(job.log_path, std::ios::app) << message << "\n";
    finished_.emplace_back(id, std::move(r));
  }

  // One squeue call for every pending job (all states, so a job that just
  // ended shows its final state); a job missing from the answer has been
  // purged from the controller, and sacct or scontrol are asked about it.
  void Poll() {
    std::string ids;
    for (const auto& [id, p] : pending_) ids += (ids.empty() ? "" : ",") + p.slurm_id;
    const ToolRun queue = RunTool({Tool("squeue"), "-h", "-t", "all", "-o", "%i|%T", "-j", ids});
    const bool none_known = queue.status != 0 && queue.err.find("Invalid job id") != std::string::npos;
    if (queue.status != 0 && !none_known) {
      // The controller may be restarting; give up only after a few minutes.
      if (++failed_polls_ * options_.poll_s < kControllerPatienceS) return;
      for (auto& [id, p] : pending_) {
        JobResult r = ReadSlurmResult(p.job, p.result_path, "");
        r.message = "squeue keeps failing (" + FirstLine(queue.err) + "); " + r.message;
        finished_.emplace_back(id, std::move(r));
      }
      pending_.clear();
      return;
    }
    failed_polls_ = 0;
    std::map<std::string, std::string> state_of;
    std::istringstream lines(queue.out);
    for (std::string line; std::getline(lines, line);) {
      const size_t bar = line.find('|');
      if (bar != std::string::npos) state_of[Trim(line.substr(0, bar))] = Trim(line.substr(bar + 1));
    }
    for (auto it = pending_.begin(); it != pending_.end();) {
      const auto listed = state_of.find(it->second.slurm_id);
      std::string state;
      if (listed != state_of.end()) {
        if (!IsTerminal(listed->second)) {
          ++it;
          continue;
        }
        state = listed->second;
      } else {
        state = FinalState(it->second.slurm_id);
      }
      finished_.emplace_back(it->first, Collect(it->second, state));
      it = pending_.erase(it);
    }
  }

  // The state of a job squeue no longer knows: sacct where accounting runs,
  // else scontrol (which remembers finished jobs for MinJobAge).
  std::string FinalState(const std::string& slurm_id) const {
    const ToolRun acct = RunTool({Tool("sacct"), "-n", "-P", "-X", "-o", "State", "-j", slurm_id});
    // "CANCELLED by 1000" -> "CANCELLED".
    if (acct.status == 0 && !Trim(acct.out).empty()) {
      const std::string first = FirstLine(acct.out);
      return first.substr(0, first.find(' '));
    }
    const ToolRun show = RunTool({Tool("scontrol"), "show", "job", "-o", slurm_id});
    const size_t at = show.out.find("JobState=");
    if (show.status != 0 || at == std::string::npos) return "";
    const size_t from = at + std::string("JobState=").size();
    return show.out.substr(from, show.out.find(' ', from) - from);
  }

  JobResult Collect(const Pending& p, const std::string& state) const {
    // A script that ran to its end wrote the result before exiting; on a
    // network file system the rename may show a moment late.
    const bool ran_out = state == "COMPLETED" || state == "FAILED";
    for (int attempt = 0; ran_out && !fs::exists(p.result_path) && attempt < 50; ++attempt) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return ReadSlurmResult(p.job, p.result_path, state);
  }

  static constexpr double kControllerPatienceS = 300.0;

  SlurmOptions options_;
  int next_id_ = 0;
  int failed_polls_ = 0;
  std::map<int, Pending> pending_;
  std::vector<std::pair<int, JobResult>> finished_;
};

}  // namespace

bool SlurmOptions::IsValid(std::string* why) const {
  if (cpus_per_task < 1) return *why = "cpus: must be >= 1", false;
  if (!(poll_s >= 0.1 && poll_s <= 600.0)) return *why = "poll: must be in [0.1, 600] seconds", false;
  return true;
}

SlurmOptions ParseSlurmOptions(const std::vector<std::string>& extra) {
  SlurmOptions o;
  const auto bad = [](const std::string& item, const std::string& what) {
    return InputError("--backend-option " + item + ": " + what);
  };
  for (const std::string& item : extra) {
    const size_t eq = item.find('=');
    if (eq == std::string::npos) throw bad(item, "not KEY=VALUE");
    const std::string key = item.substr(0, eq), value = item.substr(eq + 1);
    const auto number = [&] {
      try {
        size_t used = 0;
        const double v = std::stod(value, &used);
        if (used == value.size()) return v;
      } catch (const std::exception&) {
      }
      throw bad(item, "'" + value + "' is not a number");
    };
    if (key == "partition") {
      o.partition = value;
    } else if (key == "account") {
      o.account = value;
    } else if (key == "cpus") {
      const double v = number();
      if (v != std::floor(v) || v < 1 || v > 4096) throw bad(item, "must be a whole number in [1, 4096]");
      o.cpus_per_task = static_cast<int>(v);
    } else if (key == "mem") {
      o.mem = value;
    } else if (key == "sbatch") {
      o.sbatch.push_back(value);
    } else if (key == "poll") {
      o.poll_s = number();
    } else if (key == "tool_dir") {
      o.tool_dir = value;
    } else {
      throw bad(item,
                "unknown key for the slurm backend (partition, account, cpus, mem, sbatch, poll, tool_dir)");
    }
  }
  std::string why;
  if (!o.IsValid(&why)) throw InputError("--backend-option " + why);
  return o;
}

std::vector<std::string> SlurmSubmitArgs(const Job& job, const SlurmOptions& options) {
  std::string name = job.name;
  for (char& c : name) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_' && c != '.') c = '_';
  }
  std::vector<std::string> args = {"--parsable",
                                   "--job-name=simslam-" + name,
                                   "--chdir=" + job.work_dir,
                                   "--output=" + job.log_path,
                                   "--open-mode=append",
                                   "--cpus-per-task=" + std::to_string(options.cpus_per_task)};
  if (job.timeout_s > 0.0) {
    // Slurm's limit is a backstop in whole minutes, a minute past the
    // script's own `timeout`, so that one reports the time-out first.
    args.push_back("--time=" + std::to_string(static_cast<long>(std::ceil(job.timeout_s / 60.0)) + 1));
  }
  if (!options.partition.empty()) args.push_back("--partition=" + options.partition);
  if (!options.account.empty()) args.push_back("--account=" + options.account);
  if (!options.mem.empty()) args.push_back("--mem=" + options.mem);
  args.insert(args.end(), options.sbatch.begin(), options.sbatch.end());
  return args;
}

std::string SlurmJobScript(const Job& job, const std::string& result_path) {
  const bool limited = job.timeout_s > 0.0;
  std::ostringstream s;
  s << "#!/bin/bash\n"
    << "# simslam suite job " << ShellQuote(job.name)
    << " (backend slurm): its commands in order, the first\n"
    << "# failure ends it; the result file records how each command ended.\n"
    << "set -u\n"
    << "result=" << ShellQuote(result_path) << "\n";
  if (limited) s << "deadline=$(( $(date +%s) + " << static_cast<long>(std::ceil(job.timeout_s)) << " ))\n";
  s << ": >\"$result.tmp\"\n"
    << "finish() {\n"
    << "  timed=0\n";
  // coreutils' timeout exits 124 (TERM sufficed) or 137 (it had to KILL).
  if (limited) {
    s << "  if [ \"$1\" -eq 124 ] || [ \"$1\" -eq 137 ]; then [ \"$(date +%s)\" -ge \"$deadline\" ] && "
         "timed=1; fi\n";
  }
  s << "  echo \"end $1 $timed\" >>\"$result.tmp\"\n"
    << "  mv -f \"$result.tmp\" \"$result\"\n"
    << "  exit \"$1\"\n"
    << "}\n";
  for (size_t i = 0; i < job.commands.size(); ++i) {
    std::string argv;
    for (const std::string& a : job.commands[i]) argv += " " + ShellQuote(a);
    s << "printf '%s\\n' " << ShellQuote("$ " + CommandLine(job.commands[i])) << "\n"
      << "start=$(date +%s.%N)\n";
    if (limited) {
      s << "left=$(( deadline - $(date +%s) )); [ \"$left\" -gt 0 ] || left=1\n"
        << "timeout -k 3 \"$left\"" << argv << " </dev/null\n";
    } else {
      s << argv.substr(1) << " </dev/null\n";
    }
    s << "status=$?\n"
      << "echo \"command " << i << " $status $start $(date +%s.%N)\" >>\"$result.tmp\"\n"
      << "[ \"$status\" -eq 0 ] || finish \"$status\"\n";
  }
  s << "finish 0\n";
  return s.str();
}

JobResult ReadSlurmResult(const Job& job, const std::string& result_path,
                          const std::string& scheduler_state) {
  std::string text = ReadText(result_path);
  const bool complete = !text.empty();
  if (!complete) text = ReadText(result_path + ".tmp");
  JobResult r;
  double first_start = 0.0, last_end = 0.0;
  int last_status = 0;
  bool ended = false, timed = false;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    std::istringstream fields(line);
    std::string kind;
    fields >> kind;
    if (kind == "command") {
      int index = 0, status = 0;
      double start = 0.0, end = 0.0;
      if (!(fields >> index >> status >> start >> end)) continue;
      if (r.command_wall_s.empty()) first_start = start;
      r.command_wall_s.push_back(end - start);
      last_end = end;
      last_status = status;
    } else if (kind == "end") {
      int status = 0, timed_flag = 0;
      if (fields >> status >> timed_flag) {
        ended = true;
        last_status = status;
        timed = timed_flag != 0;
      }
    }
  }
  r.wall_s = r.command_wall_s.empty() ? 0.0 : last_end - first_start;
  const int ran = static_cast<int>(r.command_wall_s.size());
  const auto command_of = [&](int index) {
    return index < static_cast<int>(job.commands.size()) ? CommandLine(job.commands[index])
                                                         : std::string("?");
  };
  const std::string timeout_text = std::to_string(static_cast<int>(job.timeout_s));
  if (complete && ended && last_status == 0 && ran == static_cast<int>(job.commands.size())) {
    r.ok = true;
    return r;
  }
  if (complete && ended) {
    r.failed_command = std::max(ran - 1, 0);
    r.exit_status = last_status;
    r.timed_out = timed;
    r.message = timed ? "timed out after " + timeout_text + " s: " + command_of(r.failed_command)
                      : "exit status " + std::to_string(last_status) + ": " + command_of(r.failed_command);
    return r;
  }
  // Slurm ended the job before the script could finish (or it never started).
  r.failed_command = ran;
  r.exit_status = 128 + SIGKILL;
  r.timed_out = scheduler_state == "TIMEOUT";
  const std::string state = scheduler_state.empty() ? "an unknown state" : scheduler_state;
  if (r.timed_out) {
    r.message = "timed out (Slurm time limit) after " + timeout_text + " s: " + command_of(ran);
  } else if (ran == 0 && text.empty()) {
    r.message = "Slurm job ended as " + state + " before it ran (see " + job.log_path + ")";
  } else {
    r.message = "Slurm job ended as " + state + " during: " + command_of(ran);
  }
  return r;
}

std::unique_ptr<Backend> CreateSlurmBackend(const BackendOptions& options) {
  return std::make_unique<SlurmBackend>(ParseSlurmOptions(options.extra));
}

}  // namespace simslam
