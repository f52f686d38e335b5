// Fits of the paper's laws: recovery of the parameters of synthetic data generated from the
// laws with noise, honest uncertainties, automatic bulk/basal separation, and failure reports.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "basalt/continuum/closures.hpp"
#include "basalt/coupling/fits.hpp"
#include "basalt/coupling/fits_json.hpp"

using namespace basalt::coupling;
namespace ct = basalt::continuum;

namespace {
void expect_within(const FitResult& f, const std::string& name, double truth, double k = 3.5) {
  EXPECT_NEAR(f.value(name), truth, k * f.error(name)) << f.law << " " << name << " = " << f.value(name)
                                                       << " +- " << f.error(name);
}
std::string fmtv(const FitResult& f) {
  std::string s;
  for (std::size_t j = 0; j < f.names.size(); ++j)
    s += f.names[j] + "=" + std::to_string(f.values[j]) + "+-" + std::to_string(f.errors[j]) + " ";
  return s;
}

const BagnoldBulk bulk{0.30, 0.58, 25.0, 39.5};
double u_bag2(double z, double ub2, double du, double zc) {
  return ub2 + du * (1 - std::exp(-z / zc)) + bagnold_velocity(z, bulk);
}
}  // namespace

TEST(FieldsFits, UBag2RecoversParametersWithHonestErrors) {
  std::mt19937_64 rng(987);
  const double sigma = 0.03;
  std::normal_distribution<double> N(0, sigma);
  std::vector<double> z, u, s;
  for (int k = 0; k < 37; ++k) z.push_back(0.5 + k), s.push_back(sigma);
  double zz[3] = {0, 0, 0};
  const int realisations = 400;
  int converged = 0;
  FitResult last;
  for (int r = 0; r < realisations; ++r) {
    u.clear();
    for (double zi : z) u.push_back(u_bag2(zi, 1.2, 0.8, 1.0) + N(rng));
    last = fit_u_bag2(z, u, s, bulk);
    if (!last.converged) continue;
    ++converged;
    const double truth[3] = {1.2, 0.8, 1.0};
    for (int j = 0; j < 3; ++j) zz[j] += std::pow((last.values[j] - truth[j]) / last.errors[j], 2);
  }
  EXPECT_EQ(converged, realisations);
  for (int j = 0; j < 3; ++j) {
    const double v = zz[j] / converged;
    RecordProperty("zscore_variance_" + last.names[j], std::to_string(v));
    EXPECT_GT(v, 0.7) << last.names[j];
    EXPECT_LT(v, 1.35) << last.names[j];  // t distribution with n - p = 34 dof: 1.06
  }
  expect_within(last, "u_b2", 1.2);
  expect_within(last, "du", 0.8);
  expect_within(last, "z_c", 1.0);
  EXPECT_NEAR(last.reduced_chi2, 1.0, 0.5);
  RecordProperty("example", fmtv(last));
}

TEST(FieldsFits, UBag1OnTheBulk) {
  std::mt19937_64 rng(12);
  std::normal_distribution<double> N(0, 0.02);
  std::vector<double> z, u;
  for (int k = 6; k < 37; ++k) z.push_back(0.5 + k), u.push_back(2.0 + bagnold_velocity(0.5 + k, bulk) + N(rng));
  const FitResult f = fit_u_bag1(z, u, {}, bulk);
  ASSERT_TRUE(f.converged) << f.message;
  expect_within(f, "u_b1", 2.0);
  EXPECT_FALSE(f.weighted);
}

TEST(FieldsFits, VelocityProfileAnalysisSeparatesTheBasalLayer) {
  // A slip profile with a basal layer (z_c = 1, h_b = 3) and the saltating top.
  std::mt19937_64 rng(13);
  std::normal_distribution<double> N(0, 0.01);
  ct::Profile p;
  ProfileErrors e;
  for (int k = 0; k < 40; ++k) {
    const double z = 0.5 + k;
    p.z.push_back(z);
    p.u.push_back(u_bag2(z, 1.2, 0.8, 1.0) + N(rng));
    p.phi.push_back(0.58 + (z < 3 ? -0.1 : 0.0));
    p.I.push_back(0.30 + (z < 3 ? 1.0 : 0.0) + 0.01 * N(rng));
    e.u.push_back(0.01);
  }
  for (auto* c : {&p.gammadot, &p.T, &p.P, &p.tau, &p.mu}) c->assign(40, 0.0);
  const auto a = analyse_velocity_profile(p, &e, 25.0);
  EXPECT_TRUE(a.converged) << a.bag2.message;
  EXPECT_NEAR(a.h, 39.5, 1e-12);
  EXPECT_NEAR(a.z_bulk_lo, 3.0, 0.5);  // max(3 d, 3 z_c)
  EXPECT_NEAR(a.z_bulk_hi, 36.5, 1e-12);
  EXPECT_NEAR(a.I_bar, 0.30, 0.01);
  EXPECT_NEAR(a.h_b, 3.0, 4 * a.h_b_err);
  EXPECT_NEAR(a.u_b1, 2.0, 4 * a.u_b1_err + 0.01);  // u_b1 = u_b2 + du
  EXPECT_TRUE(a.basal[0] && a.basal[2] && !a.basal[3]);
  EXPECT_FALSE(a.bulk[39]);
  RecordProperty("h_b", std::to_string(a.h_b) + "+-" + std::to_string(a.h_b_err));
}

