// The nonlocal fluidity model: its limits (local mu(I) when the cooperativity length vanishes),
// the boundary conditions it is built on, the decay of the wall's excess fluidity over xi, the
// base closures' no-slip limit, the hold-up, second-order convergence, and its refusals.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "scene_helpers.hpp"
#include "basalt/continuum/column.hpp"
#include "basalt/continuum/nonlocal_model.hpp"

using namespace basalt::continuum;
using namespace basalt::continuum::test_support;

TEST(Nonlocal, VanishingCooperativityLengthIsTheLocalBagnoldProfile) {
  // xi -> 0 with a wall fluidity equal to the local one and no slip: g = g_loc everywhere, so
  // gammadot = I sqrt(P) and u = (2/3) k h^1.5 (paper eq. 3.1 without slip).
  NonlocalModelParameters p;
  p.closure = {1e-4, 0.0, 0.5, 1.0, 0.0};
  const auto r = solve_nonlocal(scene(25, 0.75, 12.0), p);
  const double mu = std::tan(25 * deg), I = I_of_mu(mu, p.mu_I), phi = phi_of_I_linear(I, p.phi_I);
  const double h = 12.0 / phi, k = I * std::sqrt(phi * std::cos(25 * deg));
  EXPECT_NEAR(r.summary.h, h, 1e-12 * h);
  EXPECT_NEAR(r.summary.u_s, 2.0 / 3.0 * k * std::pow(h, 1.5), 2e-4 * r.summary.u_s);
  // (the last nodes: the surface condition g' = 0 bends the sqrt(h - z) of the local profile)
  for (std::size_t i = 0; i + 4 < r.profile.size(); ++i)
    EXPECT_NEAR(r.profile.gammadot[i], k * std::sqrt(h - r.profile.z[i]), 1e-6) << r.profile.z[i];
  EXPECT_EQ(r.profile.u.front(), 0.0);
}

TEST(Nonlocal, BoundaryConditionsAndStressesHold) {
  const NonlocalModelParameters p;
  for (double Ra : {0.0, 0.25, 0.6}) {
    const auto r = solve_nonlocal(scene(25, Ra, 12.0), p);
    const auto& f = r.profile;
    const double mu = std::tan(25 * deg);
    const auto wall = nonlocal_wall(scene(25, Ra, 12.0), p.closure);
    // g(0) = G g_loc(0); u(0) = l_w gammadot(0); g'(h) = 0 to the mesh's first order.
    EXPECT_NEAR(f.gammadot.front() / mu, wall.fluidity_ratio * r.extras.at("g_loc_base"), 1e-12);
    EXPECT_NEAR(f.u.front(), wall.slip_length * f.gammadot.front(), 1e-12);
    const std::size_t n = f.size();
    const double dz = f.z[n - 1] - f.z[n - 2];
    EXPECT_LT(std::abs(f.gammadot[n - 1] - f.gammadot[n - 2]), 2.0 * dz * f.gammadot[n / 2]);
    EXPECT_NEAR(mass(f), 12.0, 1e-9);
    for (std::size_t i = 0; i < n; ++i) {
      EXPECT_NEAR(f.tau[i], mu * f.P[i], 1e-12);
      EXPECT_NEAR(f.T[i], std::pow(r.extras.at("alpha") * f.gammadot[i], 2), 1e-12);
      if (i > 0) {
        EXPECT_GE(f.u[i], f.u[i - 1]);  // the fluidity stays positive
      }
    }
  }
}

TEST(Nonlocal, WallExcessFluidityDecaysOverTheCooperativityLength) {
  // Deep layer, small xi against h: away from the surface g - g_loc ~ (g_w - g_loc(0)) e^{-z/xi}
  // (the particular part xi^2 g_loc'' is of relative order (xi/h)^2).
  NonlocalModelParameters p;
  p.closure = {0.3, 0.0, 0.5, 5.0, 0.0};
  const auto r = solve_nonlocal(scene(25, 0.75, 200.0), p);
  const double mu = std::tan(25 * deg), xi = r.extras.at("xi");
  const double I = r.extras.at("I_bulk"), phi = r.extras.at("phi_bulk"), h = r.summary.h;
  auto excess = [&](double z) {
    const double g = interpolate(r.profile.z, r.profile.gammadot, z) / mu;
    return g - I * std::sqrt(std::cos(25 * deg) * phi * (h - z)) / mu;
  };
  const double e0 = excess(0.0);
  for (double n : {1.0, 2.0, 3.0}) EXPECT_NEAR(excess(n * xi) / e0, std::exp(-n), 2e-3) << n;
  EXPECT_NEAR(r.h_b, 3.0 * xi, 1e-12);
}

