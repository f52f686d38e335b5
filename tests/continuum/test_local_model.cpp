// Local models: the profiles must satisfy the equations they are built from (paper eqs. 3.1-3.5,
// appendix B), conserve the hold-up, and refuse scenes without steady flow.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "scene_helpers.hpp"
#include "basalt/continuum/local_model.hpp"

using namespace basalt::continuum;
using namespace basalt::continuum::test_support;

TEST(LocalBagnold, RoughBaseIsBagnoldThroughRestAtTheLowestLayer) {
  const LocalModelParameters p;
  const auto r = solve_local(scene(25, 0.75), p, LocalVariant::bagnold);
  const double mu = std::tan(25 * deg);
  const double I = I_of_mu(mu, p.mu_I), phi = phi_of_I_linear(I, p.phi_I);
  const double h = 24.0 / phi, k = I * std::sqrt(phi * std::cos(25 * deg));
  EXPECT_NEAR(r.summary.h, h, 1e-12 * h);
  EXPECT_NEAR(r.summary.u_b, 0.0, 1e-12);  // no slip at R_a >= R_a_cr
  // Surface velocity from eq. 3.1 relative to the lowest layer z_b = 0.5.
  EXPECT_NEAR(r.summary.u_s, 2.0 / 3.0 * k * std::pow(h - 0.5, 1.5), 1e-10);
  for (std::size_t i = 0; i < r.profile.size(); ++i) {
    const double z = r.profile.z[i];
    EXPECT_NEAR(r.profile.gammadot[i], k * std::sqrt(h - z), 1e-12);
    EXPECT_NEAR(r.profile.T[i], std::pow(0.72 * r.profile.gammadot[i], 2), 1e-14);
    EXPECT_NEAR(r.profile.P[i], phi * std::cos(25 * deg) * (h - z), 1e-10);
    EXPECT_NEAR(r.profile.tau[i], mu * r.profile.P[i], 1e-12);
    if (z > 0.5 && z < h - 1) {
      EXPECT_NEAR(r.profile.I[i], I, 1e-9);
    }
    EXPECT_GE(r.profile.u[i], 0.0);
  }
}

namespace {
LocalModelParameters paper_slip() {  // local with the paper's Navier slip law (eqs. 3.4-3.5)
  LocalModelParameters p;
  p.wall = LocalWall::paper;
  return p;
}
}  // namespace

TEST(LocalBagnold, NavierSlipHoldsAtTheLowestLayer) {
  const LocalModelParameters p = paper_slip();
  for (double Ra : {0.0, 0.15, 0.25, 0.45}) {
    const auto r = solve_local(scene(25, Ra), p, LocalVariant::bagnold);
    const double ls = slip_length(Ra, std::tan(25 * deg), 0.5, p.slip);
    EXPECT_NEAR(r.summary.l_s, ls, 1e-3 * ls + 1e-3) << Ra;  // interpolation on the mesh
    EXPECT_GT(r.summary.u_b, 0.0);
  }
  // Slip falls with roughness, and u_b/u_s with it (paper fig. 5a trend).
  const auto smooth = solve_local(scene(25, 0.05), p, LocalVariant::bagnold);
  const auto mid = solve_local(scene(25, 0.45), p, LocalVariant::bagnold);
  EXPECT_GT(smooth.summary.u_b_over_u_s, mid.summary.u_b_over_u_s);
}

TEST(LocalBagnold, VelocityIsTheIntegralOfTheShearRate) {
  const auto r = solve_local(scene(24, 0.3), LocalModelParameters{}, LocalVariant::bagnold);
  const auto& z = r.profile.z;
  for (std::size_t i = 1; i + 1 < r.profile.size(); ++i) {
    const double du = (r.profile.u[i + 1] - r.profile.u[i - 1]) / (z[i + 1] - z[i - 1]);
    if (z[i] > 1 && z[i] < r.summary.h - 1) {
      EXPECT_NEAR(du, r.profile.gammadot[i], 2e-3);
    }
  }
}

TEST(LocalBagnold, HoldUpIsConserved) {
  for (double M : {6.0, 24.0, 36.0}) {
    const auto r = solve_local(scene(25, 0.25, M), LocalModelParameters{}, LocalVariant::bagnold);
    EXPECT_NEAR(mass(r.profile), M, 1e-10 * M);
    EXPECT_NEAR(r.profile.P.front(), std::cos(25 * deg) * M, 1e-9 * M);
  }
}

