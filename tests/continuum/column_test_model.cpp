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

// ---- Maxwellian bumpy-wall base energy condition (BaseEnergyModel::maxwellian_bumpy) -------
namespace {
// The same collision integrals written again independently: composite Simpson in the polar
// angle a and the full azimuth b in [0, 2 pi) (no symmetry used), for the quadrature tests.
BumpyWallIntegrals simpson_bumpy_integrals(double s, double psi, int na, int nb) {
  const double pi = std::numbers::pi;
  auto j2 = [](double t) {
    const double Phi = 0.5 * std::erfc(-t / std::sqrt(2.0));
    const double ph = std::exp(-0.5 * t * t) / std::sqrt(2.0 * std::numbers::pi);
    return (1 + t * t) * Phi + t * ph;
  };
  auto j3 = [](double t) {
    const double Phi = 0.5 * std::erfc(-t / std::sqrt(2.0));
    const double ph = std::exp(-0.5 * t * t) / std::sqrt(2.0 * std::numbers::pi);
    return (t * t * t + 3 * t) * Phi + (t * t + 2) * ph;
  };
  BumpyWallIntegrals r{0, 0, 0};
  const double ha = psi / na, hb = 2 * pi / nb;
  for (int i = 0; i <= na; ++i) {
    const double a = i * ha, wa = (i == 0 || i == na) ? 1 : (i % 2 ? 4 : 2);
    for (int j = 0; j < nb; ++j) {  // periodic in b: the trapezoid rule is spectral
      const double b = j * hb, kx = std::sin(a) * std::cos(b), t = -s * kx;
      const double w = wa * ha / 3 * hb * std::sin(a) / (pi * std::sin(psi) * std::sin(psi));
      r.normal += w * j2(t) * std::cos(a);
      r.shear -= w * j2(t) * kx;
      r.impact += w * j3(t);
    }
  }
  return r;
}

BaseConditions base_state(double T, double u, double R_a, double e_w) {
  // N_b, S_b of a M = 22 column at 25 deg; phi_b does not enter these conditions.
  const double th = 25.0 * std::numbers::pi / 180.0;
  return BaseConditions{T, 0.4, u, 22 * std::cos(th), 22 * std::sin(th), R_a,
                        roughness_angle(R_a), e_w, 0.5};
}
}  // namespace

TEST(ColumnModel, MaxwellianBumpyWithoutSlipIsTheReconstructedCondition) {
  // s = u_b/sqrt(T_b) = 0: impact/normal = 2 sqrt(2/pi) 2/(1 + cos psi), i.e. the
  // reconstructed D_b = sqrt(2/pi)(1-e_w) N sqrt(T) 2(1-cos psi)/sin^2 psi, for every psi.
  for (double R_a : {0.05, 0.25, 0.45, 0.75, 1.0}) {
    const auto b = base_state(2.3, 0.0, R_a, 0.8);
    EXPECT_NEAR(base_dissipation(BaseEnergyModel::maxwellian_bumpy, b) /
                    base_dissipation(BaseEnergyModel::reconstructed_richman, b),
                1.0, 1e-13)
        << R_a;
  }
}

TEST(ColumnModel, MaxwellianBumpyFlatWallLimit) {
  // psi -> 0: every face is the wall plane, the slip does not strike anything and D_b is the
  // flat frictionless wall's sqrt(2/pi)(1-e_w) N sqrt(T) at any slip; continuous in psi.
  const double flat = std::sqrt(2 / std::numbers::pi) * 0.2 * 22 * std::cos(25 * std::numbers::pi / 180) *
                      std::sqrt(2.3);
  for (double u : {0.0, 3.0, 30.0}) {
    auto b = base_state(2.3, u, 0.0, 0.8);
    EXPECT_NEAR(base_dissipation(BaseEnergyModel::maxwellian_bumpy, b), flat, 1e-12 * flat) << u;
    b.psi = 1e-4;  // nearly flat: the slip term is O(psi^2 s^2)
    EXPECT_NEAR(base_dissipation(BaseEnergyModel::maxwellian_bumpy, b), flat, 1e-6 * flat) << u;
  }
}

TEST(ColumnModel, MaxwellianBumpyElasticBaseDissipatesNothing) {
  // e_w = 1: no base dissipation, the whole slip work enters the flow, Q_b = S_b u_b.
  for (double u : {0.0, 1.0, 8.0}) {
    const auto b = base_state(1.7, u, 0.45, 1.0);
    EXPECT_EQ(base_dissipation(BaseEnergyModel::maxwellian_bumpy, b), 0.0);
  }
}

