// Steady branches of the column (docs/column-branches.md, "Branches and their stability"): the
// continuation through the folds of the energy-flux column, the stability of each branch, the
// eigenvalue against the time-dependent column, and the calibrated wall's single branch.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

#include "basalt/continuum/column_branches.hpp"
#include "column_problem.hpp"
#include "column_test_scenes.hpp"

using namespace basalt::continuum;

namespace {

// A rough base (R_a = 0.75) under the energy-flux condition: the dense basal layer heats up
// past a fold near theta = 27 deg, and a hotter, more dilute branch exists there too.
ContinuumScene rough_scene() {
  ContinuumScene s = test::main_case();
  s.R_a = 0.75;
  return s;
}

ColumnOptions test_options() {
  ColumnOptions o;
  o.refine_tolerance = 1e-5;  // ~250 nodes: the eigenvalue problems stay cheap
  return o;
}

ContinuationOptions theta_range(double from, double to, int seeds) {
  ContinuationOptions c;
  c.parameter = BranchParameter::theta_deg;
  c.from = from;
  c.to = to;
  c.seeds = seeds;
  return c;
}

const BranchReport& rough_theta_report() {
  static const BranchReport r = trace_branches(rough_scene(), test_options(), theta_range(26.8, 27.2, 3));
  return r;
}

// The point of a branch nearest to parameter p (folds excluded).
const BranchPoint& nearest(const Branch& b, double p) {
  const BranchPoint* best = nullptr;
  for (const auto& q : b.points)
    if (!q.fold && (!best || std::abs(q.parameter - p) < std::abs(best->parameter - p))) best = &q;
  return *best;
}

}  // namespace

TEST(ColumnBranches, ContinuationPassesBothFoldsOfTheRoughBase) {
  const BranchReport& r = rough_theta_report();
  ASSERT_EQ(r.curves, 1);
  ASSERT_EQ(r.folds.size(), 2u);
  ASSERT_EQ(r.branches.size(), 3u);
  // dense branch up to the upper fold, back along the middle branch to the lower fold, then
  // the hot branch up to the end of the range
  const double upper = r.folds[0].parameter, lower = r.folds[1].parameter;
  EXPECT_GT(upper, lower);
  EXPECT_GT(lower, 26.95);
  EXPECT_LT(upper, 27.05);
  EXPECT_LT(r.folds[0].T_wall, r.folds[1].T_wall);  // the curve heats along its length
  EXPECT_EQ(r.branches[0].start, "range end");
  EXPECT_EQ(r.branches[0].end, "fold");
  EXPECT_EQ(r.branches[2].end, "range end");
  EXPECT_NEAR(r.branches[0].points.front().parameter, 26.8, 1e-12);
  EXPECT_NEAR(r.branches[2].points.back().parameter, 27.2, 1e-12);
  // the hot branch exists inside the bistable window, below the upper fold
  bool hot_inside = false;
  for (const auto& q : r.branches[2].points) hot_inside |= q.parameter < upper && !q.fold;
  EXPECT_TRUE(hot_inside);
  for (const auto& b : r.branches)
    for (const auto& q : b.points) {
      EXPECT_LT(q.residual, 1e-8) << "p = " << q.parameter;
      EXPECT_FALSE(q.levitated);  // phi_wall 0.27-0.41: collisional
      if (!q.fold) {
        // along the middle branch p runs backwards
        EXPECT_EQ(q.dp_ds < 0, b.id == 1) << "p = " << q.parameter;
      }
    }
  // the cold (Bagnold) start reaches the dense branch below the window and the hot one above it
  ASSERT_EQ(r.reached.size(), 3u);
  EXPECT_EQ(r.reached[0].branch, 0);
  EXPECT_EQ(r.reached[1].branch, 0);  // theta = 27.0, inside the window: the dense state
  EXPECT_EQ(r.reached[2].branch, 2);
}

TEST(ColumnBranches, OneEigenvalueCrossesZeroAtEachFold) {
  const BranchReport& r = rough_theta_report();
  ASSERT_EQ(r.branches.size(), 3u);
  EXPECT_TRUE(r.branches[0].stable());
  EXPECT_TRUE(r.branches[1].unstable());
  EXPECT_TRUE(r.branches[2].stable());
  for (const auto& q : r.branches[1].points)
    if (!q.fold) {
      EXPECT_EQ(q.unstable_modes, 1) << "p = " << q.parameter;
    }
  // the leading eigenvalue is real and changes sign at each fold, where it vanishes
  double typical = 0.0;
  for (const auto& b : r.branches)
    for (const auto& q : b.points) typical = std::max(typical, std::abs(q.leading_eigenvalue.real()));
  for (const auto& f : r.folds) {
    ASSERT_TRUE(f.stability_known);
    EXPECT_LT(std::abs(f.leading_eigenvalue), 1e-6 * typical) << "fold at " << f.parameter;
  }
  auto last_before = [](const Branch& b) { return b.points[b.points.size() - 2]; };
  EXPECT_LT(last_before(r.branches[0]).leading_eigenvalue.real(), 0.0);
  EXPECT_GT(r.branches[1].points[1].leading_eigenvalue.real(), 0.0);
  EXPECT_GT(last_before(r.branches[1]).leading_eigenvalue.real(), 0.0);
  EXPECT_LT(r.branches[2].points[1].leading_eigenvalue.real(), 0.0);
  for (const auto& b : r.branches)
    for (const auto& q : b.points) EXPECT_EQ(q.leading_eigenvalue.imag(), 0.0);
}

