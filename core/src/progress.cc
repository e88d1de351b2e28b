// Progress bar on stderr (see progress.h).
#include "simslam/core/progress.h"

#include <unistd.h>

#include <cstdio>

namespace simslam {
namespace {

constexpr int kBarWidth = 30;
constexpr auto kRedrawInterval = std::chrono::milliseconds(100);  // a faster redraw only costs terminal time

}  // namespace

Progress::Progress(std::string label, int total, bool enabled)
    : label_(std::move(label)),
      total_(total),
      enabled_(enabled && total > 0),
      tty_(::isatty(STDERR_FILENO) != 0),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

Progress::~Progress() {
  if (enabled_ && tty_ && done_ > 0) std::fputc('\n', stderr);
}

void Progress::Advance() {
  ++done_;
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  if (tty_) {
    if (now - last_draw_ >= kRedrawInterval || done_ == total_) {
      last_draw_ = now;
      Print(false);
    }
    return;
  }
  const int decile = 10 * done_ / total_;
  if (decile > last_decile_) {
    last_decile_ = decile;
    Print(true);
  }
}

void Progress::Print(bool final_line) {
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double fps = elapsed > 0.0 ? done_ / elapsed : 0.0;
  const double eta = fps > 0.0 ? (total_ - done_) / fps : 0.0;
  if (final_line) {
    std::fprintf(stderr, "%s: %d/%d frames (%d%%), %.1f fps, ETA %.0f s\n", label_.c_str(), done_, total_,
                 100 * done_ / total_, fps, eta);
    return;
  }
  const int filled = kBarWidth * done_ / total_;
  std::string bar(static_cast<size_t>(filled), '=');
  bar.resize(kBarWidth, ' ');
  std::fprintf(stderr, "\r%s [%s] %d/%d frames %.1f fps ETA %.0f s ", label_.c_str(), bar.c_str(), done_,
               total_, fps, eta);
  std::fflush(stderr);
}

}  // namespace simslam