TEST(Nonlocal, TemperatureUsesTheKineticTheoryAlphaAtTheSlope) {
  // sqrt(T)/(gammadot d) is the kinetic theory's homogeneous-shear value at phi*(theta): it falls
  // with the slope as the DEM's bulk alpha does; outside the dense branch (21 deg with the
  // paper's phi_c), or when given, the number used is the one reported.
  NonlocalModelParameters p;
  double last = 1e300;
  for (double th : {23.0, 25.0, 27.0}) {
    ContinuumScene s = scene(th, 0.75, 12.0);
    s.kinetic.phi_c = kCalibratedKineticPhiC;
    const auto r = solve_nonlocal(s, p);
    const auto k = KineticConstants::from(s.kinetic);
    const double want = std::sqrt(kt_temperature_ratio(column::dense_core_phi(th, k), k));
    EXPECT_NEAR(r.extras.at("alpha"), want, 1e-12);
    EXPECT_EQ(r.extras.at("alpha_from_kinetic_theory"), 1.0);
    EXPECT_LT(want, last);
    last = want;
  }
  const auto low = solve_nonlocal(scene(21.0, 0.75, 30.0), p);  // below the kinetic onset at 0.58
  EXPECT_EQ(low.extras.at("alpha_from_kinetic_theory"), 0.0);
  EXPECT_EQ(low.extras.at("alpha"), 0.72);
  p.alpha = 0.5;
  const auto given = solve_nonlocal(scene(25, 0.75, 12.0), p);
  EXPECT_EQ(given.extras.at("alpha"), 0.5);
  EXPECT_NEAR(given.profile.T[3], std::pow(0.5 * given.profile.gammadot[3], 2), 1e-14);
}

TEST(Nonlocal, CooperativityLengthGrowsTowardsTheYieldSlope) {
  // xi = A/sqrt(mu - mu_s): the basal layer thickens as tan(theta) -> mu_s.
  const NonlocalModelParameters p;
  double last = 0;
  for (double th : {27.0, 25.0, 23.0, 21.0}) {
    const auto r = solve_nonlocal(scene(th, 0.75, 30.0), p);
    const double xi = r.extras.at("xi");
    EXPECT_NEAR(xi, p.closure.A / std::sqrt(std::tan(th * deg) - p.mu_I.mu_s), 1e-12);
    EXPECT_GT(xi, last);
    last = xi;
  }
}

TEST(Nonlocal, NoSlipFromTheCriticalRoughnessAndSlipFallsWithRoughness) {
  const NonlocalModelParameters p;
  const double Rc = p.closure.critical_roughness;
  for (double Ra : {Rc, 0.55, 0.75, 1.0}) {
    EXPECT_EQ(nonlocal_wall(scene(25, Ra, 12.0), p.closure).slip_length, 0.0);
    EXPECT_EQ(nonlocal_wall(scene(25, Ra, 12.0), p.closure).fluidity_ratio, p.closure.wall_fluidity_rough);
    EXPECT_EQ(solve_nonlocal(scene(25, Ra, 12.0), p).profile.u.front(), 0.0);
  }
  // The flat base slips with the paper's slip length times lambda, at any slope and wall friction.
  for (double th : {23.0, 25.0, 26.5}) {
    for (double mu_pw : {0.5, 0.6}) {
      ContinuumScene flat = scene(th, 0.0, 12.0);
      flat.mu_pw = mu_pw;
      EXPECT_DOUBLE_EQ(nonlocal_wall(flat, p.closure).slip_length,
                       p.closure.wall_slip_factor * flat_base_slip_length(std::tan(th * deg), mu_pw, p.slip));
    }
  }
  double last_ub = 1e300, last_us = 1e300;
  for (double Ra : {0.0, 0.1, 0.2, 0.3, 0.4}) {
    const auto r = solve_nonlocal(scene(25, Ra, 12.0), p);
    EXPECT_LT(r.summary.u_b, last_ub) << Ra;
    EXPECT_LT(r.summary.u_s, last_us) << Ra;
    last_ub = r.summary.u_b;
    last_us = r.summary.u_s;
  }
}

TEST(Nonlocal, SecondOrderConvergence) {
  // u_mean (an integral of the profile) on 201 ... 1601 nodes: the differences shrink by 4 per
  // halving of dz. u_s converges faster than that at first (the sqrt(h - z) of P at the surface
  // mixes in higher-order terms) and u_b is interpolated at z = 0.5 d, so for those the test is
  // the default mesh against a 12801-node reference: within 2e-5.
  NonlocalModelParameters p;
  auto solve_with = [&](int n) {
    p.nodes = n;
    return solve_nonlocal(scene(25, 0.25, 12.0), p).summary;
  };
  std::vector<double> um;
  for (int n : {201, 401, 801, 1601}) um.push_back(solve_with(n).u_mean);
  for (std::size_t k = 0; k + 2 < um.size(); ++k)
    EXPECT_NEAR(std::log2((um[k + 1] - um[k]) / (um[k + 2] - um[k + 1])), 2.0, 0.1) << k;
  const auto fine = solve_with(12801);
  const auto def = solve_with(NonlocalModelParameters{}.nodes);
  EXPECT_LT(std::abs(def.u_s / fine.u_s - 1), 2e-5);
  EXPECT_LT(std::abs(def.u_mean / fine.u_mean - 1), 2e-5);
  EXPECT_LT(std::abs(def.u_b / fine.u_b - 1), 2e-5);
}

