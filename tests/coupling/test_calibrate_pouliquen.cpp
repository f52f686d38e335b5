// `basalt calibrate --model pouliquen` (calibrate_command.hpp): the basal friction of steady
// uniform layers fitted per roughness. Runs made from a known Pouliquen-Forterre law must give
// that law back, every run on it; runs are grouped by their roughness; a roughness with fewer
// than three runs is refused.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <initializer_list>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "basalt/continuum/shallow_friction.hpp"
#include "basalt/coupling/calibrate_command.hpp"

namespace fs = std::filesystem;
using namespace basalt;

namespace {
const fs::path kSource = BASALT_SOURCE_DIR;
constexpr double deg = std::numbers::pi / 180.0;

// A steady uniform layer of depth h on a slope theta that obeys the law exactly:
// mu_dyn(h, Fr) = tan(theta) solved for Fr, u_mean = Fr sqrt(h cos theta).
coupling::TrainingRun layer_on(const continuum::shallow::PouliquenForterreFriction& law, const char* base,
                               double theta, double h) {
  coupling::TrainingRun r;
  r.name = std::string(base) + "_th" + std::to_string(theta);
  r.scene = coupling::load_case((kSource / "cases/validation" / base).string());
  r.scene.flow.theta_deg = theta;
  const double t1 = std::tan(law.hstop.theta1_deg * deg), t2 = std::tan(law.hstop.theta2_deg * deg);
  const double froude = law.beta * h / (law.hstop.A * ((t2 - t1) / (std::tan(theta * deg) - t1) - 1.0));
  r.h_mass = h;
  r.u_mean = froude * std::sqrt(h * std::cos(theta * deg));
  return r;
}
}  // namespace

TEST(CalibratePouliquen, RecoversTheLawItsRunsObey) {
  continuum::shallow::PouliquenForterreFriction smooth, rough;
  smooth.hstop.theta1_deg = 18.7, smooth.beta = 0.9;
  rough.hstop.theta1_deg = 21.3, rough.beta = 0.31;
  std::vector<coupling::TrainingRun> runs;
  for (double th : {22.0, 23.5, 25.0, 26.5}) runs.push_back(layer_on(rough, "Ra0.75_th25.toml", th, 8.0 + 0.2 * th - 4.0));
  for (double th : {21.0, 23.0, 25.0}) runs.push_back(layer_on(smooth, "Ra0.25_th25.toml", th, 7.5 + 0.1 * th));
  const auto cal = coupling::calibrate_pouliquen(runs);
  ASSERT_EQ(cal.bases.size(), 2u);
  EXPECT_NEAR(cal.bases[0].R_a, 0.25, 1e-4);  // in increasing roughness, whatever the order of the runs
  EXPECT_EQ(cal.bases[0].runs.size(), 3u);
  EXPECT_EQ(cal.bases[1].runs.size(), 4u);
  EXPECT_NEAR(cal.bases[0].fit.value("theta1_deg"), 18.7, 1e-6);
  EXPECT_NEAR(cal.bases[0].fit.value("beta"), 0.9, 1e-7);
  EXPECT_NEAR(cal.bases[1].fit.value("theta1_deg"), 21.3, 1e-6);
  EXPECT_NEAR(cal.bases[1].fit.value("beta"), 0.31, 1e-7);
  for (const auto& b : cal.bases)
    for (double r : b.theta_residual_deg) EXPECT_LT(std::abs(r), 1e-6);
}

TEST(CalibratePouliquen, ResidualsShowARunOffTheLaw) {
  continuum::shallow::PouliquenForterreFriction law;
  law.hstop.theta1_deg = 20.0, law.beta = 0.5;
  std::vector<coupling::TrainingRun> runs;
  for (double th : {22.0, 24.0, 26.0, 28.0}) runs.push_back(layer_on(law, "Ra0.75_th25.toml", th, 9.0));
  runs[2].u_mean *= 1.3;  // one layer 30 % faster than the law allows
  const auto cal = coupling::calibrate_pouliquen(runs);
  double worst = 0.0;
  for (double r : cal.bases[0].theta_residual_deg) worst = std::max(worst, std::abs(r));
  EXPECT_GT(worst, 0.05);  // the misfit shows in the residuals (degrees of slope)
  EXPECT_GT(cal.bases[0].fit.error("beta"), 0.0);
}

TEST(CalibratePouliquen, RefusesARoughnessWithTooFewRuns) {
  continuum::shallow::PouliquenForterreFriction law;
  std::vector<coupling::TrainingRun> runs;
  for (double th : {22.0, 24.0}) runs.push_back(layer_on(law, "Ra0.75_th25.toml", th, 9.0));
  EXPECT_THROW(coupling::calibrate_pouliquen(runs), std::runtime_error);
  runs.push_back(layer_on(law, "Ra0.75_th25.toml", 26.0, 9.0));
  runs.back().h_mass = std::numeric_limits<double>::quiet_NaN();  // no mass in its profile
  EXPECT_THROW(coupling::calibrate_pouliquen(runs), std::runtime_error);
}

