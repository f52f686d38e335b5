// `basalt calibrate --model pouliquen` (calibrate_command.hpp): the basal friction of steady
// uniform layers fitted per roughness. Runs made from a known Pouliquen-Forterre law must give
// that law back, every run on it; runs are grouped by their roughness; a roughness with fewer
// than three runs is refused.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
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
