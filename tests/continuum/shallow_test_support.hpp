// What the depth-averaged solver's tests share: the CFL number they step at and degrees.
#pragma once

#include <cmath>
#include <numbers>

namespace shallow_test {

inline constexpr double kPi = std::numbers::pi;
inline constexpr double kCfl = 0.45;

inline double sin_deg(double d) { return std::sin(d * kPi / 180.0); }
inline double cos_deg(double d) { return std::cos(d * kPi / 180.0); }

}  // namespace shallow_test
