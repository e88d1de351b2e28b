// The `local` backend: jobs as child processes of this machine, at most
// `parallel` at once, each command in its own process group so a timeout
// kills everything it started.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <mutex>
#include <set>
#include <thread>

#include "simslam/core/error.h"
#include "simslam/suite/backend.h"

namespace simslam {
namespace {

using Clock = std::chrono::steady_clock;

// The running process groups, visible to the signal handler: the children
// are in their own groups, so a Ctrl-C at the terminal does not reach them
// and the handler takes them down before the suite itself goes.
constexpr int kMaxGroups = 256;
std::atomic<pid_t> g_groups[kMaxGroups];
struct sigaction g_old_int, g_old_term;

void KillGroupsAndDie(int sig) {
  for (std::atomic<pid_t>& g : g_groups) {
    const pid_t group = g.load();
    if (group > 0) kill(-group, SIGKILL);
  }
  signal(sig, SIG_DFL);
  raise(sig);
}

void TrackGroup(pid_t group, bool running) {
  for (std::atomic<pid_t>& g : g_groups) {
    pid_t expected = running ? 0 : group;
    if (g.compare_exchange_strong(expected, running ? group : 0)) return;
  }
}

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

// Only async-signal-safe calls between fork and exec (the suite has threads).
void WriteAll(int fd, const char* text) {
  size_t left = std::strlen(text);
  while (left > 0) {
    const ssize_t n = write(fd, text, left);
    if (n <= 0) return;
    text += n;
    left -= static_cast<size_t>(n);
  }
}

std::string CommandLine(const std::vector<std::string>& argv) {
  std::string line;
  for (const std::string& a : argv) line += (line.empty() ? "" : " ") + a;
  return line;
}

class LocalBackend final : public Backend {
 public:
  explicit LocalBackend(int parallel) {
    struct sigaction action = {};
    action.sa_handler = KillGroupsAndDie;
    sigemptyset(&action.sa_mask);
    sigaction(SIGINT, &action, &g_old_int);
    sigaction(SIGTERM, &action, &g_old_term);
    for (int i = 0; i < parallel; ++i) workers_.emplace_back([this] { Work(); });
  }
  ~LocalBackend() override {
    {
      std::lock_guard lock(mutex_);
      stopping_ = true;
      for (pid_t group : running_) kill(-group, SIGKILL);
    }
    queue_cv_.notify_all();
    for (std::thread& t : workers_) t.join();
    sigaction(SIGINT, &g_old_int, nullptr);
    sigaction(SIGTERM, &g_old_term, nullptr);
  }

  int Submit(Job job) override {
    std::lock_guard lock(mutex_);
    const int id = next_id_++;
    queue_.emplace_back(id, std::move(job));
    queue_cv_.notify_one();
    return id;
  }

  std::pair<int, JobResult> WaitAny() override {
    std::unique_lock lock(mutex_);
    done_cv_.wait(lock, [this] { return !done_.empty(); });
    auto result = std::move(done_.front());
    done_.pop_front();
    return result;
  }

  std::string Name() const override { return "local"; }

 private:
  void Work() {
    while (true) {
      std::pair<int, Job> item;
      {
        std::unique_lock lock(mutex_);
        queue_cv_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
        if (stopping_) return;
        item = std::move(queue_.front());
        queue_.pop_front();
      }
      JobResult result = Run(item.second);
      std::lock_guard lock(mutex_);
      done_.emplace_back(item.first, std::move(result));
      done_cv_.notify_one();
    }
  }

