// The effective slip of a base measured by the rheometer with walls (measured_wall.hpp).
#include "basalt/continuum/measured_wall.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

namespace basalt::continuum {
namespace {

// The cells of one base (one R_a).
struct Node {
  double R_a;
  std::vector<const WallCellRun*> cells;
};

// What a cell measured, interpolated over the cells: the effective slip u_eff/sqrt(P) of the header,
// the walls' own slip u_b/sqrt(P) and temperature T_b/P (their lowest slab's, as the chute's
// summary reads its base), and the basal layer's decay length z_c (d).

double slip_per_sqrt_pressure(const WallCellRun& c, const MuIParameters& mu_I) {
  return (c.U - I_of_mu(c.mu, mu_I) * std::sqrt(c.P) * c.gap) / (2.0 * std::sqrt(c.P));
}

double wall_slip_per_sqrt_pressure(const WallCellRun& c, const MuIParameters&) { return c.u_b / std::sqrt(c.P); }

double wall_temperature_per_pressure(const WallCellRun& c, const MuIParameters&) { return c.T_b / c.P; }

// The exponential layer u = u_eff - du exp(-z/z_c) + gammadot_bulk z on the local bulk
// (gammadot_bulk = I(mu) sqrt(P)) through the walls' u_b and gammadot_b at z_b:
//   du exp(-z_b/z_c) = u_eff + gammadot_bulk z_b - u_b,   (du/z_c) exp(-z_b/z_c) = gammadot_b - gammadot_bulk.
// NaN where the lowest slab shears no faster than the bulk (no layer).
double decay_length(const WallCellRun& c, const MuIParameters& mu_I) {
  const double bulk = I_of_mu(c.mu, mu_I) * std::sqrt(c.P);
  const double excess = slip_per_sqrt_pressure(c, mu_I) * std::sqrt(c.P) + bulk * kLowestSlabCentre - c.u_b;
  return c.gammadot_b > bulk && excess > 0.0 ? excess / (c.gammadot_b - bulk) : std::nan("");
}

bool same(double a, double b) { return std::abs(a - b) < 1e-6; }

// beta of a node: the least-squares slope of ln v against ln P over its cells at the one mu where
// it has the widest pressure range (at least a factor 1.5); NaN where it has no such series.
double pressure_exponent(const Node& n, const CellMeasure& value) {
  double best = std::nan(""), range = std::log(1.5);
  for (const WallCellRun* a : n.cells) {
    double sx = 0, sy = 0, sxx = 0, sxy = 0, lo = 1e300, hi = -1e300;
    int k = 0;
    for (const WallCellRun* c : n.cells) {
      if (!same(c->mu, a->mu)) continue;
      const double v = value(*c);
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

// The cells of one kind of base as nodes of equal R_a (within 1e-3), in increasing R_a.
std::vector<Node> nodes_of(const std::vector<WallCellRun>& cells, BaseGeometry base) {
  std::vector<Node> nodes;
  for (const WallCellRun& c : cells) {
    if (c.base != base) continue;
    auto it = std::find_if(nodes.begin(), nodes.end(), [&](const Node& n) { return std::abs(n.R_a - c.R_a) < 1e-3; });
    if (it == nodes.end()) nodes.push_back({c.R_a, {&c}});
    else it->cells.push_back(&c);
  }
  std::sort(nodes.begin(), nodes.end(), [](const Node& a, const Node& b) { return a.R_a < b.R_a; });
  return nodes;
}

// beta at R_a from the lattices' pressure series: linear between the lattices that have one, held
// beyond them; 0 where none has.
double beta_at(const std::vector<Node>& lattices, double R_a, const CellMeasure& value) {
  std::vector<std::pair<double, double>> series;  // (R_a, beta)
  for (const Node& n : lattices) {
    const double b = pressure_exponent(n, value);
    if (std::isfinite(b)) series.emplace_back(n.R_a, b);
  }
  if (series.empty()) return 0.0;
  if (R_a <= series.front().first) return series.front().second;
  if (R_a >= series.back().first) return series.back().second;
  const auto hi = std::find_if(series.begin(), series.end(), [&](const auto& e) { return e.first > R_a; });
  const auto lo = hi - 1;
  const double w = (R_a - lo->first) / (hi->first - lo->first);
  return (1.0 - w) * lo->second + w * hi->second;
}

// Between two measured values, at the fraction w of the way: geometric (ln v linear), as every
// measured quantity here is positive and grows or falls roughly exponentially with the slope and
// the roughness: leaving out the middle slope (tan 25 deg) of the lattices measured at three, the
// geometric interpolation of the other two misses the cells' u_eff by -4 ... +23 %, the linear one
// by -3 ... +47 %; leaving out a lattice at tan 25 deg, by -16 ... +40 % against -16 ... +42 %,
// within 5 % on the slipping ones against 17-27 % (docs/local_model.md, "From the stored cells").
// Linear where a value is not positive.
double between(double a, double b, double w) {
  if (a > 0 && b > 0) return std::exp((1.0 - w) * std::log(a) + w * std::log(b));
  return (1.0 - w) * a + w * b;
}

// The value of one measured quantity at (R_a, mu, P_b) over the nodes of one kind of base
// (measured_wall.hpp), in the units the value function gives it; NaN, and why, where the cells
// do not reach. A node with its own pressure series has its own beta, the others the lattices'.
double interpolate(const std::vector<Node>& nodes, const std::vector<Node>& lattices, double R_a, double mu, double P_b,
                   double stiffness, const CellMeasure& value, std::string& why) {
  const double none = std::nan("");
  // v of one node at (mu, P_b): the cells at each mu corrected to P_b and averaged, between slopes
  auto node_value = [&](std::size_t i, double& v) -> bool {
    double beta = pressure_exponent(nodes[i], value);
    if (!std::isfinite(beta)) beta = beta_at(lattices, nodes[i].R_a, value);
    std::map<double, std::pair<double, int>> by_mu;
    for (const WallCellRun* c : nodes[i].cells) {
      auto it = std::find_if(by_mu.begin(), by_mu.end(), [&](const auto& e) { return same(e.first, c->mu); });
      const double corrected = value(*c) * std::pow((P_b / stiffness) / (c->P / c->stiffness), beta);
      if (it == by_mu.end()) by_mu[c->mu] = {corrected, 1};
      else it->second.first += corrected, ++it->second.second;
    }
    const double lo = by_mu.begin()->first, hi = by_mu.rbegin()->first;
    if (mu < lo - 1e-6 || mu > hi + 1e-6) {  // the case files give mu to 6 digits
      why = "mu = " + str(mu) + " is outside the slopes measured on the R_a = " + str(nodes[i].R_a) + " base (" +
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
    v = between(lower->second.first / lower->second.second, upper->second.first / upper->second.second, w);
    return true;
  };
  std::size_t j = 0;
  while (j + 1 < nodes.size() && nodes[j + 1].R_a < R_a - 1e-9) ++j;
  if (j + 1 < nodes.size() && std::abs(nodes[j + 1].R_a - R_a) < 1e-9) ++j;  // on a node
  double v = 0;
  if (std::abs(nodes[j].R_a - R_a) < 1e-9 || j + 1 == nodes.size()) {
    if (!node_value(j, v)) return none;
  } else {
    double va = 0, vb = 0;
    if (!node_value(j, va) || !node_value(j + 1, vb)) return none;
    v = between(va, vb, (R_a - nodes[j].R_a) / (nodes[j + 1].R_a - nodes[j].R_a));
  }
  return v;
}

const char* name_of(BaseGeometry b) {
  return b == BaseGeometry::flat ? "flat plane" : b == BaseGeometry::random ? "random base" : "lattice";
}

}  // namespace

double interpolate_cells(const CellMeasure& value, double R_a, double mu, double P_b, double stiffness,
                         const std::vector<WallCellRun>& cells, BaseGeometry base, std::string& why) {
  const double none = std::nan("");
  if (!(stiffness > 0)) {
    why = "the grains' stiffness is not known (the cells' slip depends on their softness P/E*)";
    return none;
  }
  const std::vector<Node> lattices = nodes_of(cells, BaseGeometry::lattice);
  const std::vector<Node> nodes = base == BaseGeometry::lattice ? lattices : nodes_of(cells, base);
  if (nodes.empty()) {
    why = std::string("no cell of a ") + name_of(base);
    return none;
  }
  // the flat plane is its one node; a random base's realisation may differ from the cells' by
  // kRandomBaseScatter in mean R_a
  const double tolerance = base == BaseGeometry::random ? kRandomBaseScatter : 1e-9;
  if (base == BaseGeometry::flat) R_a = nodes.front().R_a;
  if (R_a < nodes.front().R_a - tolerance || R_a > nodes.back().R_a + tolerance) {
    why = "R_a = " + str(R_a) + " is outside the measured " + name_of(base) + "s (" + str(nodes.front().R_a) + " to " +
          str(nodes.back().R_a) + ")";
    return none;
  }
  R_a = std::clamp(R_a, nodes.front().R_a, nodes.back().R_a);
  return interpolate(nodes, lattices, R_a, mu, P_b, stiffness, value, why);
}

MeasuredSlip measured_effective_slip(double R_a, double mu, double P_b, double stiffness, const MuIParameters& mu_I,
                                     const std::vector<WallCellRun>& cells, BaseGeometry base) {
  MeasuredSlip out;
  auto at = [&](double (*f)(const WallCellRun&, const MuIParameters&)) {
    return interpolate_cells([&](const WallCellRun& c) { return f(c, mu_I); }, R_a, mu, P_b, stiffness, cells, base,
                             out.why);
  };
  const double v_eff = at(slip_per_sqrt_pressure), v_b = at(wall_slip_per_sqrt_pressure);
  const double t_b = at(wall_temperature_per_pressure), z_c = at(decay_length);
  if (std::isfinite(v_eff) && std::isfinite(v_b) && std::isfinite(t_b) && t_b > 0.0) {
    out.u_eff = v_eff * std::sqrt(P_b);
    out.u_b = v_b * std::sqrt(P_b);
    out.T_b = t_b * P_b;
    out.z_c = z_c;  // NaN where a cell around the scene has no layer
    out.measured = true;
  }
  return out;
}

// Why the stored cells do not stand for this scene's grains and base (empty when they do): the
// measured wall is of one material.
std::string cells_material_mismatch(const ContinuumScene& s, const WallCellMaterial& m) {
  auto off = [](double a, double b) { return !(std::abs(a - b) <= 1e-6 * std::max(1.0, std::abs(b))); };
  std::string why;
  auto note = [&](bool differs, const std::string& what) {
    if (differs) why += (why.empty() ? "" : ", ") + what;
  };
  note(off(s.size_spread, m.size_spread), "size_spread " + str(s.size_spread) + " (cells " + str(m.size_spread) + ")");
  note(off(s.kinetic.e_n, m.e_n), "restitution " + str(s.kinetic.e_n) + " (cells " + str(m.e_n) + ")");
  note(off(s.kinetic.mu_p, m.mu_p), "friction " + str(s.kinetic.mu_p) + " (cells " + str(m.mu_p) + ")");
  note(off(s.e_n_base, m.e_n_base), "base restitution " + str(s.e_n_base) + " (cells " + str(m.e_n_base) + ")");
  note(off(s.mu_pw, m.mu_pw), "wall friction " + str(s.mu_pw) + " (cells " + str(m.mu_pw) + ")");
  if (s.base != BaseGeometry::flat)  // the plane has no spheres
    note(off(s.size_ratio, m.size_ratio), "size ratio " + str(s.size_ratio) + " (cells " + str(m.size_ratio) + ")");
  return why.empty() ? why : "the wall cells are of other grains or another base: " + why;
}

}  // namespace basalt::continuum