TEST(ColumnBranches, BranchPointsAgreeWithWarmStartedSolves) {
  const BranchReport& r = rough_theta_report();
  ASSERT_EQ(r.branches.size(), 3u);
  const double mid = 0.5 * (r.folds[0].parameter + r.folds[1].parameter);
  const ColumnOptions o = test_options();
  double T_dense = 0.0, T_hot = 0.0;
  for (int id : {0, 1, 2}) {
    const BranchPoint& q = nearest(r.branches[static_cast<std::size_t>(id)], mid);
    EXPECT_LT(column_steady_residual(q.state, o), 1e-8);
    // the solver, started from the point, converges on the same state (its own mesh)
    const ModelResult s = solve_column(q.state.scene, o, &q.state);
    EXPECT_NEAR(s.extras.at("T_wall") / q.T_wall, 1.0, 2e-3) << "branch " << id;
    EXPECT_NEAR(s.summary.u_s / q.u_s, 1.0, 2e-3) << "branch " << id;
    EXPECT_NEAR(s.extras.at("phi_wall"), q.phi_wall, 1e-3) << "branch " << id;
    if (id == 0) T_dense = q.T_wall;
    if (id == 2) T_hot = q.T_wall;
  }
  EXPECT_GT(T_hot, 1.8 * T_dense);  // two distinct states at (nearly) one slope
}

// The finite eigenvalues with the capacity of the solver's pseudo-transient (3/2 dT/dt) are the
// decay rates of that time stepping: a small perturbation of the steady state, stepped by
// implicit Euler on the same mesh, decays by 1/(1 - sigma dt) per step once the leading mode
// dominates.
TEST(ColumnBranches, LeadingEigenvalueIsTheDecayRateOfTheTimeDependentColumn) {
  const ColumnOptions o = test_options();
  ContinuumScene scene = rough_scene();
  scene.theta_deg = 27.01;  // the dense branch just below its fold: a slow basal mode
  ColumnSolver solver(o);
  solver.solve(scene);
  const ColumnSolution sol = solver.solution();
  const ColumnStability st = column_stability(sol, o, StabilityCapacity::isochoric);
  ASSERT_TRUE(st.stable);
  ASSERT_GE(st.eigenvalues.size(), 2u);
  const double s1 = st.leading.real();
  ASSERT_EQ(st.leading.imag(), 0.0);
  ASSERT_LT(st.eigenvalues[1].real(), 2.0 * s1);  // a gap: the leading mode takes over

  column::ColumnProblem col(o);
  col.set_scene(sol.scene);
  col.set_mesh(sol.m);
  col.newton.begin(std::chrono::steady_clock::now());
  const std::size_t N = sol.m.size();
  double* u = col.state();
  for (std::size_t j = 0; j < N; ++j) {
    u[2 * j] = sol.lnT[j] + 1e-4 * (0.5 + sol.m[j] / sol.m.back());
    u[2 * j + 1] = sol.Q[j];
  }
  const double dt = 0.1;
  col.domain.lambda = 1.0;
  col.domain.dt = dt;
  double prev = 0.0, rate = 0.0;
  const int steps = static_cast<int>(6.0 / std::abs(s1) / dt);
  for (int k = 0; k < steps; ++k) {
    for (std::size_t j = 0; j < N; ++j) col.domain.T_old[j] = std::exp(col.state()[2 * j]);
    col.domain.transient = true;
    ASSERT_TRUE(col.newton.attempt("pseudo-transient", dt)) << "step " << k;
    double amp = 0.0;
    for (std::size_t j = 0; j < N; ++j) amp = std::max(amp, std::abs(col.state()[2 * j] - sol.lnT[j]));
    if (k > 0) rate = (1.0 - prev / amp) / dt;  // amp_k = amp_{k-1} / (1 - sigma dt)
    prev = amp;
  }
  EXPECT_NEAR(rate / s1, 1.0, 1e-4) << "sigma_1 = " << s1 << ", measured " << rate;
}