TEST(Nonlocal, RefusesScenesWithoutSteadyFlowAndBadInput) {
  const NonlocalModelParameters p;
  EXPECT_THROW(solve_nonlocal(scene(19.0, 0.5, 12.0), p), NoSteadyFlow);  // tan < mu_s
  EXPECT_THROW(solve_nonlocal(scene(45.0, 0.5, 12.0), p), NoSteadyFlow);  // tan >= mu_inf
  EXPECT_THROW(solve_nonlocal(scene(21.0, 0.5, 1.0), p), NoSteadyFlow);  // h below h_stop
  ContinuumScene flat = scene(27.0, 0.0, 12.0);
  flat.mu_pw = 0.4;  // tan(27 deg) = 0.51 > mu_pw: the flat base cannot hold the layer
  EXPECT_THROW(solve_nonlocal(flat, p), NoSteadyFlow);
  // A slipping rough base at tan(theta)/mu_pw >= c = 1.05: l_s0 diverges (no steady flow); the
  // same slope on a base that does not slip flows.
  ContinuumScene steep = scene(28.0, 0.25, 12.0);
  EXPECT_THROW(solve_nonlocal(steep, p), NoSteadyFlow);
  steep.R_a = 0.6;
  EXPECT_NO_THROW(solve_nonlocal(steep, p));
  EXPECT_THROW(solve_nonlocal(scene(25, 0.5, 0.0), p), std::invalid_argument);
  EXPECT_THROW(solve_nonlocal(scene(25, 1.5, 12.0), p), std::invalid_argument);
  for (NonlocalClosure bad : {NonlocalClosure{0.0, 4, 0.4, 4, 8}, NonlocalClosure{0.6, -1, 0.4, 4, 8},
                              NonlocalClosure{0.6, 4, 0.0, 4, 8}, NonlocalClosure{0.6, 4, 0.4, 0, 8},
                              NonlocalClosure{0.6, 4, 0.4, 4, -5}}) {
    NonlocalModelParameters q;
    q.closure = bad;
    EXPECT_THROW(solve_nonlocal(scene(25, 0.25, 12.0), q), std::invalid_argument);
  }
}

TEST(Nonlocal, EveryRandomSceneSolvesOrIsRefused) {
  // 3000 random scenes over wide ranges (slopes 10-45 deg, R_a 0-1, hold-ups 0.3-1000 d, wall
  // friction 0.05-1.5, closure constants around and far from the calibrated ones): each either
  // gives a finite, monotone profile that holds the hold-up, or is refused with NoSteadyFlow or
  // std::invalid_argument. Nothing else is thrown, nothing non-finite is returned.
  std::mt19937_64 rng(7);
  auto uni = [&](double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); };
  int solved = 0, no_flow = 0, invalid = 0;
  for (int k = 0; k < 3000; ++k) {
    ContinuumScene sc = scene(uni(10, 45), k % 10 == 0 ? 0.0 : uni(0, 1), std::exp(uni(std::log(0.3), std::log(1000.0))));
    sc.mu_pw = uni(0.05, 1.5);
    NonlocalModelParameters p;
    if (k % 3 == 0) p.closure = {uni(0.01, 3), uni(0, 3), uni(0.05, 1.2), uni(0.1, 20), uni(-5, 30)};
    try {
      const auto r = solve_nonlocal(sc, p);
      ++solved;
      const auto& f = r.profile;
      ASSERT_GT(f.size(), 2u);
      for (std::size_t i = 0; i < f.size(); ++i) {
        ASSERT_TRUE(std::isfinite(f.u[i]) && std::isfinite(f.gammadot[i]) && std::isfinite(f.T[i])) << k;
        ASSERT_GE(f.gammadot[i], 0.0) << k;
        if (i > 0) {
          ASSERT_GE(f.u[i], f.u[i - 1]) << k;
        }
      }
      ASSERT_NEAR(mass(f), sc.hold_up, 1e-9 * sc.hold_up) << k;
      ASSERT_TRUE(std::isfinite(r.summary.u_mean) && std::isfinite(r.summary.u_s)) << k;
    } catch (const NoSteadyFlow&) {
      ++no_flow;
    } catch (const std::invalid_argument&) {
      ++invalid;
    }
  }
  // the ranges reach every outcome
  RecordProperty("solved", solved);
  RecordProperty("no_steady_flow", no_flow);
  RecordProperty("invalid", invalid);
  EXPECT_GT(solved, 500);
  EXPECT_GT(no_flow, 100);
  EXPECT_GT(invalid, 10);
}
