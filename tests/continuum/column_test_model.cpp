// Column model pieces: the inner phi solve, the dense-core target phi*(theta), the base
// conditions and the initial mesh.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "basalt/continuum/column.hpp"
#include "column_internal.hpp"

using namespace basalt::continuum;

namespace {
KineticConstants constants(bool lambda = true) {
  KineticParameters p;
  p.berzi_lambda = lambda;
  return KineticConstants::from(p);
}
}  // namespace

TEST(ColumnModel, PhiSolveInvertsPressureRelationOverFullRange) {
  const auto k = constants();
  for (double p : {1e-9, 1e-6, 1e-3, 0.1, 1.0, 10.0, 1e3, 1e6}) {
    const double zeta = column::solve_phi(p, k);
    const double phi = k.phi_c / (1.0 + std::exp(-zeta));
    const double f1 = transport_coefficients(phi, k).f1;
    // accuracy is limited by the representation of phi near jamming: f1 ~ 1/(phi_c - phi)
    const double limit = 1e-13 + 8e-16 * k.phi_c / (k.phi_c - phi);
    EXPECT_NEAR(f1 / p, 1.0, limit) << "p = " << p;
  }
}

TEST(ColumnModel, PhiSolveWarmStartGivesSameRoot) {
  const auto k = constants();
  const double cold = column::solve_phi(30.0, k);
  const double warm = column::solve_phi(30.0, k, cold + 0.3);
  EXPECT_NEAR(cold, warm, 1e-12);
}

// COLUMN_BVP.md 2.1 table: phi*(theta) of the local balance mu_EKT(phi) = tan(theta),
// e_n = 0.8, e_eff = 0.6327, phi_c = 0.58.
TEST(ColumnModel, DenseCoreTableLambdaOn) {
  const auto k = constants(true);
  const double theta[] = {23, 24, 25, 26, 27};
  const double phi[] = {0.5796, 0.5718, 0.5630, 0.5529, 0.5411};
  for (int i = 0; i < 5; ++i)
    EXPECT_NEAR(column::dense_core_phi(theta[i], k), phi[i], 1e-4) << theta[i];
}

TEST(ColumnModel, DenseCoreTableLambdaOff) {
  const auto k = constants(false);
  const double theta[] = {23, 24, 25, 26, 27};
  const double phi[] = {0.5664, 0.5562, 0.5444, 0.5305, 0.5134};
  for (int i = 0; i < 5; ++i)
    EXPECT_NEAR(column::dense_core_phi(theta[i], k), phi[i], 1e-4) << theta[i];
}

TEST(ColumnModel, DenseCoreRejectsSlopesOutsideDenseBranch) {
  const auto k = constants(true);
  EXPECT_THROW(column::dense_core_phi(20.0, k), NoSteadyFlow);  // below onset
  EXPECT_THROW(column::dense_core_phi(31.0, k), NoSteadyFlow);  // above mu_max = 0.566
}

TEST(ColumnModel, ReconstructedBaseDissipationFlatWallLimit) {
  // psi -> 0: the psi factor 2/(1+cos psi) -> 1, D_b = sqrt(2/pi)(1-e_w) N sqrt(T).
  BaseConditions b{2.0, 0.4, 1.0, 10.0, 4.0, 0.0, 0.0, 0.8, 0.5};
  EXPECT_NEAR(base_dissipation(BaseEnergyModel::reconstructed_richman, b),
              std::sqrt(2.0 / std::numbers::pi) * 0.2 * 10.0 * std::sqrt(2.0), 1e-12);
  b.psi = roughness_angle(0.75);  // sin^2 psi = 0.5625, cos psi = 0.6614
  EXPECT_NEAR(base_dissipation(BaseEnergyModel::reconstructed_richman, b),
              std::sqrt(2.0 / std::numbers::pi) * 0.2 * 10.0 * std::sqrt(2.0) * 2.0 /
                  (1.0 + std::sqrt(1.0 - 0.5625)),
              1e-12);
  // elastic base dissipates nothing
  b.e_w = 1.0;
  EXPECT_EQ(base_dissipation(BaseEnergyModel::reconstructed_richman, b), 0.0);
}

TEST(ColumnModel, JenkinsLougeFluxIsSlipWorkMinusDissipation) {
  BaseConditions b{2.0, 0.4, 3.0, 10.0, 4.0, 0.0, 0.0, 0.8, 0.5};
  const double q = (21.0 / 16.0 * 0.25 * 1.8 - 0.375 * 0.2) * std::sqrt(6.0) * 10.0;
  EXPECT_NEAR(b.S_b * b.u_b - base_dissipation(BaseEnergyModel::jenkins_louge_flat, b), q, 1e-12);
}

TEST(ColumnModel, GradedMeshIsMonotoneLogAtTopAndFineAtBase) {
  const auto m = column::graded_mesh(22.0, 1e-6, 1.0);
  ASSERT_GT(m.size(), 20u);
  EXPECT_DOUBLE_EQ(m.front(), 1e-6);
  EXPECT_DOUBLE_EQ(m.back(), 22.0);
  for (std::size_t i = 1; i < m.size(); ++i) ASSERT_GT(m[i], m[i - 1]);
  // top: geometric spacing (ratio ~ e^{1/1.25}); base: spacing below 0.1 in m
  EXPECT_NEAR(std::log(m[2] / m[1]), std::log(m[3] / m[2]), 0.02);
  EXPECT_LT(m.back() - m[m.size() - 2], 0.2);
  EXPECT_GT(column::graded_mesh(22.0, 1e-6, 2.0).size(), 2 * m.size() - 3);
}

TEST(ColumnModel, NodeDerivativesMatchFiniteDifferences) {
  ContinuumScene s;
  s.theta_deg = 25;
  s.R_a = 0.45;
  s.hold_up = 22;
  const auto ph = column::make_physics(s, ColumnOptions{});
  for (double m : {1e-4, 0.5, 5.0, 21.9}) {
    for (double y : {-3.0, 0.0, 1.0}) {
      double z = -1e301, zp = -1e301, zm = -1e301;
      column::NodeFields c{}, p{}, q{};
      double da = 0, dF = 0;
      ASSERT_TRUE(column::evaluate_node_derivatives(ph, m, y, z, c, da, dF));
      const double h = 1e-6;
      ASSERT_TRUE(column::evaluate_node(ph, m, y + h, zp, p));
      ASSERT_TRUE(column::evaluate_node(ph, m, y - h, zm, q));
      EXPECT_NEAR(da, (p.a - q.a) / (2 * h), 1e-6 * std::abs(da) + 1e-12) << m << " " << y;
      EXPECT_NEAR(dF, (p.FQ - q.FQ) / (2 * h), 1e-6 * std::abs(dF) + 1e-10) << m << " " << y;
    }
  }
}
