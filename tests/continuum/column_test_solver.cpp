// The column solver as callers see it: the result schema, roughness trends, failure paths,
// warm starts and sweeps with continuation.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <numbers>
#include <set>
#include <string>
#include <utility>

#include "basalt/continuum/column.hpp"
#include "column_test_scenes.hpp"

using namespace basalt::continuum;

namespace {
using test::main_case;

// Every profile value and every extra but the ones the model leaves undefined (NaN) is finite.
void expect_finite_profile(const ModelResult& r, std::set<std::string> undefined = {"h_b_5pct"}) {
  const Profile& p = r.profile;
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (double v : {p.z[i], p.phi[i], p.u[i], p.gammadot[i], p.T[i], p.P[i], p.tau[i], p.mu[i],
                     p.I[i]})
      ASSERT_TRUE(std::isfinite(v)) << "row " << i;
  }
  for (const auto& [k, v] : r.extras) {
    if (!undefined.count(k)) {
      EXPECT_TRUE(std::isfinite(v)) << k;
    }
  }
}
}  // namespace

TEST(ColumnSolver, MainCaseResultSchema) {
  const ModelResult r = solve_column(main_case());
  EXPECT_EQ(r.model, "column");
  const Profile& p = r.profile;
  ASSERT_GT(p.size(), 50u);
  EXPECT_DOUBLE_EQ(p.z.front(), 0.0);
  for (std::size_t i = 1; i < p.size(); ++i) ASSERT_GT(p.z[i], p.z[i - 1]);
  const double c = std::cos(25.0 * std::numbers::pi / 180.0);
  EXPECT_NEAR(p.P.front(), c * 22.0, 1e-12);                 // base pressure = cos(theta) M
  EXPECT_NEAR(p.tau.front() / p.P.front(), std::tan(25.0 * std::numbers::pi / 180.0), 1e-12);
  EXPECT_NEAR(p.I[5], p.gammadot[5] / std::sqrt(p.P[5]), 1e-12);
  expect_finite_profile(r);
  // values of the trial solve recorded in COLUMN_BVP.md 5 (same equations): T_b = 2.48,
  // phi_b = 0.485, u_b = 3.37, u_top = 23.7, h = 39.6
  EXPECT_NEAR(r.extras.at("T_wall"), 2.48, 0.01);
  EXPECT_NEAR(r.extras.at("phi_wall"), 0.485, 0.002);
  EXPECT_NEAR(r.extras.at("u_wall"), 3.37, 0.01);
  EXPECT_NEAR(r.summary.u_s, 23.7, 0.05);
  EXPECT_NEAR(r.summary.h, 39.6, 0.05);
  EXPECT_GT(r.h_b, 3.0);
  EXPECT_LT(r.h_b, 8.0);
  EXPECT_LT(r.extras.at("residual_norm"), 1e-10);
}

TEST(ColumnSolver, SlipDecreasesTowardVeryRoughBase) {
  double previous = 1e9;
  for (double Ra : {0.45, 0.6, 0.75, 0.85}) {
    ContinuumScene s = main_case();
    s.R_a = Ra;
    const ModelResult r = solve_column(s);
    const double ratio = r.extras.at("u_wall") / r.summary.u_s;
    EXPECT_LT(ratio, previous) << Ra;
    previous = ratio;
  }
  // Richman's slip ratio u_b/sqrt(T_b) stays finite (about 1.4) even at R_a = 0.85, so slip
  // is small against the surface velocity but not zero (see docs/column-results.md)
  EXPECT_LT(previous, 0.08);
}

TEST(ColumnSolver, FlatBaseUsesNavierSlip) {
  ContinuumScene s = main_case();
  s.R_a = 0.0;
  s.theta_deg = 23.0;
  const ModelResult r = solve_column(s);
  expect_finite_profile(r);
  const double l_s0 = flat_base_slip_length(std::tan(23.0 * std::numbers::pi / 180.0), 0.5, {});
  EXPECT_NEAR(r.extras.at("u_wall") / r.extras.at("gammadot_wall"), l_s0, 1e-9);
}

TEST(ColumnSolver, NoSteadyFlowIsReportedNotReturned) {
  ContinuumScene below = main_case();
  below.theta_deg = 20.0;  // below the model's onset (tan < mu_EKT at jamming)
  EXPECT_THROW(solve_column(below), NoSteadyFlow);
  ContinuumScene steep = main_case();
  steep.theta_deg = 32.0;  // above the maximum of the dense branch
  EXPECT_THROW(solve_column(steep), NoSteadyFlow);
  ContinuumScene flat = main_case();
  flat.R_a = 0.0;
  flat.theta_deg = 28.0;  // tan(theta)/mu_pw > c = 1.05: the flat-base slip law diverges
  EXPECT_THROW(solve_column(flat), NoSteadyFlow);
  ContinuumScene smooth = main_case();
  smooth.R_a = 0.05;  // basal runaway under the reconstructed energy condition
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_THROW(solve_column(smooth), NoSteadyFlow);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0);
}

