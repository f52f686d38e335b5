// Closures of the depth-averaged solver tabulated from a steady column model
// (shallow_closure.hpp; definitions, grid and accuracy in docs/shallow.md, "Closures from the
// column").
#include "basalt/continuum/shallow_closure.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <sstream>

#include "basalt/continuum/local_model.hpp"  // NoSteadyFlow
#include "basalt/continuum/shallow_friction.hpp"

namespace basalt::continuum::shallow {

namespace {

constexpr double deg = std::numbers::pi / 180.0;

std::string num(double x) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}

std::string short_num(double x) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.6g", x);
  return buf;
}

std::string list(const std::vector<double>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.6g", v[i]);
    if (i) s += ", ";
    s += buf;
  }
  return s + "]";
}

// ---- monotone cubic Hermite ----------------------------------------------------------------

// Node slopes of the shape-preserving piecewise-cubic Hermite interpolant (Fritsch & Carlson
// 1980, in the weighted-harmonic form of Fritsch & Butland 1984, as MATLAB's pchip): monotone
// data give a monotone interpolant, and a local extremum of the data gets a zero slope.
std::vector<double> pchip_slopes(const std::vector<double>& x, const std::vector<double>& y) {
  const std::size_t n = x.size();
  std::vector<double> m(n, 0.0);
  if (n < 2) return m;
  std::vector<double> h(n - 1), d(n - 1);
  for (std::size_t k = 0; k + 1 < n; ++k) {
    h[k] = x[k + 1] - x[k];
    d[k] = (y[k + 1] - y[k]) / h[k];
  }
  if (n == 2) return {d[0], d[0]};
  for (std::size_t k = 1; k + 1 < n; ++k) {
    if (d[k - 1] * d[k] <= 0.0) continue;
    const double w1 = 2.0 * h[k] + h[k - 1], w2 = h[k] + 2.0 * h[k - 1];
    m[k] = (w1 + w2) / (w1 / d[k - 1] + w2 / d[k]);
  }
  // One-sided three-point ends, kept shape-preserving.
  auto end = [](double h0, double h1, double d0, double d1) {
    double s = ((2.0 * h0 + h1) * d0 - h0 * d1) / (h0 + h1);
    if (s * d0 <= 0.0) return 0.0;
    if (d0 * d1 <= 0.0 && std::abs(s) > 3.0 * std::abs(d0)) return 3.0 * d0;
    return s;
  };
  m[0] = end(h[0], h[1], d[0], d[1]);
  m[n - 1] = end(h[n - 2], h[n - 3], d[n - 2], d[n - 3]);
  return m;
}

struct Hermite {  // the cubic Hermite basis on [0, 1]
  double h00, h10, h01, h11;
  explicit Hermite(double t) {
    const double t2 = t * t, t3 = t2 * t;
    h00 = 2 * t3 - 3 * t2 + 1;
    h10 = t3 - 2 * t2 + t;
    h01 = -2 * t3 + 3 * t2;
    h11 = t3 - t2;
  }
};

// The cubic through (0, v0), (1, v1) with slopes d0, d1 per unit of u, and its derivative.
double cubic(double u, double v0, double v1, double d0, double d1) {
  const Hermite H(u);
  return H.h00 * v0 + H.h01 * v1 + H.h10 * d0 + H.h11 * d1;
}
double cubic_derivative(double u, double v0, double v1, double d0, double d1) {
  const double u2 = u * u;
  return (6 * u2 - 6 * u) * (v0 - v1) + (3 * u2 - 4 * u + 1) * d0 + (3 * u2 - 2 * u) * d1;
}

// The interval k of a sorted grid holding x (clamped to the first and last).
std::size_t interval(const std::vector<double>& grid, double x) {
  if (x <= grid.front()) return 0;
  if (x >= grid.back()) return grid.size() - 2;
  return static_cast<std::size_t>(std::upper_bound(grid.begin(), grid.end(), x) - grid.begin()) - 1;
}

[[noreturn]] void bad_table(const std::string& what) {
  throw std::invalid_argument("closure table: " + what);
}

}  // namespace

