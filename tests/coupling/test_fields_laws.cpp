// fit_laws over a set of synthetic runs (what `basalt fit` calls) and the profile.csv reader.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>

#include "basalt/continuum/closures.hpp"
#include "basalt/coupling/fits.hpp"
#include "basalt/coupling/fits_json.hpp"
#include "basalt/coupling/profile_reader.hpp"

using namespace basalt::coupling;
namespace ct = basalt::continuum;
namespace fs = std::filesystem;

namespace {
// A steady run at angle theta: bulk on mu(I) and phi(I) linear, u from eq. 3.3 with a basal
// layer of z_c = 1, T = (alpha gammadot)^2, P = phi cos(theta) (h - z), tau = P tan(theta).
RunProfile synthetic_run(double theta, double R_a, double e_n, std::mt19937_64& rng, double zc = 1.0,
                         double surface_offset = 0.0) {
  std::normal_distribution<double> N(0, 1);
  const double mu = std::tan(theta * std::numbers::pi / 180);
  const double I = ct::I_of_mu(mu, {}), phi = ct::phi_of_I_linear(I, {});
  RunProfile r;
  r.name = "theta" + std::to_string(theta);
  r.theta_deg = theta, r.R_a = R_a, r.e_n = e_n;
  const int rows = 30;
  const double h = rows - 0.5;
  const BagnoldBulk b{I, phi, theta, h};
  auto u = [&](double z) { return 0.6 + 0.5 * (1 - std::exp(-z / zc)) + bagnold_velocity(z, b); };
  auto& p = r.profile;
  for (int k = 0; k < rows; ++k) {
    const double z = 0.5 + k;
    p.z.push_back(z);
    p.u.push_back(u(z) + 0.002 * N(rng));
    r.errors.u.push_back(0.002);
  }
  for (int k = 0; k < rows; ++k) {
    const int lo = k == 0 ? 0 : k - 1, hi = k == rows - 1 ? k : k + 1;
    const double gd = (p.u[hi] - p.u[lo]) / (p.z[hi] - p.z[lo]);
    const double P = phi * std::cos(theta * std::numbers::pi / 180) * (h + surface_offset - p.z[k]);
    p.gammadot.push_back(gd);
    p.T.push_back(std::pow(0.72 * gd * (1 + 0.01 * N(rng)), 2));
    p.phi.push_back(phi + 0.002 * N(rng));
    p.P.push_back(P);
    p.tau.push_back(P * mu);
    p.mu.push_back(mu + 0.003 * N(rng));
    p.I.push_back(gd / std::sqrt(P));
  }
  return r;
}
}  // namespace

TEST(FieldsLaws, FitLawsPoolsRunsAndRecoversTheBulkLaws) {
  std::mt19937_64 rng(21);
  std::vector<RunProfile> runs;
  for (double th : {21.0, 22.5, 24.0, 25.5, 27.0, 28.5, 30.0}) runs.push_back(synthetic_run(th, 0.0, 0.8, rng));
  const LawFits f = fit_laws(runs);
  ASSERT_EQ(f.runs.size(), runs.size());
  for (const auto& r : f.runs) {
    EXPECT_TRUE(r.ok) << r.message;
    EXPECT_NEAR(r.analysis.h_b, 3.0, 4 * r.analysis.h_b_err + 0.2) << r.name;
    EXPECT_TRUE(std::isfinite(r.l_s));
    EXPECT_TRUE(r.analysis.I_bar_consistent) << r.name << ": " << r.analysis.I_bar_fit << " vs " << r.analysis.I_bar;
  }
  ASSERT_TRUE(f.alpha.converged) << f.alpha.message;
  EXPECT_NEAR(f.alpha.value("alpha"), 0.72, 4 * f.alpha.error("alpha"));
  ASSERT_TRUE(f.mu_of_I.converged) << f.mu_of_I.message;
  EXPECT_NEAR(f.mu_of_I.value("mu_s"), 0.36, 4 * f.mu_of_I.error("mu_s") + 0.01);
  ASSERT_TRUE(f.phi_of_I_linear.converged);
  EXPECT_NEAR(f.phi_of_I_linear.value("phi_c"), 0.58, 4 * f.phi_of_I_linear.error("phi_c"));
  EXPECT_NEAR(f.phi_of_I_linear.value("kappa"), 0.14, 4 * f.phi_of_I_linear.error("kappa"));
  EXPECT_EQ(f.phi_of_I_cubic.names.size(), 1u);  // phi_c fixed from the linear fit
  // All runs share e_n = 0.8: beta = h_b sqrt(1 - e_n) = 3 sqrt(0.2) = 1.34.
  ASSERT_TRUE(f.beta.converged) << f.beta.message;
  EXPECT_NEAR(f.beta.value("beta"), 3.0 * std::sqrt(0.2), 0.1);
  // Seven flat runs: the flat-base slip fit has data (whatever the synthetic l_s).
  EXPECT_EQ(f.slip.flat.n_points, runs.size());
  RecordProperty("mu_s", std::to_string(f.mu_of_I.value("mu_s")) + "+-" + std::to_string(f.mu_of_I.error("mu_s")));
  // The JSON and the plot tables for `basalt fit`.
  const std::string j = law_fits_json(f).str();
  EXPECT_NE(j.find("\"muI_mu_s\""), std::string::npos);
  EXPECT_NE(j.find("\"runs_used\": 7"), std::string::npos) << j;
  const auto plots = law_fits_plot_csv(f);
  ASSERT_EQ(plots.size(), 7u);
  EXPECT_EQ(plots[1].first, "mu_I");
  EXPECT_EQ(plots[1].second.rfind("kind,x,y,y_err\n", 0), 0u);
  EXPECT_NE(plots[1].second.find("\nfit,"), std::string::npos);
  EXPECT_EQ(f.mu_data.x.size(), f.mu_of_I.n_points);
}

