// Closures of the depth-averaged solver tabulated from the nonlocal column model
// (shallow_closure.hpp; docs/shallow-closures.md, "Closures from the column"). Each test prints the
// `measured:` numbers the docs quote.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <numbers>
#include <sstream>

#include "basalt/continuum/closures.hpp"
#include "basalt/continuum/local_model.hpp"
#include "basalt/continuum/nonlocal_model.hpp"
#include "basalt/continuum/shallow.hpp"
#include "basalt/continuum/column.hpp"
#include "basalt/continuum/shallow_closure.hpp"
#include "basalt/continuum/shallow_friction.hpp"
#include "basalt/coupling/case.hpp"
#include "basalt/coupling/shallow_case.hpp"

namespace bc = basalt::continuum;
namespace bs = basalt::continuum::shallow;
namespace fs = std::filesystem;

namespace {

const fs::path kTable = fs::path(BASALT_SOURCE_DIR) / "cases/shallow/closures/nonlocal.csv";
constexpr double kDeg = std::numbers::pi / 180.0;
double tan_deg(double d) { return std::tan(d * kDeg); }

// The model the shipped table was made from: the compiled defaults (checked against the
// table's provenance below) on the default case's material.
const bc::NonlocalModelParameters kModel{};

std::string read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The column's own steady flow of depth h.
bc::ModelResult column(double theta_deg, double R_a, double h) {
  bc::ContinuumScene s;
  s.theta_deg = theta_deg;
  s.R_a = R_a;
  return bs::solve_at_depth([](const bc::ContinuumScene& sc) { return bc::solve_nonlocal(sc, kModel); }, s, h,
                            kModel.mu_I, kModel.phi_I);
}
bs::DepthAverages column_averages(double theta_deg, double R_a, double h) {
  const auto r = column(theta_deg, R_a, h);
  return bs::depth_averages(r.profile, r.summary.h, theta_deg);
}

std::shared_ptr<const bs::ClosureInterpolant> shipped() {
  static const auto t = std::make_shared<const bs::ClosureInterpolant>(
      bs::parse_closure_table(read(kTable), kTable.string()));
  return t;
}

std::string provenance(const bs::ClosureTable& t, const std::string& key) {
  for (const auto& [k, v] : t.provenance)
    if (k == key) return v;
  return "";
}

std::size_t block_of(const bs::ClosureInterpolant& t, double R_a) { return t.bracket(R_a).lo; }

// Geometric midpoints of the table's depths and midpoints of its branch nodes: the points
// farthest from every node.
struct OffNode {
  double h, theta;
};
std::vector<OffNode> off_nodes(const bs::ClosureInterpolant& t, std::size_t b) {
  std::vector<OffNode> out;
  const auto& rows = t.table().blocks[b].rows;
  for (std::size_t j = 0; j + 1 < rows.size(); ++j) {
    const double h = std::sqrt(rows[j].h * rows[j + 1].h);
    const double lo = t.theta_stop_deg(b, h), hi = t.theta_top_deg(b, h);
    const std::size_t n = t.table().s.size();
    for (std::size_t k = 0; k + 1 < n; ++k) {
      const double s = 0.5 * (t.table().s[k] + t.table().s[k + 1]);
      out.push_back({h, lo + s * (hi - lo)});
    }
  }
  return out;
}

}  // namespace

// ---- definitions ---------------------------------------------------------------------------

