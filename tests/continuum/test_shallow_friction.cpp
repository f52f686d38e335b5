// Basal closures of the depth-averaged solver against the h_stop fit they are built on.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "basalt/continuum/closures.hpp"
#include "basalt/continuum/shallow_friction.hpp"

namespace bc = basalt::continuum;
namespace bs = basalt::continuum::shallow;

namespace {
double tan_deg(double deg) { return std::tan(deg * std::numbers::pi / 180.0); }
}  // namespace

TEST(ShallowFriction, CoulombIsConstant) {
  const bs::BasalFriction f = bs::CoulombFriction{0.42};
  EXPECT_EQ(bs::basal_friction(f, 3.0, 0.0), 0.42);
  EXPECT_EQ(bs::basal_friction(f, 0.1, 5.0), 0.42);
}

// mu_stop(h) is tan theta_stop(h), the inverse of the library's h_stop fit.
TEST(ShallowFriction, PouliquenStopBranchIsTheHstopCurve) {
  const bs::PouliquenForterreFriction f;
  for (double h : {0.5, 2.0, 3.84, 10.0, 40.0})
    EXPECT_NEAR(f.mu_stop(h), tan_deg(bc::theta_stop_deg(h, f.hstop)), 1e-14) << h;
}

// A steady uniform layer has mu_b = tan(theta): the dynamic branch must give it at the flow rule
// Fr = beta h / h_stop(theta).
TEST(ShallowFriction, PouliquenDynamicBranchHoldsTheFlowRule) {
  const bs::PouliquenForterreFriction f;
  for (double theta : {21.0, 25.0, 30.0})
    for (double h : {5.0, 10.0, 40.0}) {
      const double froude = f.beta * h / bc::hstop_over_d(theta, f.hstop);
      if (froude < f.beta) continue;  // h below h_stop: no steady flow there
      EXPECT_NEAR(f.mu_b(h, froude), tan_deg(theta), 1e-13) << theta << " " << h;
    }
}

TEST(ShallowFriction, PouliquenBranchesJoin) {
  bs::PouliquenForterreFriction f;
  f.theta3_deg = f.hstop.theta1_deg + 2.0;  // some hysteresis: mu_start > mu_stop
  const double h = 6.0;
  EXPECT_DOUBLE_EQ(f.mu_b(h, 0.0), f.mu_start(h));
  EXPECT_GT(f.mu_start(h), f.mu_stop(h));
  EXPECT_DOUBLE_EQ(f.mu_b(h, f.beta), f.mu_stop(h));
  // continuous at Fr = beta from below, and the intermediate branch lies between start and stop
  EXPECT_NEAR(f.mu_b(h, f.beta * (1 - 1e-9)), f.mu_stop(h), 1e-9);
  const double mid = f.mu_b(h, 0.5 * f.beta);
  EXPECT_LT(mid, f.mu_start(h));
  EXPECT_GT(mid, f.mu_stop(h));
  // the dynamic branch rises with Fr towards tan theta2
  EXPECT_LT(f.mu_b(h, 0.5), f.mu_b(h, 1.0));
  EXPECT_LT(f.mu_b(h, 1.0), tan_deg(f.hstop.theta2_deg));
}