// ---- depth averages -----------------------------------------------------------------------

DepthAverages depth_averages(const Profile& p, double h, double theta_deg) {
  if (p.size() < 2) throw std::invalid_argument("depth_averages: the profile needs two points");
  double m = 0, mu = 0, muu = 0, pz = 0;  // int phi, int phi u, int phi u^2, int P
  for (std::size_t i = 1; i < p.size(); ++i) {
    const double dz = 0.5 * (p.z[i] - p.z[i - 1]);
    m += dz * (p.phi[i] + p.phi[i - 1]);
    mu += dz * (p.phi[i] * p.u[i] + p.phi[i - 1] * p.u[i - 1]);
    muu += dz * (p.phi[i] * p.u[i] * p.u[i] + p.phi[i - 1] * p.u[i - 1] * p.u[i - 1]);
    pz += dz * (p.P[i] + p.P[i - 1]);
  }
  if (!(m > 0 && mu > 0 && h > 0))
    throw std::invalid_argument("depth_averages: no mass or no motion in the profile");
  DepthAverages a;
  a.h = h;
  a.u_mean = mu / m;
  a.alpha = muu * m / (mu * mu);
  const double phibar = m / h;
  a.K = pz / (std::cos(theta_deg * deg) * phibar * 0.5 * h * h);
  return a;
}

std::vector<double> geometric_grid(double lo, double hi, int n) {
  if (!(n >= 2 && lo > 0 && hi > lo && std::isfinite(hi)))
    throw std::invalid_argument("geometric_grid: need n >= 2 and 0 < lo < hi");
  std::vector<double> v(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) v[i] = lo * std::pow(hi / lo, static_cast<double>(i) / (n - 1));
  v.front() = lo;
  v.back() = hi;
  return v;
}

ModelResult solve_at_depth(const std::function<ModelResult(const ContinuumScene&)>& solve,
                           ContinuumScene scene, double h, const MuIParameters& mu_I,
                           const PhiIParameters& phi_I) {
  const double mu = std::tan(scene.theta_deg * deg);
  // Outside (mu_s, mu_inf) the model refuses whatever the hold-up; phi_c is then as good a guess.
  const double phi = (mu > mu_I.mu_s && mu < mu_I.mu_inf) ? phi_of_I_linear(I_of_mu(mu, mu_I), phi_I)
                                                           : phi_I.phi_c;
  scene.hold_up = h * phi;
  for (int iteration = 0; iteration < 20; ++iteration) {
    ModelResult r = solve(scene);
    if (std::abs(r.summary.h - h) <= 1e-12 * h) return r;
    if (!(r.summary.h > 0)) break;
    scene.hold_up *= h / r.summary.h;
  }
  throw std::runtime_error("solve_at_depth: the model's depth does not converge to h = " + num(h));
}

// ---- tabulation ---------------------------------------------------------------------------

namespace {

struct RowSampler {
  const TabulationGrid& g;
  const SteadySolve& solve;
  double R_a, h;

