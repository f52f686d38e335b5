// Closures of the depth-averaged solver tabulated from a steady column model: the depth
// averages of a profile and the sampling of each steady branch (shallow_closure.hpp;
// definitions, grid and accuracy in docs/shallow-closures.md, "Closures from the column").
#include "basalt/continuum/shallow_closure.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "basalt/continuum/column.hpp"       // ColumnSolveError
#include "basalt/continuum/local_model.hpp"  // NoSteadyFlow
#include "shallow_closure_internal.hpp"

namespace basalt::continuum::shallow {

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
  // Secant on h(M), started by the proportional step M h/h(M): the depth grows with the hold-up,
  // but near the steep end of a slipping branch only weakly (a fixed point of M h/h(M) would
  // crawl there).
  double M_prev = 0, h_prev = 0;
  for (int iteration = 0; iteration < 30; ++iteration) {
    ModelResult r = solve(scene);
    // 1e-5: the column's depth, read off its adaptive mesh, jumps by a few 1e-6 under changes
    // of the hold-up of 1e-9 near the steep end of its branch (the nonlocal model's is exact);
    // the table's depth grid is 20 % apart
    if (std::abs(r.summary.h - h) <= 1e-5 * h) return r;
    if (!(r.summary.h > 0)) break;
    const double M = scene.hold_up, slope = iteration > 0 ? (r.summary.h - h_prev) / (M - M_prev) : 0.0;
    double next = slope > 0 ? M + (h - r.summary.h) / slope : M * h / r.summary.h;
    if (!(next > 0.5 * M && next < 2.0 * M)) next = M * h / r.summary.h;  // a wild secant step
    M_prev = M, h_prev = r.summary.h;
    scene.hold_up = next;
  }
  throw std::runtime_error("solve_at_depth: no hold-up found that gives the depth h = " + num(h) + " at theta = " +
                           num(scene.theta_deg) + " deg, R_a = " + num(scene.R_a) + " (last tried: hold-up " +
                           num(M_prev) + ", depth " + num(h_prev) +
                           "); the model's depth may not be monotone in its hold-up there");
}

// ---- tabulation ---------------------------------------------------------------------------

namespace {

struct RowSampler {
  const TabulationGrid& g;
  const SteadySolve& solve;
  double R_a, h;

  // The steady flow at theta, or nothing. Solved once per theta: the edge bisections, the
  // Froude checks and the arc-length root-finds come back to slopes already solved (a solve is
  // deterministic, so the memo changes no number).
  std::optional<ModelResult> steady(double theta) const {
    if (const auto it = solved.find(theta); it != solved.end()) return it->second;
    std::optional<ModelResult> r;
    try {
      r = solve(theta, R_a, h);
    } catch (const NoSteadyFlow&) {
      r = std::nullopt;
    }
    solved.emplace(theta, r);
    return r;
  }
  mutable std::map<double, std::optional<ModelResult>> solved;
  double froude(const ModelResult& r, double theta) const {
    return depth_averages(r.profile, r.summary.h, theta).u_mean / std::sqrt(h * std::cos(theta * deg));
  }
  // The edge between a steady slope and one without steady flow, from the steady side. A
  // column solve that does not converge there counts as beyond the edge: at the jamming end of
  // the kinetic friction (21.16 deg) the column's steady state is reached ever more stiffly, and
  // the solver gives up before the NoSteadyFlow diagnosis (counted in edge_solve_failures).
  double edge(double ok, double fail) const {
    while (std::abs(ok - fail) > g.edge_tolerance_deg) {
      const double mid = 0.5 * (ok + fail);
      bool is_steady;
      try {
        is_steady = steady(mid).has_value();
      } catch (const ColumnSolveError&) {
        is_steady = false;
        ++edge_solve_failures;
      }
      (is_steady ? ok : fail) = mid;
    }
    return ok;
  }
  mutable int edge_solve_failures = 0;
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

ClosureTable tabulate_closures(const TabulationGrid& g, const SteadySolve& solve, unsigned threads) {
  check_grid(g);
  ClosureTable t;
  for (int k = 0; k < g.branch_nodes; ++k) t.s.push_back(static_cast<double>(k) / (g.branch_nodes - 1));
  // Every (R_a, h) is sampled on its own, so the rows are shared out to the threads and
  // collected in grid order: the table is the same for any thread count.
  struct Cell {
    std::optional<ClosureRow> row;
    std::string why;
    int edge_solve_failures = 0;
    std::exception_ptr error;
  };
  const std::size_t nh = g.h.size(), n = g.R_a.size() * nh;
  std::vector<Cell> cells(n);
  std::atomic<std::size_t> next{0};
  auto worker = [&] {
    for (std::size_t c = next++; c < n; c = next++) {
      try {
        RowSampler sampler{g, solve, g.R_a[c / nh], g.h[c % nh], {}};
        cells[c].row = sampler.sample(t.s, cells[c].why);
        cells[c].edge_solve_failures = sampler.edge_solve_failures;
      } catch (...) {
        cells[c].error = std::current_exception();
      }
    }
  };
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  threads = static_cast<unsigned>(std::min<std::size_t>(threads, std::max<std::size_t>(1, n)));
  std::vector<std::thread> pool;
  for (unsigned k = 1; k < threads; ++k) pool.emplace_back(worker);
  worker();
  for (auto& th : pool) th.join();
  std::string left_out;
  int edge_solve_failures = 0;
  for (std::size_t r = 0; r < g.R_a.size(); ++r) {
    ClosureBlock b;
    b.R_a = g.R_a[r];
    for (std::size_t i = 0; i < nh; ++i) {
      Cell& cell = cells[r * nh + i];
      if (cell.error) std::rethrow_exception(cell.error);  // the first in grid order, as one thread meets it
      if (cell.row)
        b.rows.push_back(std::move(*cell.row));
      else
        left_out.append(left_out.empty() ? "" : "; ")
            .append("R_a = " + short_num(b.R_a) + ", h = " + short_num(g.h[i]) + ": " + cell.why);
      edge_solve_failures += cell.edge_solve_failures;
    }
    if (b.rows.empty())
      throw std::runtime_error("closure tabulation: no steady branch at any depth on R_a = " + num(b.R_a));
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
                  {"left_out", left_out.empty() ? "none" : left_out},
                  {"edge_solve_failures", std::to_string(edge_solve_failures) +
                                              " (solves in the edge bisections that did not converge, taken as beyond the edge)"}};
  return t;
}

}  // namespace basalt::continuum::shallow
