// A sphere on the flat frictional wall: sliding and rolling accelerations.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "dem_test_util.hpp"

using namespace basalt::dem;
using namespace basalt::dem::test;

namespace {
struct Fit {
  double accel, spin_accel;
};
/// Release a sphere at its equilibrium overlap on the plane z = 0 tilted by theta and fit
/// x(t) = a0 + a1 t + a t^2 / 2 (and w_y likewise) over t in [t0, t1] after the transient.
Fit incline(double theta_deg, double mu_pw) {
  Material m = test_material(0.8, 0.5);
  BaseSpec b;
  b.kind = BaseKind::flat;
  b.wall_friction = mu_pw;
  RunSpec r = test_run(5e-6);
  const double L = 0.05;
  Engine eng(m, b, r, L, L, BaseLayer{}, true);
  eng.set_theta_deg(theta_deg);
  const double R = 0.5 * m.d, mass = m.density * 4.0 / 3.0 * M_PI * R * R * R;
  const double th = theta_deg * M_PI / 180;
  const PairParams& p = eng.pair_params(ContactKind::flow_wall);
  const double delta = std::pow(mass * 9.81 * std::cos(th) / ((4.0 / 3.0) * p.E_star * std::sqrt(R)), 2.0 / 3.0);
  eng.add_particle(0.01, 0.02, R - delta, R);
  const double t0 = 0.02, t1 = 0.12;
  double S[3][3] = {{0}}, bx[3] = {0}, bw[3] = {0};
  double x_unwrapped = 0, x_prev = eng.x()[0];
  while (eng.time() < t1) {
    eng.step();
    double dx = eng.x()[0] - x_prev;
    dx -= L * std::round(dx / L);
    x_unwrapped += dx;
    x_prev = eng.x()[0];
    if (eng.time() < t0) continue;
    const double t = eng.time(), phi[3] = {1, t, 0.5 * t * t};
    for (int a = 0; a < 3; ++a) {
      for (int c = 0; c < 3; ++c) S[a][c] += phi[a] * phi[c];
      bx[a] += phi[a] * x_unwrapped;
      bw[a] += phi[a] * eng.wy()[0];
    }
  }
  // solve the 3x3 normal equations (Cramer)
  auto det3 = [](double M[3][3]) {
    return M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1]) -
           M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0]) +
           M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0]);
  };
  auto solve_last = [&](const double rhs[3]) {
    double M[3][3];
    for (int a = 0; a < 3; ++a)
      for (int c = 0; c < 3; ++c) M[a][c] = c == 2 ? rhs[a] : S[a][c];
    return det3(M) / det3(S);
  };
  const double a = solve_last(bx);
  // w_y(t) is linear in t: its slope is the coefficient of t in the same quadratic basis
  double M[3][3];
  for (int i = 0; i < 3; ++i)
    for (int c = 0; c < 3; ++c) M[i][c] = c == 1 ? bw[i] : S[i][c];
  const double alpha = det3(M) / det3(S);
  return {a, alpha};
}
}  // namespace

TEST(Incline, SlidesWithCoulombAccelerationBeyondSlipAngle) {
  // A free sphere slips only when tan(theta) > (7/2) mu_pw (below, friction can enforce
  // rolling). mu_pw = 0.5: slip beyond 60.3 deg; here 65 deg.
  const double theta = 65, mu = 0.5, th = theta * M_PI / 180;
  const Fit f = incline(theta, mu);
  const double expected = 9.81 * (std::sin(th) - mu * std::cos(th));
  std::printf("theta %.0f, mu_pw %.1f: a = %.5f, Coulomb sliding %.5f (%+.3f%%)\n", theta, mu, f.accel,
              expected, 100 * (f.accel - expected) / expected);
  EXPECT_NEAR(f.accel, expected, 0.01 * expected);
}

TEST(Incline, SlidesWithLowWallFriction) {
  const double theta = 30, mu = 0.1, th = theta * M_PI / 180;  // tan 30 = 0.577 > 0.35
  const Fit f = incline(theta, mu);
  const double expected = 9.81 * (std::sin(th) - mu * std::cos(th));
  std::printf("theta %.0f, mu_pw %.1f: a = %.5f, Coulomb sliding %.5f (%+.3f%%)\n", theta, mu, f.accel,
              expected, 100 * (f.accel - expected) / expected);
  EXPECT_NEAR(f.accel, expected, 0.01 * expected);
  // friction torque spins the sphere up: d(w_y)/dt = 5 mu g cos(theta) / (2 R)
  const double alpha = 5 * mu * 9.81 * std::cos(th) / (2 * 0.0025);
  EXPECT_NEAR(f.spin_accel, alpha, 0.01 * alpha);
}

TEST(Incline, RollsWithoutSlippingBelowSlipAngle) {
  for (double theta : {15.0, 35.0}) {  // 35 deg > atan(mu_pw) = 26.6 deg, still rolling
    const double th = theta * M_PI / 180;
    const Fit f = incline(theta, 0.5);
    const double expected = 5.0 / 7.0 * 9.81 * std::sin(th);
    std::printf("theta %.0f, mu_pw 0.5: a = %.5f, rolling 5/7 g sin = %.5f (%+.3f%%)\n", theta,
                f.accel, expected, 100 * (f.accel - expected) / expected);
    EXPECT_NEAR(f.accel, expected, 0.01 * expected);
    // rolling: w_y = v / R, so d(w_y)/dt = a / R
    EXPECT_NEAR(f.spin_accel, expected / 0.0025, 0.01 * expected / 0.0025);
  }
}