  std::optional<ModelResult> steady(double theta) const {
    try {
      return solve(theta, R_a, h);
    } catch (const NoSteadyFlow&) {
      return std::nullopt;
    }
  }
  double froude(const ModelResult& r, double theta) const {
    return depth_averages(r.profile, r.summary.h, theta).u_mean / std::sqrt(h * std::cos(theta * deg));
  }
  // The edge between a steady slope and one without steady flow, from the steady side.
  double edge(double ok, double fail) const {
    while (std::abs(ok - fail) > g.edge_tolerance_deg) {
      const double mid = 0.5 * (ok + fail);
      (steady(mid) ? ok : fail) = mid;
    }
    return ok;
  }
  // The row, or nothing (and why) where this depth has no usable steady branch.
  std::optional<ClosureRow> sample(const std::vector<double>& s, std::string& why) const {
    const int n_scan = static_cast<int>(std::ceil((g.theta_max_deg - g.theta_min_deg) / g.scan_step_deg));
    auto scan_theta = [&](int i) {
      return g.theta_min_deg + (g.theta_max_deg - g.theta_min_deg) * i / n_scan;
    };
    int first = -1, last = -1;
    for (int i = 0; i <= n_scan; ++i) {
      const bool ok = steady(scan_theta(i)).has_value();
      if (ok && first < 0) first = i;
      if (ok) last = i;
      if (!ok && first >= 0) break;  // the first contiguous branch
    }
    if (first < 0) {
      why = "no steady flow in the window";
      return std::nullopt;
    }
    const double lo = first == 0 ? scan_theta(0) : edge(scan_theta(first), scan_theta(first - 1));
    double hi = last == n_scan ? scan_theta(n_scan) : edge(scan_theta(last), scan_theta(last + 1));
    if (froude(*steady(lo), lo) >= g.froude_max) {
      why = "the slowest steady flow is faster than froude_max";
      return std::nullopt;
    }
    if (froude(*steady(hi), hi) > g.froude_max) {  // cut the top at Fr = froude_max
      double below = lo, above = hi;
      while (above - below > g.edge_tolerance_deg) {
        const double mid = 0.5 * (below + above);
        (froude(*steady(mid), mid) <= g.froude_max ? below : above) = mid;
      }
      hi = below;
    }
    if (!(hi > lo)) {
      why = "the branch is narrower than the edge tolerance";
      return std::nullopt;
    }
    // The nodes are equally spaced in the normalised L1 arc length of the branch,
    //   s = ((theta - theta_lo)/(theta_hi - theta_lo) + (u - u_lo)/(u_hi - u_lo))/2,
    // so that they follow u where it grows fast (towards the slip law's divergence) and theta
    // where u grows slowly; u(theta) increases, so s does.
    auto u_at = [&](double theta) {
      const auto r = steady(theta);
      if (!r)
        throw std::runtime_error("closure tabulation: no steady flow at theta = " + num(theta) +
                                 " deg inside the branch [" + num(lo) + ", " + num(hi) + "] of R_a = " +
                                 num(R_a) + ", h = " + num(h) + " (a gap narrower than scan_step_deg)");
      return depth_averages(r->profile, r->summary.h, theta).u_mean;
    };
    const double u_lo = u_at(lo), u_hi = u_at(hi);
    auto arc = [&](double theta) { return 0.5 * ((theta - lo) / (hi - lo) + (u_at(theta) - u_lo) / (u_hi - u_lo)); };
    ClosureRow row;
    row.h = h;
    double previous = lo;
    for (std::size_t k = 0; k < s.size(); ++k) {
      double theta = k == 0 ? lo : hi;
      if (k > 0 && k + 1 < s.size()) {  // Illinois (regula falsi) on arc(theta) = s_k
        double a = previous, b = hi, fa = arc(a) - s[k], fb = arc(b) - s[k];
        int side = 0;
        for (int it = 0; it < 100 && b - a > 1e-12; ++it) {
          theta = (a * fb - b * fa) / (fb - fa);
          const double f = arc(theta) - s[k];
          if (std::abs(f) < 1e-13) break;
          if (f * fb > 0) {
            b = theta, fb = f;
            if (side == -1) fa *= 0.5;
            side = -1;
          } else {
            a = theta, fa = f;
            if (side == 1) fb *= 0.5;
            side = 1;
          }
        }
      }
      previous = theta;
      const auto r = steady(theta);
      const DepthAverages a = depth_averages(r->profile, r->summary.h, theta);
      row.theta_deg.push_back(theta);
      row.u_mean.push_back(a.u_mean);
      row.u_b.push_back(r->summary.u_b);
      row.u_s.push_back(r->summary.u_s);
      row.alpha.push_back(a.alpha);
      row.K.push_back(a.K);
      if (k > 0 && !(row.u_mean[k] > row.u_mean[k - 1]))
        throw std::runtime_error("closure tabulation: u_mean does not increase with theta at R_a = " +
                                 num(R_a) + ", h = " + num(h) + ", theta = " + num(theta) +
                                 " deg: mu_b(u_mean) would not be a function");
    }
    return row;
  }
};

void check_grid(const TabulationGrid& g) {
  auto increasing = [](const std::vector<double>& v) {
    for (std::size_t i = 1; i < v.size(); ++i)
      if (!(v[i] > v[i - 1])) return false;
    return !v.empty();
  };
  if (!increasing(g.R_a) || !(g.R_a.front() >= 0 && g.R_a.back() <= 1))
    throw std::invalid_argument("closure grid: R_a must be increasing values in [0, 1]");
  if (!increasing(g.h) || !(g.h.front() > 0) || !std::isfinite(g.h.back()))
    throw std::invalid_argument("closure grid: h must be increasing values > 0");
  if (!(g.branch_nodes >= 4 && g.branch_nodes <= 1000))
    throw std::invalid_argument("closure grid: branch_nodes must lie in [4, 1000]");
  if (!(g.theta_min_deg > 0 && g.theta_max_deg > g.theta_min_deg && g.theta_max_deg < 90))
    throw std::invalid_argument("closure grid: need 0 < theta_min_deg < theta_max_deg < 90");
  if (!(g.scan_step_deg > 0 && g.edge_tolerance_deg > 0 && g.edge_tolerance_deg < g.scan_step_deg))
    throw std::invalid_argument("closure grid: need 0 < edge_tolerance_deg < scan_step_deg");
  if (!(g.froude_max > 0 && std::isfinite(g.froude_max)))
    throw std::invalid_argument("closure grid: froude_max must be a finite number > 0");
}

}  // namespace

