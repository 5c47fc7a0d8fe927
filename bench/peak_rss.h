/// @file peak_rss.h
/// @brief The benchmarks' measure of memory: the kernel's peak resident set (Linux: VmHWM).
#pragma once

#include <cstdlib>
#include <fstream>
#include <string>

namespace wellspaced::bench {

/// Restart the kernel's peak resident set count, so that each workload's peak can be read
/// alone; false where that is not possible.
inline bool resetPeakRss() {
  std::ofstream clear("/proc/self/clear_refs");
  return bool(clear << "5");
}

/// The peak resident set since resetPeakRss() (or the start), in bytes (0 if unknown).
inline double peakRssBytes() {
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);)
    if (line.rfind("VmHWM:", 0) == 0) return std::atof(line.c_str() + 6) * 1024.0;
  return 0;
}

}  // namespace wellspaced::bench
