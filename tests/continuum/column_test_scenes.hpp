// Scenes shared by the column tests.
#pragma once

#include "basalt/continuum/scene.hpp"

namespace basalt::continuum::test {

// The formulation notes' main case: theta = 25 deg, R_a = 0.45, hold-up M = 22.
inline ContinuumScene main_case() {
  ContinuumScene s;
  s.theta_deg = 25.0;
  s.R_a = 0.45;
  s.hold_up = 22.0;
  return s;
}

}  // namespace basalt::continuum::test