TEST(FieldsFits, MuOfIRecovered) {
  std::mt19937_64 rng(14);
  std::normal_distribution<double> N(0, 0.005);
  std::vector<double> I, mu, s;
  const ct::MuIParameters truth;
  for (int k = 0; k < 60; ++k) {
    const double i = 0.02 * std::pow(1.07, k);
    I.push_back(i), mu.push_back(ct::mu_of_I(i, truth) + N(rng)), s.push_back(0.005);
  }
  const FitResult f = fit_mu_of_I(I, mu, s);
  ASSERT_TRUE(f.converged) << f.message;
  expect_within(f, "mu_s", truth.mu_s);
  expect_within(f, "mu_inf", truth.mu_inf);
  expect_within(f, "I0", truth.I0);
  RecordProperty("fit", fmtv(f));
}

TEST(FieldsFits, PhiOfILinearAndCubicRecovered) {
  std::mt19937_64 rng(15);
  std::normal_distribution<double> N(0, 0.003);
  std::vector<double> I, phl, phc;
  const ct::PhiIParameters truth;
  for (int k = 0; k < 40; ++k) {
    const double i = 0.05 + 0.01 * k;
    I.push_back(i);
    phl.push_back(ct::phi_of_I_linear(i, truth) + N(rng));
  }
  const FitResult lin = fit_phi_of_I_linear(I, phl);
  ASSERT_TRUE(lin.converged);
  expect_within(lin, "phi_c", truth.phi_c);
  expect_within(lin, "kappa", truth.kappa);
  std::vector<double> Ic;
  for (int k = 0; k < 50; ++k) {
    const double i = 0.05 * std::pow(1.08, k);  // up to I ~ 2: the dilute basal layer
    Ic.push_back(i);
    phc.push_back(ct::phi_of_I_cubic(i, truth) + N(rng));
  }
  const FitResult fixed = fit_phi_of_I_cubic(Ic, phc, {}, truth.phi_c);
  ASSERT_TRUE(fixed.converged);
  EXPECT_EQ(fixed.names.size(), 1u);
  expect_within(fixed, "kappa_prime", truth.kappa_cubic);
  const FitResult free = fit_phi_of_I_cubic(Ic, phc);
  ASSERT_TRUE(free.converged);
  expect_within(free, "phi_c", truth.phi_c);
  expect_within(free, "kappa_prime", truth.kappa_cubic);
  EXPECT_GT(free.error("kappa_prime"), fixed.error("kappa_prime"));
}

TEST(FieldsFits, AlphaAndBetaRecovered) {
  std::mt19937_64 rng(16);
  std::normal_distribution<double> N(0, 1.0);
  std::vector<double> gd, T, sT;
  for (int k = 0; k < 30; ++k) {
    const double g = 0.05 + 0.03 * k, sq = 0.72 * g * (1 + 0.02 * N(rng));
    gd.push_back(g), T.push_back(sq * sq), sT.push_back(2 * sq * 0.02 * 0.72 * g);
  }
  const FitResult a = fit_alpha(gd, T, sT);
  ASSERT_TRUE(a.converged);
  expect_within(a, "alpha", 0.72);
  std::vector<double> en, hb;
  for (double e : {0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9})
    en.push_back(e), hb.push_back(ct::basal_layer_thickness(e, 1.42) + 0.1 * N(rng));
  const FitResult b = fit_beta(en, hb);
  ASSERT_TRUE(b.converged);
  expect_within(b, "beta", 1.42);
}