ClosureTable tabulate_closures(const TabulationGrid& g, const SteadySolve& solve) {
  check_grid(g);
  ClosureTable t;
  for (int k = 0; k < g.branch_nodes; ++k) t.s.push_back(static_cast<double>(k) / (g.branch_nodes - 1));
  std::string left_out;
  for (double R_a : g.R_a) {
    ClosureBlock b;
    b.R_a = R_a;
    for (double h : g.h) {
      std::string why;
      if (auto row = RowSampler{g, solve, R_a, h}.sample(t.s, why))
        b.rows.push_back(std::move(*row));
      else
        left_out.append(left_out.empty() ? "" : "; ").append("R_a = " + short_num(R_a) + ", h = " + short_num(h) + ": " + why);
    }
    if (b.rows.empty())
      throw std::runtime_error("closure tabulation: no steady branch at any depth on R_a = " + num(R_a));
    t.blocks.push_back(std::move(b));
  }
  t.provenance = {{"grid_R_a", list(g.R_a)},
                  {"grid_h_over_d", list(g.h)},
                  {"branch_nodes", std::to_string(g.branch_nodes) +
                                       " along each branch, equally spaced in s = ((theta - theta_stop)/(theta_top - "
                                       "theta_stop) + (u_mean - u_stop)/(u_top - u_stop))/2"},
                  {"theta_window_deg", "[" + short_num(g.theta_min_deg) + ", " + short_num(g.theta_max_deg) +
                                           "], scanned every " + short_num(g.scan_step_deg)},
                  {"edge_tolerance_deg", short_num(g.edge_tolerance_deg)},
                  {"froude_max", short_num(g.froude_max)},
                  {"left_out", left_out.empty() ? "none" : left_out}};
  return t;
}

// ---- the file -----------------------------------------------------------------------------

namespace {
constexpr const char* kHeader = "R_a,h_over_d,s,theta_deg,u_mean,u_b,u_s,alpha,K";
constexpr const char* kColumns[] = {"R_a", "h_over_d", "s", "theta_deg", "u_mean", "u_b", "u_s", "alpha", "K"};
}  // namespace