TEST(ColumnSolver, SolverFailureCarriesDiagnosis) {
  ColumnOptions o;
  o.max_newton_iterations = 1;
  o.max_homotopy_steps = 0;
  o.pseudo_transient = false;
  try {
    solve_column(main_case(), o);
    FAIL() << "expected ColumnSolveError";
  } catch (const ColumnSolveError& e) {
    EXPECT_FALSE(e.history().empty());
    EXPECT_TRUE(std::isfinite(e.residual_norm()));
    EXPECT_GT(e.residual_norm(), o.tolerance);
    EXPECT_NE(std::string(e.what()).find("theta=25"), std::string::npos);
  }
}

TEST(ColumnSolver, InvalidInputIsRefused) {
  ContinuumScene s = main_case();
  s.R_a = 1.2;
  EXPECT_THROW(solve_column(s), std::invalid_argument);
  s = main_case();
  s.hold_up = -1.0;
  EXPECT_THROW(solve_column(s), std::invalid_argument);
}

TEST(ColumnSolver, WarmStartConvergesInFewIterations) {
  ColumnSolver solver;
  const ModelResult cold = solver.solve(main_case());
  const ColumnSolution warm = solver.solution();
  ContinuumScene next = main_case();
  next.R_a = 0.5;
  const ModelResult r = solver.solve(next, &warm);
  EXPECT_LE(r.extras.at("newton_iterations"), 12.0);
  EXPECT_EQ(r.extras.at("homotopy_steps"), 0.0);
  const ModelResult again = solve_column(next);
  EXPECT_NEAR(r.summary.u_b / again.summary.u_b, 1.0, 1e-4);
  (void)cold;
}

TEST(ColumnSolver, SweepContinuesAlongRoughnessAndHoldUp) {
  const auto path =
      sweep_path(main_case(), SweepParameter::R_a, {0.85, 0.75, 0.65, 0.55, 0.45, 0.4});
  const auto points = sweep(path);
  ASSERT_EQ(points.size(), path.size());
  for (const auto& p : points) {
    ASSERT_EQ(p.status, SweepPoint::Status::converged) << p.message;
    expect_finite_profile(p.result);
  }
  // a later point agrees with a cold solve of the same scene (mesh differs: discretisation)
  const ModelResult cold = solve_column(path.back());
  EXPECT_NEAR(points.back().result.summary.u_b / cold.summary.u_b, 1.0, 1e-4);
  const auto hold = sweep(sweep_path(main_case(), SweepParameter::hold_up, {11, 22, 44}));
  for (const auto& p : hold) ASSERT_EQ(p.status, SweepPoint::Status::converged) << p.message;
  EXPECT_GT(hold[2].result.summary.u_s, hold[1].result.summary.u_s);
}

TEST(ColumnSolver, SweepReportsNoSteadyFlowAndRecovers) {
  const auto points =
      sweep(sweep_path(main_case(), SweepParameter::theta_deg, {24.0, 20.0, 25.0}));
  ASSERT_EQ(points.size(), 3u);
  EXPECT_EQ(points[0].status, SweepPoint::Status::converged);
  EXPECT_EQ(points[1].status, SweepPoint::Status::no_steady_flow);
  EXPECT_FALSE(points[1].message.empty());
  EXPECT_EQ(points[2].status, SweepPoint::Status::converged) << points[2].message;
}

TEST(ColumnSolver, LambdaSwitchAndRestitutionSweep) {
  ContinuumScene s = main_case();
  s.kinetic.berzi_lambda = false;
  s.theta_deg = 24.0;
  EXPECT_NO_THROW(solve_column(s));
  const auto pts = sweep(sweep_path(main_case(), SweepParameter::e_n, {0.8, 0.85, 0.9}));
  for (const auto& p : pts) EXPECT_NE(p.status, SweepPoint::Status::failed) << p.message;
}

TEST(ColumnSolver, ParallelSweepMatchesSequential) {
  const auto a = sweep_path(main_case(), SweepParameter::R_a, {0.75, 0.6, 0.45});
  const auto b = sweep_path(main_case(), SweepParameter::theta_deg, {24.0, 25.0, 26.0});
  const auto par = sweep_parallel({a, b}, {}, 2);
  const auto seq_a = sweep(a), seq_b = sweep(b);
  ASSERT_EQ(par.size(), 2u);
  for (std::size_t i = 0; i < 3; ++i) {
    ASSERT_EQ(par[0][i].status, SweepPoint::Status::converged);
    ASSERT_EQ(par[1][i].status, SweepPoint::Status::converged);
    EXPECT_DOUBLE_EQ(par[0][i].result.summary.u_s, seq_a[i].result.summary.u_s);
    EXPECT_DOUBLE_EQ(par[1][i].result.summary.u_s, seq_b[i].result.summary.u_s);
  }
}

