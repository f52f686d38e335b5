// Verification of the basal-layer development of the depth-averaged solver (shallow.hpp;
// docs/shallow-closures.md, "Basal-layer development"): the relaxation against its exact solution
// and its order in time, the transport against the exact steady adaptation profile and its order
// in space, conservation of each base's share, and tau = 0 as the solver without development.
// Each test prints its measured numbers ("measured:").
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "basalt/continuum/shallow.hpp"
#include "shallow_test_support.hpp"

namespace bs = basalt::continuum::shallow;

namespace {

using shallow_test::cos_deg, shallow_test::kCfl, shallow_test::kPi, shallow_test::sin_deg;

// A periodic chute whose first half is base 0 and second half base 1.
bs::Scene two_base_chute(double theta_deg, double length, int cells, bs::BasalFriction first,
                         bs::BasalFriction second, double tau_first, double tau_second) {
  bs::Scene s;
  s.theta_deg = theta_deg;
  s.length = length;
  s.cells = cells;
  s.upstream.kind = s.downstream.kind = bs::BoundaryKind::periodic;
  s.development.bases = {first, second};
  s.development.development_time = {tau_first, tau_second};
  for (int i = 0; i < cells; ++i) {
    const bool second_half = (i + 0.5) * length / cells >= 0.5 * length;
    s.development.base_of_cell.push_back(second_half ? 1 : 0);
    s.friction.push_back(second_half ? second : first);
  }
  return s;
}

// A 100 d periodic chute at 25 deg: the library's Pouliquen law on the first half, the same with
// theta1 = 15 deg on the second, both developing over tau.
bs::Scene pouliquen_chute(int cells, double tau) {
  bs::PouliquenForterreFriction rough, smooth;
  smooth.hstop.theta1_deg = 15;
  return two_base_chute(25, 100, cells, rough, smooth, tau, tau);
}

bs::State uniform(int cells, double h, double u) {
  bs::State st;
  st.h.assign(static_cast<std::size_t>(cells), h);
  st.q.assign(static_cast<std::size_t>(cells), h * u);
  return st;
}

}  // namespace

// A uniform layer on base 1 that arrives adapted to base 0 (Coulomb mu_0, mu_1): w_0 = e^(-t/tau)
// and u(t) = u0 + (sin th - mu_1 cos th) t - cos th (mu_0 - mu_1) tau (1 - e^(-t/tau)).
TEST(ShallowDevelopment, AUniformLayerRelaxesAsTheExactSolution) {
  const double theta = 25, mu0 = 0.30, mu1 = 0.45, tau = 20, u0 = 1.0, t_end = 40;
  auto run = [&](double dt) {
    bs::Scene s = two_base_chute(theta, 400, 4, bs::CoulombFriction{mu0}, bs::CoulombFriction{mu1}, 0, tau);
    for (auto& b : s.development.base_of_cell) b = 1;
    bs::State st = uniform(4, 5.0, u0);
    st.adapted = {std::vector<double>(4, 1.0), std::vector<double>(4, 0.0)};
    bs::Solver solver(s, st);
    while (solver.time() < t_end - 1e-12) solver.step(kCfl, std::min(dt, t_end - solver.time()));
    return solver;
  };
  const double exact_u = u0 + (sin_deg(theta) - mu1 * cos_deg(theta)) * t_end -
                         cos_deg(theta) * (mu0 - mu1) * tau * (1 - std::exp(-t_end / tau));
  std::vector<double> err;
  for (double dt : {2.0, 1.0, 0.5}) {
    const bs::Solver s = run(dt);
    EXPECT_NEAR(s.state().adapted[0][2], std::exp(-t_end / tau), 1e-13);  // the relaxation is exact
    err.push_back(std::abs(s.velocity(2) - exact_u));
  }
  const double order = std::log2(err[1] / err[2]);
  std::printf("measured: u(t=%g) exact %.6f, errors %.3e %.3e %.3e at dt = 2, 1, 0.5, order %.2f\n", t_end,
              exact_u, err[0], err[1], err[2], order);
  EXPECT_LT(err[2], 1e-3 * exact_u);
  EXPECT_GT(order, 1.8);  // Heun with Strang-split relaxation: second order in time
}

