// Closures against independently computed values (tests/continuum/closures_reference.py) and
// against limits that must hold whatever the implementation.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "basalt/continuum/closures.hpp"
#include "basalt/geometry/base_geometry.hpp"

using namespace basalt::continuum;
namespace {
const double pi = std::numbers::pi;
KineticConstants paper() { return KineticConstants::from(KineticParameters{}); }
double rad(double deg) { return deg * pi / 180.0; }
}  // namespace

TEST(EffectiveRestitution, ChialvoSundaresanGivesThePapersStatedValue) {
  EXPECT_NEAR(effective_restitution(0.8, 0.5), 0.6326523798886776, 1e-14);
  EXPECT_NEAR(effective_restitution(0.8, 0.5), 0.63, 0.005);  // the paper's stated number
  EXPECT_DOUBLE_EQ(effective_restitution(0.7, 0.0), 0.7);     // frictionless: e_eff = e_n
}

TEST(EffectiveRestitution, PrintedFormulaIsImpossibleAtThePapersParameters) {
  // The disagreement recorded in docs/closures.md: the printed expansion exceeds 1.
  EXPECT_GT(effective_restitution_printed(0.8, 0.5), 1.0);
  EXPECT_NEAR(effective_restitution_printed(0.8, 0.5), 1.1396, 1e-4);
  // Its mu^2 coefficient (9/2) is that of Chialvo-Sundaresan's expansion; the linear ones differ
  // (pi/2 against 3/2), so the difference is (3/2 - pi/2) mu + O(mu^3).
  for (double mu : {1e-3, 1e-2}) {
    const double diff = effective_restitution_printed(0.8, mu) - effective_restitution(0.8, mu);
    EXPECT_NEAR(diff / mu, 1.5 - pi / 2, 10 * mu * mu) << mu;
  }
}

TEST(EffectiveRestitution, ClampedAtZeroForVeryInelasticFrictionalSpheres) {
  EXPECT_DOUBLE_EQ(effective_restitution(0.1, 0.5), 0.0);
}

TEST(RadialDistribution, ReferenceValues) {
  EXPECT_NEAR(radial_distribution(0.1, 0.58), 1.3031550068587103, 1e-13);
  EXPECT_NEAR(radial_distribution(0.3, 0.58), 2.4781341107871726, 1e-13);
  EXPECT_NEAR(radial_distribution(0.45, 0.58), 5.485810995452868, 1e-12);
  EXPECT_NEAR(radial_distribution(0.55, 0.58), 48.72732815119663, 1e-10);
}

TEST(RadialDistribution, DiluteLimitAndDivergenceAtJamming) {
  EXPECT_NEAR(radial_distribution(1e-9, 0.58), 1.0, 1e-8);
  EXPECT_GT(radial_distribution(0.58 - 1e-8, 0.58), 1e7);
  EXPECT_THROW(radial_distribution(0.58, 0.58), std::domain_error);
  EXPECT_THROW(radial_distribution(-0.1, 0.58), std::domain_error);
}

TEST(RadialDistribution, MonotoneAndContinuouslyDifferentiableAtTheBlend) {
  double prev = radial_distribution(0.0, 0.58);
  for (double phi = 0.005; phi < 0.579; phi += 0.005) {
    const double g = radial_distribution(phi, 0.58);
    EXPECT_GT(g, prev) << phi;
    prev = g;
  }
  // Derivative against a central difference, including both sides of phi = 0.4.
  for (double phi : {0.2, 0.399999, 0.400001, 0.5, 0.57}) {
    const double h = 1e-7;
    const double fd =
        (radial_distribution(phi + h, 0.58) - radial_distribution(phi - h, 0.58)) / (2 * h);
    EXPECT_NEAR(radial_distribution_derivative(phi, 0.58), fd, 1e-5 * std::abs(fd)) << phi;
  }
  EXPECT_NEAR(radial_distribution_derivative(0.4 - 1e-12, 0.58),
              radial_distribution_derivative(0.4 + 1e-12, 0.58), 1e-8);
}

