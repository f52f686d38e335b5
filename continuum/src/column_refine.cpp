#include "column_refine.hpp"

#include <algorithm>
#include <cmath>

namespace basalt::continuum::column {

bool interval_errors(const ColumnProblem& col, std::vector<double>& e) {
  const std::size_t N = col.nodes();
  const std::vector<double>& m = col.domain.m();
  const std::vector<double>& lnm = col.domain.lnm();
  const std::vector<double>& sy = col.domain.source_lnT();
  const std::vector<double>& sQ = col.domain.source_Q();
  const double* u = col.state();
  std::vector<double> Fy(N), Fq(N), Fu(N);
  NodeFields nf{};
  double u_scale = 1.0;
  for (std::size_t j = 0; j < N; ++j) {
    if (!col.domain.node(u, j, nf)) return false;
    Fy[j] = nf.a * u[2 * j + 1] + sy[j];
    Fq[j] = (nf.FQ + sQ[j]) / col.ph.Q_ref;
    Fu[j] = m[j] * nf.gamma / nf.phi;
    u_scale = std::max(u_scale, std::abs(Fu[j]));
  }
  auto d2 = [](const std::vector<double>& xs, const std::vector<double>& f, std::size_t j) {
    const double h0 = xs[j] - xs[j - 1], h1 = xs[j + 1] - xs[j];
    return 2.0 * ((f[j + 1] - f[j]) / h1 - (f[j] - f[j - 1]) / h0) / (h0 + h1);
  };
  e.assign(N - 1, 0.0);
  for (std::size_t j = 1; j + 1 < N; ++j) {
    const double cy = std::abs(d2(m, Fy, j)), cq = std::abs(d2(m, Fq, j));
    const double cu = std::abs(d2(lnm, Fu, j)) / u_scale;
    for (std::size_t i : {j - 1, j}) {
      const double h = m[i + 1] - m[i], hl = lnm[i + 1] - lnm[i];
      const double err = std::max({h * h * h * cy, h * h * h * cq, hl * hl * hl * cu}) / 12.0;
      e[i] = std::max(e[i], err);
    }
  }
  return true;
}

std::optional<MeshState> refined_mesh(const ColumnProblem& col) {
  const ColumnOptions& opt = col.opt;
  const std::size_t N = col.nodes();
  if (N >= opt.max_nodes) return std::nullopt;
  const std::vector<double>& m = col.domain.m();
  const std::vector<double>& lnm = col.domain.lnm();
  const std::vector<double>& zeta = col.domain.zeta();
  const double* u = col.state();
  std::vector<double> e;
  if (!interval_errors(col, e)) return std::nullopt;
  // The local error scales like h^3, so k = ceil((e/tol)^{1/3}) pieces bring an interval
  // under tolerance in one pass (capped at 8).
  std::vector<int> split(N - 1, 1);
  std::size_t count = 0;
  for (std::size_t i = 0; i + 1 < N; ++i)
    if (e[i] > opt.refine_tolerance) {
      split[i] = std::min(8, static_cast<int>(std::ceil(std::cbrt(e[i] / opt.refine_tolerance))));
      count += static_cast<std::size_t>(split[i] - 1);
    }
  // Neighbouring intervals stay within a factor 2.5 (smooth grading), both ways.
  for (std::size_t i = 0; i + 2 < N; ++i) {
    const double h0 = (m[i + 1] - m[i]) / split[i], h1 = (m[i + 2] - m[i + 1]) / split[i + 1];
    if (h1 > 2.5 * h0) {
      const int k = static_cast<int>(std::ceil(h1 / (2.5 * h0) * split[i + 1]));
      count += static_cast<std::size_t>(k - split[i + 1]);
      split[i + 1] = k;
    }
  }
  for (std::size_t i = N - 1; i-- > 1;) {
    const double h0 = (m[i] - m[i - 1]) / split[i - 1], h1 = (m[i + 1] - m[i]) / split[i];
    if (h0 > 2.5 * h1) {
      const int k = static_cast<int>(std::ceil(h0 / (2.5 * h1) * split[i - 1]));
      count += static_cast<std::size_t>(k - split[i - 1]);
      split[i - 1] = k;
    }
  }
  if (count == 0) return std::nullopt;
  if (N + count > opt.max_nodes) return std::nullopt;
  MeshState next;
  for (std::size_t j = 0; j < N; ++j) {
    next.m.push_back(m[j]);
    next.lnT.push_back(u[2 * j]);
    next.Q.push_back(u[2 * j + 1]);
    next.zeta.push_back(zeta[j]);
    if (j + 1 < N && split[j] > 1) {
      // geometric where the mesh is logarithmic (the top), arithmetic elsewhere
      const bool geometric = m[j + 1] > 1.2 * m[j];
      for (int piece = 1; piece < split[j]; ++piece) {
        const double w = static_cast<double>(piece) / split[j];
        const double mid = geometric ? std::exp(lnm[j] + w * (lnm[j + 1] - lnm[j]))
                                     : m[j] + w * (m[j + 1] - m[j]);
        next.m.push_back(mid);
        next.lnT.push_back((1 - w) * u[2 * j] + w * u[2 * j + 2]);
        next.Q.push_back((1 - w) * u[2 * j + 1] + w * u[2 * j + 3]);
        next.zeta.push_back((1 - w) * zeta[j] + w * zeta[j + 1]);
      }
    }
  }
  return next;
}

// Removes interior nodes whose two intervals both have an error estimate below tolerance/16
// (merging doubles h, i.e. 8x the error), never two neighbours in one pass, and only where
// the merged interval stays within 2.5x of its neighbours.
std::optional<MeshState> pruned_mesh(const ColumnProblem& col) {
  const std::size_t N = col.nodes();
  if (N < 40) return std::nullopt;
  std::vector<double> e;
  if (!interval_errors(col, e)) return std::nullopt;
  const std::vector<double>& m = col.domain.m();
  const double small = col.opt.refine_tolerance / 16.0;
  std::vector<char> keep(N, 1);
  std::size_t removed = 0;
  for (std::size_t j = 2; j + 2 < N; ++j) {
    if (!keep[j - 1] || e[j - 1] >= small || e[j] >= small) continue;
    const double merged = m[j + 1] - m[j - 1];
    const double left = m[j - 1] - m[j - 2], right = m[j + 2] - m[j + 1];
    if (merged > 2.5 * left || merged > 2.5 * right) continue;
    keep[j] = 0;
    ++removed;
  }
  if (removed < N / 10) return std::nullopt;
  MeshState next;
  const std::vector<double>& zeta = col.domain.zeta();
  const double* u = col.state();
  for (std::size_t j = 0; j < N; ++j) {
    if (!keep[j]) continue;
    next.m.push_back(m[j]);
    next.lnT.push_back(u[2 * j]);
    next.Q.push_back(u[2 * j + 1]);
    next.zeta.push_back(zeta[j]);
  }
  return next;
}

}  // namespace basalt::continuum::column