TEST(ColumnSolver, BaseEnergyConditionIsSwappable) {
  // Flat base, default Jenkins-Louge condition: a dense (non-levitated) basal layer.
  ContinuumScene flat = main_case();
  flat.R_a = 0.0;
  const ModelResult jl = solve_column(flat);
  EXPECT_GT(jl.extras.at("phi_wall"), 0.4);
  EXPECT_LT(std::abs(jl.extras.at("energy_residual_discrete")), 1e-9);
  // A custom D_b equal to the slip work makes the base adiabatic: Q_b = 0.
  ColumnOptions o;
  int calls = 0;
  o.custom_base_dissipation = [&calls](const BaseConditions& b) {
    ++calls;
    return b.S_b * b.u_b;
  };
  const ModelResult r = solve_column(main_case(), o);
  EXPECT_GT(calls, 0);
  EXPECT_NEAR(r.extras.at("Q_base"), 0.0, 1e-9);
  EXPECT_NEAR(r.extras.at("D_base"), r.extras.at("slip_work"), 1e-12);
  // Jenkins-Louge is refused on a bumpy base
  ColumnOptions bad;
  bad.base_energy = BaseEnergyModel::jenkins_louge_flat;
  EXPECT_THROW(solve_column(main_case(), bad), std::invalid_argument);
}

TEST(ColumnSolver, MaxwellianBumpyBaseConvergesOnMainCase) {
  // The slip-dependent bumpy-wall condition on the main case, with and without the frictional
  // effective e_w: converged, conservative, and Q_b = S_b u_b - D_b with D_b the model's own
  // value at the converged wall state. More base dissipation than the reconstructed condition
  // gives a cooler, denser, slower base.
  const ModelResult rec = solve_column(main_case());
  double T_prev = rec.extras.at("T_wall");
  for (bool frictional : {false, true}) {
    ColumnOptions o;
    o.base_energy = BaseEnergyModel::maxwellian_bumpy;
    o.frictional_base_restitution = frictional;
    const ModelResult r = solve_column(main_case(), o);
    expect_finite_profile(r);
    const auto& e = r.extras;
    EXPECT_LT(e.at("residual_norm"), 1e-10);
    EXPECT_LT(std::abs(e.at("energy_residual_discrete")), 1e-9);
    EXPECT_LT(std::abs(e.at("energy_residual")), 2e-5);
    EXPECT_NEAR(e.at("Q_base"), e.at("slip_work") - e.at("D_base"), 1e-9 * e.at("slip_work"));
    EXPECT_NEAR(e.at("e_w"), frictional ? effective_restitution(0.8, 0.5) : 0.8, 1e-15);
    const double psi = roughness_angle(0.45);
    const double N = std::cos(25.0 * std::numbers::pi / 180.0) * 22.0;
    const BaseConditions b{e.at("T_wall"), e.at("phi_wall"), e.at("u_wall"), N,
                           std::tan(25.0 * std::numbers::pi / 180.0) * N, 0.45, psi, e.at("e_w"), 0.5};
    EXPECT_NEAR(e.at("D_base"), base_dissipation(BaseEnergyModel::maxwellian_bumpy, b),
                1e-12 * e.at("D_base"));
    EXPECT_GT(e.at("D_base"), base_dissipation(BaseEnergyModel::reconstructed_richman, b));
    EXPECT_LT(e.at("T_wall"), T_prev) << frictional;
    EXPECT_LT(r.summary.u_s, rec.summary.u_s) << frictional;
    T_prev = e.at("T_wall");
  }
}

TEST(ColumnSolver, BaseEnergyBudgetOnTheDemCases) {
  // The column's base energy budget on the two DEM cases with each bumpy condition (the
  // table of docs/validation-base-energy.md, "Base energy condition against the DEM"): converged, and
  // Q_b = S_b u_b - D_b as tabulated (to 2e-3 relative). DEM: default case Q_base = 8.24,
  // D_base = 4.92; rough case Q_base = 0.21, D_base = 0.383.
  struct Case { double theta, R_a, M; double Q[4]; };
  const Case cases[] = {{25.0, 0.2499853333, 5.898082384, {40.537, 29.821, 38.461, 26.753}},
                        {24.0, 0.75, 4.800564546, {0.7256, 0.3500, 0.6340, 0.2500}}};
  for (const Case& c : cases) {
    ContinuumScene s;
    s.theta_deg = c.theta;
    s.R_a = c.R_a;
    s.hold_up = c.M;
    for (int v = 0; v < 4; ++v) {
      ColumnOptions o;
      o.base_energy = v >= 2 ? BaseEnergyModel::maxwellian_bumpy : BaseEnergyModel::reconstructed_richman;
      o.frictional_base_restitution = v % 2 == 1;
      const ModelResult r = solve_column(s, o);
      EXPECT_LT(r.extras.at("residual_norm"), 1e-10);
      EXPECT_NEAR(r.extras.at("Q_base"), c.Q[v], 2e-3 * c.Q[v]) << c.R_a << " variant " << v;
    }
  }
}