std::string closure_table_csv(const ClosureTable& t) {
  std::string out;
  for (const auto& [key, value] : t.provenance) {
    std::string v = value;
    std::replace(v.begin(), v.end(), '\n', ' ');
    out.append("# ").append(key).append(": ").append(v).append("\n");
  }
  out += std::string(kHeader) + "\n";
  for (const ClosureBlock& b : t.blocks)
    for (const ClosureRow& r : b.rows)
      for (std::size_t k = 0; k < t.s.size(); ++k) {
        const double v[] = {b.R_a, r.h, t.s[k], r.theta_deg[k], r.u_mean[k], r.u_b[k], r.u_s[k], r.alpha[k], r.K[k]};
        for (std::size_t c = 0; c < 9; ++c) {
          if (!std::isfinite(v[c]))  // never write a NaN: a table with one is a failed tabulation
            throw std::runtime_error(std::string("closure table: ") + kColumns[c] + " is not finite at R_a = " +
                                     num(b.R_a) + ", h = " + num(r.h));
          if (c) out += ',';  // (appended apart: "," + num() trips GCC 12's -Wrestrict)
          out += num(v[c]);
        }
        out += "\n";
      }
  return out;
}

ClosureTable parse_closure_table(std::string_view text, const std::string& source) {
  ClosureTable t;
  std::istringstream in{std::string(text)};
  std::string line;
  int line_no = 0;
  bool header = false;
  std::size_t k = 0;  // the node of the current row
  auto fail = [&](const std::string& column, const std::string& value, const std::string& problem) {
    throw ClosureTableError(source + ":" + std::to_string(line_no) + ": " + column +
                            (value.empty() ? "" : " = " + value) + ": " + problem);
  };
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    if (line[0] == '#') {
      const auto colon = line.find(": ");
      if (!header && colon != std::string::npos && line.size() > 2)
        t.provenance.emplace_back(line.substr(2, colon - 2), line.substr(colon + 2));
      continue;
    }
    if (!header) {
      if (line != kHeader) fail("header", line, std::string("must be ") + kHeader);
      header = true;
      continue;
    }
    std::vector<std::string> cells;
    for (std::size_t pos = 0;;) {
      const std::size_t comma = line.find(',', pos);
      cells.push_back(line.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos));
      if (comma == std::string::npos) break;
      pos = comma + 1;
    }
    if (cells.size() != 9)
      fail("line", "", "has " + std::to_string(cells.size()) + " columns, needs 9 (" + std::string(kHeader) + ")");
    double v[9];
    for (std::size_t c = 0; c < 9; ++c) {
      const std::string& cell = cells[c];
      char* end = nullptr;
      v[c] = std::strtod(cell.c_str(), &end);
      if (cell.empty() || end != cell.c_str() + cell.size()) fail(kColumns[c], cell, "must be a number");
      if (!std::isfinite(v[c])) fail(kColumns[c], cell, "must be a finite number");
    }
    const double R_a = v[0], h = v[1], s = v[2];
    const bool new_block = t.blocks.empty() || R_a != t.blocks.back().R_a;
    const bool new_row = new_block || h != t.blocks.back().rows.back().h;
    if (new_row) {
      if (!t.blocks.empty() && k != t.s.size())
        fail("s", num(s), "the previous row (R_a, h) ends before s = 1: every row has the nodes of the first");
      k = 0;
      if (new_block) {
        if (!(R_a >= 0 && R_a <= 1)) fail("R_a", num(R_a), "must lie in [0, 1]");
        if (!t.blocks.empty() && !(R_a > t.blocks.back().R_a))
          fail("R_a", num(R_a), "blocks must come in increasing R_a");
        t.blocks.push_back({R_a, {}});
      } else if (!(h > t.blocks.back().rows.back().h)) {
        fail("h_over_d", num(h), "rows of a block must come in increasing h");
      }
      if (!(h > 0)) fail("h_over_d", num(h), "must be > 0");
      t.blocks.back().rows.push_back({h, {}, {}, {}, {}, {}, {}});
    }
    if (t.blocks.size() == 1 && t.blocks[0].rows.size() == 1) {  // the first row defines s
      if (!(t.s.empty() ? s == 0 : s > t.s.back()) || s > 1)
        fail("s", num(s), "the first row's s must increase from 0 to 1");
      t.s.push_back(s);
    } else if (k >= t.s.size() || s != t.s[k]) {
      fail("s", num(s), "every row must have the s nodes of the first row (" + list(t.s) + ")");
    }
    ClosureRow& r = t.blocks.back().rows.back();
    if (!r.theta_deg.empty() && !(v[3] > r.theta_deg.back())) fail("theta_deg", num(v[3]), "must increase along a row");
    if (!r.u_mean.empty() && !(v[4] > r.u_mean.back()))
      fail("u_mean", num(v[4]), "must increase along a row (mu_b(u_mean) is a function)");
    if (!(v[3] > 0 && v[3] < 90)) fail("theta_deg", num(v[3]), "must lie in (0, 90)");
    if (!(v[4] >= 0)) fail("u_mean", num(v[4]), "must be >= 0");
    if (!(v[7] >= 1 - 1e-9 && v[7] <= 2)) fail("alpha", num(v[7]), "must lie in [1, 2] (<u^2>/u_mean^2)");
    if (!(v[8] > 0)) fail("K", num(v[8]), "must be > 0");
    r.theta_deg.push_back(v[3]);
    r.u_mean.push_back(v[4]);
    r.u_b.push_back(v[5]);
    r.u_s.push_back(v[6]);
    r.alpha.push_back(v[7]);
    r.K.push_back(v[8]);
    ++k;
  }
  if (!header) fail("header", "", std::string("missing: the file has no line ") + kHeader);
  if (t.blocks.empty()) fail("rows", "", "the table has no rows");
  if (t.s.size() < 2 || t.s.back() != 1) fail("s", "", "the rows must run from s = 0 to s = 1");
  if (k != t.s.size()) fail("s", "", "the last row ends before s = 1");
  return t;
}

