// The measured wall of the local model (continuum/include/basalt/continuum/measured_wall.hpp): on
// a cell it is that cell's effective slip, linear between lattices and slopes, a power of the
// pressure along a pressure series, refused outside what was measured; and `local` leaves the
// base at it.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "basalt/continuum/local_model.hpp"
#include "basalt/continuum/measured_wall.hpp"

using namespace basalt::continuum;

namespace {

const MuIParameters kMuI{};
const double kTan23 = std::tan(23.0 * M_PI / 180.0), kTan25 = std::tan(25.0 * M_PI / 180.0),
             kTan27 = std::tan(27.0 * M_PI / 180.0);

const double kStiffness = 2.0e5;  // E*/(rho_p g d) of the cells' grains

// A cell whose effective slip is v sqrt(P): U = 2 v sqrt(P) + I(mu) sqrt(P) G.
WallCellRun cell(double R_a, double mu, double P, double v, double gap = 16.0) {
  return {R_a, mu, P, 2.0 * v * std::sqrt(P) + I_of_mu(mu, kMuI) * std::sqrt(P) * gap, gap, kStiffness};
}

}  // namespace

TEST(MeasuredWall, OnACellItIsThatCellsEffectiveSlip) {
  const std::vector<WallCellRun> cells{cell(0.25, kTan25, 10.9, 4.8), cell(0.55, kTan25, 10.9, 0.9)};
  for (const auto& c : cells) {
    const MeasuredSlip s = measured_effective_slip(c.R_a, c.mu, c.P, kStiffness, kMuI, cells);
    ASSERT_TRUE(s.measured) << s.why;
    EXPECT_NEAR(s.u_eff, (c.U - I_of_mu(c.mu, kMuI) * std::sqrt(c.P) * c.gap) / 2.0, 1e-12);
  }
}

TEST(MeasuredWall, IsLinearBetweenLatticesAndBetweenSlopes) {
  const std::vector<WallCellRun> cells{cell(0.25, kTan23, 10.9, 3.0), cell(0.25, kTan27, 10.9, 7.0),
                                       cell(0.55, kTan23, 10.9, 1.0), cell(0.55, kTan27, 10.9, 2.0)};
  const double mid_mu = 0.5 * (kTan23 + kTan27), sq = std::sqrt(10.9);
  const MeasuredSlip a = measured_effective_slip(0.25, mid_mu, 10.9, kStiffness, kMuI, cells);
  ASSERT_TRUE(a.measured) << a.why;
  EXPECT_NEAR(a.u_eff, 5.0 * sq, 1e-12);
  const MeasuredSlip b = measured_effective_slip(0.40, mid_mu, 10.9, kStiffness, kMuI, cells);
  ASSERT_TRUE(b.measured) << b.why;
  EXPECT_NEAR(b.u_eff, 0.5 * (5.0 + 1.5) * sq, 1e-12);
}

// Along a pressure series v = v0 P^beta is followed exactly; a lattice without a series takes
// beta linear in R_a between lattices that have one.
TEST(MeasuredWall, FollowsThePressureSeriesAsAPowerLaw) {
  auto v = [](double v0, double beta, double P) { return v0 * std::pow(P, beta); };
  const std::vector<WallCellRun> cells{cell(0.25, kTan25, 4.0, v(2.0, 0.2, 4.0)), cell(0.25, kTan25, 20.0, v(2.0, 0.2, 20.0)),
                                       cell(0.55, kTan25, 4.0, v(0.5, 0.0, 4.0)), cell(0.55, kTan25, 20.0, v(0.5, 0.0, 20.0)),
                                       cell(0.40, kTan25, 10.0, 1.0)};
  const MeasuredSlip s = measured_effective_slip(0.25, kTan25, 9.0, kStiffness, kMuI, cells);
  ASSERT_TRUE(s.measured) << s.why;
  EXPECT_NEAR(s.u_eff, v(2.0, 0.2, 9.0) * 3.0, 1e-10);
  const MeasuredSlip m = measured_effective_slip(0.40, kTan25, 5.0, kStiffness, kMuI, cells);  // beta 0.1 there
  ASSERT_TRUE(m.measured) << m.why;
  EXPECT_NEAR(m.u_eff, 1.0 * std::pow(0.5, 0.1) * std::sqrt(5.0), 1e-10);
}

