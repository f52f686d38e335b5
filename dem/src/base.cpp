#include "basalt/dem/base.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace basalt::dem {

double lattice_spacing_for_roughness(double R_a, double size_ratio) {
  std::ostringstream why;
  if (!(size_ratio > 0.0)) {
    why << "base size ratio r must be > 0, got " << size_ratio;
    throw std::invalid_argument(why.str());
  }
  if (!(R_a > 0.0) || R_a > 1.0) {
    why << "base roughness R_a must lie in (0, 1] (R_a > 1 means void filling), got " << R_a;
    throw std::invalid_argument(why.str());
  }
  const double eps = (1.0 + size_ratio) * std::sqrt(3.0 * R_a / 4.0) - 1.0;
  if (eps < 0.0) {
    why << "R_a = " << R_a << " with r = " << size_ratio << " needs epsilon = " << eps
        << " < 0 (overlapping base spheres); the smallest R_a for this r is "
        << lattice_roughness(0.0, size_ratio);
    throw std::invalid_argument(why.str());
  }
  return eps;
}

LatticeFit make_lattice_base(double d_b, double epsilon, double L, double W) {
  if (!(d_b > 0.0) || epsilon < 0.0)
    throw std::invalid_argument("lattice base needs d_b > 0 and epsilon >= 0");
  LatticeFit fit;
  fit.spacing = (1.0 + epsilon) * d_b;
  const double row = fit.spacing * std::sqrt(3.0) / 2.0;
  fit.n_x = std::max(3, static_cast<int>(std::lround(L / fit.spacing)));
  fit.n_y = std::max(4, 2 * static_cast<int>(std::lround(W / (2.0 * row))));
  fit.L = fit.n_x * fit.spacing;
  fit.W = fit.n_y * row;
  fit.layer.radius = 0.5 * d_b;
  for (int j = 0; j < fit.n_y; ++j) {
    const double shift = (j % 2) ? 0.5 * fit.spacing : 0.0;  // alternate rows: triangles
    for (int i = 0; i < fit.n_x; ++i) {
      fit.layer.x.push_back((i + 0.25) * fit.spacing + shift);
      fit.layer.y.push_back((j + 0.5) * row);
      fit.layer.z.push_back(-0.5 * d_b);
    }
  }
  return fit;
}

LatticeFit make_lattice_base_of_width(double d_b, double epsilon, double L, double W) {
  if (!(d_b > 0.0) || epsilon < 0.0 || !(W > 0))
    throw std::invalid_argument("lattice base needs d_b > 0, epsilon >= 0 and W > 0");
  const double row = (1.0 + epsilon) * d_b * std::sqrt(3.0) / 2.0;
  const int n_y = std::max(4, 2 * static_cast<int>(std::lround(W / (2.0 * row))));
  const double spacing = W / n_y * 2.0 / std::sqrt(3.0);
  if (spacing < d_b * (1 - 1e-12))
    throw std::invalid_argument("lattice base of width W: the spacing fitting W would overlap the base spheres");
  LatticeFit fit = make_lattice_base(d_b, spacing / d_b - 1.0, L, W);
  fit.W = W;  // exact, not the product recomputed
  return fit;
}

namespace {

// Cell grid of side >= d_b over the periodic box: an overlap can only be with the 3x3
// neighbouring cells.
struct DiskGrid {
  double L, W;
  int nx, ny;
  std::vector<std::vector<std::size_t>> cells;
  DiskGrid(double L_, double W_, double d_b)
      : L(L_), W(W_), nx(std::max(1, static_cast<int>(L_ / d_b))),
        ny(std::max(1, static_cast<int>(W_ / d_b))),
        cells(static_cast<std::size_t>(nx * ny)) {}
  std::pair<int, int> cell_xy(double x, double y) const {
    return {std::clamp(static_cast<int>(x / L * nx), 0, nx - 1),
            std::clamp(static_cast<int>(y / W * ny), 0, ny - 1)};
  }
  std::size_t cell_of(double x, double y) const {
    const auto [cx, cy] = cell_xy(x, y);
    return static_cast<std::size_t>(cy * nx + cx);
  }
  // squared distance of two centres through the nearest periodic image; (ex, ey) is set to
  // that image's separation
  double distance2(double x1, double y1, double x2, double y2, double& ex, double& ey) const {
    ex = x1 - x2;
    ey = y1 - y2;
    ex -= L * std::round(ex / L);
    ey -= W * std::round(ey / W);
    return ex * ex + ey * ey;
  }
  template <class F>
  void for_neighbour_cells(double x, double y, F&& f) const {
    const auto [cx, cy] = cell_xy(x, y);
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const int qx = (cx + dx + nx) % nx, qy = (cy + dy + ny) % ny;
        if (!f(cells[static_cast<std::size_t>(qy * nx + qx)])) return;
      }
  }
};