// Bagnold's no-slip profile u = 1 - (1 - z/h)^(3/2) at constant phi has alpha = 0.45/0.6^2 = 1.25
// and u_mean = 0.6; a plug has alpha = 1; the hydrostatic normal stress has K = 1.
TEST(ShallowClosures, DepthAveragesOfBagnoldAndOfAPlug) {
  const double h = 10.0, theta = 25.0, phi = 0.55;
  bc::Profile p;
  const std::size_t n = 4001;
  p.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    p.z[i] = h * static_cast<double>(i) / (n - 1);
    p.phi[i] = phi;
    p.u[i] = 1.0 - std::pow(1.0 - p.z[i] / h, 1.5);
    p.P[i] = std::cos(theta * kDeg) * phi * (h - p.z[i]);
  }
  const auto a = bs::depth_averages(p, h, theta);
  std::printf("measured: Bagnold alpha %.9f, u_mean %.9f, K %.15f\n", a.alpha, a.u_mean, a.K);
  EXPECT_NEAR(a.alpha, 1.25, 1e-6);  // trapezoid rule on 4001 nodes
  EXPECT_NEAR(a.u_mean, 0.6, 1e-6);
  EXPECT_NEAR(a.K, 1.0, 1e-13);  // P is linear in z: the trapezoid rule is exact
  for (auto& u : p.u) u = 3.0;
  const auto plug = bs::depth_averages(p, h, theta);
  EXPECT_NEAR(plug.alpha, 1.0, 1e-12);  // round-off of 4000-term sums
  EXPECT_NEAR(plug.u_mean, 3.0, 1e-12);
}

// ---- the shipped table ---------------------------------------------------------------------

// cases/shallow/closures/nonlocal.csv is the nonlocal model with the compiled (calibrated)
// constants: its nodes are the model's solutions, and the edge of each branch is the model's
// onset (the paper's h_stop(theta), which the model imposes).
TEST(ShallowClosures, ShippedTableIsTheModelsOwn) {
  const auto& t = shipped()->table();
  EXPECT_EQ(provenance(t, "model"), "nonlocal");
  const bc::NonlocalClosure d{};
  std::ostringstream constants;
  constants << "A = " << d.A << ", wall_slip_factor = " << d.wall_slip_factor;
  EXPECT_NE(provenance(t, "nonlocal").find(constants.str()), std::string::npos) << provenance(t, "nonlocal");
  EXPECT_EQ(t.blocks.size(), 8u);
  double worst = 0, worst_edge = 0;
  for (const auto& b : t.blocks)
    for (std::size_t j : {std::size_t{0}, b.rows.size() / 2, b.rows.size() - 1}) {
      const auto& r = b.rows[j];
      for (std::size_t k : {std::size_t{0}, t.s.size() / 2, t.s.size() - 1}) {
        const auto m = column(r.theta_deg[k], b.R_a, r.h);
        const auto a = bs::depth_averages(m.profile, m.summary.h, r.theta_deg[k]);
        for (auto [table, model] : {std::pair{r.u_mean[k], a.u_mean}, std::pair{r.u_b[k], m.summary.u_b},
                                    std::pair{r.u_s[k], m.summary.u_s}, std::pair{r.alpha[k], a.alpha},
                                    std::pair{r.K[k], a.K}})
          worst = std::max(worst, std::abs(table - model) / std::abs(model));
      }
      // the edge: steady at theta(s = 0), not 1e-5 deg below it, and the paper's theta_stop
      const double edge = r.theta_deg[0];
      EXPECT_THROW(column(edge - 1e-5, b.R_a, r.h), bc::NoSteadyFlow) << b.R_a << " " << r.h;
      worst_edge = std::max(worst_edge, std::abs(edge - bc::theta_stop_deg(r.h, kModel.hstop)));
    }
  std::printf("measured: nodes against fresh solves, worst relative difference %.2e; edge against the paper's "
              "theta_stop %.2e deg\n", worst, worst_edge);
  EXPECT_LT(worst, 1e-12);
  EXPECT_LT(worst_edge, 2e-6);  // the tabulation's edge tolerance is 1e-6 deg
}