// Without gravity the cell has one stress ratio besides mu, P/E*: stiffer grains under the same P are
// the cell's grains under a lower one.
TEST(MeasuredWall, StifferGrainsAreTheCellsUnderALowerPressure) {
  auto v = [](double v0, double beta, double s) { return v0 * std::pow(s, beta); };
  const std::vector<WallCellRun> cells{cell(0.25, kTan25, 4.0, v(2.0, 0.2, 4.0 / kStiffness)),
                                       cell(0.25, kTan25, 20.0, v(2.0, 0.2, 20.0 / kStiffness))};
  const MeasuredSlip a = measured_effective_slip(0.25, kTan25, 10.0, 10.0 * kStiffness, kMuI, cells);
  const MeasuredSlip b = measured_effective_slip(0.25, kTan25, 1.0, kStiffness, kMuI, cells);
  ASSERT_TRUE(a.measured && b.measured);
  EXPECT_NEAR(a.u_eff / std::sqrt(10.0), b.u_eff / std::sqrt(1.0), 1e-10);
  EXPECT_FALSE(measured_effective_slip(0.25, kTan25, 10.0, std::nan(""), kMuI, cells).measured);
}

TEST(MeasuredWall, SaysWhereItWasNotMeasured) {
  const std::vector<WallCellRun> cells{cell(0.25, kTan23, 10.9, 3.0), cell(0.25, kTan25, 10.9, 5.0),
                                       cell(0.55, kTan25, 10.9, 1.0)};
  const MeasuredSlip flat = measured_effective_slip(0.0, kTan25, 10.9, kStiffness, kMuI, cells);
  EXPECT_FALSE(flat.measured);
  EXPECT_NE(flat.why.find("outside the measured lattices"), std::string::npos) << flat.why;
  const MeasuredSlip steep = measured_effective_slip(0.25, kTan27, 10.9, kStiffness, kMuI, cells);
  EXPECT_FALSE(steep.measured);
  EXPECT_NE(steep.why.find("outside the slopes measured"), std::string::npos) << steep.why;
  // between 0.25 and 0.55 at 23 deg the 0.55 lattice was not measured at that slope
  EXPECT_FALSE(measured_effective_slip(0.4, kTan23, 10.9, kStiffness, kMuI, cells).measured);
}

// local leaves the base at the measured velocity (u(0) = u_eff, P_b its own hydrostatic weight),
// and where the cells do not reach it, or are of other grains, falls back on the paper's slip law
// and says so.
TEST(MeasuredWall, LocalLeavesTheBaseAtTheMeasuredVelocity) {
  const std::vector<WallCellRun> cells{cell(0.25, kTan25, 10.9, 4.8), cell(0.55, kTan25, 10.9, 0.9)};
  ContinuumScene scene;
  scene.theta_deg = 25.0;
  scene.hold_up = 12.0;
  scene.R_a = 0.25;
  scene.stiffness = kStiffness;
  scene.size_spread = 0.1;
  scene.size_ratio = 2.0;
  LocalModelParameters p;
  p.cells = &cells;
  const ModelResult r = solve_local(scene, p, LocalVariant::bagnold);
  EXPECT_EQ(r.extras.at("wall_measured"), 1.0);
  const double phi = r.extras.at("phi_bulk"), P_b = std::cos(25.0 * M_PI / 180.0) * scene.hold_up;
  EXPECT_NEAR(r.profile.phi[0], phi, 1e-12);
  EXPECT_NEAR(r.profile.u[0], 4.8 * std::sqrt(P_b), 1e-9);
  scene.R_a = 0.1;  // not measured: the paper's slip law
  const ModelResult q = solve_local(scene, p, LocalVariant::bagnold);
  EXPECT_EQ(q.extras.at("wall_measured"), 0.0);
  scene.R_a = 0.25;
  scene.size_spread = 0.15;  // other grains than the cells': the paper's slip law
  EXPECT_EQ(solve_local(scene, p, LocalVariant::bagnold).extras.at("wall_measured"), 0.0);
  scene.size_spread = 0.1;
  p.wall = LocalWall::paper;
  scene.R_a = 0.25;
  const ModelResult paper = solve_local(scene, p, LocalVariant::bagnold);
  EXPECT_EQ(paper.extras.at("wall_measured"), 0.0);
  EXPECT_LT(paper.profile.u[0], 0.5 * r.profile.u[0]);  // the paper's law slips far less here
}