// ---- the calibrated wall (docs/column-calibrated-wall.md, "The calibrated wall") --------------

TEST(CalibratedWall, TableInterpolatesDilationLinearlyAndSlipGeometrically) {
  const CalibratedWallTable t{{0.2, 0.4, 0.6}, {0.3, 0.1, 0.05}, {1.0, 0.25, 0.1}};
  const auto at_node = calibrated_wall_state(t, 0.4);
  EXPECT_DOUBLE_EQ(at_node.dilation, 0.1);
  EXPECT_DOUBLE_EQ(at_node.slip_factor, 0.25);
  const auto mid = calibrated_wall_state(t, 0.3);
  EXPECT_NEAR(mid.dilation, 0.2, 1e-15);
  EXPECT_NEAR(mid.slip_factor, 0.5, 1e-15);  // the geometric mean of 1 and 0.25
  EXPECT_DOUBLE_EQ(calibrated_wall_state(t, 0.0).dilation, 0.3);   // held below the first node
  EXPECT_DOUBLE_EQ(calibrated_wall_state(t, 0.9).slip_factor, 0.1);  // and above the last
  EXPECT_THROW(calibrated_wall_state({{0.2, 0.2}, {0.1, 0.1}, {1, 1}}, 0.2), std::invalid_argument);
  EXPECT_DOUBLE_EQ(calibrated_wall_state({{0.2}, {0.1}, {0.0}}, 0.2).slip_factor, 0.0);  // no slip
  EXPECT_THROW(calibrated_wall_state({{0.2}, {0.7}, {1.0}}, 0.2), std::invalid_argument);
  EXPECT_THROW(calibrated_wall_state({{}, {}, {}}, 0.2), std::invalid_argument);
  // towards a node that does not slip the factor falls linearly (its logarithm has no end)
  EXPECT_NEAR(calibrated_wall_state({{0.2, 0.4}, {0.1, 0.1}, {0.3, 0.0}}, 0.35).slip_factor, 0.075, 1e-15);
  EXPECT_THROW(calibrated_wall_state({{0.2}, {0.1}, {-0.1}}, 0.2), std::invalid_argument);
  CalibratedWallTable bad_layer{{0.2}, {0.1}, {1.0}};
  bad_layer.wall_layer_viscosity = 1.2;
  EXPECT_THROW(calibrated_wall_state(bad_layer, 0.2), std::invalid_argument);
  bad_layer.wall_layer_viscosity = 0.6;
  bad_layer.wall_layer_mass = 0.0;
  EXPECT_THROW(calibrated_wall_state(bad_layer, 0.2), std::invalid_argument);
  // the shipped table: one node per training run, dilute smooth walls, dense rough ones
  const auto& shipped = calibrated_wall_table();
  ASSERT_EQ(shipped.R_a.size(), 8u);
  EXPECT_GT(shipped.dilation.front(), 2.0 * shipped.dilation.back());
  EXPECT_GT(shipped.slip_factor.front(), 10.0 * shipped.slip_factor.back());
}

TEST(CalibratedWall, SoftnessMovesTheDilationLinearlyAboutTheReference) {
  // (W1) with the softness term: dilation(R_a) + k(R_a) (kappa - kappa_ref), k piecewise linear
  // in R_a through its own nodes and held outside them; the slip factor does not depend on kappa.
  CalibratedWallTable t{{0.2, 0.6}, {0.2, 0.1}, {0.5, 0.1}};
  t.softness_R_a = {0.3, 0.5};
  t.dilation_per_softness = {40.0, 0.0};
  t.reference_softness = 1e-3;
  EXPECT_NEAR(calibrated_wall_state(t, 0.3, 1e-3).dilation, 0.175, 1e-15);  // at the reference: the table's
  EXPECT_NEAR(calibrated_wall_state(t, 0.3, 0.5e-3).dilation, 0.175 - 40.0 * 0.5e-3, 1e-15);
  EXPECT_NEAR(calibrated_wall_state(t, 0.4, 2e-3).dilation, 0.15 + 20.0 * 1e-3, 1e-15);  // k halfway
  EXPECT_NEAR(calibrated_wall_state(t, 0.2, 2e-3).dilation, 0.2 + 40.0 * 1e-3, 1e-15);   // k held below
  EXPECT_NEAR(calibrated_wall_state(t, 0.6, 9e-3).dilation, 0.1, 1e-15);                 // and above
  EXPECT_DOUBLE_EQ(calibrated_wall_state(t, 0.3, std::nan("")).dilation, calibrated_wall_state(t, 0.3).dilation);
  EXPECT_NEAR(calibrated_wall_state(t, 0.3, std::nan("")).dilation, 0.175, 1e-15);  // not known: the reference
  EXPECT_DOUBLE_EQ(calibrated_wall_state(t, 0.3, 0.2e-3).slip_factor, calibrated_wall_state(t, 0.3).slip_factor);
  t.dilation_per_softness = {400.0, 400.0};
  EXPECT_DOUBLE_EQ(calibrated_wall_state(t, 0.3, 0.0).dilation, 0.0);  // at most as dense as the core
  EXPECT_THROW(calibrated_wall_state(t, 0.3, -1e-3), std::invalid_argument);
  t.reference_softness = std::nan("");
  EXPECT_THROW(calibrated_wall_state(t, 0.3, 1e-3), std::invalid_argument);
  t.reference_softness = 1e-3;
  t.dilation_per_softness = {1.0};
  EXPECT_THROW(calibrated_wall_state(t, 0.3, 1e-3), std::invalid_argument);
  // the shipped table: stiffer grains (smaller kappa) make the wall of a slipping base denser,
  // and the no-slip node hardly moves
  const auto& shipped = calibrated_wall_table();
  ASSERT_EQ(shipped.softness_R_a.size(), 4u);
  EXPECT_GT(shipped.dilation_per_softness.front(), 10.0);
  EXPECT_LT(std::abs(shipped.dilation_per_softness.back()), 0.1 * shipped.dilation_per_softness.front());
}