// The steady periodic state of a uniform layer (h, u held by mu = tan(theta) on both bases) on a
// chute of two halves: w_0 = 1 - (1 - a) e^(-x/lambda) on base 0, b e^(-(x - L/2)/lambda) on
// base 1, lambda = u tau, a = E/(1 + E), b = 1 - (1 - a) E, E = e^(-L/(2 lambda)).
TEST(ShallowDevelopment, TheSteadyAdaptationLengthIsTheLayerSpeedTimesTau) {
  const double theta = 25, L = 100, h = 5, u = 2, tau = 10, lambda = u * tau;
  const double E = std::exp(-L / (2 * lambda)), a = E / (1 + E), b = 1 - (1 - a) * E;
  // the exact cell average of w_0 over [x0, x1], a cell inside one half
  auto exact_mean = [&](double x0, double x1) {
    const bool first_half = x0 + x1 < L;
    auto integral = [&](double x) {
      return first_half ? x + (1 - a) * lambda * std::exp(-x / lambda)
                        : -b * lambda * std::exp(-(x - 0.5 * L) / lambda);
    };
    return (integral(x1) - integral(x0)) / (x1 - x0);
  };
  const bs::CoulombFriction held{std::tan(theta * kPi / 180)};
  std::vector<double> err;
  for (int cells : {50, 100, 200}) {
    bs::Solver solver(two_base_chute(theta, L, cells, held, held, tau, tau), uniform(cells, h, u));
    solver.advance_to(12 * tau + 6 * L / u, kCfl);
    const double dx = L / cells;
    double l1 = 0;
    for (int i = 0; i < cells; ++i) l1 += std::abs(solver.state().adapted[0][i] - exact_mean(i * dx, (i + 1) * dx)) * dx / L;
    err.push_back(l1);
    EXPECT_NEAR(solver.velocity(cells / 3), u, 1e-12);  // the layer itself stayed uniform
  }
  const double order = std::log2(err[1] / err[2]);
  std::printf("measured: steady w_0 L1 errors %.3e %.3e %.3e at 50, 100, 200 cells, order %.2f "
              "(a = %.4f, b = %.4f)\n", err[0], err[1], err[2], order, a, b);
  EXPECT_LT(err[2], 3e-4);
  // MUSCL with a limiter: second order on the smooth exponentials, first at the two kinks where
  // the base changes, which cost O(dx^2) of L1 each: the whole stays near second order
  EXPECT_GT(order, 1.5);
}

// Without relaxation (tau so long that e^(-dt/tau) rounds to 1) the transport conserves the mass
// of each base's share, sum_i h_i w_k,i dx, to round-off, on a layer whose depth and speed vary.
TEST(ShallowDevelopment, EachBaseShareIsConservedByTheTransport) {
  const double L = 100;
  const int cells = 100;
  const bs::Scene s = pouliquen_chute(cells, 1e300);
  bs::State st;
  for (int i = 0; i < cells; ++i) {
    const double x = (i + 0.5) * L / cells;
    st.h.push_back(6 + 2 * std::sin(2 * kPi * x / L));
    st.q.push_back(st.h.back() * (3 + std::cos(2 * kPi * x / L)));
  }
  bs::Solver solver(s, st);  // every cell adapted to its own base at the start
  auto share = [&](std::size_t k) {
    double m = 0;
    for (int i = 0; i < cells; ++i) m += solver.state().h[i] * solver.state().adapted[k][i];
    return m * L / cells;
  };
  const double m0 = share(0), m1 = share(1), total = solver.mass();
  solver.advance_to(200, kCfl);
  std::printf("measured: share of base 0 %.15g -> %.15g, of base 1 %.15g -> %.15g after %lld steps\n", m0,
              share(0), m1, share(1), static_cast<long long>(solver.steps()));
  EXPECT_NEAR(share(0), m0, 1e-12 * total);
  EXPECT_NEAR(share(1), m1, 1e-12 * total);
  EXPECT_NEAR(share(0) + share(1), solver.mass(), 1e-12 * total);
  // the shares moved: base 0's material has spread over base 1's stretch and back
  EXPECT_GT(solver.state().adapted[0][3 * cells / 4], 0.05);
}

