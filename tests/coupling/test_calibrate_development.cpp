// `basalt calibrate --model development` (calibrate_command.hpp): the development time of a layer
// moving onto a new base. A layer made by the model with a known tau must give it back, a layer
// that takes the new friction at once must give tau = 0, and a stored DEM run must read as one.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>
#include <vector>

#include "basalt/continuum/shallow_friction.hpp"
#include "basalt/coupling/calibrate_command.hpp"
#include "basalt/coupling/shallow_case.hpp"

namespace fs = std::filesystem;
using namespace basalt;

namespace {
const fs::path kSource = BASALT_SOURCE_DIR;
constexpr double deg = std::numbers::pi / 180.0;

struct Laws {
  continuum::shallow::PouliquenForterreFriction rough, smooth;
  Laws() {
    rough.hstop.theta1_deg = 21.0, rough.beta = 0.3;
    smooth.hstop.theta1_deg = 17.0, smooth.beta = 0.9;
  }
};

// A layer that leaves the rough base's steady state on the smooth base, written by the model
// itself: samples every 0.01 s (d = 5 mm) and a depth that dilates by 10 % as it speeds up.
coupling::DevelopmentRun synthetic_run(const Laws& laws, double tau) {
  coupling::DevelopmentRun run;
  run.name = "synthetic";
  run.theta_deg = 25;
  run.time_unit_s = std::sqrt(0.005 / 9.81);
  const double dt = 0.01 / run.time_unit_s;
  for (int i = 0; i < 3000; ++i) {
    run.t.push_back(i * dt);
    run.h.push_back(8.0 + 0.8 * (1 - std::exp(-i * dt / 150)));
  }
  // the rough law's steady Froude number at 25 deg and h = 8
  const double t1 = std::tan(21.0 * deg), t2 = std::tan(laws.rough.hstop.theta2_deg * deg);
  const double fr = 0.3 * 8.0 / (laws.rough.hstop.A * ((t2 - t1) / (std::tan(25 * deg) - t1) - 1.0));
  run.u = coupling::developing_layer(run, laws.rough, laws.smooth, 0, run.t.size() - 1,
                                     fr * std::sqrt(8.0 * std::cos(25 * deg)), tau);
  run.u_final = run.u.back();
  return run;
}
}  // namespace

TEST(CalibrateDevelopment, GivesBackTheDevelopmentTimeOfALayerMadeWithIt) {
  const Laws laws;
  for (double tau : {15.0, 60.0}) {
    const auto run = synthetic_run(laws, tau);
    const auto f = coupling::fit_development(run, laws.rough, laws.smooth, 0.0);
    EXPECT_NEAR(f.development_time, tau, 2e-3 * tau) << "tau " << tau;
    EXPECT_LT(f.rms, 1e-3);
    EXPECT_GT(f.rms_instant, 20 * f.rms);  // without development the layer cannot be fitted
    // the friction at the start is the old base's, not the new one's
    EXPECT_LT(std::abs(f.mu_dem_start - f.mu_from_start), std::abs(f.mu_dem_start - f.mu_to_start));
  }
}

TEST(CalibrateDevelopment, ALayerThatTakesTheNewFrictionAtOnceHasNone) {
  const Laws laws;
  const auto run = synthetic_run(laws, 0.0);
  const auto f = coupling::fit_development(run, laws.rough, laws.smooth, 0.0);
  EXPECT_EQ(f.development_time, 0.0);
  EXPECT_LT(f.rms_instant, 1e-6);
  EXPECT_NEAR(f.mu_dem_start, f.mu_to_start, 0.02 * f.mu_to_start);
}

TEST(CalibrateDevelopment, ReadsAStoredRunAndTheBaseItCameFrom) {
  const auto run = coupling::load_development_run(kSource / "cases/reference/development/Ra0.25_th25_H8_from_Ra0.75");
  EXPECT_NEAR(run.R_a, 0.25, 1e-3);
  EXPECT_NEAR(run.from_R_a, 0.75, 1e-3);
  EXPECT_EQ(run.from_run, "Ra0.75_th23_H8");
  ASSERT_GT(run.t.size(), 1000u);
  EXPECT_EQ(run.t.front(), 0.0);  // from the flow's start
  // the series' velocity averaged where the profile was gives the profile's u_mean back, and the
  // layer starts near the speed of the run it came from (3.30)
  EXPECT_GT(run.u[20], 2.5);
  EXPECT_LT(run.u[20], 4.5);
  EXPECT_NEAR(run.u.back(), run.u_final, 0.1 * run.u_final);
  EXPECT_GT(run.h.back(), 8.0);
  EXPECT_LT(run.h.back(), 11.0);
}

