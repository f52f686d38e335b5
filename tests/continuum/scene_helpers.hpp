// Helpers shared by the continuum model tests: a scene on an incline, the hold-up of a profile.
#pragma once

#include <cstddef>
#include <numbers>

#include "basalt/continuum/profile.hpp"
#include "basalt/continuum/scene.hpp"

namespace basalt::continuum::test_support {

inline constexpr double deg = std::numbers::pi / 180.0;

inline ContinuumScene scene(double theta, double R_a, double M = 24.0) {
  ContinuumScene s;
  s.theta_deg = theta;
  s.R_a = R_a;
  s.hold_up = M;
  return s;
}

// int phi dz by the trapezoid rule on the profile's own mesh.
inline double mass(const Profile& p) {
  double m = 0;
  for (std::size_t i = 1; i < p.size(); ++i) m += 0.5 * (p.z[i] - p.z[i - 1]) * (p.phi[i] + p.phi[i - 1]);
  return m;
}

}  // namespace basalt::continuum::test_support