TEST(FieldsFits, HstopRecovered) {
  std::mt19937_64 rng(17);
  std::normal_distribution<double> N(0, 0.02);
  std::vector<double> th, h;
  const ct::HstopParameters truth;
  for (int k = 0; k < 25; ++k) {
    const double t = 20.3 + 0.6 * k;
    th.push_back(t), h.push_back(ct::hstop_over_d(t, truth) * (1 + N(rng)));
  }
  const FitResult f = fit_hstop(th, h);
  ASSERT_TRUE(f.converged) << f.message;
  expect_within(f, "A", truth.A);
  expect_within(f, "theta1_deg", truth.theta1_deg);
  expect_within(f, "theta2_deg", truth.theta2_deg);
  RecordProperty("fit", fmtv(f));
}

TEST(FieldsFits, SlipLawRecoveredOverASetOfRuns) {
  std::mt19937_64 rng(18);
  std::normal_distribution<double> N(0, 0.03);
  const ct::SlipLawParameters truth;
  std::vector<SlipRun> runs;
  for (double th : {21.0, 22.0, 23.0, 24.0, 25.0, 26.0}) {
    const double mu = std::tan(th * std::numbers::pi / 180);
    for (double Ra : {0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.65, 0.75}) {
      const double ls = ct::slip_length(Ra, mu, 0.5, truth);
      runs.push_back({Ra, mu, 0.5, ls * (1 + N(rng)) + 0.01 * N(rng), ls * 0.03 + 0.01});
    }
  }
  const SlipLawFit f = fit_slip_law(runs);
  ASSERT_TRUE(f.flat.converged) << f.flat.message;
  ASSERT_TRUE(f.roughness.converged) << f.roughness.message;
  expect_within(f.flat, "a", truth.a);
  expect_within(f.flat, "b", truth.b);
  expect_within(f.flat, "c", truth.c);
  expect_within(f.roughness, "R_a_cr", truth.R_a_cr);
  EXPECT_NEAR(f.parameters().R_a_cr, f.roughness.value("R_a_cr"), 0);
  RecordProperty("flat", fmtv(f.flat));
  RecordProperty("roughness", fmtv(f.roughness));
}

TEST(FieldsFits, FitsThatCannotSucceedSaySo) {
  // All points at one I: mu_inf and I0 cannot be separated.
  std::vector<double> I(10, 0.3), mu(10);
  for (int k = 0; k < 10; ++k) mu[k] = 0.5 + 0.001 * (k % 3);
  const FitResult f = fit_mu_of_I(I, mu);
  EXPECT_FALSE(f.converged);
  EXPECT_FALSE(f.message.empty());
  EXPECT_THROW(f.require_converged(), FitError);
  // Fewer points than parameters.
  const std::vector<double> two{0.1, 0.2};
  const FitResult g = fit_mu_of_I(two, two);
  EXPECT_FALSE(g.converged);
  EXPECT_NE(g.message.find("2 data points for 3 parameters"), std::string::npos);
  // An iteration limit too small to converge.
  std::vector<double> z, u;
  for (int k = 0; k < 30; ++k) z.push_back(0.5 + k), u.push_back(u_bag2(0.5 + k, 1.2, 0.8, 1.0));
  FitOptions o;
  o.max_iterations = 1;
  const FitResult h = fit_hstop(z, u, {}, o);
  EXPECT_FALSE(h.converged);
  // Non-finite data are refused outright.
  std::vector<double> bad{0.1, NAN, 0.3, 0.4};
  EXPECT_THROW(fit_phi_of_I_linear(bad, bad), std::invalid_argument);
  // A profile too thin for a bulk.
  ct::Profile p;
  p.resize(5);
  for (int k = 0; k < 5; ++k) p.z[k] = 0.5 + k;
  EXPECT_THROW(analyse_velocity_profile(p, nullptr, 25.0), FitError);
}

TEST(FieldsFits, JsonFields) {
  std::vector<double> x{0.1, 0.2, 0.3, 0.4}, y{0.566, 0.552, 0.538, 0.524};
  const FitResult f = fit_phi_of_I_linear(x, y);
  JsonObject j;
  add_fit_to_json(j, f, "phiI_");
  const std::string s = j.str();
  EXPECT_NE(s.find("\"phiI_phi_c\": 0.58"), std::string::npos) << s;
  EXPECT_NE(s.find("\"phiI_kappa_err\""), std::string::npos);
  EXPECT_NE(s.find("\"phiI_converged\": true"), std::string::npos);
}