TEST(CalibrateDevelopment, RefusesARunThatDidNotStartFromAnotherBase) {
  EXPECT_THROW(coupling::load_development_run(kSource / "cases/reference/validation/Ra0.25_th25_H8"), std::runtime_error);
}

namespace {
std::string two_stretch_case(const std::string& second_extra) {
  return "[scene]\ntheta_deg = 25.0\n[domain]\nlength_over_d = 100.0\ncells = 10\nupstream = \"periodic\"\n"
         "downstream = \"periodic\"\n[friction]\nlaw = \"pouliquen\"\n[base]\n[[base.stretches]]\nfrom_x_over_d = 0.0\n"
         "R_a = 0.75\n[[base.stretches]]\nfrom_x_over_d = 50.0\nR_a = 0.25\ntheta1_deg = 18.0\n" +
         second_extra + "\n[initial]\nh_over_d = 8.0\nu = 3.0\n[time]\nt_end = 10.0\noutput_every = 5.0\n";
}
}  // namespace

// A stretch's development_time turns development on for the case: every stretch is a base, the
// others adapt at once (tau = 0); without one the scene has no development; a negative one is
// refused. A stretch's level_over_d is the solver's bed under its cells.
TEST(CalibrateDevelopment, AStretchsDevelopmentTimeAndLevelReachTheSolver) {
  namespace cp = basalt::coupling;
  const std::string name = (kSource / "cases/shallow/probe.toml").string();
  const auto s = cp::shallow_scene(cp::parse_shallow_case(two_stretch_case("development_time = 12.5"), name));
  ASSERT_EQ(s.development.bases.size(), 2u);
  EXPECT_EQ(s.development.development_time, (std::vector<double>{0.0, 12.5}));
  EXPECT_EQ(s.development.base_of_cell, (std::vector<int>{0, 0, 0, 0, 0, 1, 1, 1, 1, 1}));
  EXPECT_TRUE(cp::shallow_scene(cp::parse_shallow_case(two_stretch_case(""), name)).development.bases.empty());
  EXPECT_TRUE(cp::shallow_scene(cp::parse_shallow_case(two_stretch_case(""), name)).bed.empty());
  const auto stepped = cp::shallow_scene(cp::parse_shallow_case(two_stretch_case("level_over_d = 0.4"), name));
  EXPECT_EQ(stepped.bed, (std::vector<double>{0, 0, 0, 0, 0, 0.4, 0.4, 0.4, 0.4, 0.4}));
  try {
    cp::parse_shallow_case(two_stretch_case("development_time = -1"), name);
    ADD_FAILURE() << "a negative development_time was accepted";
  } catch (const cp::CaseError& e) {
    EXPECT_NE(std::string(e.what()).find("development_time"), std::string::npos) << e.what();
  }
}

// A stretch's entry and exit friction excesses reach the solver's cells within edge_length_over_d
// of its start and its end (10 cells of 10 d: a 16-d edge covers the cells centred at 55 and 65 d
// at the entry and at 85 and 95 d at the exit, a 15-d one only 55 and 95); none given, none at
// all; a value beyond 1 is refused.
TEST(CalibrateDevelopment, AStretchsEdgeFrictionReachesItsEdgeCells) {
  namespace cp = basalt::coupling;
  const std::string name = (kSource / "cases/shallow/probe.toml").string();
  const auto s = cp::shallow_scene(cp::parse_shallow_case(
      two_stretch_case("entry_friction_excess = 0.2\nexit_friction_excess = -0.05\nedge_length_over_d = 16.0"), name));
  EXPECT_EQ(s.friction_excess, (std::vector<double>{0, 0, 0, 0, 0, 0.2, 0.2, 0, -0.05, -0.05}));
  const auto s15 = cp::shallow_scene(cp::parse_shallow_case(
      two_stretch_case("entry_friction_excess = 0.2\nexit_friction_excess = -0.05\nedge_length_over_d = 15.0"), name));
  EXPECT_EQ(s15.friction_excess, (std::vector<double>{0, 0, 0, 0, 0, 0.2, 0, 0, 0, -0.05}));
  EXPECT_TRUE(cp::shallow_scene(cp::parse_shallow_case(two_stretch_case(""), name)).friction_excess.empty());
  try {
    cp::parse_shallow_case(two_stretch_case("entry_friction_excess = 1.5"), name);
    ADD_FAILURE() << "an excess of 1.5 was accepted";
  } catch (const cp::CaseError& e) {
    EXPECT_NE(std::string(e.what()).find("entry_friction_excess"), std::string::npos) << e.what();
  }
}