TEST(CalibratedWall, TheSoftnessIsTheHertzOverlapScaleAtTheBasePressure) {
  // kappa = (P_w/E*)^(2/3) with P_w = cos(theta) M: eight times the load, four times the overlap
  EXPECT_NEAR(contact_softness(8.0, 1e5) / contact_softness(1.0, 1e5), 4.0, 1e-12);
  EXPECT_NEAR(contact_softness(1.0, 1e6), 1e-4, 1e-16);
  ContinuumScene s = main_case();
  s.R_a = 0.3;
  s.kinetic.phi_c = 0.591649;
  s.stiffness = 4e5;  // E*/(rho_p g d) of 5 mm grains at E = 5e7 Pa, nu = 0.4
  ColumnOptions o;
  o.base_condition = BaseCondition::calibrated_wall;
  o.wall_table = {{0.0}, {0.12}, {0.2}};
  o.wall_table.softness_R_a = {0.0};
  o.wall_table.dilation_per_softness = {30.0};
  o.wall_table.reference_softness = 1e-3;
  const ModelResult a = solve_column(s, o);
  const double kappa = std::pow(std::cos(s.theta_deg * std::numbers::pi / 180.0) * s.hold_up / s.stiffness, 2.0 / 3.0);
  EXPECT_NEAR(a.extras.at("wall_softness"), kappa, 1e-12 * kappa);
  EXPECT_NEAR(a.extras.at("wall_dilation"), 0.12 + 30.0 * (kappa - 1e-3), 1e-12);
  EXPECT_NEAR(a.extras.at("phi_wall"), a.extras.at("phi_star") - a.extras.at("wall_dilation"), 1e-9);
  // a thinner layer presses the wall less: a denser wall, which slips and shears less
  s.hold_up *= 0.5;
  const ModelResult b = solve_column(s, o);
  EXPECT_LT(b.extras.at("wall_dilation"), a.extras.at("wall_dilation"));
  s.stiffness = std::nan("");  // not known: the table's dilation, no softness reported
  const ModelResult c = solve_column(s, o);
  EXPECT_NEAR(c.extras.at("wall_dilation"), 0.12, 1e-15);
  EXPECT_EQ(c.extras.count("wall_softness"), 0u);
}

TEST(CalibratedWall, ImposesTheWallStateAndLeavesTheInteriorIndependentOfTheSlip) {
  ContinuumScene s = main_case();
  s.kinetic.phi_c = 0.591649;
  ColumnOptions o;
  o.base_condition = BaseCondition::calibrated_wall;
  o.wall_table = {{0.0}, {0.12}, {0.2}};
  const ModelResult a = solve_column(s, o);
  o.wall_table.slip_factor = {0.4};
  const ModelResult b = solve_column(s, o);
  expect_finite_profile(a, {"h_b_5pct", "D_base"});
  EXPECT_LT(a.extras.at("residual_norm"), 1e-10);
  // (W1): the wall's volume fraction is phi* - dilation
  EXPECT_NEAR(a.extras.at("phi_wall"), a.extras.at("phi_star") - 0.12, 1e-9);
  // (W2): Navier slip on the paper's flat-base slip length times the factor
  const double l_s0 = flat_base_slip_length(std::tan(s.theta_deg * std::numbers::pi / 180.0), s.mu_pw, {});
  EXPECT_NEAR(a.extras.at("u_wall"), 0.2 * l_s0 * a.extras.at("gammadot_wall"), 1e-12 * a.extras.at("u_wall"));
  // With T imposed at the wall the slip does not feed back: same T, phi, h; u shifted by the
  // difference of the slips.
  ASSERT_EQ(a.profile.size(), b.profile.size());
  const double shift = b.extras.at("u_wall") - a.extras.at("u_wall");
  EXPECT_NEAR(shift, 0.2 * l_s0 * a.extras.at("gammadot_wall"), 1e-9);
  for (std::size_t i = 0; i < a.profile.size(); i += 7) {
    EXPECT_NEAR(b.profile.T[i], a.profile.T[i], 1e-9 * a.profile.T[i]);
    EXPECT_NEAR(b.profile.u[i] - a.profile.u[i], shift, 1e-9 * a.profile.u[i]);
  }
  EXPECT_NEAR(b.summary.h, a.summary.h, 1e-9);
  // The base's own dissipation is not modelled; the global energy identity closes with W - Q_b.
  EXPECT_TRUE(std::isnan(a.extras.at("D_base")));
  EXPECT_LT(std::abs(a.extras.at("energy_residual")), 1e-4);
  EXPECT_GT(a.extras.at("Q_base"), 0.0);  // a dilated wall feeds the interior
}