// The kinetic-theory column (calibrated wall) tabulates too, on a rough and a slipping base: its
// branch starts at the jamming end of the kinetic friction at every depth (it has no h_stop) and
// ends below the wall's slip-length limit; the rows sit at their depths, and a node is the column
// solved there. Near both ends the column's depth moves with its adaptive mesh, so solve_at_depth
// takes it to 1e-5 (the table's depths are 20 % apart). Tabulated on three threads, the table is
// the same.
TEST(ShallowClosures, TheKineticColumnTabulatesAtEveryDepth) {
  bc::ColumnOptions o;
  o.base_condition = bc::BaseCondition::calibrated_wall;
  const bs::SteadySolve solve = [&](double theta_deg, double R_a, double h) {
    bc::ContinuumScene s;
    s.theta_deg = theta_deg;
    s.R_a = R_a;
    s.kinetic.phi_c = 0.591649;
    return bs::solve_at_depth([&](const bc::ContinuumScene& sc) { return bc::solve_column(sc, o); }, s, h,
                              kModel.mu_I, kModel.phi_I);
  };
  bs::TabulationGrid g;
  g.R_a = {0.25, 0.75};
  g.h = {2.0, 8.0};
  g.branch_nodes = 5;
  g.edge_tolerance_deg = 1e-4;
  const bs::ClosureTable t = bs::tabulate_closures(g, solve);
  ASSERT_EQ(t.blocks.size(), 2u);
  for (const auto& b : t.blocks) {
    ASSERT_EQ(b.rows.size(), 2u) << b.R_a;
    for (const auto& r : b.rows) {
      EXPECT_NEAR(r.theta_deg.front(), 21.16, 0.02) << b.R_a << " " << r.h;  // the jamming end
      EXPECT_LT(r.theta_deg.back(), 27.71) << b.R_a << " " << r.h;            // tan(theta) < 1.05 mu_pw
      const auto m = solve(r.theta_deg[2], b.R_a, r.h);
      EXPECT_NEAR(m.summary.h, r.h, 1e-5 * r.h);
      EXPECT_NEAR(bs::depth_averages(m.profile, m.summary.h, r.theta_deg[2]).u_mean, r.u_mean[2], 1e-9 * r.u_mean[2]);
    }
  }
  EXPECT_NE(provenance(t, "edge_solve_failures"), "");
  // the four cells shared out to three threads: the same table, byte for byte
  EXPECT_EQ(bs::closure_table_csv(bs::tabulate_closures(g, solve, 3)), bs::closure_table_csv(t));
}

// The normal-stress factor of the nonlocal model is 1: its P is hydrostatic and its phi the
// bulk's at every depth.
TEST(ShallowClosures, NormalStressFactorOfTheNonlocalModelIsOne) {
  for (const auto& b : shipped()->table().blocks)
    for (const auto& r : b.rows)
      for (double K : r.K) ASSERT_NEAR(K, 1.0, 1e-12) << b.R_a << " " << r.h;
}

// ---- interpolation -------------------------------------------------------------------------

TEST(ShallowClosures, InterpolationReproducesTheNodes) {
  const auto t = shipped();
  const auto& table = t->table();
  for (std::size_t b = 0; b < t->blocks(); ++b)
    for (const auto& r : table.blocks[b].rows)
      for (std::size_t k = 0; k < table.s.size(); ++k) {
        const auto f = t->steady_flow(b, r.h, r.theta_deg[k]);
        ASSERT_TRUE(f) << r.h << " " << r.theta_deg[k];
        EXPECT_NEAR(f->u_mean, r.u_mean[k], 1e-13 * r.u_mean[k]);
        EXPECT_NEAR(f->u_b, r.u_b[k], 1e-12 * std::max(1.0, r.u_b[k]));
        EXPECT_NEAR(f->alpha, r.alpha[k], 1e-13);
        EXPECT_NEAR(t->tan_theta_of_speed(b, r.h, r.u_mean[k]), tan_deg(r.theta_deg[k]), 1e-13);
      }
}

