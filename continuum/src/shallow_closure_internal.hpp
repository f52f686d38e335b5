// Internal pieces of the closure table shared by its translation units (not installed API):
// degrees, and numbers as the table file and the messages write them.
#pragma once

#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

namespace basalt::continuum::shallow {

inline constexpr double deg = std::numbers::pi / 180.0;

// 17 significant digits: a number of the table file reads back exactly.
inline std::string num(double x) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}

// 6 significant digits: the provenance and the messages.
inline std::string short_num(double x) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.6g", x);
  return buf;
}

inline std::string list(const std::vector<double>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.6g", v[i]);
    if (i) s += ", ";
    s += buf;
  }
  return s + "]";
}

}  // namespace basalt::continuum::shallow