TEST(CalibratedWall, TheLowestLayerTemperatureFollowsTheBaseSlipRelation) {
  // (R1) tan(theta) = C(R_a) u_b/sqrt(T_b): T_b = (C u_b/tan(theta))^2, C piecewise linear in R_a
  CalibratedWallTable t{{0.2, 0.6}, {0.2, 0.1}, {0.5, 0.1}};
  EXPECT_TRUE(std::isnan(lowest_layer_temperature_from_slip(t, 0.3, 2.0, 0.5)));  // not in the table: not modelled
  t.base_slip_coefficient = {0.1, 0.3};
  EXPECT_NEAR(lowest_layer_temperature_from_slip(t, 0.2, 2.0, 0.5), 0.16, 1e-15);
  EXPECT_NEAR(lowest_layer_temperature_from_slip(t, 0.4, 2.0, 0.5), 0.64, 1e-15);  // C = 0.2 halfway
  EXPECT_NEAR(lowest_layer_temperature_from_slip(t, 0.9, 2.0, 0.5), 1.44, 1e-15);  // held above the last node
  // a steeper slope transmits more stress at the same velocity: the layer is colder
  EXPECT_NEAR(lowest_layer_temperature_from_slip(t, 0.2, 2.0, 1.0) / lowest_layer_temperature_from_slip(t, 0.2, 2.0, 0.5),
              0.25, 1e-15);
  EXPECT_THROW(lowest_layer_temperature_from_slip(t, 0.2, 2.0, 0.0), std::invalid_argument);
  t.base_slip_coefficient = {0.1};
  EXPECT_THROW(lowest_layer_temperature_from_slip(t, 0.2, 2.0, 0.5), std::invalid_argument);
  EXPECT_THROW(calibrated_wall_state(t, 0.2), std::invalid_argument);
  t.base_slip_coefficient = {0.1, 0.0};
  EXPECT_THROW(lowest_layer_temperature_from_slip(t, 0.2, 2.0, 0.5), std::invalid_argument);
}

TEST(CalibratedWall, TheLowestLayerTemperatureFollowsTheInteriorsAboveIt) {
  // (R2) T_b = r(R_a) T_interior, ln r piecewise linear in R_a, held outside the nodes
  CalibratedWallTable t{{0.2, 0.6}, {0.2, 0.1}, {0.5, 0.1}};
  EXPECT_TRUE(std::isnan(lowest_layer_temperature_from_interior(t, 0.3, 0.5)));  // not in the table: not modelled
  t.lowest_layer_temperature_ratio = {4.0, 1.0};
  EXPECT_NEAR(lowest_layer_temperature_from_interior(t, 0.2, 0.5), 2.0, 1e-15);
  EXPECT_NEAR(lowest_layer_temperature_from_interior(t, 0.4, 0.5), 1.0, 1e-14);  // r = 2 halfway: the geometric mean
  EXPECT_NEAR(lowest_layer_temperature_from_interior(t, 0.9, 0.5), 0.5, 1e-15);  // held above the last node
  EXPECT_NEAR(lowest_layer_temperature_from_interior(t, 0.0, 0.5), 2.0, 1e-15);  // and below the first
  EXPECT_THROW(lowest_layer_temperature_from_interior(t, 0.2, 0.0), std::invalid_argument);
  t.lowest_layer_temperature_ratio = {4.0};
  EXPECT_THROW(lowest_layer_temperature_from_interior(t, 0.2, 0.5), std::invalid_argument);
  EXPECT_THROW(calibrated_wall_state(t, 0.2), std::invalid_argument);
  t.lowest_layer_temperature_ratio = {4.0, -1.0};
  EXPECT_THROW(lowest_layer_temperature_from_interior(t, 0.2, 0.5), std::invalid_argument);
}