// Off the nodes (geometric midpoints in h, midpoints along the branch, every block), against
// fresh solves of the model at the same (h, theta): u_mean and alpha, and mu_b read back from
// the model's u_mean against tan(theta).
TEST(ShallowClosures, OffNodeSteadyFlowsMatchTheModel) {
  const auto t = shipped();
  double worst_u = 0, worst_alpha = 0, worst_mu = 0, worst_ub = 0;
  OffNode where{0, 0};
  double where_R_a = 0;
  std::size_t points = 0;
  std::vector<double> errors_u;
  for (std::size_t b = 0; b < t->blocks(); ++b)
    for (const OffNode& p : off_nodes(*t, b)) {
      const auto f = t->steady_flow(b, p.h, p.theta);
      ASSERT_TRUE(f);
      const auto m = column(p.theta, t->R_a(b), p.h);
      const auto a = bs::depth_averages(m.profile, m.summary.h, p.theta);
      errors_u.push_back(std::abs(f->u_mean / a.u_mean - 1));
      if (std::abs(f->u_mean / a.u_mean - 1) > worst_u) {
        worst_u = std::abs(f->u_mean / a.u_mean - 1);
        where = p;
        where_R_a = t->R_a(b);
      }
      worst_ub = std::max(worst_ub, std::abs(f->u_b - m.summary.u_b) / a.u_mean);
      worst_alpha = std::max(worst_alpha, std::abs(f->alpha - a.alpha));
      const bs::TabulatedFriction fr = bs::tabulated_friction(t, t->R_a(b), p.theta);
      const double froude = a.u_mean / std::sqrt(p.h * std::cos(p.theta * kDeg));
      worst_mu = std::max(worst_mu, std::abs(fr.mu_b(p.h, froude) / tan_deg(p.theta) - 1));
      ++points;
    }
  std::sort(errors_u.begin(), errors_u.end());
  const double p95 = errors_u[errors_u.size() * 95 / 100];
  std::printf("measured: u_mean relative error, 95th percentile %.2e, median %.2e\n", p95, errors_u[errors_u.size() / 2]);
  std::printf("measured: %zu off-node points; u_mean worst relative error %.2e, u_b %.2e of u_mean, alpha %.2e, "
              "mu_b(h, u_mean) against tan(theta) %.2e; u_mean worst at R_a %.2f, h %.3f, theta %.4f\n", points, worst_u,
              worst_ub, worst_alpha, worst_mu, where_R_a, where.h, where.theta);
  // The accuracy docs/shallow-closures.md states for the shipped grid (15 depths, 25 nodes per branch):
  // the largest errors are at the ends of the branches (the slowest flows of the deepest layers,
  // the fastest of the thinnest), between the nodes.
  EXPECT_LT(worst_u, 1e-2);
  EXPECT_LT(p95, 1e-3);
  EXPECT_LT(worst_ub, 2e-3);
  EXPECT_LT(worst_alpha, 3e-3);
  EXPECT_LT(worst_mu, 5e-4);
}

// C^1 in s and in log h where the data are: the interpolant has no jumps at the nodes, and its
// difference quotients across a node agree from both sides.
TEST(ShallowClosures, InterpolantIsContinuousWithContinuousSlopesAcrossNodes) {
  const auto t = shipped();
  const std::size_t b = block_of(*t, 0.25);
  const auto& rows = t->table().blocks[b].rows;
  const double eps = 1e-6;
  double worst_kink = 0;
  for (std::size_t j = 1; j + 1 < rows.size(); ++j) {  // across h_j, at a fixed slope inside the branch
    const double theta = 0.5 * (t->theta_stop_deg(b, rows[j].h) + t->theta_top_deg(b, rows[j].h));
    auto u = [&](double h) { return t->steady_flow(b, h, theta)->u_mean; };
    const double h = rows[j].h;
    const double left = (u(h) - u(h * (1 - eps))) / (h * eps), right = (u(h * (1 + eps)) - u(h)) / (h * eps);
    worst_kink = std::max(worst_kink, std::abs(left - right) / std::abs(right));
  }
  std::printf("measured: slope jump of u_mean across the depth nodes, worst %.2e (relative)\n", worst_kink);
  EXPECT_LT(worst_kink, 1e-3);  // a kink of the size of the data's curvature would be ~1e-1
}