// tau = 0 on every base is the solver without development, bit for bit.
TEST(ShallowDevelopment, TauZeroIsTheSolverWithoutDevelopment) {
  const int cells = 80;
  const bs::Scene with = pouliquen_chute(cells, 0);
  bs::Scene without = with;
  without.development = {};
  bs::State st = uniform(cells, 7, 1);
  bs::Solver a(with, st), b(without, st);
  a.advance_to(300, kCfl);
  b.advance_to(300, kCfl);
  ASSERT_EQ(a.steps(), b.steps());
  for (int i = 0; i < cells; ++i) {
    EXPECT_EQ(a.state().h[i], b.state().h[i]);
    EXPECT_EQ(a.state().q[i], b.state().q[i]);
  }
  std::printf("measured: %lld steps, h and q identical with tau = 0 and without development\n",
              static_cast<long long>(a.steps()));
}

TEST(ShallowDevelopment, RefusesInconsistentDevelopment) {
  bs::Scene s = two_base_chute(25, 100, 10, bs::CoulombFriction{0.4}, bs::CoulombFriction{0.5}, 1, 1);
  const bs::State st = uniform(10, 5, 1);
  bs::Scene bad = s;
  bad.development.development_time = {1, -1};
  EXPECT_THROW(bs::Solver(bad, st), std::invalid_argument);
  bad = s;
  bad.development.base_of_cell[3] = 2;
  EXPECT_THROW(bs::Solver(bad, st), std::invalid_argument);
  bs::State weights = st;
  weights.adapted = {std::vector<double>(10, 0.7), std::vector<double>(10, 0.7)};
  EXPECT_THROW(bs::Solver(s, weights), std::invalid_argument);
  bs::Scene none = s;
  none.development = {};
  weights.adapted = {std::vector<double>(10, 0.5), std::vector<double>(10, 0.5)};
  EXPECT_THROW(bs::Solver(none, weights), std::invalid_argument);
}

// The friction excess is the closure's friction plus a number, cell by cell: a Coulomb chute
// with an excess on some cells runs bitwise as the chute whose cells have those Coulomb
// coefficients, and an excess that takes a cell's friction below 0 leaves it frictionless.
TEST(ShallowFrictionExcess, IsAddedToTheCellsItNamesAndNeverDrives) {
  constexpr int n = 60;
  const auto coulomb_chute = [&](const std::vector<double>& mu) {
    bs::Scene s;
    s.theta_deg = 25;
    s.length = 60;
    s.cells = n;
    s.upstream.kind = s.downstream.kind = bs::BoundaryKind::periodic;
    for (double m : mu) s.friction.push_back(bs::CoulombFriction{m});
    return s;
  };
  bs::State init = uniform(n, 6.0, 3.0);
  for (int i = 0; i < n; ++i) init.h[static_cast<std::size_t>(i)] += 0.5 * std::sin(2 * kPi * i / n);
  std::vector<double> mu(n, 0.45), excess(n, 0.0), with(n, 0.45);
  for (int i = 10; i < 16; ++i) excess[static_cast<std::size_t>(i)] = 0.12, with[static_cast<std::size_t>(i)] = 0.45 + 0.12;
  for (int i = 40; i < 43; ++i) excess[static_cast<std::size_t>(i)] = -0.6, with[static_cast<std::size_t>(i)] = 0.0;
  bs::Scene a = coulomb_chute(mu);
  a.friction_excess = excess;
  bs::Solver sa(a, init), sb(coulomb_chute(with), init);
  for (int k = 0; k < 400; ++k) {
    sa.step(kCfl, 0.5);
    sb.step(kCfl, 0.5);
  }
  EXPECT_EQ(sa.state().h, sb.state().h);
  EXPECT_EQ(sa.state().q, sb.state().q);
  EXPECT_GT(sa.time(), 10.0);
  bs::Scene bad = coulomb_chute(mu);
  bad.friction_excess.assign(n - 1, 0.0);
  EXPECT_THROW(bs::Solver(bad, init), std::invalid_argument);
}
