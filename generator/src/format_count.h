/// @file format_count.h
/// @brief Counts in limit messages: two significant digits ("1e+10", "4.2e+06").
#pragma once

#include <cstdio>
#include <string>

namespace wellspaced {

inline std::string formatCount(double n) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2g", n);
  return buf;
}

}  // namespace wellspaced