// The table's h_stop(theta) is the inverse of its theta_stop(h), and both closures share it:
// it is the paper's h_stop curve that Pouliquen-Forterre's law is built on. The flow rules
// differ; the ratio Fr_table/Fr_PF is printed for docs/shallow-closures.md.
TEST(ShallowClosures, FlowRuleAgainstPouliquenForterre) {
  const auto t = shipped();
  const bs::PouliquenForterreFriction pf;
  for (double R_a : {0.75, 0.25, 0.0})
    for (double theta : {22.0, 23.0, 24.0}) {  // h_stop(25 deg) = 3.8 d is below the table's 4 d
      const std::size_t b = block_of(*t, R_a);
      const auto hs = t->h_stop(b, theta);
      ASSERT_TRUE(hs) << R_a << " " << theta;
      EXPECT_NEAR(*hs / bc::hstop_over_d(theta, pf.hstop), 1.0, 1e-4) << R_a << " " << theta;
      std::printf("measured: R_a %.2f theta %.0f h_stop %.3f:", R_a, theta, *hs);
      for (double h : {10.0, 20.0, 40.0}) {
        const auto f = t->steady_flow(b, h, theta);
        if (!f) continue;
        const double fr = f->u_mean / std::sqrt(h * std::cos(theta * kDeg));
        std::printf("  h %2.0f Fr %.2f (PF %.2f, ratio %.2f)", h, fr, pf.beta * h / *hs, fr / (pf.beta * h / *hs));
      }
      std::printf("\n");
    }
}

// ---- what the model says about the shape factor --------------------------------------------

// On a base that does not slip (R_a >= R_c) the nonlocal model's profile is Bagnold's plus a
// wall layer of thickness ~xi that shears faster (wall fluidity G_0 > 1): the layer moves more
// like a plug than Bagnold's and alpha < 1.25, the more so the thinner the layer, and
// alpha -> 1.25 as h/xi -> infinity. With slip (R_a < R_c) the profile is slip plus a shear
// part, and alpha falls toward 1 as the slip grows (R_a -> 0).
TEST(ShallowClosures, ShapeFactorTendsToBagnoldOnARoughBaseAndToOneWithSlip) {
  const auto t = shipped();
  const double theta = 25.0;
  const std::size_t rough = block_of(*t, 0.75);
  double rough_max = 0;
  for (const auto& r : t->table().blocks[rough].rows)
    for (double a : r.alpha) rough_max = std::max(rough_max, a);
  EXPECT_LT(rough_max, 1.25);
  const double a60 = column_averages(theta, 0.75, 60).alpha, a200 = column_averages(theta, 0.75, 200).alpha,
               a1000 = column_averages(theta, 0.75, 1000).alpha;
  std::printf("measured: R_a 0.75, 25 deg: alpha %.4f, %.4f, %.4f at h = 60, 200, 1000; largest in the table %.4f\n",
              a60, a200, a1000, rough_max);
  EXPECT_LT(a60, a200);
  EXPECT_LT(a200, a1000);
  EXPECT_LT(a1000, 1.25);
  EXPECT_GT(a1000, 1.24);
  // at fixed (h, theta), alpha falls as the base slips more
  double previous = 2.0;
  std::printf("measured: alpha at h = 20, 25 deg:");
  for (double R_a : {0.75, 0.45, 0.35, 0.25, 0.15, 0.0}) {
    const auto f = t->steady_flow(block_of(*t, R_a), 20.0, theta);
    ASSERT_TRUE(f);
    std::printf("  R_a %.2f: %.4f (u_b/u_mean %.2f)", R_a, f->alpha, f->u_b / f->u_mean);
    EXPECT_LE(f->alpha, previous + 1e-12) << R_a;
    previous = f->alpha;
  }
  std::printf("\n");
  // and on the flat base alpha lies below the rough base's at every node of the flat table
  double flat_max = 0, smallest_gap = 1;
  for (const auto& r : t->table().blocks[0].rows)
    for (std::size_t k = 0; k < r.alpha.size(); ++k) {
      flat_max = std::max(flat_max, r.alpha[k]);
      const auto no_slip = t->steady_flow(rough, r.h, r.theta_deg[k]);
      ASSERT_TRUE(no_slip) << r.h << " " << r.theta_deg[k];
      smallest_gap = std::min(smallest_gap, no_slip->alpha - r.alpha[k]);
    }
  std::printf("measured: largest alpha on the flat base %.4f; smallest alpha(R_a 0.75) - alpha(flat) %.4f\n",
              flat_max, smallest_gap);
  EXPECT_GT(smallest_gap, 0.0);
}