TEST(ViscosityJ, ReferenceValuesWithCorrectedDenominator) {
  const auto k = paper();
  for (auto [phi, J] : {std::pair{0.1, 11.366320227833613}, {0.3, 1.9044353930761637},
                        {0.5, 1.2967082753343815}, {0.55, 1.251288216036214}}) {
    EXPECT_NEAR(viscosity_J(phi, radial_distribution(phi, 0.58), 0.8, k.lambda), J, 1e-12 * J);
  }
}

TEST(ViscosityJ, DiluteElasticLimitIsChapmanEnskog) {
  // f2 -> 5 sqrt(pi)/96 as phi -> 0 at e = 1 without the Lambda factor (J ~ 1/G^2, f2 ~ 1/g0).
  KineticParameters kp;
  kp.e_n = 1.0;
  kp.mu_p = 0.0;
  kp.berzi_lambda = false;
  const auto k = KineticConstants::from(kp);
  const double phi = 1e-7;
  EXPECT_NEAR(transport_coefficients(phi, k).f2, 5 * std::sqrt(pi) / 96, 1e-6);
}

TEST(ViscosityJ, LambdaFactorIsASwitch) {
  KineticParameters on, off;
  off.berzi_lambda = false;
  EXPECT_NEAR(KineticConstants::from(on).lambda, 1.0 + pi / 12 * 1.4 / 2.2, 1e-15);
  EXPECT_DOUBLE_EQ(KineticConstants::from(off).lambda, 1.0);
}

TEST(ConductivityM, ReferenceValuesAndDiluteLimit) {
  EXPECT_NEAR(conductivity_M(0.3, radial_distribution(0.3, 0.58), 0.8), 2.544286727181009, 1e-12);
  EXPECT_NEAR(conductivity_M(0.5, radial_distribution(0.5, 0.58), 0.8), 1.4806408609791748, 1e-12);
  KineticParameters kp;
  kp.e_n = 1.0;
  kp.mu_p = 0.0;
  const auto k = KineticConstants::from(kp);
  const double phi = 1e-7;
  EXPECT_NEAR(transport_coefficients(phi, k).f4, 25 * std::sqrt(pi) / 128, 1e-6);
}

TEST(CorrelationFactor, OneBelowOnsetAndGrowingAbove) {
  const double e = 0.6326523798886776;
  EXPECT_DOUBLE_EQ(correlation_factor_X(0.3, e, 0.64), 1.0);
  EXPECT_DOUBLE_EQ(correlation_factor_X(0.49, e, 0.64), 1.0);
  EXPECT_NEAR(correlation_factor_X(0.55, e, 0.64), 1 + 26 * (1 - e) / 15 * 0.06 / 0.09, 1e-14);
}

TEST(KineticStresses, BagnoldFormsAgainstReference) {
  const auto k = paper();
  for (auto [phi, p, t] : {std::tuple{0.1, 0.3712355945391045, 0.21254693397511992},
                           {0.3, 0.4669563069693293, 0.24948567691836898},
                           {0.45, 1.3747558431341127, 0.7747561164768598},
                           {0.5, 3.368850465779426, 1.9060260752965335},
                           {0.55, 21.24532682938152, 10.480759060801166}}) {
    EXPECT_NEAR(bagnold_pressure_coefficient(phi, k), p, 1e-11 * p) << phi;
    EXPECT_NEAR(bagnold_shear_coefficient(phi, k), t, 1e-11 * t) << phi;
  }
}

TEST(KineticStresses, HomogeneousShearBalancesProductionAndDissipation) {
  // With T from kt_temperature_ratio, tau gammadot = Gamma exactly (appendix C, eq. C9).
  const auto k = paper();
  for (double phi : {0.1, 0.3, 0.5, 0.56}) {
    const double gd = 0.7;
    const double T = kt_temperature_ratio(phi, k) * gd * gd;
    const double production = kt_shear_stress(phi, T, gd, k) * gd;
    EXPECT_NEAR(kt_dissipation(phi, T, gd, k), production, 1e-12 * production) << phi;
    // Correlation length is X d in homogeneous shear.
    EXPECT_NEAR(correlation_length(phi, gd, T, k), transport_coefficients(phi, k).X, 1e-12);
    // Bagnold forms follow from the stresses at that T.
    EXPECT_NEAR(kt_pressure(phi, T, k) / (gd * gd), bagnold_pressure_coefficient(phi, k), 1e-10);
  }
}

