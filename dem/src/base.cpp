#include "basalt/dem/base.hpp"

#include <cmath>
#include <random>
#include <sstream>
#include <stdexcept>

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

BaseLayer make_random_base(double d_b, double areal_fraction, double L, double W,
                           std::uint64_t seed) {
  if (!(areal_fraction > 0.0) || areal_fraction > 0.5)
    throw std::invalid_argument("random base areal fraction must lie in (0, 0.5], got " +
                                std::to_string(areal_fraction));
  const auto n = static_cast<std::size_t>(
      std::lround(areal_fraction * L * W / (M_PI * d_b * d_b / 4.0)));
  BaseLayer layer;
  layer.radius = 0.5 * d_b;
  // A cell grid of side >= d_b: an overlap can only be with the 3x3 neighbouring cells.
  const int nx = std::max(1, static_cast<int>(L / d_b)), ny = std::max(1, static_cast<int>(W / d_b));
  std::vector<std::vector<std::size_t>> cells(static_cast<std::size_t>(nx * ny));
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ux(0.0, L), uy(0.0, W);
  const std::size_t max_tries = 1000 * n + 100000;
  std::size_t tries = 0;
  while (layer.size() < n) {
    if (++tries > max_tries)
      throw std::runtime_error("random base: could not place " + std::to_string(n) +
                               " spheres without overlap");
    const double px = ux(rng), py = uy(rng);
    const int cx = std::min(nx - 1, static_cast<int>(px / L * nx));
    const int cy = std::min(ny - 1, static_cast<int>(py / W * ny));
    bool free = true;
    for (int dy = -1; dy <= 1 && free; ++dy)
      for (int dx = -1; dx <= 1 && free; ++dx) {
        const int qx = (cx + dx + nx) % nx, qy = (cy + dy + ny) % ny;
        for (std::size_t k : cells[static_cast<std::size_t>(qy * nx + qx)]) {
          double ex = px - layer.x[k], ey = py - layer.y[k];
          ex -= L * std::round(ex / L);
          ey -= W * std::round(ey / W);
          if (ex * ex + ey * ey < d_b * d_b) { free = false; break; }
        }
      }
    if (!free) continue;
    cells[static_cast<std::size_t>(cy * nx + cx)].push_back(layer.size());
    layer.x.push_back(px);
    layer.y.push_back(py);
    layer.z.push_back(-0.5 * d_b);
  }
  return layer;
}

}  // namespace basalt::dem