// ---- the depth-averaged solver with the tabulated closure ------------------------------------

// A uniform layer on a periodic chute, started from rest, settles to the column's own steady
// speed at its depth and slope (off every node of the table): the depth-averaged solver and
// the column agree on uniform flow.
TEST(ShallowClosures, UniformLayerSettlesToTheColumnsFlow) {
  const auto t = shipped();
  struct Case {
    double R_a, h, theta;
  };
  for (const Case c : {Case{0.75, 13.0, 25.3}, Case{0.35, 13.0, 25.3}, Case{0.25, 27.0, 23.7}, Case{0.0, 9.0, 23.5},
                       Case{0.30, 13.0, 25.3}}) {
    bs::Scene s;
    s.theta_deg = c.theta;
    s.length = 800;
    s.cells = 8;
    s.upstream.kind = s.downstream.kind = bs::BoundaryKind::periodic;
    s.friction = {bs::tabulated_friction(t, c.R_a, c.theta)};
    bs::Solver solver(s, {std::vector<double>(8, c.h), std::vector<double>(8, 0.0), {}});
    solver.advance_to(20000, 0.45);
    const double u_end = solver.velocity(3);
    solver.advance_to(21000, 0.45);
    const double u = solver.velocity(3);
    const double model = column_averages(c.theta, c.R_a, c.h).u_mean;
    std::printf("measured: R_a %.2f h %.0f theta %.1f: shallow u_mean %.6f, column %.6f, difference %.2e; change "
                "over the last 1000: %.1e\n", c.R_a, c.h, c.theta, u, model, u / model - 1, std::abs(u - u_end) / u);
    EXPECT_LT(std::abs(u - u_end), 1e-6 * u);  // settled
    EXPECT_NEAR(solver.state().h[0], c.h, 1e-12 * c.h);
    // R_a between two tabulated roughnesses (0.30) is interpolated linearly in mu_b; the others
    // lie on the table's R_a and are off its (h, theta) nodes
    EXPECT_NEAR(u / model, 1.0, c.R_a == 0.30 ? 0.05 : 1e-3) << c.R_a;
  }
}

// ---- the file ----------------------------------------------------------------------------

