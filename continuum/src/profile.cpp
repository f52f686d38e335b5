#include "basalt/continuum/profile.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace basalt::continuum {

void Profile::resize(std::size_t n) {
  for (auto* c : {&z, &phi, &u, &gammadot, &T, &P, &tau, &mu, &I}) c->assign(n, 0.0);
}

double interpolate(const std::vector<double>& z, const std::vector<double>& f, double at) {
  if (z.empty() || z.size() != f.size()) throw std::invalid_argument("interpolate: bad columns");
  if (at <= z.front()) return f.front();
  if (at >= z.back()) return f.back();
  const auto it = std::upper_bound(z.begin(), z.end(), at);
  const std::size_t i = static_cast<std::size_t>(it - z.begin());
  const double w = (at - z[i - 1]) / (z[i] - z[i - 1]);
  return (1.0 - w) * f[i - 1] + w * f[i];
}

ProfileSummary summarize(const Profile& p, double h, double z_b) {
  if (p.size() < 2) throw std::invalid_argument("summarize: profile needs at least two points");
  ProfileSummary s;
  s.h = h;
  s.u_b = interpolate(p.z, p.u, z_b);
  s.gammadot_b = interpolate(p.z, p.gammadot, z_b);
  s.T_b = interpolate(p.z, p.T, z_b);
  s.phi_b = interpolate(p.z, p.phi, z_b);
  s.u_s = p.u.back();
  s.u_b_over_u_s = s.u_s != 0.0 ? s.u_b / s.u_s : 0.0;
  s.l_s = s.gammadot_b > 0.0 ? s.u_b / s.gammadot_b : 0.0;
  s.u_b_over_sqrt_T_b = s.T_b > 0.0 ? s.u_b / std::sqrt(s.T_b) : 0.0;
  double mass = 0.0, flux = 0.0;
  for (std::size_t i = 1; i < p.size(); ++i) {
    const double dz = p.z[i] - p.z[i - 1];
    mass += 0.5 * dz * (p.phi[i] + p.phi[i - 1]);
    flux += 0.5 * dz * (p.phi[i] * p.u[i] + p.phi[i - 1] * p.u[i - 1]);
  }
  s.u_mean = mass > 0.0 ? flux / mass : 0.0;
  return s;
}

}  // namespace basalt::continuum
