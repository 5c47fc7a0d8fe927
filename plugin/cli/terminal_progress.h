// A progress line per phase on a terminal (stderr), its percentage updated in place.
#pragma once

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <string>

namespace wellspaced::cli {

class TerminalProgress {
 public:
  explicit TerminalProgress(bool enabled) : enabled_(enabled && ::isatty(STDERR_FILENO)) {}
  ~TerminalProgress() { finish(); }
  TerminalProgress(const TerminalProgress&) = delete;
  TerminalProgress& operator=(const TerminalProgress&) = delete;

  void operator()(const std::string& phase, double fraction) {
    if (!enabled_) return;
    if (phase != phase_) {
      finish();
      phase_ = phase;
      start_ = std::chrono::steady_clock::now();
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    std::fprintf(stderr, "\r%-10s %5.1f%%  %7.2f s", phase.c_str(), 100 * fraction, seconds);
    std::fflush(stderr);
  }
  /// Close the current phase's line with its elapsed time.
  void finish() {
    if (enabled_ && !phase_.empty()) {
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
      std::fprintf(stderr, "\r%-10s  done   %7.2f s\n", phase_.c_str(), seconds);
    }
    phase_.clear();
  }

 private:
  bool enabled_;
  std::string phase_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace wellspaced::cli