TEST(ColumnModel, MaxwellianBumpySmallSlipExpansion) {
  // Second order in s: D/(N sqrt T) = sqrt(2/pi)(1-e_w)[2/(1+c) + s^2 K/2]/[1 + s^2 sin^2 psi/4]
  // (c = cos psi, K = Richman's 2(1-c)/sin^2 psi - c); the remainder is O(s^4): its ratio
  // between s = 0.2 and 0.1 is 16. The shear integral starts as (sqrt(2/pi)/3) K s.
  for (double R_a : {0.25, 0.75, 1.0}) {
    const double psi = roughness_angle(R_a), c = std::cos(psi), s2 = std::sin(psi) * std::sin(psi);
    const double K = 2 / (1 + c) - c;
    double err[2];
    for (int i = 0; i < 2; ++i) {
      const double s = 0.1 * (i + 1);
      const auto b = base_state(1.0, s, R_a, 0.8);
      const double D = base_dissipation(BaseEnergyModel::maxwellian_bumpy, b) / b.N_b;
      const double ex = std::sqrt(2 / std::numbers::pi) * 0.2 * (2 / (1 + c) + s * s * K / 2) /
                        (1 + s * s * s2 / 4);
      err[i] = D / ex - 1;
      const auto I = bumpy_wall_integrals(s, psi);
      EXPECT_NEAR(I.shear / s / (std::sqrt(2 / std::numbers::pi) * K / 3), 1.0, 0.003) << R_a;
    }
    EXPECT_LT(std::abs(err[1]), 2e-5) << R_a;
    EXPECT_NEAR(err[1] / err[0], 16.0, 1.0) << R_a;
  }
}

TEST(ColumnModel, MaxwellianBumpyLargeSlipAsymptote) {
  // s >> 1: only the upstream faces are struck, at v ~ u |k_x|:
  // D/(N sqrt T) -> (1-e_w)/2 s (32/(3 pi)) int_0^psi sin^4 / sin^4 psi, approached as 1/s^2.
  for (double R_a : {0.75, 1.0}) {
    const double psi = roughness_angle(R_a);
    const double I4 = 3 * psi / 8 - std::sin(2 * psi) / 4 + std::sin(4 * psi) / 32;
    const double lim = 0.5 * 0.2 * 32 / (3 * std::numbers::pi) * I4 / std::pow(std::sin(psi), 4);
    const double s = 30.0;
    const auto b = base_state(1.0, s, R_a, 0.8);
    const double D = base_dissipation(BaseEnergyModel::maxwellian_bumpy, b) / b.N_b;
    EXPECT_NEAR(D / (s * lim), 1.0, 0.01) << R_a;  // 1.0062 (R_a = 0.75), 1.0044 (1.0)
    EXPECT_GT(D / (s * lim), 1.0) << R_a;
  }
}

TEST(ColumnModel, MaxwellianBumpySlipOnlyAddsDissipation) {
  // Slip can only add impacts: D_b grows with s from the no-slip (reconstructed) value.
  for (double R_a : {0.05, 0.25, 0.45, 0.75, 1.0}) {
    double prev = base_dissipation(BaseEnergyModel::reconstructed_richman, base_state(1.0, 0, R_a, 0.8));
    for (double s : {0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0}) {
      const double D = base_dissipation(BaseEnergyModel::maxwellian_bumpy, base_state(1.0, s, R_a, 0.8));
      EXPECT_GT(D, prev) << R_a << " " << s;
      prev = D;
    }
  }
}

TEST(ColumnModel, MaxwellianBumpyQuadratureAgainstIndependentRule) {
  // The 16 x 32 Gauss-Legendre rule against composite Simpson (160 x 1024, full azimuth).
  for (double R_a : {0.05, 0.25, 0.75, 1.0}) {
    for (double s : {0.0, 0.7, 3.0, 12.0, 30.0}) {
      const double psi = roughness_angle(R_a);
      const auto a = bumpy_wall_integrals(s, psi);
      const auto r = simpson_bumpy_integrals(s, psi, 160, 1024);
      EXPECT_NEAR(a.normal / r.normal, 1.0, 5e-6) << R_a << " " << s;
      EXPECT_NEAR(a.impact / r.impact, 1.0, 5e-6) << R_a << " " << s;
      if (s > 0) {
        EXPECT_NEAR(a.shear / r.shear, 1.0, 5e-6) << R_a << " " << s;
      }
    }
  }
}