TEST(FieldsLaws, ThinRunsAreReportedNotFatal) {
  std::mt19937_64 rng(22);
  std::vector<RunProfile> runs{synthetic_run(25, 0.1, NAN, rng)};
  RunProfile thin = runs[0];
  thin.name = "thin";
  thin.profile.resize(5);
  for (int k = 0; k < 5; ++k) thin.profile.z[k] = 0.5 + k;
  thin.errors = {};
  runs.push_back(thin);
  const LawFits f = fit_laws(runs);
  EXPECT_TRUE(f.runs[0].ok);
  EXPECT_FALSE(f.runs[1].ok);
  EXPECT_NE(f.runs[1].message.find("bulk"), std::string::npos) << f.runs[1].message;
  EXPECT_FALSE(f.beta.converged);  // no run with e_n
  EXPECT_FALSE(f.slip.flat.converged);
}

TEST(FieldsLaws, ProfileCsvRoundTrip) {
  std::mt19937_64 rng(23);
  const RunProfile r = synthetic_run(25, 0.2, 0.8, rng);
  ProfileErrors e;
  for (auto* c : {&e.phi, &e.u, &e.gammadot, &e.T, &e.P, &e.tau, &e.mu, &e.I}) c->assign(r.profile.size(), 0.01);
  e.u[3] = NAN;
  const fs::path dir = fs::path(BASALT_BINARY_DIR) / "fields_laws_tests";
  fs::create_directories(dir);
  write_file_atomically(dir / "profile.csv", profile_csv({"synthetic", "dem", "test"}, r.profile, &e));
  const ProfileTable t = read_profile_csv(dir / "profile.csv");
  ASSERT_EQ(t.profile.size(), r.profile.size());
  EXPECT_TRUE(t.has_errors);
  EXPECT_EQ(t.header.at("case"), "synthetic");
  EXPECT_EQ(t.header.at("model"), "dem");
  for (std::size_t i = 0; i < t.profile.size(); ++i) {
    EXPECT_NEAR(t.profile.u[i], r.profile.u[i], 1e-9 * std::abs(r.profile.u[i]));
    if (std::isfinite(r.profile.I[i])) {
      EXPECT_NEAR(t.profile.I[i], r.profile.I[i], 1e-9 * std::abs(r.profile.I[i]));
    } else {
      EXPECT_TRUE(std::isnan(t.profile.I[i]));  // written as nan
    }
  }
  EXPECT_TRUE(std::isnan(t.errors.u[3]));
  EXPECT_DOUBLE_EQ(t.errors.phi[0], 0.01);
  // Without error columns.
  write_file_atomically(dir / "plain.csv", profile_csv({"synthetic", "column", "test"}, r.profile));
  EXPECT_FALSE(read_profile_csv(dir / "plain.csv").has_errors);
  // A malformed file names file and line.
  std::ofstream(dir / "bad.csv") << "# case: x\nz_over_d,phi,u\n0.5,0.5,1\n";
  try {
    read_profile_csv(dir / "bad.csv");
    ADD_FAILURE();
  } catch (const std::runtime_error& ex) {
    EXPECT_NE(std::string(ex.what()).find("bad.csv:2: no column 'gammadot'"), std::string::npos) << ex.what();
  }
}

TEST(FieldsLaws, FreeIbarCopesWithAnInconsistentBulkI) {
  // P vanishing half a diameter above the uppermost point makes the bulk mean of I ~2% off
  // the velocity profile's own Bagnold coefficient. With I_bar fixed (the paper's recipe) the
  // misfit leaks into the exponential tail and z_c is far off; with I_bar free it is not.
  std::mt19937_64 rng(24);
  const RunProfile r = synthetic_run(27.0, 0.2, 0.8, rng, 1.0, 0.5);
  const ProfileErrors* e = &r.errors;
  const auto fixed = analyse_velocity_profile(r.profile, e, r.theta_deg);
  LayerSelection sel;
  sel.free_I_bar = true;
  const auto free = analyse_velocity_profile(r.profile, e, r.theta_deg, sel);
  ASSERT_TRUE(free.converged) << free.bag2.message;
  EXPECT_GT(std::abs(fixed.h_b - 3.0), 1.0);
  EXPECT_FALSE(fixed.I_bar_consistent);  // the check flags it
  EXPECT_NEAR(fixed.I_bar_fit, free.bag2.value("I_bar"), 3 * fixed.I_bar_fit_err);
  EXPECT_NEAR(free.h_b, 3.0, 4 * free.h_b_err + 0.05);
  EXPECT_EQ(free.bag2.names.size(), 4u);
  RecordProperty("h_b_fixed_I", std::to_string(fixed.h_b));
  RecordProperty("h_b_free_I", std::to_string(free.h_b) + "+-" + std::to_string(free.h_b_err));
}