  JobResult Run(const Job& job) {
    JobResult r;
    const Clock::time_point start = Clock::now();
    const int log = open(job.log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (log < 0) {
      r.message = job.log_path + ": cannot open log: " + std::strerror(errno);
      r.exit_status = 127;
      r.failed_command = 0;
      return r;
    }
    const int null_in = open("/dev/null", O_RDONLY | O_CLOEXEC);
    const bool limited = job.timeout_s > 0.0;
    const Clock::time_point deadline =
        start + std::chrono::duration_cast<Clock::duration>(
                    std::chrono::duration<double>(limited ? job.timeout_s : 0));
    r.ok = true;
    for (size_t i = 0; i < job.commands.size() && r.ok; ++i) {
      const std::vector<std::string>& command = job.commands[i];
      const std::string header = "$ " + CommandLine(command) + "\n";
      WriteAll(log, header.c_str());
      std::vector<char*> argv;
      for (const std::string& a : command) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      const std::string exec_failed = "cannot execute " + command[0] + "\n";
      const Clock::time_point command_start = Clock::now();
      pid_t pid;
      {
        // No new child while the destructor kills the running ones.
        std::lock_guard lock(mutex_);
        if (stopping_) break;
        pid = fork();
        if (pid == 0) {
          setpgid(0, 0);
          if (chdir(job.work_dir.c_str()) != 0) {
            WriteAll(log, "cannot enter the job's folder\n");
            _exit(127);
          }
          dup2(null_in, 0);
          dup2(log, 1);
          dup2(log, 2);
          execv(argv[0], argv.data());
          WriteAll(log, exec_failed.c_str());
          _exit(127);
        }
        if (pid > 0) {
          setpgid(pid, pid);  // also in the parent: no race with a kill below
          running_.insert(pid);
          TrackGroup(pid, true);
        }
      }
      if (pid < 0) {
        r.ok = false;
        r.exit_status = 127;
        r.failed_command = static_cast<int>(i);
        r.message = std::string("fork failed: ") + std::strerror(errno);
        break;
      }
      int status = 0;
      bool term_sent = false;
      Clock::time_point term_time;
      while (true) {
        const pid_t w = waitpid(pid, &status, WNOHANG);
        if (w == pid) break;
        if (w < 0 && errno != EINTR) break;
        const Clock::time_point now = Clock::now();
        if (limited && !term_sent && now >= deadline) {
          kill(-pid, SIGTERM);
          term_sent = true;
          term_time = now;
          r.timed_out = true;
        } else if (term_sent && now - term_time > std::chrono::seconds(3)) {
          kill(-pid, SIGKILL);
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
      // Whatever the command left running in its group goes with it.
      kill(-pid, SIGKILL);
      {
        std::lock_guard lock(mutex_);
        running_.erase(pid);
        TrackGroup(pid, false);
      }
      r.command_wall_s.push_back(Seconds(Clock::now() - command_start));
      const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      if (code != 0 || r.timed_out) {
        r.ok = false;
        r.exit_status = code;
        r.failed_command = static_cast<int>(i);
        r.message = r.timed_out ? "timed out after " + std::to_string(static_cast<int>(job.timeout_s)) +
                                      " s: " + CommandLine(command)
                                : "exit status " + std::to_string(code) + ": " + CommandLine(command);
      }
    }
    if (r.ok && r.command_wall_s.size() != job.commands.size()) {
      r.ok = false;
      r.exit_status = 128 + SIGKILL;
      r.failed_command = static_cast<int>(r.command_wall_s.size());
      r.message = "cancelled";
    }
    if (null_in >= 0) close(null_in);
    close(log);
    r.wall_s = Seconds(Clock::now() - start);
    return r;
  }

  std::mutex mutex_;
  std::condition_variable queue_cv_, done_cv_;
  std::deque<std::pair<int, Job>> queue_;
  std::deque<std::pair<int, JobResult>> done_;
  std::set<pid_t> running_;
  std::vector<std::thread> workers_;
  int next_id_ = 0;
  bool stopping_ = false;
};

}  // namespace

std::unique_ptr<Backend> CreateLocalBackend(const BackendOptions& options) {
  if (options.parallel < 1 || options.parallel > kMaxGroups) throw InputError("-j: must be in 1..256");
  if (!options.extra.empty()) {
    throw InputError("--backend-option: the local backend takes none (got '" + options.extra[0] + "')");
  }
  return std::make_unique<LocalBackend>(options.parallel);
}

}  // namespace simslam
