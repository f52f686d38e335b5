#include "basalt/dem/contact_law.hpp"

#include <algorithm>
#include <map>
#include <mutex>
#include <stdexcept>

namespace basalt::dem {

namespace {

// Right-hand side of the dimensionless collision ODE (docs/dem-contact-laws.md eq. N4):
// x'' = -f(x, x'), f = x^{3/2} + a x^{1/4} x' (clipped at 0 when clip).
inline double accel(double x, double v, double a, bool clip) {
  const double xp = x > 0.0 ? x : 0.0;
  const double f = xp * std::sqrt(xp) + a * std::sqrt(std::sqrt(xp)) * v;
  return clip && f < 0.0 ? 0.0 : -f;
}

}  // namespace

double restitution_for_prefactor(double c, bool clip) {
  const double a = c * std::sqrt(1.5);
  const double h = 1e-4;  // tau_c ~ 3.2 in these units: ~3e4 RK4 steps per collision
  double x = 0.0, v = 1.0;
  for (int step = 0; step < 10000000; ++step) {
    const double k1x = v, k1v = accel(x, v, a, clip);
    const double k2x = v + 0.5 * h * k1v, k2v = accel(x + 0.5 * h * k1x, k2x, a, clip);
    const double k3x = v + 0.5 * h * k2v, k3v = accel(x + 0.5 * h * k2x, k3x, a, clip);
    const double k4x = v + h * k3v, k4v = accel(x + h * k3x, k4x, a, clip);
    const double xn = x + h / 6.0 * (k1x + 2 * k2x + 2 * k3x + k4x);
    const double vn = v + h / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v);
    if (step > 0 && xn <= 0.0) {
      // Contact ends at x = 0: interpolate the velocity linearly to the crossing.
      const double s = x / (x - xn);
      return -(v + s * (vn - v));
    }
    x = xn;
    v = vn;
    if (v >= 0.0 && x <= 0.0) return 0.0;
  }
  throw std::runtime_error("restitution_for_prefactor: collision did not end");
}

double calibrated_damping_prefactor(double e) {
  if (!(e > 0.0 && e <= 1.0))
    throw std::invalid_argument("restitution must lie in (0,1], got " + std::to_string(e));
  if (e == 1.0) return 0.0;
  static std::mutex mutex;
  static std::map<double, double> cache;
  {
    std::lock_guard<std::mutex> lock(mutex);
    if (auto it = cache.find(e); it != cache.end()) return it->second;
  }
  double lo = 0.0, hi = std::max(1.0, 2.0 * closed_form_damping_prefactor(e));
  while (restitution_for_prefactor(hi, true) > e) hi *= 2.0;
  for (int it = 0; it < 48 && hi - lo > 1e-12 * hi; ++it) {
    const double mid = 0.5 * (lo + hi);
    (restitution_for_prefactor(mid, true) > e ? lo : hi) = mid;
  }
  const double c = 0.5 * (lo + hi);
  std::lock_guard<std::mutex> lock(mutex);
  cache[e] = c;
  return c;
}

PairParams mix_pair(const Material& m, double restitution, double mu, DampingModel damping) {
  if (!(restitution > 0.0 && restitution <= 1.0))
    throw std::invalid_argument("restitution must lie in (0,1], got " +
                                std::to_string(restitution));
  if (mu < 0.0) throw std::invalid_argument("friction coefficient must be >= 0");
  const double E = m.youngs_modulus, nu = m.poisson_ratio;
  PairParams p;
  p.E_star = 1.0 / (2.0 * (1.0 - nu * nu) / E);
  p.G_star = 1.0 / (2.0 * 2.0 * (2.0 - nu) * (1.0 + nu) / E);
  p.restitution = restitution;
  p.c_n = damping == DampingModel::calibrated ? calibrated_damping_prefactor(restitution)
                                              : closed_form_damping_prefactor(restitution);
  p.c_t = closed_form_damping_prefactor(restitution);
  p.mu = mu;
  p.kt_over_Sn = std::sqrt(4.0 * p.G_star / p.E_star);
  return p;
}

}  // namespace basalt::dem