TEST(CalibratedWall, TheColumnReportsItsLowestLayersTemperatureByBothRelations) {
  ContinuumScene s = main_case();
  s.kinetic.phi_c = 0.591649;
  ColumnOptions o;
  o.base_condition = BaseCondition::calibrated_wall;
  o.wall_table = {{0.0}, {0.12}, {0.2}};
  const ModelResult bare = solve_column(s, o);
  EXPECT_EQ(bare.extras.count("T_lowest_layer"), 0u);
  EXPECT_EQ(bare.extras.count("T_lowest_layer_from_slip"), 0u);
  o.wall_table.base_slip_coefficient = {0.09};
  o.wall_table.lowest_layer_temperature_ratio = {1.7};
  const ModelResult r = solve_column(s, o);
  // (R1) from its own velocity at 0.5 d, (R2) from its own temperature at 2.5 d
  const double u_b = interpolate(r.profile.z, r.profile.u, kLowestLayerCentre);
  const double tan_t = std::tan(s.theta_deg * std::numbers::pi / 180.0);
  EXPECT_NEAR(r.extras.at("T_lowest_layer_from_slip"), std::pow(0.09 * u_b / tan_t, 2),
              1e-12 * r.extras.at("T_lowest_layer_from_slip"));
  const double T_interior = interpolate(r.profile.z, r.profile.T, kInteriorReferenceHeight);
  EXPECT_NEAR(r.extras.at("T_lowest_layer"), 1.7 * T_interior, 1e-12 * T_interior);
  // neither feeds back into the solve: the profile is the bare table's
  EXPECT_EQ(r.summary.u_s, bare.summary.u_s);
  // the shipped table: the smoother the base, the hotter its lowest layer at a given velocity, and
  // against the interior above it, hotter than it over the bases that slip, colder over those that do not
  const auto& shipped = calibrated_wall_table();
  ASSERT_EQ(shipped.base_slip_coefficient.size(), shipped.R_a.size());
  EXPECT_GT(shipped.base_slip_coefficient.back(), 5.0 * shipped.base_slip_coefficient.front());
  ASSERT_EQ(shipped.lowest_layer_temperature_ratio.size(), shipped.R_a.size());
  EXPECT_GT(shipped.lowest_layer_temperature_ratio.front(), 2.0);
  EXPECT_LT(shipped.lowest_layer_temperature_ratio.back(), 1.0);
}

// A 12 d hold-up on roughness R_a with the calibrated bulk, on a wall table of one node.
static std::pair<ContinuumScene, ColumnOptions> thin_layer_on_one_wall_node(double R_a, double dilation,
                                                                           double slip_factor) {
  ContinuumScene s = main_case();
  s.R_a = R_a;
  s.hold_up = 12.0;
  s.kinetic.phi_c = 0.591649;
  ColumnOptions o;
  o.base_condition = BaseCondition::calibrated_wall;
  o.wall_table = {{0.0}, {dilation}, {slip_factor}};
  return {s, o};
}

TEST(CalibratedWall, TheWallLayerShearsFasterByItsViscosityFactor) {
  // (W3): f2 carries omega over the layer. With T and phi imposed at the wall the wall's shear
  // rate is that of the same state divided by omega(0) exactly; the layer's extra shear work
  // feeds the interior, which then draws less from the wall, and the energy identity still closes.
  auto [s, o] = thin_layer_on_one_wall_node(0.25, 0.125, 0.4);
  const ModelResult bare = solve_column(s, o);
  o.wall_table.wall_layer_viscosity = 0.6;
  o.wall_table.wall_layer_mass = 0.8;
  const ModelResult layer = solve_column(s, o);
  expect_finite_profile(layer, {"h_b_5pct", "D_base"});
  EXPECT_LT(layer.extras.at("residual_norm"), 1e-10);
  EXPECT_NEAR(layer.extras.at("T_wall"), bare.extras.at("T_wall"), 1e-12 * bare.extras.at("T_wall"));
  EXPECT_NEAR(layer.extras.at("phi_wall"), bare.extras.at("phi_wall"), 1e-12);
  const double omega0 = 1.0 - 0.4 / (1.0 + std::exp(-0.8 / kWallLayerWidth));
  EXPECT_NEAR(layer.extras.at("gammadot_wall") * omega0, bare.extras.at("gammadot_wall"),
              1e-10 * bare.extras.at("gammadot_wall"));
  EXPECT_GT(layer.summary.u_s - layer.extras.at("u_wall"), bare.summary.u_s - bare.extras.at("u_wall"));
  EXPECT_LT(layer.extras.at("Q_base"), bare.extras.at("Q_base"));
  EXPECT_LT(std::abs(layer.extras.at("energy_residual")), 1e-4);
  EXPECT_LT(std::abs(layer.extras.at("energy_residual_discrete")), 1e-8);
  // Far above the layer the closures hold: there omega is 1 to round-off, so the local relation
  // gamma = S/(f2 sqrt T) of the bare closure holds at the profile's T and phi (to the precision
  // of its phi near the pole, 1e-6; a factor 0.6 would be off by 67 %).
  const auto& p = layer.profile;
  const std::size_t i = p.size() / 2;
  const auto tc = transport_coefficients(p.phi[i], KineticConstants::from(s.kinetic));
  EXPECT_NEAR(p.gammadot[i], p.tau[i] / (tc.f2 * std::sqrt(p.T[i])), 1e-5 * p.gammadot[i]);
}