// ---- interpolation ------------------------------------------------------------------------

ClosureInterpolant::ClosureInterpolant(ClosureTable table) : table_(std::move(table)) {
  const auto& s = table_.s;
  if (s.size() < 2 || s.front() != 0 || s.back() != 1) bad_table("s must run from 0 to 1 in >= 2 nodes");
  for (std::size_t k = 1; k < s.size(); ++k)
    if (!(s[k] > s[k - 1])) bad_table("s must increase");
  if (table_.blocks.empty()) bad_table("no blocks");
  for (std::size_t i = 0; i < table_.blocks.size(); ++i) {
    const ClosureBlock& cb = table_.blocks[i];
    if (i > 0 && !(cb.R_a > table_.blocks[i - 1].R_a)) bad_table("blocks must come in increasing R_a");
    if (cb.rows.empty()) bad_table("a block without rows");
    Block b;
    for (std::size_t j = 0; j < cb.rows.size(); ++j) {
      const ClosureRow& r = cb.rows[j];
      if (!(r.h > 0) || (j > 0 && !(r.h > cb.rows[j - 1].h))) bad_table("rows must come in increasing h > 0");
      const std::vector<double>* f[kFields] = {&r.theta_deg, &r.u_mean, &r.u_b, &r.u_s, &r.alpha, &r.K};
      for (int q = 0; q < kFields; ++q) {
        if (f[q]->size() != s.size()) bad_table("a row without one value per s node");
        for (double v : *f[q])
          if (!std::isfinite(v)) bad_table("a value that is not finite");
        b.field[q].f.push_back(*f[q]);
      }
      for (std::size_t k = 1; k < s.size(); ++k)
        if (!(r.theta_deg[k] > r.theta_deg[k - 1] && r.u_mean[k] > r.u_mean[k - 1]))
          bad_table("theta and u_mean must increase along each row");
      b.x.push_back(std::log(r.h));
    }
    const std::size_t J = b.x.size();
    for (Nodes& n : b.field) {
      n.fs.resize(J);
      n.fx.assign(J, std::vector<double>(s.size(), 0.0));
      n.fxs.resize(J);
      for (std::size_t j = 0; j < J; ++j) n.fs[j] = pchip_slopes(s, n.f[j]);
      for (std::size_t k = 0; k < s.size(); ++k) {
        std::vector<double> column(J);
        for (std::size_t j = 0; j < J; ++j) column[j] = n.f[j][k];
        const std::vector<double> m = pchip_slopes(b.x, column);
        for (std::size_t j = 0; j < J; ++j) n.fx[j][k] = m[j];
      }
      for (std::size_t j = 0; j < J; ++j) n.fxs[j] = pchip_slopes(s, n.fx[j]);
    }
    blocks_.push_back(std::move(b));
  }
}