TEST(KineticStresses, DenseRootOfFrictionMatchesTableOfFormulationNotes) {
  // mu_EKT(phi*) = tan(theta) on the dense branch, phi* from the independent script.
  const auto k = paper();
  for (auto [th, phistar] : {std::pair{23.0, 0.5796151956785283}, {25.0, 0.5629706530765487},
                             {27.0, 0.5411188661593941}}) {
    EXPECT_NEAR(kt_friction(phistar, k), std::tan(rad(th)), 1e-9) << th;
  }
  // Inertial number is consistent with the pressure form: I^-2 = p/(rho d^2 gammadot^2).
  EXPECT_NEAR(std::pow(kt_inertial_number(0.5, k), -2), bagnold_pressure_coefficient(0.5, k), 1e-12);
}

TEST(MuI, ValuesInverseAndLimits) {
  const MuIParameters p;
  EXPECT_DOUBLE_EQ(mu_of_I(0.0, p), 0.36);
  EXPECT_NEAR(mu_of_I(1e9, p), 0.98, 1e-8);
  EXPECT_NEAR(mu_of_I(0.9, p), 0.36 + 0.62 / 2, 1e-15);  // I = I0 is half way
  const double mu25 = std::tan(rad(25));
  EXPECT_NEAR(I_of_mu(mu25, p), 0.9 * (mu25 - 0.36) / (0.98 - mu25), 1e-15);
  for (double I : {0.01, 0.2, 1.0, 5.0}) EXPECT_NEAR(I_of_mu(mu_of_I(I, p), p), I, 1e-12 * I);
  EXPECT_THROW(I_of_mu(0.3, p), std::domain_error);
  EXPECT_THROW(I_of_mu(1.0, p), std::domain_error);
}

TEST(PhiI, LinearAndCubicLaws) {
  const PhiIParameters p;
  EXPECT_DOUBLE_EQ(phi_of_I_linear(0.0, p), 0.58);
  EXPECT_NEAR(phi_of_I_linear(0.2, p), 0.552, 1e-15);
  EXPECT_DOUBLE_EQ(phi_of_I_cubic(0.0, p), 0.58);
  EXPECT_NEAR(phi_of_I_cubic(1.0, p), 0.58 / std::pow(1.13, 3), 1e-15);
  // The cubic law agrees with the linear one to first order: d phi/dI = -3 kappa' phi_c.
  EXPECT_NEAR((phi_of_I_cubic(1e-6, p) - 0.58) / 1e-6, -3 * 0.13 * 0.58, 1e-5);
  EXPECT_GT(phi_of_I_cubic(50.0, p), 0.0);  // stays positive in the dilute limit
}

// eq. 2.1 and its inverse live in basalt/geometry (one definition for the DEM, the models and
// the case check); the continuum's roughness angle is the checked form of geometry's.
TEST(Roughness, LatticeFormulaAndInverse) {
  using basalt::geometry::lattice_roughness;
  using basalt::geometry::lattice_spacing;
  EXPECT_NEAR(lattice_roughness(0.299, 2.0), 4.0 / 3.0 * std::pow(1.299 / 3.0, 2), 1e-15);
  EXPECT_NEAR(lattice_roughness(0.299, 2.0), 0.25, 0.001);
  for (double Ra : {0.15, 0.25, 0.45, 0.85})
    EXPECT_NEAR(lattice_roughness(lattice_spacing(Ra, 2.0), 2.0), Ra, 1e-14);
  EXPECT_NEAR(lattice_roughness(basalt::geometry::max_lattice_spacing(2.0), 2.0), 1.0, 1e-15);
  EXPECT_NEAR(std::pow(std::sin(roughness_angle(0.6)), 2), 0.45, 1e-15);      // R_a = 4/3 sin^2
  EXPECT_NEAR(roughness_angle(1.0), pi / 3, 1e-15);
  EXPECT_THROW(roughness_angle(1.2), std::domain_error);
}

TEST(KineticSlip, ReferenceValuesAtTwentyFiveDegrees) {
  const auto k = paper();
  const double mu = std::tan(rad(25));
  EXPECT_NEAR(kt_slip_ratio(0.3, 0.05, mu, k), 14.23060148568813, 1e-10);
  EXPECT_NEAR(kt_slip_ratio(0.3, 0.2, mu, k), 3.867190537840111, 1e-11);
  EXPECT_NEAR(kt_slip_ratio(0.5, 0.45, mu, k), 2.146279123441796, 1e-11);
  EXPECT_NEAR(kt_slip_ratio(0.5, 0.75, mu, k), 1.5944523781647937, 1e-11);
}

