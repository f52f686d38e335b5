// The effective slip of a base measured by the rheometer with walls (measured_wall.hpp).
#include "basalt/continuum/measured_wall.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

namespace basalt::continuum {
namespace {

// Cells of one lattice, by mu (within 1e-6).
struct Node {
  double R_a;
  std::vector<const WallCellRun*> cells;
};

double slip_per_sqrt_pressure(const WallCellRun& c, const MuIParameters& mu_I) {
  return (c.U - I_of_mu(c.mu, mu_I) * std::sqrt(c.P) * c.gap) / (2.0 * std::sqrt(c.P));
}

bool same(double a, double b) { return std::abs(a - b) < 1e-6; }

// beta of a node: the least-squares slope of ln v against ln P over its cells at the one mu where
// it has the widest pressure range (at least a factor 1.5); NaN where it has no such series.
double pressure_exponent(const Node& n, const MuIParameters& mu_I) {
  double best = std::nan(""), range = std::log(1.5);
  for (const WallCellRun* a : n.cells) {
    double sx = 0, sy = 0, sxx = 0, sxy = 0, lo = 1e300, hi = -1e300;
    int k = 0;
    for (const WallCellRun* c : n.cells) {
      if (!same(c->mu, a->mu)) continue;
      const double v = slip_per_sqrt_pressure(*c, mu_I);
      if (!(v > 0)) return std::nan("");
      const double x = std::log(c->P / c->stiffness), y = std::log(v);
      sx += x, sy += y, sxx += x * x, sxy += x * y, ++k;
      lo = std::min(lo, x), hi = std::max(hi, x);
    }
    if (k >= 2 && hi - lo > range) {
      range = hi - lo;
      best = (k * sxy - sx * sy) / (k * sxx - sx * sx);
    }
  }
  return best;
}

std::string str(double x) {
  std::ostringstream s;
  s.precision(4);
  s << x;
  return s.str();
}

}  // namespace

MeasuredSlip measured_effective_slip(double R_a, double mu, double P_b, double stiffness, const MuIParameters& mu_I,
                                     const std::vector<WallCellRun>& cells) {
  MeasuredSlip out;
  if (!(stiffness > 0)) {
    out.why = "the grains' stiffness is not known (the cells' slip depends on their softness P/E*)";
    return out;
  }
  std::vector<Node> nodes;
  for (const WallCellRun& c : cells) {
    auto it = std::find_if(nodes.begin(), nodes.end(), [&](const Node& n) { return std::abs(n.R_a - c.R_a) < 1e-3; });
    if (it == nodes.end()) nodes.push_back({c.R_a, {&c}});
    else it->cells.push_back(&c);
  }
  std::sort(nodes.begin(), nodes.end(), [](const Node& a, const Node& b) { return a.R_a < b.R_a; });
  if (nodes.empty() || R_a < nodes.front().R_a - 1e-9 || R_a > nodes.back().R_a + 1e-9) {
    out.why = "R_a = " + str(R_a) + " is outside the measured lattices" +
              (nodes.empty() ? std::string() : " (" + str(nodes.front().R_a) + " to " + str(nodes.back().R_a) + ")");
    return out;
  }
  // beta per node, filled between the nodes that have a pressure series, held beyond them
  std::vector<double> beta(nodes.size());
  std::vector<std::size_t> series;
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    beta[i] = pressure_exponent(nodes[i], mu_I);
    if (std::isfinite(beta[i])) series.push_back(i);
  }
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    if (std::isfinite(beta[i])) continue;
    if (series.empty()) { beta[i] = 0.0; continue; }
    const auto hi = std::find_if(series.begin(), series.end(), [&](std::size_t j) { return nodes[j].R_a > nodes[i].R_a; });
    if (hi == series.begin()) beta[i] = beta[series.front()];
    else if (hi == series.end()) beta[i] = beta[series.back()];
    else {
      const std::size_t a = *(hi - 1), b = *hi;
      const double w = (nodes[i].R_a - nodes[a].R_a) / (nodes[b].R_a - nodes[a].R_a);
      beta[i] = (1.0 - w) * beta[a] + w * beta[b];
    }
  }
  // v of one node at (mu, P_b): the cells at each mu corrected to P_b and averaged, linear in mu
  auto node_value = [&](std::size_t i, double& v) -> bool {
    std::map<double, std::pair<double, int>> by_mu;
    for (const WallCellRun* c : nodes[i].cells) {
      auto it = std::find_if(by_mu.begin(), by_mu.end(), [&](const auto& e) { return same(e.first, c->mu); });
      const double corrected =
          slip_per_sqrt_pressure(*c, mu_I) * std::pow((P_b / stiffness) / (c->P / c->stiffness), beta[i]);
      if (it == by_mu.end()) by_mu[c->mu] = {corrected, 1};
      else it->second.first += corrected, ++it->second.second;
    }
    const double lo = by_mu.begin()->first, hi = by_mu.rbegin()->first;
    if (mu < lo - 1e-6 || mu > hi + 1e-6) {  // the case files give mu to 6 digits
      out.why = "mu = " + str(mu) + " is outside the slopes measured on the R_a = " + str(nodes[i].R_a) + " lattice (" +
                str(lo) + " to " + str(hi) + ")";
      return false;
    }
    auto upper = by_mu.lower_bound(mu - 1e-6);
    if (upper == by_mu.end()) --upper;
    if (same(upper->first, mu) || upper == by_mu.begin()) {
      v = upper->second.first / upper->second.second;
      return true;
    }
    auto lower = std::prev(upper);
    const double w = (mu - lower->first) / (upper->first - lower->first);
    v = (1.0 - w) * lower->second.first / lower->second.second + w * upper->second.first / upper->second.second;
    return true;
  };
  std::size_t j = 0;
  while (j + 1 < nodes.size() && nodes[j + 1].R_a < R_a - 1e-9) ++j;
  if (j + 1 < nodes.size() && std::abs(nodes[j + 1].R_a - R_a) < 1e-9) ++j;  // on a node
  double v = 0;
  if (std::abs(nodes[j].R_a - R_a) < 1e-9 || j + 1 == nodes.size()) {
    if (!node_value(j, v)) return out;
  } else {
    double va = 0, vb = 0;
    if (!node_value(j, va) || !node_value(j + 1, vb)) return out;
    const double w = (R_a - nodes[j].R_a) / (nodes[j + 1].R_a - nodes[j].R_a);
    v = (1.0 - w) * va + w * vb;
  }
  out.u_eff = v * std::sqrt(P_b);
  out.measured = true;
  return out;
}

}  // namespace basalt::continuum
