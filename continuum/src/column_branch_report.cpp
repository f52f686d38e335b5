// The report of the branches (column_branch_report.hpp): the quantities of each converged point
// with its stability and levitation flag, the split of the curves at their folds, which branch
// holds a state, and the branches' verdicts (column_branches.hpp).
#include "column_branch_report.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <sstream>
#include <utility>

#include "column_arclength.hpp"
#include "column_result.hpp"
#include "column_stability.hpp"

namespace basalt::continuum {
namespace column {
namespace {

// Two states of one parameter are the same when ln T_wall, u_s (relative) and phi_wall / 0.1
// differ by less than this: above the discretisation differences between the continuation's
// mesh and a fresh solve's, below the distance between the branches away from a fold.
constexpr double kSameState = 2e-2;

}  // namespace

std::string fmt_num(double v) {
  std::ostringstream os;
  os.precision(6);
  os << v;
  return os.str();
}

double collisional_ratio(double phi, const KineticConstants& k) {
  return transport_coefficients(phi, k).f1 / phi - 1.0;
}

BranchPoint BranchTracer::point(const std::vector<double>& x, double p, double dp_ds) {
  set_parameter(p);
  std::copy(x.begin(), x.end(), col_.state());
  col_.log = {};
  BranchPoint b;
  b.parameter = p;
  b.dp_ds = dp_ds;
  const ModelResult r = column::assemble_result(col_);
  b.T_wall = r.extras.at("T_wall");
  b.phi_wall = r.extras.at("phi_wall");
  b.u_wall = r.extras.at("u_wall");
  b.u_s = r.summary.u_s;
  b.u_mean = r.summary.u_mean;
  b.h = r.summary.h;
  b.collisional_ratio = collisional_ratio(b.phi_wall, col_.ph.k);
  b.levitated = b.collisional_ratio < 1.0;
  b.residual = col_.newton.residual_norm();
  b.state = col_.snapshot();
  if (c_.stability) {
    try {
      const ColumnStability st = stability_at(col_, x, band_, c_.capacity);
      b.stability_known = !st.eigenvalues.empty();
      b.stable = st.stable;
      b.unstable_modes = st.unstable_modes;
      b.leading_eigenvalue = st.leading;
    } catch (const std::exception&) {
      b.stability_known = false;
    }
  }
  return b;
}

int branch_of(const std::vector<Branch>& branches, double p, double T_wall, double phi_wall, double u_s) {
  int best = -1;
  double best_d = std::numeric_limits<double>::infinity();
  for (const Branch& b : branches) {
    for (std::size_t i = 0; i + 1 < b.points.size(); ++i) {
      const BranchPoint& a = b.points[i];
      const BranchPoint& c = b.points[i + 1];
      const double lo = std::min(a.parameter, c.parameter), hi = std::max(a.parameter, c.parameter);
      if (p < lo - 1e-12 * std::max(1.0, std::abs(p)) || p > hi + 1e-12 * std::max(1.0, std::abs(p))) continue;
      const double w = hi > lo ? (p - a.parameter) / (c.parameter - a.parameter) : 0.0;
      const double lt = std::log(a.T_wall) + w * (std::log(c.T_wall) - std::log(a.T_wall));
      const double ph = a.phi_wall + w * (c.phi_wall - a.phi_wall);
      const double us = a.u_s + w * (c.u_s - a.u_s);
      const double d = std::max({std::abs(lt - std::log(T_wall)), std::abs(ph - phi_wall) / 0.1,
                                 std::abs(us - u_s) / std::max(1.0, std::abs(u_s))});
      if (d < best_d) {
        best_d = d;
        best = b.id;
      }
    }
    if (b.points.size() == 1 && std::abs(b.points[0].parameter - p) <= 1e-12 * std::max(1.0, std::abs(p))) {
      const BranchPoint& a = b.points[0];
      const double d = std::abs(std::log(a.T_wall) - std::log(T_wall));
      if (d < best_d) {
        best_d = d;
        best = b.id;
      }
    }
  }
  return best_d < kSameState ? best : -1;
}

// Splits a curve at its folds into branches.
void split_curve(Curve& c, int curve_id, std::vector<Branch>& out, std::vector<BranchPoint>& folds) {
  Branch cur;
  cur.curve = curve_id;
  cur.start = c.start;
  for (std::size_t i = 0; i < c.points.size(); ++i) {
    cur.points.push_back(c.points[i]);
    if (c.points[i].fold && i > 0 && i + 1 < c.points.size()) {
      folds.push_back(c.points[i]);
      cur.end = "fold";
      cur.id = static_cast<int>(out.size());
      out.push_back(cur);
      cur = Branch{};
      cur.curve = curve_id;
      cur.start = "fold";
      cur.points.push_back(c.points[i]);
    }
  }
  cur.end = c.end;
  cur.id = static_cast<int>(out.size());
  out.push_back(std::move(cur));
}

}  // namespace column

bool Branch::stable() const {
  bool any = false;
  for (const auto& p : points)
    if (p.stability_known && !p.fold) {
      if (!p.stable) return false;
      any = true;
    }
  return any;
}
bool Branch::unstable() const {
  bool any = false;
  for (const auto& p : points)
    if (p.stability_known && !p.fold) {
      if (p.stable) return false;
      any = true;
    }
  return any;
}
bool Branch::levitated() const {
  if (points.empty()) return false;
  for (const auto& p : points)
    if (!p.levitated) return false;
  return true;
}
bool Branch::any_levitated() const {
  for (const auto& p : points)
    if (p.levitated) return true;
  return false;
}

}  // namespace basalt::continuum