namespace {
// An h_stop measurement that obeys the law's static branch exactly.
coupling::HstopPoint stop_on(const continuum::shallow::PouliquenForterreFriction& law, double R_a, double h) {
  return {"hstop_h" + std::to_string(h), R_a, std::atan(law.mu_stop(h)) / deg, h};
}

// Steady runs of one depth on a case's base and h_stop points on the same base, all on the law.
coupling::PouliquenCalibration calibrate_on(const continuum::shallow::PouliquenForterreFriction& law,
                                            const char* base, double R_a, std::initializer_list<double> thetas,
                                            double h, std::initializer_list<double> stop_depths) {
  std::vector<coupling::TrainingRun> runs;
  for (double th : thetas) runs.push_back(layer_on(law, base, th, h));
  std::vector<coupling::HstopPoint> stops;
  for (double hs : stop_depths) stops.push_back(stop_on(law, R_a, hs));
  return coupling::calibrate_pouliquen(runs, stops);
}
}  // namespace

TEST(CalibratePouliquen, HstopRunsGiveTheStaticBranchAndTheRunsBeta) {
  continuum::shallow::PouliquenForterreFriction law;
  law.hstop.theta1_deg = 20.5, law.hstop.A = 0.9, law.beta = 0.6;  // an h_stop curve unlike the paper's
  const auto cal = calibrate_on(law, "Ra0.75_th25.toml", 0.75, {24.0, 26.0}, 8.5, {2.5, 5.0, 9.0});
  ASSERT_EQ(cal.bases.size(), 1u);
  const auto& b = cal.bases[0];
  EXPECT_EQ(b.hstop.size(), 3u);
  EXPECT_NEAR(b.static_fit.value("theta1_deg"), 20.5, 1e-6);
  EXPECT_NEAR(b.static_fit.value("A"), 0.9, 1e-6);
  EXPECT_NEAR(b.law.beta, 0.6, 1e-6);
  EXPECT_NEAR(b.law.hstop.theta2_deg, continuum::HstopParameters{}.theta2_deg, 0.0);  // not fitted
  for (double r : b.theta_residual_deg) EXPECT_LT(std::abs(r), 1e-6);
  for (double r : b.hstop_residual_deg) EXPECT_LT(std::abs(r), 1e-6);
  // Runs of one depth fix theta1 and beta/A only (the dynamic branch depends on A through beta/A):
  // without the h_stop points the fit carries the paper's A and gets the flows but not h_stop.
  std::vector<coupling::TrainingRun> three;
  for (double th : {24.0, 25.0, 26.0}) three.push_back(layer_on(law, "Ra0.75_th25.toml", th, 8.5));
  const auto without = coupling::calibrate_pouliquen(three).bases[0].law;
  EXPECT_NEAR(without.beta / without.hstop.A, 0.6 / 0.9, 1e-6);
  EXPECT_GT(std::abs(std::atan(without.mu_stop(2.5)) - std::atan(law.mu_stop(2.5))) / deg, 1.0);
}

TEST(CalibratePouliquen, RefusesTooFewHstopPointsOrRuns) {
  continuum::shallow::PouliquenForterreFriction law;
  std::vector<coupling::TrainingRun> runs;
  for (double th : {24.0, 26.0}) runs.push_back(layer_on(law, "Ra0.75_th25.toml", th, 9.0));
  std::vector<coupling::HstopPoint> stops{stop_on(law, 0.75, 3.0), stop_on(law, 0.75, 6.0)};
  EXPECT_THROW(coupling::calibrate_pouliquen(runs, stops), std::runtime_error);  // two points, two parameters
  stops.push_back(stop_on(law, 0.75, 10.0));
  EXPECT_NO_THROW(coupling::calibrate_pouliquen(runs, stops));
  runs.pop_back();
  EXPECT_THROW(coupling::calibrate_pouliquen(runs, stops), std::runtime_error);  // beta needs two runs
}

TEST(CalibratePouliquen, ReadsAStoredHstopRun) {
  const auto h = coupling::load_hstop_point(kSource / "cases/reference/hstop/Ra0.75_H6_spread0.15");
  EXPECT_EQ(h.name, "Ra0.75_H6_spread0.15");
  EXPECT_NEAR(h.R_a, 0.75, 1e-6);
  EXPECT_NEAR(h.theta_stop_deg, 22.2, 1e-9);
  EXPECT_NEAR(h.h_stop, 5.567281286, 1e-9);
  // A directory without hstop.json (a flowing run) is refused, naming the file.
  try {
    coupling::load_hstop_point(kSource / "cases/reference/validation/Ra0.75_th25");
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("hstop.json"), std::string::npos) << e.what();
  }
}

TEST(CalibratePouliquen, OneBaseWhetherItsLatticeIsGivenBySpacingOrByRoughness) {
  // cases/validation/Ra0.25_th25.toml gives its lattice by spacing (R_a = 0.249985); an h_stop case
  // gives the same lattice by roughness = 0.25: both are one base.
  continuum::shallow::PouliquenForterreFriction law;
  law.hstop.theta1_deg = 15.0, law.hstop.A = 2.0, law.beta = 0.8;
  const auto cal = calibrate_on(law, "Ra0.25_th25.toml", 0.25, {20.0, 23.0}, 8.0, {3.0, 6.0, 10.0});
  ASSERT_EQ(cal.bases.size(), 1u);
  EXPECT_EQ(cal.bases[0].runs.size(), 2u);
  EXPECT_EQ(cal.bases[0].hstop.size(), 3u);
  EXPECT_NEAR(cal.bases[0].law.beta, 0.8, 1e-6);
}
