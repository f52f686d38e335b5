// The measured wall of the local model (continuum/include/basalt/continuum/measured_wall.hpp): on
// a cell it is that cell's effective slip, linear between lattices and slopes, a power of the
// pressure along a pressure series, refused outside what was measured; and `local` leaves the
// base at it.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "basalt/continuum/local_model.hpp"
#include "basalt/continuum/measured_wall.hpp"
#include "basalt/continuum/nonlocal_model.hpp"
#include "scene_helpers.hpp"

using namespace basalt::continuum;

namespace {

const MuIParameters kMuI{};
const double kTan23 = std::tan(23.0 * M_PI / 180.0), kTan25 = std::tan(25.0 * M_PI / 180.0),
             kTan27 = std::tan(27.0 * M_PI / 180.0);

const double kStiffness = 2.0e5;  // E*/(rho_p g d) of the cells' grains

// A cell whose effective slip is v sqrt(P), U = 2 v sqrt(P) + I(mu) sqrt(P) G, whose walls slip at
// w sqrt(P) (by default 0.6 v), with a basal layer of decay length z_c: gammadot_b is the bulk's
// I(mu) sqrt(P) plus what the layer u = u_eff - du exp(-z/z_c) + I sqrt(P) z has at z = 0.5 through
// u_b; its walls' temperature T_b = 0.3 P.
WallCellRun cell(double R_a, double mu, double P, double v, double gap = 16.0, double w = -1.0, double z_c = 2.0) {
  const double bulk = I_of_mu(mu, kMuI) * std::sqrt(P), u_b = (w < 0.0 ? 0.6 * v : w) * std::sqrt(P);
  const double gammadot_b = bulk + (v * std::sqrt(P) + 0.5 * bulk - u_b) / z_c;
  return {R_a, mu, P, 2.0 * v * std::sqrt(P) + bulk * gap, gap, kStiffness, u_b, gammadot_b, 0.3 * P};
}

// A layer of the cells' grains on the R_a = 0.25 lattice at 25 deg, of hold-up M.
ContinuumScene scene_of_the_cells_grains(double M) {
  ContinuumScene scene;
  scene.theta_deg = 25.0;
  scene.hold_up = M;
  scene.R_a = 0.25;
  scene.stiffness = kStiffness;
  scene.size_spread = 0.1;
  scene.size_ratio = 2.0;
  return scene;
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

// Between lattices and between slopes the measured values are interpolated geometrically (their
// logarithm linear): halfway, the geometric mean.
TEST(MeasuredWall, IsGeometricBetweenLatticesAndBetweenSlopes) {
  const std::vector<WallCellRun> cells{cell(0.25, kTan23, 10.9, 3.0), cell(0.25, kTan27, 10.9, 7.0),
                                       cell(0.55, kTan23, 10.9, 1.0), cell(0.55, kTan27, 10.9, 2.0)};
  const double mid_mu = 0.5 * (kTan23 + kTan27), sq = std::sqrt(10.9);
  const MeasuredSlip a = measured_effective_slip(0.25, mid_mu, 10.9, kStiffness, kMuI, cells);
  ASSERT_TRUE(a.measured) << a.why;
  EXPECT_NEAR(a.u_eff, std::sqrt(3.0 * 7.0) * sq, 1e-12);
  EXPECT_NEAR(a.u_b, 0.6 * std::sqrt(3.0 * 7.0) * sq, 1e-12);
  const MeasuredSlip b = measured_effective_slip(0.40, mid_mu, 10.9, kStiffness, kMuI, cells);
  ASSERT_TRUE(b.measured) << b.why;
  EXPECT_NEAR(b.u_eff, std::sqrt(std::sqrt(3.0 * 7.0) * std::sqrt(1.0 * 2.0)) * sq, 1e-12);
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
  ContinuumScene scene = scene_of_the_cells_grains(12.0);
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

// local_basal on the measured wall: its basal layer has the cell's decay length, its bulk leaves the
// base at the cell's effective slip (the velocity local starts from, u_b2 + du = u_eff) and the
// layer passes through the walls' own slip at the lowest slab's centre z_b = 0.5 d; on a wall that
// grips (slip below what the layer can reach) the wall is held at rest.
TEST(MeasuredWall, LocalBasalPassesThroughTheWallsSlipAndLeavesItAtTheEffectiveSlip) {
  const std::vector<WallCellRun> cells{cell(0.25, kTan25, 10.9, 4.8, 16.0, 2.5, 1.6),
                                       cell(0.55, kTan25, 10.9, 0.9, 16.0, 0.05, 2.6)};
  ContinuumScene scene = scene_of_the_cells_grains(12.0);
  LocalModelParameters p;
  p.cells = &cells;
  const double P_b = std::cos(25.0 * M_PI / 180.0) * scene.hold_up;
  const ModelResult r = solve_local(scene, p, LocalVariant::bagnold_basal);
  EXPECT_EQ(r.extras.at("wall_measured"), 1.0);
  EXPECT_EQ(r.extras.at("basal_split_consistent"), 1.0);
  EXPECT_NEAR(r.extras.at("u_b2") + r.extras.at("delta_u"), 4.8 * std::sqrt(P_b), 1e-9);
  EXPECT_NEAR(r.summary.u_b, 2.5 * std::sqrt(P_b), 1e-3 * r.summary.u_b);  // interpolation on the mesh
  EXPECT_NEAR(r.summary.T_b, 0.3 * P_b, 1e-3 * r.summary.T_b);              // the cells' temperature
  EXPECT_GT(r.extras.at("delta_u"), 0.0);
  EXPECT_NEAR(r.extras.at("z_c"), 1.6, 1e-9);  // the cell's layer
  EXPECT_NEAR(r.h_b, 3.0 * 1.6, 1e-9);
  EXPECT_NEAR(test_support::mass(r.profile), scene.hold_up, 1e-8);
  // the same effective slip as local: far from the base the two differ by the cubic phi(I) only
  const ModelResult bag = solve_local(scene, p, LocalVariant::bagnold);
  EXPECT_NEAR(r.extras.at("u_b1"), bag.profile.u[0], 1e-9);
  scene.R_a = 0.55;
  const ModelResult grip = solve_local(scene, p, LocalVariant::bagnold_basal);
  EXPECT_EQ(grip.extras.at("u_b2"), 0.0);
  EXPECT_NEAR(grip.profile.u[0], 0.0, 1e-12);
  EXPECT_NEAR(grip.extras.at("delta_u"), 0.9 * std::sqrt(P_b), 1e-9);
  EXPECT_GT(grip.summary.u_b, 0.05 * std::sqrt(P_b));
  // without cells of these grains: the paper's laws
  scene.R_a = 0.25;
  scene.size_spread = 0.15;
  const ModelResult other = solve_local(scene, p, LocalVariant::bagnold_basal);
  EXPECT_EQ(other.extras.at("wall_measured"), 0.0);
  EXPECT_TRUE(std::isfinite(other.extras.at("slip_ratio_base")));
}

// Each kind of base is measured by cells of that kind: the flat plane by its own cells alone (no
// lattice of small R_a stands in for it), a random base by the random cells at its mean R_a (held
// within a realisation's scatter beyond them, refused further), both at the lattices' pressure
// exponent where they have no series of their own.
TEST(MeasuredWall, EachKindOfBaseIsMeasuredByItsOwnCells) {
  auto of = [](WallCellRun c, BaseGeometry b) { return c.base = b, c; };
  auto v = [](double v0, double beta, double P) { return v0 * std::pow(P, beta); };
  const std::vector<WallCellRun> cells{cell(0.15, kTan25, 4.0, v(6.0, 0.2, 4.0 / kStiffness)),
                                       cell(0.15, kTan25, 20.0, v(6.0, 0.2, 20.0 / kStiffness)),
                                       of(cell(0.0, kTan25, 10.0, 12.0), BaseGeometry::flat),
                                       of(cell(0.24, kTan25, 10.0, 3.0), BaseGeometry::random),
                                       of(cell(0.34, kTan25, 10.0, 1.0), BaseGeometry::random)};
  const double sq = std::sqrt(10.0);
  const MeasuredSlip flat = measured_effective_slip(0.0, kTan25, 10.0, kStiffness, kMuI, cells, BaseGeometry::flat);
  ASSERT_TRUE(flat.measured) << flat.why;
  EXPECT_NEAR(flat.u_eff, 12.0 * sq, 1e-10);
  EXPECT_FALSE(measured_effective_slip(0.0, kTan25, 10.0, kStiffness, kMuI, cells).measured);  // no lattice at 0
  EXPECT_FALSE(measured_effective_slip(0.0, kTan23, 10.0, kStiffness, kMuI, cells, BaseGeometry::flat).measured);
  // the flat cell under another pressure: the lattices' beta (0.2), in the softness P/E*
  const MeasuredSlip flat_deep = measured_effective_slip(0.0, kTan25, 40.0, kStiffness, kMuI, cells, BaseGeometry::flat);
  EXPECT_NEAR(flat_deep.u_eff, 12.0 * std::pow(4.0, 0.2) * std::sqrt(40.0), 1e-9);
  const MeasuredSlip mid = measured_effective_slip(0.29, kTan25, 10.0, kStiffness, kMuI, cells, BaseGeometry::random);
  ASSERT_TRUE(mid.measured) << mid.why;
  EXPECT_NEAR(mid.u_eff, std::sqrt(3.0 * 1.0) * sq, 1e-10);
  const MeasuredSlip near_end = measured_effective_slip(0.355, kTan25, 10.0, kStiffness, kMuI, cells, BaseGeometry::random);
  ASSERT_TRUE(near_end.measured) << near_end.why;
  EXPECT_NEAR(near_end.u_eff, 1.0 * sq, 1e-10);
  const MeasuredSlip beyond = measured_effective_slip(0.40, kTan25, 10.0, kStiffness, kMuI, cells, BaseGeometry::random);
  EXPECT_FALSE(beyond.measured);
  EXPECT_NE(beyond.why.find("outside the measured random bases"), std::string::npos) << beyond.why;
  // the lattice at 0.15 is not moved by the random and flat cells
  const MeasuredSlip lattice = measured_effective_slip(0.15, kTan25, 4.0, kStiffness, kMuI, cells);
  ASSERT_TRUE(lattice.measured) << lattice.why;
  EXPECT_NEAR(lattice.u_eff, v(6.0, 0.2, 4.0 / kStiffness) * 2.0, 1e-10);
}

// The nonlocal model's measured wall: a cell sheared as the model itself would shear it (its
// fluidity profile between two walls of fluidity ratio G slipping at u_w, integrated numerically
// here) gives back that G and u_w; the model on that base under the cell's pressure then has
// them as its wall and the cell's temperature in its lowest slab, and falls back on its
// calibrated closure for other grains.
TEST(MeasuredWall, TheNonlocalWallIsTheModelsOwnSolutionInTheCell) {
  const NonlocalClosure closure;
  const double mu = kTan25, P = 10.9, gap = 16.0, G = 5.0, v_w = 0.8;
  const double g_loc = I_of_mu(mu, kMuI) * std::sqrt(P) / mu, xi = closure.A / std::sqrt(mu - kMuI.mu_s);
  auto g = [&](double z) { return g_loc * (1.0 + (G - 1.0) * std::cosh((z - 0.5 * gap) / xi) / std::cosh(0.5 * gap / xi)); };
  auto u = [&](double z) {  // u_w + int_0^z mu g, trapezoids
    const int n = 200000;
    double s = 0.0;
    for (int k = 0; k < n; ++k) s += 0.5 * (g(z * k / n) + g(z * (k + 1) / n)) * z / n;
    return v_w * std::sqrt(P) + mu * s;
  };
  WallCellRun c{0.25, mu, P, u(gap) + v_w * std::sqrt(P), gap, kStiffness, u(kLowestSlabCentre), 1.0, 1.0};
  const CellFluidityWall w = fluidity_wall_of_cell(c, closure.A, kMuI);
  EXPECT_NEAR(w.fluidity_ratio, G, 1e-6);
  EXPECT_NEAR(w.slip_per_sqrt_pressure, v_w, 1e-6);

  const std::vector<WallCellRun> cells{c, [&] { WallCellRun d = c; d.R_a = 0.55; return d; }()};
  ContinuumScene scene = scene_of_the_cells_grains(P / std::cos(25.0 * M_PI / 180.0));  // its weight: the cell's P
  NonlocalModelParameters p;
  p.wall = NonlocalWallSource::measured;
  p.cells = &cells;
  const ModelResult r = solve_nonlocal(scene, p);
  EXPECT_EQ(r.extras.at("wall_measured"), 1.0);
  EXPECT_NEAR(r.extras.at("wall_fluidity_ratio"), G, 1e-6);
  EXPECT_NEAR(r.extras.at("u_wall"), v_w * std::sqrt(P), 1e-6);
  EXPECT_NEAR(r.profile.u[0], v_w * std::sqrt(P), 1e-6);
  // the lowest slab at the cell's temperature (T_b = 1 at the cell's P, this layer's P_b), the
  // bulk's (alpha gammadot)^2 far from the wall
  EXPECT_NEAR(r.summary.T_b, 1.0, 1e-3);
  const double alpha = r.extras.at("alpha");
  const std::size_t far = 3 * r.profile.size() / 4;  // some 8 xi above the wall
  EXPECT_GT(r.profile.z[far], 8.0 * r.extras.at("xi"));
  EXPECT_NEAR(r.profile.T[far], std::pow(alpha * r.profile.gammadot[far], 2), 1e-3 * r.profile.T[far]);
  EXPECT_LT(r.profile.T[0], 0.5 * std::pow(alpha * r.profile.gammadot[0], 2));  // the cell's wall is colder
  scene.size_spread = 0.15;  // other grains: the calibrated closure
  const ModelResult q = solve_nonlocal(scene, p);
  EXPECT_EQ(q.extras.at("wall_measured"), 0.0);
  EXPECT_NEAR(q.extras.at("wall_fluidity_ratio"), nonlocal_wall(scene, closure).fluidity_ratio, 1e-12);
}