TEST(CalibratedWall, ALayerDissipatingItsExtraWorkInPlaceIsColderAndClosesTheEnergyBudget) {
  // (W4): with chi = 1 the layer's extra shear work (1 - omega) S gammadot is a local sink, not a
  // source of fluctuation energy. The wall state is imposed, so the layer above the wall is colder
  // and the interior draws more from the wall; the energy identity closes with the sink counted.
  auto [s, o] = thin_layer_on_one_wall_node(0.55, 0.085, 0.01);
  o.wall_table.wall_layer_viscosity = 0.6;
  o.wall_table.wall_layer_mass = 0.8;
  const ModelResult heats = solve_column(s, o);
  o.wall_table.layer_work_dissipated = {1.0};
  const ModelResult sinks = solve_column(s, o);
  expect_finite_profile(sinks, {"h_b_5pct", "D_base"});
  EXPECT_LT(sinks.extras.at("residual_norm"), 1e-10);
  EXPECT_EQ(heats.extras.at("layer_dissipation"), 0.0);
  EXPECT_GT(sinks.extras.at("layer_dissipation"), 0.0);
  // at most the whole extra work of the layer: (1 - omega) of the shear work, omega >= 0.6
  EXPECT_LT(sinks.extras.at("layer_dissipation"), 0.4 * sinks.extras.at("shear_production"));
  EXPECT_NEAR(sinks.extras.at("T_wall"), heats.extras.at("T_wall"), 1e-12 * heats.extras.at("T_wall"));
  EXPECT_LT(sinks.summary.T_b, heats.summary.T_b);  // colder at 0.5 d
  EXPECT_GT(sinks.extras.at("Q_base"), heats.extras.at("Q_base"));
  EXPECT_LT(std::abs(sinks.extras.at("energy_residual")), 1e-4);
  EXPECT_LT(std::abs(sinks.extras.at("energy_residual_discrete")), 1e-8);
  // between a node that slips and one that does not, chi is linear in R_a (held outside the nodes)
  CalibratedWallTable t{{0.4, 0.6}, {0.1, 0.1}, {0.1, 0.0}};
  t.layer_work_dissipated = {0.0, 1.0};
  EXPECT_NEAR(calibrated_wall_state(t, 0.45).layer_work_dissipated, 0.25, 1e-15);
  EXPECT_EQ(calibrated_wall_state(t, 0.3).layer_work_dissipated, 0.0);
  EXPECT_EQ(calibrated_wall_state(t, 0.9).layer_work_dissipated, 1.0);
  // chi is a share: outside [0, 1], or not one per node, it is refused
  o.wall_table.layer_work_dissipated = {1.5};
  EXPECT_THROW(solve_column(s, o), std::invalid_argument);
  o.wall_table.layer_work_dissipated = {0.5, 0.5};
  EXPECT_THROW(solve_column(s, o), std::invalid_argument);
  // the shipped table: the layer dissipates in place on the nodes that do not slip, and only there
  const auto& shipped = calibrated_wall_table();
  ASSERT_EQ(shipped.layer_work_dissipated.size(), shipped.R_a.size());
  for (std::size_t i = 0; i < shipped.R_a.size(); ++i)
    EXPECT_EQ(shipped.layer_work_dissipated[i], shipped.R_a[i] > 0.5 ? 1.0 : 0.0) << shipped.R_a[i];
}

TEST(CalibratedWall, ADilatedWallHeatsAndSpeedsTheLayer) {
  // More dilation at the wall = a hotter wall = a faster, thicker layer (monotone response, no
  // fold: the Dirichlet wall cannot levitate).
  ContinuumScene s = main_case();
  s.R_a = 0.25;
  s.kinetic.phi_c = 0.591649;
  ColumnOptions o;
  o.base_condition = BaseCondition::calibrated_wall;
  double last_u = 0.0, last_T = 0.0;
  for (double dil : {0.05, 0.1, 0.2, 0.3}) {
    o.wall_table = {{0.0}, {dil}, {0.5}};
    const ModelResult r = solve_column(s, o);
    EXPECT_GT(r.summary.u_s, last_u) << dil;
    EXPECT_GT(r.extras.at("T_wall"), last_T) << dil;
    last_u = r.summary.u_s;
    last_T = r.extras.at("T_wall");
  }
}

TEST(CalibratedWall, RefusesCustomDissipationAndTooSteepSlip) {
  ContinuumScene s = main_case();
  ColumnOptions o;
  o.base_condition = BaseCondition::calibrated_wall;
  o.custom_base_dissipation = [](const BaseConditions& b) { return 0.5 * b.S_b * b.u_b; };
  EXPECT_THROW(solve_column(s, o), std::invalid_argument);
  o.custom_base_dissipation = nullptr;
  s.theta_deg = 28.5;  // tan(theta)/mu_pw = 1.086 > c = 1.05: the slip law has no value
  EXPECT_THROW(solve_column(s, o), NoSteadyFlow);
}
