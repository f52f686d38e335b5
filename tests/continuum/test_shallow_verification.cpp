// Verification of the depth-averaged solver (docs/shallow-numerics.md, "Verification"): order on a smooth
// solution, lake at rest, mass conservation, frictionless dam breaks against their exact
// solutions, and the Coulomb block. Each test prints its measured numbers ("measured:").
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <numbers>
#include <vector>

#include "basalt/continuum/shallow.hpp"
#include "shallow_test_support.hpp"

namespace bs = basalt::continuum::shallow;

namespace {

using shallow_test::cos_deg, shallow_test::kCfl, shallow_test::kPi, shallow_test::sin_deg;

bs::Scene scene(double theta_deg, double length, int cells, bs::BoundaryKind ends,
                bs::BasalFriction friction, double alpha = 1.25) {
  bs::Scene s;
  s.theta_deg = theta_deg;
  s.length = length;
  s.cells = cells;
  s.upstream.kind = s.downstream.kind = ends;
  s.alpha = alpha;
  s.friction = {friction};
  return s;
}

// Cell values of h and q from functions of x at the cell centres.
bs::State state_of(const bs::Scene& s, const std::function<double(double)>& h,
                   const std::function<double(double)>& q) {
  bs::State st;
  const double dx = s.length / s.cells;
  for (int i = 0; i < s.cells; ++i) {
    const double x = (i + 0.5) * dx;
    st.h.push_back(h(x));
    st.q.push_back(q(x));
  }
  return st;
}

double max_abs(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

// Cell averages of the fine solution over the coarse cells (fine cells per coarse cell: r).
std::vector<double> restrict_to(const std::vector<double>& fine, int r) {
  std::vector<double> c(fine.size() / r, 0.0);
  for (std::size_t i = 0; i < fine.size(); ++i) c[i / r] += fine[i] / r;
  return c;
}

double l1_difference(const std::vector<double>& a, const std::vector<double>& b, double dx) {
  double e = 0;
  for (std::size_t i = 0; i < a.size(); ++i) e += std::abs(a[i] - b[i]) * dx;
  return e;
}

// ---- exact dam-break solutions (frictionless, horizontal, alpha = K = 1, g = 1) -------------

// Depth of the Stoker solution (h_right > 0) or the Ritter solution (h_right = 0) at similarity
// variable xi = (x - x_dam)/t.
struct DamBreak {
  double h_left, h_right;
  double h_mid = 0, u_mid = 0, shock_speed = 0;

  DamBreak(double hl, double hr) : h_left(hl), h_right(hr) {
    if (hr <= 0) return;
    // Middle state: the rarefaction's u_m = 2 (c_l - c_m) equals the shock's
    // u_m = (h_m - h_r) sqrt((h_m + h_r)/(2 h_m h_r)); bisection on h_m in (h_r, h_l).
    double lo = hr, hi = hl;
    for (int it = 0; it < 200; ++it) {
      const double hm = 0.5 * (lo + hi);
      const double rarefaction = 2.0 * (std::sqrt(hl) - std::sqrt(hm));
      const double shock = (hm - hr) * std::sqrt((hm + hr) / (2.0 * hm * hr));
      (rarefaction > shock ? lo : hi) = hm;
    }
    h_mid = 0.5 * (lo + hi);
    u_mid = 2.0 * (std::sqrt(hl) - std::sqrt(h_mid));
    shock_speed = h_mid * u_mid / (h_mid - hr);
  }

  double h(double xi) const {
    const double cl = std::sqrt(h_left);
    if (xi <= -cl) return h_left;
    const double fan = (2.0 * cl - xi) * (2.0 * cl - xi) / 9.0;
    if (h_right <= 0) return xi < 2.0 * cl ? fan : 0.0;
    if (xi <= u_mid - std::sqrt(h_mid)) return fan;
    return xi < shock_speed ? h_mid : h_right;
  }
};

// Exact cell averages of h over the mesh (64-point midpoint rule per cell).
std::vector<double> dam_break_averages(const DamBreak& d, double length, int cells, double x_dam,
                                       double t) {
  std::vector<double> avg(cells, 0.0);
  const double dx = length / cells;
  constexpr int kSub = 64;
  for (int i = 0; i < cells; ++i)
    for (int k = 0; k < kSub; ++k) {
      const double x = (i + (k + 0.5) / kSub) * dx;
      avg[i] += d.h((x - x_dam) / t) / kSub;
    }
  return avg;
}

double dam_break_l1(double h_left, double h_right, int cells, double* min_h = nullptr) {
  constexpr double L = 100, x_dam = 50, t_end = 8;
  auto s = scene(0, L, cells, bs::BoundaryKind::wall, bs::CoulombFriction{0.0}, 1.0);
  bs::Solver solver(s, state_of(s, [&](double x) { return x < x_dam ? h_left : h_right; },
                                [](double) { return 0.0; }));
  double lowest = 0;
  while (solver.time() < t_end) {
    solver.step(kCfl, t_end - solver.time());
    for (double h : solver.state().h) lowest = std::min(lowest, h);
  }
  if (min_h) *min_h = lowest;
  const auto exact = dam_break_averages(DamBreak(h_left, h_right), L, cells, x_dam, t_end);
  return l1_difference(solver.state().h, exact, L / cells);
}

}  // namespace

// ---- (1) order on a smooth solution ----------------------------------------------------------

// A periodic, smooth, accelerating layer over a smooth bed with Coulomb friction (u > 0
// throughout, so the friction is smooth), against a run on 8x the finest mesh.
TEST(ShallowVerification, SecondOrderOnASmoothSolution) {
  constexpr double L = 100, t_end = 5;
  const double k = 2 * kPi / L;
  auto run = [&](int cells) {
    auto s = scene(20, L, cells, bs::BoundaryKind::periodic, bs::CoulombFriction{0.2});
    const double dx = L / cells;
    for (int i = 0; i < cells; ++i) s.bed.push_back(0.5 * std::cos(k * (i + 0.5) * dx));
    bs::Solver solver(s, state_of(
                             s, [&](double x) { return 5.0 + 0.5 * std::sin(k * x) - 0.5 * std::cos(k * x); },
                             [&](double x) {
                               const double h = 5.0 + 0.5 * std::sin(k * x) - 0.5 * std::cos(k * x);
                               return h * (2.0 + 0.2 * std::cos(k * x));
                             }));
    solver.advance_to(t_end, kCfl);
    return solver.state();
  };
  const std::vector<int> meshes{50, 100, 200, 400};
  const int reference_cells = 3200;
  const auto ref = run(reference_cells);
  std::vector<double> err_h, err_q;
  for (int n : meshes) {
    const auto st = run(n);
    const int r = reference_cells / n;
    err_h.push_back(l1_difference(st.h, restrict_to(ref.h, r), L / n));
    err_q.push_back(l1_difference(st.q, restrict_to(ref.q, r), L / n));
  }
  for (std::size_t i = 1; i < meshes.size(); ++i) {
    const double order_h = std::log2(err_h[i - 1] / err_h[i]);
    const double order_q = std::log2(err_q[i - 1] / err_q[i]);
    std::printf("measured: cells %d -> %d: L1(h) %.3e -> %.3e order %.3f; L1(q) %.3e -> %.3e order %.3f\n",
                meshes[i - 1], meshes[i], err_h[i - 1], err_h[i], order_h, err_q[i - 1], err_q[i], order_q);
    if (i == meshes.size() - 1) {  // the finest pair: asymptotic, limiter clipping resolved
      EXPECT_GT(order_h, 1.7);
      EXPECT_GT(order_q, 1.7);
    }
  }
}

// ---- (2) states at rest ----------------------------------------------------------------------

// A lake at rest over a bump, submerged and emerged (a dry island), with walls: 2000 steps.
TEST(ShallowVerification, LakeAtRestOverABumpStaysAtRest) {
  for (double bump : {0.8, 3.0}) {
    auto s = scene(0, 100, 200, bs::BoundaryKind::wall, bs::CoulombFriction{0.0}, 1.0);
    const double dx = s.length / s.cells;
    for (int i = 0; i < s.cells; ++i) {
      const double x = (i + 0.5) * dx;
      s.bed.push_back(bump * std::exp(-(x - 50) * (x - 50) / 100.0));
    }
    const double surface = 2.0;
    bs::State init;
    for (double b : s.bed) {
      init.h.push_back(std::max(0.0, surface - b));
      init.q.push_back(0.0);
    }
    bs::Solver solver(s, init);
    for (int n = 0; n < 2000; ++n) solver.step(kCfl, 1.0);
    std::vector<double> dh(s.cells);
    for (int i = 0; i < s.cells; ++i) dh[i] = solver.state().h[i] - init.h[i];
    std::printf("measured: bump %.1f: after %lld steps (t = %.1f) max|h - h0| = %.2e, max|q| = %.2e\n",
                bump, static_cast<long long>(solver.steps()), solver.time(), max_abs(dh),
                max_abs(solver.state().q));
    // round-off: a few hundred ulps of the hydrostatic momentum flux g h^2/2 = 2
    EXPECT_LE(max_abs(dh), 1e-13);
    EXPECT_LE(max_abs(solver.state().q), 1e-13);
  }
}

// A mound at rest on a 20 deg incline, held by Coulomb friction mu = 0.5 > tan 20: the largest
// driving force sin(theta) + cos(theta) |h_x| = 0.40 stays below mu cos(theta) = 0.47.
TEST(ShallowVerification, LayerHeldByFrictionOnAnInclineStaysAtRest) {
  auto s = scene(20, 100, 100, bs::BoundaryKind::periodic, bs::CoulombFriction{0.5});
  const auto init = state_of(s, [](double x) { return 5.0 + std::sin(2 * kPi * x / 100.0); },
                             [](double) { return 0.0; });
  bs::Solver solver(s, init);
  for (int n = 0; n < 2000; ++n) solver.step(kCfl, 1.0);
  EXPECT_EQ(solver.state().h, init.h);  // exactly: no mass crosses between resting cells
  EXPECT_EQ(max_abs(solver.state().q), 0.0);
}

// ---- (3) mass ------------------------------------------------------------------------------

TEST(ShallowVerification, MassIsConservedWithPeriodicAndWallEnds) {
  for (auto ends : {bs::BoundaryKind::periodic, bs::BoundaryKind::wall}) {
    auto s = scene(28, 200, 200, ends, bs::PouliquenForterreFriction{});
    // a block released into a thin layer, with a bump, so fronts, shocks and stops all occur
    for (int i = 0; i < s.cells; ++i) s.bed.push_back(i > 120 && i < 140 ? 1.0 : 0.0);
    bs::Solver solver(s, state_of(s, [](double x) { return x > 20 && x < 60 ? 8.0 : 0.0; },
                                  [](double x) { return x > 20 && x < 60 ? 4.0 : 0.0; }));
    const double m0 = solver.mass();
    double worst = 0;
    for (int n = 0; n < 3000; ++n) {
      solver.step(kCfl, 1.0);
      worst = std::max(worst, std::abs(solver.mass() - m0) / m0);
    }
    std::printf("measured: %s: mass %.6g, worst relative change over %lld steps %.2e\n",
                ends == bs::BoundaryKind::periodic ? "periodic" : "wall", m0,
                static_cast<long long>(solver.steps()), worst);
    EXPECT_LE(worst, 1e-13);  // round-off of a sum of 200 terms, accumulated over the steps
  }
}

// With inflow upstream and outflow downstream, the mass in the domain changes by exactly what
// the boundary fluxes carried.
TEST(ShallowVerification, MassBalanceWithInflowAndOutflow) {
  auto s = scene(30, 200, 200, bs::BoundaryKind::outflow, bs::PouliquenForterreFriction{});
  s.upstream = {bs::BoundaryKind::inflow, 4.0, 6.0};
  bs::Solver solver(s, state_of(s, [](double x) { return x < 100 ? 3.0 : 0.0; },
                                [](double) { return 0.0; }));
  const double m0 = solver.mass();
  double worst = 0;
  for (int n = 0; n < 3000; ++n) {
    solver.step(kCfl, 1.0);
    const auto& b = solver.boundary_mass();
    worst = std::max(worst, std::abs(solver.mass() - m0 - b.in_upstream + b.out_downstream) / m0);
  }
  const auto& b = solver.boundary_mass();
  std::printf("measured: t = %.1f: inflow %.4g, outflow %.4g, mass %.4g -> %.4g, worst imbalance %.2e\n",
              solver.time(), b.in_upstream, b.out_downstream, m0, solver.mass(), worst);
  EXPECT_GT(b.out_downstream, 0.1 * m0);  // material did leave, so the balance is tested
  EXPECT_LE(worst, 1e-13);
}

// ---- (4) dam breaks --------------------------------------------------------------------------

// Ritter (dry bed) and Stoker (wet bed, h_r/h_l = 0.25). Both contain a discontinuity (the
// bore, or the kink and the h ~ (x_f - x)^2 front), where a second-order scheme converges at
// order 1 at best in L1. Where the bore sits within its cell changes the error of one doubling
// (single pairs range from 0.7 to 1.2 for Stoker), so the test takes the least-squares order
// over four meshes, asks for > 0.8, and for a smaller error on every refinement.
TEST(ShallowVerification, DamBreaksConvergeToTheirExactSolutions) {
  for (double h_right : {0.0, 0.5}) {
    const std::vector<int> meshes{100, 200, 400, 800};
    std::vector<double> errors;
    for (int cells : meshes) {
      double min_h = 0;
      errors.push_back(dam_break_l1(2.0, h_right, cells, &min_h));
      EXPECT_GE(min_h, 0.0);  // positivity, every step
      const double mass = 2.0 * 50 + h_right * 50;
      std::printf("measured: %s, %d cells: L1(h) = %.3e (%.3e of the mass)\n",
                  h_right > 0 ? "Stoker" : "Ritter", cells, errors.back(), errors.back() / mass);
      if (errors.size() > 1) {
        EXPECT_LT(errors.back(), errors[errors.size() - 2]);
      }
    }
    // least-squares slope of log2(error) against log2(cells)
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    const double n = static_cast<double>(meshes.size());
    for (std::size_t i = 0; i < meshes.size(); ++i) {
      const double x = std::log2(meshes[i]), y = std::log2(errors[i]);
      sx += x, sy += y, sxx += x * x, sxy += x * y;
    }
    const double order = -(n * sxy - sx * sy) / (n * sxx - sx * sx);
    std::printf("measured: %s fitted L1 order %.3f\n", h_right > 0 ? "Stoker" : "Ritter", order);
    EXPECT_GT(order, 0.8);
    EXPECT_LT(errors.back() / (2.0 * 50 + h_right * 50), 1e-3);
  }
}

// ---- (5) the Coulomb block -------------------------------------------------------------------

// A uniform layer (periodic) launched at u0 with mu > tan(theta) decelerates at
// a = mu cos(theta) - sin(theta), stops at t = u0/a after u0^2/(2a), and stays at rest.
TEST(ShallowVerification, CoulombBlockStopsWhereTheAnalyticSolutionSays) {
  constexpr double theta = 20, mu = 0.5, u0 = 2.0, h0 = 5.0, L = 100;
  const double a = mu * cos_deg(theta) - sin_deg(theta);
  auto s = scene(theta, L, 20, bs::BoundaryKind::periodic, bs::CoulombFriction{mu});
  bs::Solver solver(s, state_of(s, [](double) { return h0; }, [](double) { return h0 * u0; }));
  double t_stop = -1, dt_last = 0;
  while (solver.time() < 3 * u0 / a) {
    const double dt = solver.step(kCfl, 10.0);
    for (int i = 0; i < s.cells; ++i) ASSERT_GE(solver.velocity(i), 0.0);  // never reverses
    if (t_stop < 0 && solver.velocity(0) == 0.0) {
      t_stop = solver.time();
      dt_last = dt;
    }
  }
  // the distance travelled: the mass that crossed x = 0 over the depth
  const double distance = solver.boundary_mass().in_upstream / h0;
  std::printf("measured: stop at t = %.4f (exact %.4f, dt %.3f), distance %.4f (exact %.4f)\n",
              t_stop, u0 / a, dt_last, distance, u0 * u0 / (2 * a));
  // Heun integrates the constant deceleration exactly; only the step that stops can be late by
  // under one dt, and the distance is short or long by at most a dt^2 in it.
  EXPECT_GE(t_stop, u0 / a - 1e-12);
  EXPECT_LE(t_stop, u0 / a + dt_last);
  EXPECT_NEAR(distance, u0 * u0 / (2 * a), a * dt_last * dt_last);
  EXPECT_EQ(max_abs(solver.state().q), 0.0);  // and still exactly at rest at 3 t_stop
}

// With mu < tan(theta) the layer accelerates at sin(theta) - mu cos(theta).
TEST(ShallowVerification, CoulombLayerAcceleratesBelowItsFrictionAngle) {
  constexpr double theta = 30, mu = 0.3, u0 = 0.5, h0 = 5.0, t_end = 20;
  auto s = scene(theta, 100, 20, bs::BoundaryKind::periodic, bs::CoulombFriction{mu});
  bs::Solver solver(s, state_of(s, [](double) { return h0; }, [](double) { return h0 * u0; }));
  solver.advance_to(t_end, kCfl);
  const double expected = u0 + (sin_deg(theta) - mu * cos_deg(theta)) * t_end;
  for (int i = 0; i < s.cells; ++i) EXPECT_NEAR(solver.velocity(i), expected, 1e-12 * expected);
}

// A layer launched from rest with mu > tan(theta) never starts: the static friction holds it.
TEST(ShallowVerification, CoulombLayerAtRestDoesNotStart) {
  auto s = scene(20, 100, 20, bs::BoundaryKind::periodic, bs::CoulombFriction{0.5});
  bs::Solver solver(s, state_of(s, [](double) { return 5.0; }, [](double) { return 0.0; }));
  for (int n = 0; n < 100; ++n) solver.step(kCfl, 1.0);
  EXPECT_EQ(max_abs(solver.state().q), 0.0);
}

// A finite block on a rough incline spreads, stops, and is then exactly at rest: no creep of the
// deposit or its fronts.
TEST(ShallowVerification, FiniteBlockComesToRestAndStays) {
  auto s = scene(24, 300, 300, bs::BoundaryKind::wall, bs::PouliquenForterreFriction{});
  bs::Solver solver(s, state_of(s, [](double x) { return x > 20 && x < 60 ? 10.0 : 0.0; },
                                [](double) { return 0.0; }));
  const double m0 = solver.mass();
  solver.advance_to(2000, kCfl);
  ASSERT_EQ(max_abs(solver.state().q), 0.0) << "not at rest at t = 2000";
  const auto deposit = solver.state().h;
  for (int n = 0; n < 1000; ++n) solver.step(kCfl, 10.0);
  EXPECT_EQ(solver.state().h, deposit);
  EXPECT_NEAR(solver.mass(), m0, 1e-12 * m0);
}

// The Pouliquen-Forterre law drives a uniform layer to its steady flow, Fr = beta h/h_stop.
TEST(ShallowVerification, PouliquenLayerReachesTheFlowRule) {
  constexpr double theta = 25, h0 = 10;
  const bs::PouliquenForterreFriction law;
  auto s = scene(theta, 100, 10, bs::BoundaryKind::periodic, law);
  bs::Solver solver(s, state_of(s, [](double) { return h0; }, [](double) { return h0 * 0.5; }));
  solver.advance_to(1000, kCfl);
  const double h_stop = basalt::continuum::hstop_over_d(theta, law.hstop);
  const double expected = law.beta * h0 / h_stop * std::sqrt(h0 * cos_deg(theta));
  std::printf("measured: steady u = %.12f, flow rule %.12f\n", solver.velocity(0), expected);
  EXPECT_NEAR(solver.velocity(0), expected, 1e-10 * expected);
}