double ClosureInterpolant::h_min(std::size_t block) const { return table_.blocks.at(block).rows.front().h; }
double ClosureInterpolant::h_max(std::size_t block) const { return table_.blocks.at(block).rows.back().h; }

ClosureInterpolant::RowPosition ClosureInterpolant::locate(const Block& b, double h) const {
  if (b.x.size() == 1) return {0, 0, 0.0, 0.0};
  const double x = std::log(std::max(h, 1e-300));
  const std::size_t j = interval(b.x, x);
  const double dx = b.x[j + 1] - b.x[j];
  return {j, j + 1, std::clamp((x - b.x[j]) / dx, 0.0, 1.0), dx};
}

std::pair<double, double> ClosureInterpolant::at_node(const Nodes& n, const RowPosition& r, std::size_t k) const {
  if (r.j == r.j1) return {n.f[r.j][k], n.fs[r.j][k]};
  const Hermite H(r.t);
  return {H.h00 * n.f[r.j][k] + H.h01 * n.f[r.j1][k] + r.dx * (H.h10 * n.fx[r.j][k] + H.h11 * n.fx[r.j1][k]),
          H.h00 * n.fs[r.j][k] + H.h01 * n.fs[r.j1][k] + r.dx * (H.h10 * n.fxs[r.j][k] + H.h11 * n.fxs[r.j1][k])};
}

double ClosureInterpolant::value(const Block& b, Field f, const RowPosition& r, double s) const {
  const auto& grid = table_.s;
  const std::size_t k = interval(grid, s);
  const double ds = grid[k + 1] - grid[k];
  const auto [v0, d0] = at_node(b.field[f], r, k);
  const auto [v1, d1] = at_node(b.field[f], r, k + 1);
  const double u = std::clamp((s - grid[k]) / ds, 0.0, 1.0);
  return cubic(u, v0, v1, d0 * ds, d1 * ds);
}

std::optional<double> ClosureInterpolant::solve_s(const Block& b, Field f, const RowPosition& r,
                                                  double target) const {
  const auto& grid = table_.s;
  const std::size_t n = grid.size();
  if (target < at_node(b.field[f], r, 0).first || target > at_node(b.field[f], r, n - 1).first)
    return std::nullopt;
  // The last node not above the target (the field increases along s at the nodes).
  std::size_t lo = 0, hi = n - 1;
  while (hi - lo > 1) {
    const std::size_t mid = (lo + hi) / 2;
    (at_node(b.field[f], r, mid).first <= target ? lo : hi) = mid;
  }
  const double ds = grid[hi] - grid[lo];
  const auto [v0, d0] = at_node(b.field[f], r, lo);
  const auto [v1, d1] = at_node(b.field[f], r, hi);
  if (target == v0) return grid[lo];
  if (target == v1) return grid[hi];
  // Newton on the cubic, kept inside the bracket [a, c] where it changes sign (bisection
  // where a Newton step would leave it).
  double a = 0, c = 1, u = (target - v0) / (v1 - v0);
  for (int it = 0; it < 100; ++it) {
    const double g = cubic(u, v0, v1, d0 * ds, d1 * ds) - target;
    if (g == 0) break;
    (g < 0 ? a : c) = u;
    const double dg = cubic_derivative(u, v0, v1, d0 * ds, d1 * ds);
    double next = dg > 0 ? u - g / dg : 0.5 * (a + c);
    if (!(next > a && next < c)) next = 0.5 * (a + c);
    if (std::abs(next - u) <= 1e-15) {
      u = next;
      break;
    }
    u = next;
  }
  return grid[lo] + u * ds;
}

double ClosureInterpolant::theta_stop_deg(std::size_t block, double h) const {
  const Block& b = blocks_.at(block);
  return at_node(b.field[kTheta], locate(b, h), 0).first;
}

double ClosureInterpolant::theta_top_deg(std::size_t block, double h) const {
  const Block& b = blocks_.at(block);
  return at_node(b.field[kTheta], locate(b, h), table_.s.size() - 1).first;
}

