// Progress of a long run on stderr: a redrawn bar (frames, fps, ETA) on a
// terminal, a plain line every 10 % otherwise (logs, CI, Slurm). Wall time is
// only ever shown here, never written into outputs.
#pragma once

#include <chrono>
#include <string>

namespace simslam {

class Progress {
 public:
  // `enabled` false prints nothing (tests, --quiet).
  Progress(std::string label, int total, bool enabled);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  // Called after each finished frame (from one thread at a time).
  void Advance();

 private:
  void Print(bool final_line);

  std::string label_;
  int total_;
  int done_ = 0;
  bool enabled_;
  bool tty_;
  int last_decile_ = 0;
  std::chrono::steady_clock::time_point start_, last_draw_;
};

}  // namespace simslam