TEST(ColumnBranches, CalibratedWallMainCaseHasOneStableBranch) {
  ColumnOptions o = test_options();
  o.base_condition = BaseCondition::calibrated_wall;
  ContinuumScene s = test::main_case();
  s.kinetic.phi_c = 0.591649;  // the case files' calibrated bulk
  const BranchReport r = trace_branches(s, o, theta_range(23.0, 27.0, 3));
  EXPECT_EQ(r.curves, 1);
  EXPECT_TRUE(r.folds.empty());
  ASSERT_EQ(r.branches.size(), 1u);
  const Branch& b = r.branches[0];
  EXPECT_NEAR(b.points.front().parameter, 23.0, 1e-12);
  EXPECT_NEAR(b.points.back().parameter, 27.0, 1e-12);
  EXPECT_TRUE(b.stable());
  EXPECT_FALSE(b.any_levitated());
  for (const auto& q : b.points) {
    EXPECT_GT(q.dp_ds, 0.0);
    EXPECT_LT(q.leading_eigenvalue.real(), -0.1);
  }
  for (const auto& t : r.reached) EXPECT_EQ(t.branch, 0) << "theta = " << t.parameter;
}

// Smooth base, thin layer (the default case's R_a = 0.25, M = 5.9 end): one curve from the
// levitated base at small R_a to the dense one; the flag follows the wall state per point.
TEST(ColumnBranches, LevitatedStatesAreReportedAsSuch) {
  ContinuumScene s = test::main_case();
  s.hold_up = 5.9;
  ContinuationOptions c;
  c.parameter = BranchParameter::R_a;
  c.from = 0.25;
  c.to = 0.45;
  c.seeds = 2;
  c.stability = false;
  const BranchReport r = trace_branches(s, test_options(), c);
  ASSERT_EQ(r.branches.size(), 1u);
  ASSERT_EQ(r.reached.size(), 2u);
  EXPECT_TRUE(r.reached[0].levitated);  // the cold solve at R_a = 0.25 lands on a gas layer
  EXPECT_LT(r.reached[0].phi_wall, 0.1);
  EXPECT_GT(r.reached[0].T_wall, 30.0);
  EXPECT_FALSE(r.reached[1].levitated);
  EXPECT_GT(r.reached[1].phi_wall, 0.4);
  EXPECT_TRUE(r.branches[0].any_levitated());
  EXPECT_FALSE(r.branches[0].levitated());
  // the flag switches once along the curve, where T_wall is far above the dense end's
  int switches = 0;
  const auto& pts = r.branches[0].points;
  for (std::size_t i = 1; i < pts.size(); ++i) {
    if (pts[i].levitated != pts[i - 1].levitated) {
      ++switches;
      EXPECT_GT(pts[i].T_wall, 5.0 * pts.back().T_wall);
    }
  }
  EXPECT_EQ(switches, 1);
}

TEST(ColumnBranches, RefusesRangesOutsideTheParameterDomain) {
  const ContinuumScene s = test::main_case();
  auto message = [&](ContinuationOptions c) {
    try {
      trace_branches(s, test_options(), c);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(message(theta_range(27.0, 25.0, 3)).find("from < to"), std::string::npos);
  EXPECT_NE(message(theta_range(25.0, 95.0, 3)).find("theta_deg = 95 is outside (0, 90)"), std::string::npos);
  ContinuationOptions c = theta_range(0.0, 0.4, 3);
  c.parameter = BranchParameter::R_a;
  EXPECT_NE(message(c).find("R_a = 0 is outside (0, 1]"), std::string::npos);
  c = theta_range(24.0, 26.0, 1);
  EXPECT_NE(message(c).find("seeds must lie in [2, 1000], got 1"), std::string::npos);
}

// The hold-up moves the base of the mesh: each point's mesh ends at its own M, and the curve
// passes through the cold solves at M = 10, 20 and 30 (their states match the branch's).
TEST(ColumnBranches, HoldUpContinuationStretchesTheMesh) {
  ContinuationOptions c;
  c.parameter = BranchParameter::hold_up;
  c.from = 10.0;
  c.to = 30.0;
  c.seeds = 3;
  c.stability = false;
  const BranchReport r = trace_branches(test::main_case(), test_options(), c);
  EXPECT_EQ(r.curves, 1);
  EXPECT_TRUE(r.folds.empty());
  ASSERT_EQ(r.branches.size(), 1u);
  const Branch& b = r.branches[0];
  EXPECT_NEAR(b.points.front().parameter, 10.0, 1e-12);
  EXPECT_NEAR(b.points.back().parameter, 30.0, 1e-12);
  for (const auto& q : b.points) {
    EXPECT_EQ(q.state.m.back(), q.parameter);
    EXPECT_EQ(q.state.scene.hold_up, q.parameter);
    EXPECT_LT(q.residual, 1e-8);
  }
  for (const auto& t : r.reached) EXPECT_EQ(t.branch, 0) << "M = " << t.parameter;
  // a deeper layer is hotter at the base (T_wall grows with the overburden)
  for (std::size_t i = 1; i < b.points.size(); ++i) EXPECT_GT(b.points[i].T_wall, b.points[i - 1].T_wall);
}