TEST(KineticSlip, DivergesOnAFlatBaseAndDecreasesWithRoughness) {
  const auto k = paper();
  const double mu = std::tan(rad(25));
  EXPECT_GT(kt_slip_ratio(0.4, 1e-6, mu, k), 1e4);
  double prev = kt_slip_ratio(0.4, 0.01, mu, k);
  for (double Ra = 0.05; Ra <= 1.0; Ra += 0.05) {
    const double s = kt_slip_ratio(0.4, Ra, mu, k);
    EXPECT_LT(s, prev) << Ra;
    prev = s;
  }
  EXPECT_THROW(kt_slip_ratio(0.4, 0.0, mu, k), std::domain_error);
  // Proportional to mu_b.
  EXPECT_NEAR(kt_slip_ratio(0.4, 0.3, 2 * mu, k), 2 * kt_slip_ratio(0.4, 0.3, mu, k), 1e-12);
}

TEST(NavierSlip, FlatBaseLengthAndRoughnessScaling) {
  const SlipLawParameters p;
  const double mu = std::tan(rad(25));
  EXPECT_NEAR(flat_base_slip_length(mu, 0.5, p), 4.990965319621905, 1e-12);
  EXPECT_NEAR(slip_length(0.3, mu, 0.5, p), 4.990965319621905 * 0.5, 1e-12);
  EXPECT_DOUBLE_EQ(slip_length(0.6, mu, 0.5, p), 0.0);
  EXPECT_DOUBLE_EQ(slip_length(0.75, mu, 0.5, p), 0.0);
  // Diverges as tan(theta)/mu_pw -> c; refused beyond.
  EXPECT_GT(flat_base_slip_length(0.5 * 1.05 * (1 - 1e-9), 0.5, p), 1e3);
  EXPECT_THROW(flat_base_slip_length(0.53, 0.5, p), std::domain_error);
}

TEST(BreardLaw, LimitsAndInverse) {
  const auto p = BreardParameters::monodisperse();
  EXPECT_DOUBLE_EQ(breard_wall_friction(0.0, 0.5, p), 0.5);
  EXPECT_NEAR(breard_wall_friction(1e6, 0.5, p), 0.283, 1e-6);
  // Transition where b x^c = 1.
  const double x_half = std::pow(1.0 / 27178.0, 1.0 / 5.22);
  EXPECT_NEAR(breard_wall_friction(x_half, 0.5, p), 0.283 + 0.217 / 2, 1e-12);
  for (double mu_w : {0.3, 0.4, 0.466, 0.49})
    EXPECT_NEAR(breard_wall_friction(breard_argument_for_friction(mu_w, 0.5, p), 0.5, p), mu_w, 1e-12);
  EXPECT_THROW(breard_argument_for_friction(0.55, 0.5, p), std::domain_error);
}

TEST(Hstop, PaperMasterCurve) {
  const HstopParameters p;
  EXPECT_NEAR(hstop_over_d(25.0, p), 3.8380295067580072, 1e-12);
  EXPECT_TRUE(std::isinf(hstop_over_d(19.0, p)));
  EXPECT_DOUBLE_EQ(hstop_over_d(38.0, p), 0.0);
  for (double th : {20.0, 23.0, 27.0, 35.0}) EXPECT_NEAR(theta_stop_deg(hstop_over_d(th, p), p), th, 1e-10);
  // Monotone: a thicker layer stops at a lower angle.
  EXPECT_LT(theta_stop_deg(40.0, p), theta_stop_deg(10.0, p));
}

TEST(BasalLayer, KumaranScaling) {
  EXPECT_NEAR(basal_layer_thickness(0.8), 1.42 / std::sqrt(0.2), 1e-15);
  EXPECT_NEAR(basal_layer_thickness(0.8), 3.175, 0.001);  // the paper's h_b ~ 3d at e_n = 0.8
  EXPECT_THROW(basal_layer_thickness(1.0), std::domain_error);
}