// Random sequential addition: each sphere at a uniform position, kept if it overlaps none.
void random_sequential_addition(BaseLayer& layer, std::size_t n, double d_b, double L, double W,
                                std::mt19937_64& rng) {
  DiskGrid grid(L, W, d_b);
  std::uniform_real_distribution<double> ux(0.0, L), uy(0.0, W);
  const std::size_t max_tries = 1000 * n + 100000;
  std::size_t tries = 0;
  while (layer.size() < n) {
    if (++tries > max_tries)
      throw std::runtime_error("random base: could not place " + std::to_string(n) +
                               " spheres without overlap");
    const double px = ux(rng), py = uy(rng);
    bool free = true;
    grid.for_neighbour_cells(px, py, [&](const std::vector<std::size_t>& cell) {
      double ex, ey;
      for (std::size_t k : cell)
        if (grid.distance2(px, py, layer.x[k], layer.y[k], ex, ey) < d_b * d_b) {
          free = false;
          return false;
        }
      return true;
    });
    if (!free) continue;
    grid.cells[grid.cell_of(px, py)].push_back(layer.size());
    layer.x.push_back(px);
    layer.y.push_back(py);
    layer.z.push_back(-0.5 * d_b);
  }
}

// The coverage of the inflated spheres the relaxation packs (see relaxed_random_packing).
constexpr double kRelaxationCoverage = 0.75;

// Denser than random sequential addition can go: n uniform positions, then overlap relaxation
// (each overlapping pair pushed apart along its centre line by its overlap, shared equally, a
// sweep at a time, until no pair overlaps). The result is an amorphous packing whose voids are
// bounded by the relaxation, the kind of base a layer of beads shaken onto a plate makes.
void relaxed_random_packing(BaseLayer& layer, std::size_t n, double d_b, double L, double W,
                            std::mt19937_64& rng) {
  std::uniform_real_distribution<double> ux(0.0, L), uy(0.0, W);
  std::vector<double> x(n), y(n);
  for (std::size_t i = 0; i < n; ++i) { x[i] = ux(rng); y[i] = uy(rng); }
  // The relaxation works with spheres inflated to the maximum coverage: the result has every
  // pair at least d_relax apart, so its voids are bounded and nearly uniform (a relaxation to
  // contact alone leaves clusters of touching spheres next to large holes); the margin keeps
  // round-off from leaving an overlap behind.
  const double coverage = static_cast<double>(n) * M_PI * d_b * d_b / (4.0 * L * W);
  const double d_relax = d_b * std::max(1.0, std::sqrt(kRelaxationCoverage / coverage));
  const double target = d_relax * (1.0 + 1e-9);
  constexpr int kMaxSweeps = 20000;
  std::vector<double> px(n), py(n);
  for (int sweep = 0; sweep < kMaxSweeps; ++sweep) {
    DiskGrid grid(L, W, d_relax);
    for (std::size_t i = 0; i < n; ++i) grid.cells[grid.cell_of(x[i], y[i])].push_back(i);
    std::fill(px.begin(), px.end(), 0.0);
    std::fill(py.begin(), py.end(), 0.0);
    double worst = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      grid.for_neighbour_cells(x[i], y[i], [&](const std::vector<std::size_t>& cell) {
        for (std::size_t j : cell) {
          if (j <= i) continue;
          double ex, ey;
          const double r2 = grid.distance2(x[i], y[i], x[j], y[j], ex, ey);
          if (r2 >= d_relax * d_relax) continue;
          double r = std::sqrt(r2);
          if (r < 1e-12 * d_b) { ex = d_b; ey = 0.0; r = d_b; }  // coincident: any direction
          const double push = 0.5 * (target - r) / r;
          worst = std::max(worst, d_relax - r);
          px[i] += push * ex; py[i] += push * ey;
          px[j] -= push * ex; py[j] -= push * ey;
        }
        return true;
      });
    }
    if (worst == 0.0) {
      for (std::size_t i = 0; i < n; ++i) {
        layer.x.push_back(x[i]);
        layer.y.push_back(y[i]);
        layer.z.push_back(-0.5 * d_b);
      }
      return;
    }
    for (std::size_t i = 0; i < n; ++i) {
      x[i] -= L * std::floor((x[i] + px[i]) / L) - px[i];
      y[i] -= W * std::floor((y[i] + py[i]) / W) - py[i];
    }
  }
  throw std::runtime_error("random base: the overlap relaxation of " + std::to_string(n) +
                           " spheres did not converge");
}

}  // namespace

BaseLayer make_random_base(double d_b, double areal_fraction, double L, double W,
                           std::uint64_t seed) {
  if (!(areal_fraction > 0.0) || areal_fraction > kRandomBaseMaxCoverage)
    throw std::invalid_argument("random base areal fraction must lie in (0, " +
                                std::to_string(kRandomBaseMaxCoverage) + "], got " +
                                std::to_string(areal_fraction));
  const auto n = static_cast<std::size_t>(
      std::lround(areal_fraction * L * W / (M_PI * d_b * d_b / 4.0)));
  BaseLayer layer;
  layer.radius = 0.5 * d_b;
  std::mt19937_64 rng(seed);
  if (areal_fraction <= kRandomSequentialMaxCoverage)
    random_sequential_addition(layer, n, d_b, L, W, rng);
  else
    relaxed_random_packing(layer, n, d_b, L, W, rng);
  return layer;
}

}  // namespace basalt::dem
