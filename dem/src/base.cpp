#include "basalt/dem/base.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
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
  const double eps = geometry::lattice_spacing(R_a, size_ratio);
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
  const double coverage = static_cast<double>(n) * std::numbers::pi * d_b * d_b / (4.0 * L * W);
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
      std::lround(areal_fraction * L * W / (std::numbers::pi * d_b * d_b / 4.0)));
  BaseLayer layer;
  layer.radius = 0.5 * d_b;
  std::mt19937_64 rng(seed);
  if (areal_fraction <= kRandomSequentialMaxCoverage)
    random_sequential_addition(layer, n, d_b, L, W, rng);
  else
    relaxed_random_packing(layer, n, d_b, L, W, rng);
  return layer;
}

ChuteBase build_chute_base(const Material& material, const BaseSpec& base, const FlowSpec& flow,
                           std::uint64_t seed) {
  ChuteBase out;
  std::ostringstream why;
  const double d = material.d;
  double L = flow.L_over_d * d, W = flow.W_over_d * d;
  BaseLayer layer;
  bool flat = false;
  double wall_z = 0.0;
  std::ostringstream rep;
  if (base.kind == BaseKind::flat) {
    flat = true;
    rep << "flat frictional wall z = 0, mu_pw = " << base.wall_friction << "; box " << L << " x " << W << " m";
  } else {
    if (!(base.size_ratio > 0))
      throw std::invalid_argument("base.size_ratio must be > 0, got " + std::to_string(base.size_ratio));
    const double d_b = d / base.size_ratio;
    if (base.kind == BaseKind::lattice) {
      double eps = base.spacing;
      if (eps < 0) {
        if (base.roughness < 0)
          throw std::invalid_argument("lattice base needs base.spacing (epsilon) or base.roughness (R_a)");
        eps = lattice_spacing_for_roughness(base.roughness, base.size_ratio);
      }
      const double eps_max = geometry::max_lattice_spacing(base.size_ratio);
      if (eps > eps_max) {
        why << "base.spacing epsilon = " << eps << " gives R_a = " << lattice_roughness(eps, base.size_ratio)
            << " > 1 (void filling); for r = " << base.size_ratio << " epsilon must be <= " << eps_max;
        throw std::invalid_argument(why.str());
      }
      // R_a <= 1 holds the mean sphere; a size spread lets the smallest through earlier.
      const double d_pass = lattice_hole_passage_diameter(d_b, eps);
      if ((1.0 - material.size_spread) * d <= d_pass) {
        why << "particles.size_spread = " << material.size_spread << ": the smallest flow spheres (diameter "
            << (1.0 - material.size_spread) * d << " m) fall through the holes of this lattice (r = "
            << base.size_ratio << ", epsilon = " << eps << ", R_a = " << lattice_roughness(eps, base.size_ratio)
            << "); size_spread must be < " << 1.0 - d_pass / d << " here, or the base denser";
        throw std::invalid_argument(why.str());
      }
      const bool striped = base.second_from_over_d > 0;
      const double L_first = striped ? base.second_from_over_d * d : L;
      if (striped && !(base.second_from_over_d < flow.L_over_d && base.second_roughness > 0 && base.second_roughness <= 1))
        throw std::invalid_argument("base.second_from_over_d must lie inside the box (0, L_over_d) and "
                                    "base.second_roughness in (0, 1]");
      LatticeFit fit = make_lattice_base(d_b, eps, L_first, W);
      rep << "triangular lattice r = " << base.size_ratio << ", epsilon = " << eps << ", spacing "
          << fit.spacing << " m, " << fit.n_x << " x " << fit.n_y
          << " spheres; spacing kept exact, box adjusted from " << L_first << " x " << W << " m to "
          << fit.L << " x " << fit.W << " m";
      L = fit.L;
      W = fit.W;
      out.lattice_spacing = fit.spacing;
      layer = std::move(fit.layer);
      if (striped) {
        // The second stretch has the width of the first exactly (its spacing adjusted to fill it
        // with rows), its length the rest of the requested box. Its spheres follow the first
        // stretch's; each stretch's R_a is measured on its own periodic tile.
        const double eps2 = lattice_spacing_for_roughness(base.second_roughness, base.size_ratio);
        LatticeFit second = make_lattice_base_of_width(d_b, eps2, flow.L_over_d * d - L, W);
        if ((1.0 - material.size_spread) * d <= lattice_hole_passage_diameter(d_b, second.spacing / d_b - 1.0))
          throw std::invalid_argument("base.second_roughness = " + std::to_string(base.second_roughness) +
                                      ": the smallest flow spheres fall through the holes of the second lattice");
        out.second_roughness = measure_roughness(second.layer, second.L, second.W, d);
        out.roughness = measure_roughness(layer, L, W, d);  // the first stretch on its own tile
        rep << "; then from x = " << L << " m a second lattice, spacing " << second.spacing << " m, "
            << second.n_x << " x " << second.n_y << " spheres, " << second.L << " m long (measured R_a = "
            << out.second_roughness.mean << " +- " << out.second_roughness.stddev << ")";
        for (std::size_t k = 0; k < second.layer.size(); ++k) {
          layer.x.push_back(L + second.layer.x[k]);
          layer.y.push_back(second.layer.y[k]);
          layer.z.push_back(second.layer.z[k]);
        }
        out.second_from = L;
        L += second.L;
        // where the two lattices meet the gaps are not a lattice's: a floor beneath the base
        // (as under a random base) holds whatever passes them
        flat = true;
        wall_z = -d_b;
      }
    } else {
      // The mean of A_i/A_m over a periodic triangulation is exactly L W / (2 N A_m) (Euler:
      // 2N triangles), so a target R_a fixes the areal fraction N pi d_b^2 / (4 L W).
      double fraction = base.areal_fraction;
      if (base.roughness > 0) {
        const double A_m = geometry::trap_area_over_db2(base.size_ratio) * d_b * d_b;
        fraction = std::numbers::pi * d_b * d_b / (8.0 * A_m * base.roughness);
      }
      layer = make_random_base(d_b, fraction, L, W, seed ^ 0x9e3779b97f4a7c15ULL);
      // Random insertion leaves gaps a flow sphere can pass: the spheres stand on a floor (the
      // plate of a glued-bead chute), which holds what falls into a gap.
      flat = true;
      wall_z = -d_b;
      rep << "random base r = " << base.size_ratio << ", areal fraction " << fraction
          << ", " << layer.size() << " spheres on a floor at z = -d_b; box " << L << " x " << W
          << " m";
    }
    if (out.second_from == 0) out.roughness = measure_roughness(layer, L, W, d);
    rep << "; measured R_a = " << out.roughness.mean << " +- " << out.roughness.stddev << " ("
        << out.roughness.triangles << " triangles, " << out.roughness.method << ")";
  }
  out.report = rep.str();
  out.L = L;
  out.W = W;
  out.flat = flat;
  out.wall_z = wall_z;
  out.layer = std::move(layer);
  return out;
}

}  // namespace basalt::dem