TEST(ShallowClosures, TableFileRoundTripsAndDamageIsRefused) {
  const std::string text = read(kTable);
  const auto t = bs::parse_closure_table(text, "t.csv");
  EXPECT_EQ(bs::closure_table_csv(t), text);  // 17 digits: the doubles come back exactly
  auto refused = [&](const std::string& damaged, const std::string& says) {
    try {
      bs::parse_closure_table(damaged, "t.csv");
      ADD_FAILURE() << "accepted: " << says;
    } catch (const bs::ClosureTableError& e) {
      EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
    }
  };
  const std::size_t header = text.find("R_a,h_over_d");
  const std::size_t first = text.find('\n', header) + 1, second = text.find('\n', first) + 1;
  const std::string row1 = text.substr(first, second - first - 1);
  const int line1 = static_cast<int>(std::count(text.begin(), text.begin() + first, '\n')) + 1;
  auto with_row1 = [&](std::string row) { return text.substr(0, first) + row + text.substr(second - 1); };
  refused(with_row1(row1.substr(0, row1.rfind(','))), "t.csv:" + std::to_string(line1) + ": line: has 8 columns");
  refused(with_row1(row1.substr(0, row1.rfind(',')) + ",nan"), "K = nan: must be a finite number");
  refused(with_row1(row1.substr(0, row1.find(',')) + ",-4" + row1.substr(row1.find(',', row1.find(',') + 1))),
          "h_over_d = -4: must be > 0");
  refused(text.substr(0, header) + "R_a,h,s\n" + text.substr(first), "header");
  // the second node slower than the first: mu_b(u) would not be a function
  const std::size_t third = text.find('\n', second) + 1;
  std::string row2 = text.substr(second, third - second - 1);
  std::vector<std::string> cells;
  for (std::size_t p = 0, q; p != std::string::npos; p = q == std::string::npos ? q : q + 1) {
    q = row2.find(',', p);
    cells.push_back(row2.substr(p, q == std::string::npos ? q : q - p));
  }
  cells[4] = "0.5";
  std::string slow;
  for (std::size_t c = 0; c < cells.size(); ++c) slow += (c ? "," : "") + cells[c];
  refused(text.substr(0, second) + slow + text.substr(third - 1), "u_mean = 0.5: must increase along a row");
}

// ---- the case file ------------------------------------------------------------------------

namespace {
std::string table_case(const std::string& scene_extra, const std::string& stretch_extra) {
  return "[scene]\ntheta_deg = 25.3\n" + scene_extra +
         "\n[domain]\nlength_over_d = 800.0\ncells = 8\nupstream = \"periodic\"\ndownstream = \"periodic\"\n"
         "[friction]\nlaw = \"table\"\nfile = \"closures/nonlocal.csv\"\n"
         "[base]\n[[base.stretches]]\nfrom_x_over_d = 0.0\nR_a = 0.35\n" + stretch_extra +
         "\n[initial]\nh_over_d = 13.0\n[time]\nt_end = 10.0\noutput_every = 5.0\n";
}
const std::string kCaseName = (fs::path(BASALT_SOURCE_DIR) / "cases/shallow/probe.toml").string();
}  // namespace

TEST(ShallowClosures, CaseSelectsTheTableAndItsShapeFactor) {
  namespace cp = basalt::coupling;
  const cp::ShallowCase c = cp::parse_shallow_case(table_case("alpha = \"table\"", ""), kCaseName);
  ASSERT_EQ(c.friction_law, "table");
  const auto* f = std::get_if<bs::TabulatedFriction>(&c.stretches[0].friction);
  ASSERT_NE(f, nullptr);
  EXPECT_EQ(f->R_a, 0.35);
  const auto flow = shipped()->steady_flow(block_of(*shipped(), 0.35), 13.0, 25.3);
  ASSERT_TRUE(flow);
  EXPECT_TRUE(c.alpha_from_table);
  EXPECT_EQ(c.alpha, flow->alpha);
  EXPECT_EQ(c.normal_stress_factor, 1.0);  // the default: not asked from the table

  auto refused = [&](const std::string& text, const std::string& says) {
    try {
      cp::parse_shallow_case(text, kCaseName);
      ADD_FAILURE() << "accepted: " << says;
    } catch (const cp::CaseError& e) {
      EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
    }
  };
  refused(table_case("", "beta = 0.2"), "base.stretches[0].beta");
  refused(table_case("alpha = \"tabel\"", ""), "must be a number or \"table\"");
  std::string far = table_case("", "");
  far.replace(far.find("R_a = 0.35"), 10, "R_a = 0.9");
  refused(far, "outside the table's R_a");
  std::string steep = table_case("alpha = \"table\"", "");
  steep.replace(steep.find("theta_deg = 25.3"), 16, "theta_deg = 35.0");
  refused(steep, "no steady flow at theta = 35 deg");
  std::string missing = table_case("", "");
  missing.replace(missing.find("closures/nonlocal.csv"), 21, "closures/none.csv");
  refused(missing, "friction.file");
}