TEST(ColumnModel, BaseFluxDerivativeIsSmoothForEveryBumpyModel) {
  // The Jacobian's base row is d Q_b / d ln T_b by a central difference with step 1e-5 in
  // ln T_b (phi_b and u_b follow T_b). For each bumpy energy condition it must agree with a
  // Richardson-extrapolated derivative: Q_b(ln T_b) is smooth (no quadrature or phi-solve
  // noise), so the analytic band Jacobian stays exact with the new condition.
  ContinuumScene s;
  s.theta_deg = 25;
  s.R_a = 0.45;
  s.hold_up = 22;
  struct Variant { BaseEnergyModel m; bool frictional; };
  for (const Variant v : {Variant{BaseEnergyModel::reconstructed_richman, false},
                          Variant{BaseEnergyModel::maxwellian_bumpy, false},
                          Variant{BaseEnergyModel::maxwellian_bumpy, true}}) {
    ColumnOptions o;
    o.base_energy = v.m;
    o.frictional_base_restitution = v.frictional;
    const auto ph = column::make_physics(s, o);
    auto Qb = [&](double y) {
      double z = -1e301;
      column::NodeFields nf{};
      EXPECT_TRUE(column::evaluate_node(ph, ph.M, y, z, nf));
      return column::evaluate_base(ph, nf.T, nf.phi).Q_b;
    };
    for (double y : {-1.0, 0.5, 2.0, 4.0}) {
      const double h = 1e-5;
      const double jac = (Qb(y + h) - Qb(y - h)) / (2 * h);
      const double d1 = (Qb(y + 1e-3) - Qb(y - 1e-3)) / 2e-3;
      const double d2 = (Qb(y + 5e-4) - Qb(y - 5e-4)) / 1e-3;
      const double rich = (4 * d2 - d1) / 3;
      EXPECT_NEAR(jac, rich, 1e-7 * std::abs(rich)) << static_cast<int>(v.m) << " " << y;
    }
  }
}

TEST(ColumnModel, FrictionalBaseRestitutionUsesTheBulkRule) {
  ContinuumScene s;
  s.R_a = 0.45;
  ColumnOptions o;
  o.frictional_base_restitution = true;
  EXPECT_NEAR(column::make_physics(s, o).e_w, effective_restitution(0.8, 0.5), 1e-15);
  EXPECT_NEAR(column::make_physics(s, o).e_w, 0.6327, 1e-4);
  s.R_a = 0.0;  // the flat base's Jenkins-Louge condition carries its friction explicitly
  EXPECT_EQ(column::make_physics(s, o).e_w, 0.8);
}

TEST(ColumnModel, BaseDissipationAtTheDemBaseStates) {
  // Each D_b formula at the DEM's measured base state (docs/validation-base-energy.md,
  // "Base energy condition against the DEM"): T_b, u_b at z = 0.5 d and N_b = P_base of the
  // DEM summaries.
  // Default case (R_a = 0.25, theta = 25): D_base(DEM) = 4.917; rough case (R_a = 0.75,
  // theta = 24): D_base(DEM) = 0.383. The numbers of the table, to 1e-4.
  struct Row { double T, u, N, R_a; double rec, rec_f, max, max_f; };
  const Row rows[] = {{1.147830435, 5.464033301, 5.412578699, 0.2499853333, 0.9734, 1.7878, 1.4074, 2.5850},
                      {0.02981898598, 0.3003095652, 4.45329633, 0.75, 0.1477, 0.2713, 0.1793, 0.3293}};
  for (const Row& r : rows) {
    for (int f = 0; f < 2; ++f) {
      const double e_w = f ? effective_restitution(0.8, 0.5) : 0.8;
      const BaseConditions b{r.T, 0.4, r.u, r.N, 0.0, r.R_a, roughness_angle(r.R_a), e_w, 0.5};
      EXPECT_NEAR(base_dissipation(BaseEnergyModel::reconstructed_richman, b), f ? r.rec_f : r.rec, 1e-4);
      EXPECT_NEAR(base_dissipation(BaseEnergyModel::maxwellian_bumpy, b), f ? r.max_f : r.max, 1e-4);
    }
  }
}
