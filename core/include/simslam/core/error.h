// Error kinds: InputError for bad user files and arguments (one line, exit 2),
// SIMSLAM_CHECK for our own bugs (abort with file:line).
#pragma once

#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace simslam {

// Bad input from a user: the message is the complete one-line report, e.g.
// "configs/x.yaml:12: camera.fx: must be > 0". The CLI prints it and exits 2.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Exit status for bad input, as the command line documents.
inline constexpr int kExitBadInput = 2;

[[noreturn]] inline void CheckFailed(const char* expr, const char* file, int line) {
  std::fprintf(stderr, "%s:%d: internal check failed: %s\n", file, line, expr);
  std::abort();
}

}  // namespace simslam

#define SIMSLAM_CHECK(cond) ((cond) ? (void)0 : ::simslam::CheckFailed(#cond, __FILE__, __LINE__))