TEST(LocalBasal, WhereTheSlipLawsAgreeTheLayerSatisfiesBoth) {
  // At 27 deg the Navier and kinetic-theory slip laws are compatible for 0.15 <= R_a <= 0.45
  // (docs/local_model.md): the layer carries du > 0 and meets both conditions.
  const LocalModelParameters p = paper_slip();
  const double mu = std::tan(27 * deg);
  const auto k = KineticConstants::from(KineticParameters{});
  for (double Ra : {0.15, 0.25, 0.35}) {
    const auto r = solve_local(scene(27, Ra), p, LocalVariant::bagnold_basal);
    ASSERT_EQ(r.extras.at("basal_split_consistent"), 1.0) << Ra;
    const auto& pr = r.profile;
    const double du = r.extras.at("delta_u"), u_b1 = r.extras.at("u_b1");
    EXPECT_GT(du, 0.0);
    EXPECT_NEAR(r.extras.at("u_b2") + du, u_b1, 1e-12);
    // Kinetic-theory slip at z = 0 with sqrt(T_b) = alpha gammadot(0) and phi_b = phi(0).
    EXPECT_NEAR(pr.u.front(), kt_slip_ratio(pr.phi.front(), Ra, mu, k) * std::sqrt(pr.T.front()),
                1e-8 * pr.u.front()) << Ra;
    EXPECT_NEAR(r.h_b, 1.42 / std::sqrt(0.2), 1e-12);
    EXPECT_NEAR(mass(pr), 24.0, 1e-8);
    // Dilated and sheared faster than Bagnold at the base.
    EXPECT_LT(pr.phi.front(), r.extras.at("phi_bulk"));
    // The bulk is eq. 3.1 with the same effective slip: far from the base only Bagnold remains.
    const auto bag = solve_local(scene(27, Ra), paper_slip(), LocalVariant::bagnold);
    EXPECT_NEAR(bag.extras.at("u_b1"), u_b1, 0.05 * u_b1);
  }
}

TEST(LocalBasal, WhereTheSlipLawsContradictEachOtherTheModelSaysSo) {
  // At 25 deg, R_a = 0.05 the kinetic-theory slip ratio (14.4) times alpha exceeds the Navier
  // slip length: a layer would need du < 0. The model keeps eq. 3.1 and flags it.
  const auto r = solve_local(scene(25, 0.05), paper_slip(), LocalVariant::bagnold_basal);
  EXPECT_EQ(r.extras.at("basal_split_consistent"), 0.0);
  EXPECT_TRUE(std::isnan(r.h_b));
  EXPECT_TRUE(std::isnan(r.extras.at("delta_u")));
  // No layer: the shear rate is Bagnold's everywhere, k sqrt(h - z).
  const double k = r.extras.at("I_bulk") * std::sqrt(r.extras.at("phi_bulk") * std::cos(25 * deg));
  for (std::size_t i = 0; i < r.profile.size(); ++i)
    EXPECT_NEAR(r.profile.gammadot[i], k * std::sqrt(r.summary.h - r.profile.z[i]), 1e-7);
}

TEST(LocalBasal, FlatBaseUsesTheWallFrictionLaw) {
  const auto r = solve_local(scene(25, 0.0), paper_slip(), LocalVariant::bagnold_basal);
  const auto x = breard_argument_for_friction(std::tan(25 * deg), 0.5, BreardParameters::monodisperse());
  EXPECT_NEAR(r.extras.at("slip_ratio_base"), 1.0 / x, 1e-12);
}

TEST(LocalBasal, NoSlipRegimeHasNoBasalLayer) {
  const auto a = solve_local(scene(25, 0.7), paper_slip(), LocalVariant::bagnold_basal);
  EXPECT_TRUE(std::isnan(a.h_b));
  EXPECT_NEAR(a.summary.u_b, 0.0, 1e-12);
}

TEST(LocalModel, RefusesScenesWithoutSteadyFlow) {
  const LocalModelParameters p;
  for (auto v : {LocalVariant::bagnold, LocalVariant::bagnold_basal}) {
    EXPECT_THROW(solve_local(scene(18, 0.7), p, v), NoSteadyFlow);        // tan < mu_s
    EXPECT_THROW(solve_local(scene(21, 0.7, 6.0), p, v), NoSteadyFlow);   // h < h_stop(21)
    EXPECT_THROW(solve_local(scene(28, 0.0), p, v), NoSteadyFlow);        // flat base accelerates
    EXPECT_THROW(solve_local(scene(46, 0.7), p, v), NoSteadyFlow);        // tan > mu_inf
    EXPECT_NO_THROW(solve_local(scene(28, 0.7), p, v));                   // rough base holds it
  }
  try {
    solve_local(scene(21, 0.7, 6.0), p, LocalVariant::bagnold);
  } catch (const NoSteadyFlow& e) {
    EXPECT_NE(std::string(e.what()).find("h_stop"), std::string::npos) << e.what();
  }
}