std::optional<SteadyFlow> ClosureInterpolant::steady_flow(std::size_t block, double h, double theta_deg) const {
  const Block& b = blocks_.at(block);
  const RowPosition r = locate(b, h);
  const auto s = solve_s(b, kTheta, r, theta_deg);
  if (!s) return std::nullopt;
  return SteadyFlow{value(b, kTheta, r, *s), value(b, kU, r, *s),     value(b, kUb, r, *s),
                    value(b, kUs, r, *s),    value(b, kAlpha, r, *s), value(b, kK, r, *s)};
}

double ClosureInterpolant::tan_theta_of_speed(std::size_t block, double h, double u) const {
  const Block& b = blocks_.at(block);
  const RowPosition r = locate(b, h);
  const std::size_t n = table_.s.size();
  if (u <= at_node(b.field[kU], r, 0).first) return std::tan(at_node(b.field[kTheta], r, 0).first * deg);
  if (u >= at_node(b.field[kU], r, n - 1).first) return std::tan(at_node(b.field[kTheta], r, n - 1).first * deg);
  return std::tan(value(b, kTheta, r, *solve_s(b, kU, r, u)) * deg);
}

std::optional<double> ClosureInterpolant::h_stop(std::size_t block, double theta_deg) const {
  // theta_stop(h) decreases with h: bisection in log h between the first and the last row.
  double lo = h_min(block), hi = h_max(block);
  if (theta_deg > theta_stop_deg(block, lo) || theta_deg < theta_stop_deg(block, hi)) return std::nullopt;
  for (int it = 0; it < 200 && hi - lo > 1e-13 * hi; ++it) {
    const double mid = std::sqrt(lo * hi);
    (theta_stop_deg(block, mid) > theta_deg ? lo : hi) = mid;
  }
  return std::sqrt(lo * hi);
}

ClosureInterpolant::Bracket ClosureInterpolant::bracket(double R_a) const {
  const auto& bl = table_.blocks;
  constexpr double same = 1e-12;  // an R_a written with fewer digits than the table's
  if (!(R_a >= bl.front().R_a - same && R_a <= bl.back().R_a + same))
    throw std::invalid_argument("R_a = " + num(R_a) + " is outside the table's R_a [" + num(bl.front().R_a) +
                                ", " + num(bl.back().R_a) + "]");
  for (std::size_t i = 0; i < bl.size(); ++i)
    if (std::abs(R_a - bl[i].R_a) <= same) return {i, i, 0.0};
  std::size_t hi = 1;
  while (bl[hi].R_a < R_a) ++hi;
  return {hi - 1, hi, (R_a - bl[hi - 1].R_a) / (bl[hi].R_a - bl[hi - 1].R_a)};
}

// ---- the friction alternative (shallow_friction.hpp) -----------------------------------------

TabulatedFriction tabulated_friction(std::shared_ptr<const ClosureInterpolant> table, double R_a,
                                     double theta_deg) {
  if (!table) throw std::invalid_argument("tabulated friction: no table");
  if (!(std::abs(theta_deg) < 90)) throw std::invalid_argument("tabulated friction: theta_deg must lie in (-90, 90)");
  const auto br = table->bracket(R_a);
  TabulatedFriction f;
  f.table = std::move(table);
  f.R_a = R_a;
  f.lo = br.lo;
  f.hi = br.hi;
  f.w = br.w;
  f.cos_theta = std::cos(theta_deg * deg);
  return f;
}

// Linear in R_a between the bracketing tables: the model's own R_a dependence has a kink at
// the critical roughness R_c (the slip indicator (1 - R_a/R_c)_+), which a smooth interpolant
// across the tabulated roughnesses would round off on both sides.
double TabulatedFriction::mu_b(double h, double froude) const {
  const double u = froude * std::sqrt(h * cos_theta);
  const double lo_mu = table->tan_theta_of_speed(lo, h, u);
  if (w == 0.0) return lo_mu;
  return (1.0 - w) * lo_mu + w * table->tan_theta_of_speed(hi, h, u);
}

}  // namespace basalt::continuum::shallow
