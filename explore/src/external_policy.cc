// An external agent as the policy: a child process (the command through
// /bin/sh -c) reads one observation line per step on stdin and answers one
// action line on stdout (the protocol is in docs/explore.md, "External agents").
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <thread>

#include "policies.h"
#include "simslam/core/error.h"

extern char** environ;

namespace simslam {
namespace {

constexpr int kProtocolVersion = 1;
// What an error message quotes of the agent's output, at most.
constexpr size_t kQuoteChars = 120;
// How much of the agent's stderr is kept for error messages.
constexpr size_t kStderrTail = 4096;

// Paths go into a space-separated line: '%', whitespace and control
// characters become %XX (urllib.parse.unquote reverses it); empty is "-".
std::string EncodeField(const std::string& s) {
  if (s.empty()) return "-";
  std::string out;
  for (const unsigned char c : s) {
    if (c == '%' || c <= ' ' || c == 0x7f) {
      char buffer[4];
      std::snprintf(buffer, sizeof(buffer), "%%%02X", c);
      out += buffer;
    } else {
      out += static_cast<char>(c);
    }
  }
  return out;
}

// The agent's text made safe for a one-line message.
std::string Quote(const std::string& s) {
  std::string out;
  for (const unsigned char c : s.substr(0, kQuoteChars))
    out += (c < ' ' || c == 0x7f) ? '?' : static_cast<char>(c);
  if (s.size() > kQuoteChars) out += "...";
  return "'" + out + "'";
}

std::string LastLine(const std::string& text) {
  size_t end = text.find_last_not_of("\r\n \t");
  if (end == std::string::npos) return "";
  const size_t begin = text.rfind('\n', end);
  return text.substr(begin == std::string::npos ? 0 : begin + 1,
                     end + 1 - (begin == std::string::npos ? 0 : begin + 1));
}

class ExternalPolicy : public ExplorationPolicy {
 public:
  explicit ExternalPolicy(const PolicyOptions& options) : options_(options) {
    // stdin is a socket so that writing to an agent that has gone away fails
    // with EPIPE (send's MSG_NOSIGNAL) instead of killing us with SIGPIPE.
    int in_pair[2], out_pipe[2], err_pipe[2];
    if (socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, in_pair) != 0 || pipe2(out_pipe, O_CLOEXEC) != 0 ||
        pipe2(err_pipe, O_CLOEXEC) != 0) {
      throw InputError(Prefix() + "cannot create pipes: " + std::strerror(errno));
    }
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, in_pair[1], STDIN_FILENO);
    posix_spawn_file_actions_adddup2(&actions, out_pipe[1], STDOUT_FILENO);
    posix_spawn_file_actions_adddup2(&actions, err_pipe[1], STDERR_FILENO);
    posix_spawnattr_t attributes;
    posix_spawnattr_init(&attributes);
    // Its own process group, so that shutting it down reaches the shell's children.
    posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETPGROUP);
    posix_spawnattr_setpgroup(&attributes, 0);
    std::string command = options.agent_command;
    char sh[] = "/bin/sh", dash_c[] = "-c";
    char* argv[] = {sh, dash_c, command.data(), nullptr};
    const int status = posix_spawn(&pid_, "/bin/sh", &actions, &attributes, argv, environ);
    posix_spawn_file_actions_destroy(&actions);
    posix_spawnattr_destroy(&attributes);
    close(in_pair[1]);
    close(out_pipe[1]);
    close(err_pipe[1]);
    to_agent_ = in_pair[0];
    from_agent_ = out_pipe[0];
    agent_stderr_ = err_pipe[0];
    if (status != 0) {
      pid_ = -1;
      throw InputError(Prefix() + "cannot start /bin/sh: " + std::strerror(status));
    }
    // The greeting: protocol version and action mode; no answer expected.
    // A failed write shows at the first step, with the agent's exit status.
    Send("simslam_explore " + std::to_string(kProtocolVersion) + " " + ActionModeName(options.mode) + "\n");
  }

  ~ExternalPolicy() override {
    CloseFd(&to_agent_);  // EOF on its stdin: the agent's cue to exit
    if (pid_ > 0) {
      if (!WaitExit(std::chrono::milliseconds(1000)) && pid_ > 0) {
        kill(-pid_, SIGTERM);
        if (!WaitExit(std::chrono::milliseconds(500)) && pid_ > 0) {
          kill(-pid_, SIGKILL);
          waitpid(pid_, nullptr, 0);
        }
      }
    }
    CloseFd(&from_agent_);
    CloseFd(&agent_stderr_);
  }

  ExploreDecision Decide(const ExploreObservation& observation) override {
    std::ostringstream line;
    line.precision(9);
    char stamp[32];
    std::snprintf(stamp, sizeof(stamp), "%.9f", static_cast<double>(observation.t_ns) * 1e-9);
    line << "obs " << observation.step << " " << stamp << " " << TrackingStateName(observation.tracking)
         << " ";
    if (observation.T_world_camera) {
      const Eigen::Vector3d& t = observation.T_world_camera->translation();
      const Eigen::Quaterniond& q = observation.T_world_camera->quaternion();
      line << t.x() << " " << t.y() << " " << t.z() << " " << q.x() << " " << q.y() << " " << q.z() << " "
           << q.w();
    } else {
      line << "lost";
    }
    line << " " << (observation.bumped ? 1 : 0) << " " << EncodeField(observation.rgb_path) << " "
         << EncodeField(observation.depth_path) << " " << EncodeField(observation.grid_path) << "\n";
    if (!Send(line.str())) Fail(observation.step, "");
    return Parse(observation.step, ReadLine(observation.step));
  }

 private:
  std::string Prefix() const { return "external agent '" + options_.agent_command + "': "; }

  bool Send(const std::string& text) {
    size_t sent = 0;
    while (sent < text.size()) {
      const ssize_t n = send(to_agent_, text.data() + sent, text.size() - sent, MSG_NOSIGNAL);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) return false;
      sent += static_cast<size_t>(n);
    }
    return true;
  }

  // The agent's next stdout line; drains stderr meanwhile so it never blocks on it.
  std::string ReadLine(int step) {
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(options_.agent_timeout_s);
    while (true) {
      const size_t newline = stdout_buffer_.find('\n');
      if (newline != std::string::npos) {
        std::string result = stdout_buffer_.substr(0, newline);
        stdout_buffer_.erase(0, newline + 1);
        if (!result.empty() && result.back() == '\r') result.pop_back();
        return result;
      }
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) {
        char seconds[32];
        std::snprintf(seconds, sizeof(seconds), "%g", options_.agent_timeout_s);
        throw InputError(Prefix() + "no answer to step " + std::to_string(step) + " within " + seconds +
                         " s" + StderrNote());
      }
      pollfd fds[2] = {{from_agent_, POLLIN, 0}, {agent_stderr_, POLLIN, 0}};
      const int ready = poll(fds, agent_stderr_ >= 0 ? 2 : 1, static_cast<int>(left.count()));
      if (ready < 0 && errno != EINTR) throw InputError(Prefix() + "poll failed: " + std::strerror(errno));
      if (ready <= 0) continue;
      char buffer[4096];
      if (fds[1].revents & (POLLIN | POLLHUP)) {
        const ssize_t n = read(agent_stderr_, buffer, sizeof(buffer));
        if (n > 0) {
          stderr_tail_.append(buffer, static_cast<size_t>(n));
          if (stderr_tail_.size() > kStderrTail) stderr_tail_.erase(0, stderr_tail_.size() - kStderrTail);
        } else {
          CloseFd(&agent_stderr_);
        }
      }
      if (fds[0].revents & (POLLIN | POLLHUP)) {
        const ssize_t n = read(from_agent_, buffer, sizeof(buffer));
        if (n > 0) {
          stdout_buffer_.append(buffer, static_cast<size_t>(n));
        } else if (n == 0 || errno != EINTR) {
          Fail(step, stdout_buffer_);
        }
      }
    }
  }

  // The agent closed its stdout or stdin: it has exited (or is about to).
  [[noreturn]] void Fail(int step, const std::string& partial) {
    // Collect what it wrote to stderr on the way out.
    if (agent_stderr_ >= 0) {
      char buffer[4096];
      ssize_t n = 0;
      pollfd fd = {agent_stderr_, POLLIN, 0};
      while (poll(&fd, 1, 200) > 0 && (n = read(agent_stderr_, buffer, sizeof(buffer))) > 0) {
        stderr_tail_.append(buffer, static_cast<size_t>(n));
      }
    }
    std::string how = "exited";
    int status = 0;
    if (pid_ > 0 && WaitExit(std::chrono::milliseconds(1000), &status)) {
      how = WIFEXITED(status) ? "exited with status " + std::to_string(WEXITSTATUS(status))
                              : "was killed by signal " + std::to_string(WTERMSIG(status));
    } else {
      how = "closed its output";
    }
    std::string message = Prefix() + how + " before answering step " + std::to_string(step);
    if (!partial.empty()) message += " (it printed " + Quote(partial) + ")";
    throw InputError(message + StderrNote());
  }

  std::string StderrNote() const {
    const std::string last = LastLine(stderr_tail_);
    return last.empty() ? "" : "; its stderr: " + Quote(last);
  }

  ExploreDecision Parse(int step, const std::string& answer) {
    std::istringstream in(answer);
    std::string word;
    in >> word;
    ExploreDecision decision;
    const bool discrete = options_.mode == ActionMode::kDiscrete;
    bool ok = false;
    if (word == "done") {
      decision.done = true;
      decision.reason = "the external agent answered done";
      ok = true;
    } else if (word == "stop") {
      ok = true;
    } else if (discrete && (word == "forward" || word == "left" || word == "right")) {
      decision.action.kind = word == "forward" ? ExploreAction::kForward
                             : word == "left"  ? ExploreAction::kTurnLeft
                                               : ExploreAction::kTurnRight;
      ok = true;
    } else if (!discrete && word == "vel") {
      decision.action.kind = ExploreAction::kVelocity;
      ok = static_cast<bool>(in >> decision.action.v_mps >> decision.action.omega_radps) &&
           std::isfinite(decision.action.v_mps) && std::isfinite(decision.action.omega_radps);
    }
    std::string rest;
    if (ok && !(in >> rest)) return decision;
    throw InputError(Prefix() + "printed " + Quote(answer) + " for step " + std::to_string(step) +
                     " (expected " +
                     (discrete ? "forward, left, right, stop or done" : "vel V OMEGA, stop or done") +
                     " in " + ActionModeName(options_.mode) + " mode)" + StderrNote());
  }

  bool WaitExit(std::chrono::milliseconds limit, int* status = nullptr) {
    const auto deadline = std::chrono::steady_clock::now() + limit;
    int local = 0;
    while (true) {
      const pid_t r = waitpid(pid_, &local, WNOHANG);
      if (r == pid_) {
        if (status) *status = local;
        pid_ = -1;
        return true;
      }
      if (r < 0 && errno != EINTR) {  // not our child any more: nothing to wait for
        pid_ = -1;
        return false;
      }
      if (std::chrono::steady_clock::now() >= deadline) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }

  static void CloseFd(int* fd) {
    if (*fd >= 0) close(*fd);
    *fd = -1;
  }

  PolicyOptions options_;
  pid_t pid_ = -1;
  int to_agent_ = -1, from_agent_ = -1, agent_stderr_ = -1;
  std::string stdout_buffer_, stderr_tail_;
};

}  // namespace

std::unique_ptr<ExplorationPolicy> MakeExternalPolicy(const PolicyOptions& options) {
  return std::make_unique<ExternalPolicy>(options);
}

}  // namespace simslam
