#pragma once
// One contact between two spheres through the chute engine's laws (contact_law.hpp), for the
// rheometers (simple_shear.cpp, wall_shear.cpp), which evaluate their few thousand grains one
// contact at a time. The chute engine's own passes (contact_gather.hpp) do the same geometry in
// lanes.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "basalt/dem/contact_law.hpp"

namespace basalt::dem::sphere_contact {

/// N grains of the material: diameters uniform in [(1 - s) d, (1 + s) d] drawn in turn from rng,
/// their masses, moments of inertia (solid spheres) and volumes.
struct DrawnGrains {
  std::vector<double> R, m, inertia, V;
  double mean_diameter = 0, volume = 0, mass = 0;
};
inline DrawnGrains draw_grains(const Material& mat, std::size_t N, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> diam(mat.d * (1.0 - mat.size_spread), mat.d * (1.0 + mat.size_spread));
  DrawnGrains g;
  double dsum = 0;
  for (std::size_t i = 0; i < N; ++i) {
    const double R = 0.5 * diam(rng);
    const double V = 4.0 / 3.0 * std::numbers::pi * R * R * R, m = mat.density * 4.0 / 3.0 * std::numbers::pi * R * R * R;
    g.R.push_back(R);
    g.m.push_back(m);
    g.inertia.push_back(0.4 * m * R * R);
    g.V.push_back(V);
    g.volume += V;
    g.mass += m;
    dsum += 2.0 * R;
  }
  g.mean_diameter = dsum / static_cast<double>(N);
  return g;
}

/// The two bodies at the contact: radii, the relative velocity of i's centre against j's
/// (j's image's, a wall sphere's translation) and the spins (a wall sphere has none).
struct Pair {
  double ri, rj;
  double v[3];
  double wi[3], wj[3];
};

/// The forces of one touching contact: F on i (on j: -F), the torques on i and j.
struct Forces {
  double F[3];
  double torque_i[3], torque_j[3];
  double normal;       ///< |F_n| (>= 0)
  double overlap;      ///< delta / min(r_i, r_j)
  bool sliding = false;  ///< the tangential force at the Coulomb limit
};

/// The laws at one touching contact of known geometry: the unit normal n from the partner to i,
/// the overlap delta, the levers ai, aj from each centre to the contact point, R*, m* and the
/// smaller radius (for the reported overlap).
inline void contact_forces(const PairParams& p, const double n[3], double delta, double ai, double aj, double R_star,
                           const Pair& b, double m_star, double r_min, double dt, TangentialHistory& h, Forces& out) {
  const double* v = b.v;
  const double vn = v[0] * n[0] + v[1] * n[1] + v[2] * n[2];
  const NormalForce fn = hertz_normal(p, delta, vn, R_star, m_star);
  // the contact points' relative velocity v_i - v_j - (a_i w_i + a_j w_j) x n, its tangential part
  const double sx = ai * b.wi[0] + aj * b.wj[0], sy = ai * b.wi[1] + aj * b.wj[1], sz = ai * b.wi[2] + aj * b.wj[2];
  const double vr[3] = {v[0] - (sy * n[2] - sz * n[1]), v[1] - (sz * n[0] - sx * n[2]), v[2] - (sx * n[1] - sy * n[0])};
  const double vrn = vr[0] * n[0] + vr[1] * n[1] + vr[2] * n[2];
  const double vt[3] = {vr[0] - vrn * n[0], vr[1] - vrn * n[1], vr[2] - vrn * n[2]};
  double ft[3] = {0, 0, 0};
  TangentialEnergy unused;
  if (p.frictional()) mindlin_tangential<false>(p, n, vt, fn.sqrt_Rd, fn.sqrt_Sm, fn.total, dt, h.xi, h.k_t, ft, unused);
  for (int k = 0; k < 3; ++k) out.F[k] = fn.total * n[k] + ft[k];
  // torque on each body: -lever n x F_t (on j the lever and the force both change sign)
  const double nxf[3] = {n[1] * ft[2] - n[2] * ft[1], n[2] * ft[0] - n[0] * ft[2], n[0] * ft[1] - n[1] * ft[0]};
  for (int k = 0; k < 3; ++k) {
    out.torque_i[k] = -ai * nxf[k];
    out.torque_j[k] = -aj * nxf[k];
  }
  out.normal = fn.total;
  out.overlap = delta / r_min;
  const double ft2 = ft[0] * ft[0] + ft[1] * ft[1] + ft[2] * ft[2];
  out.sliding = p.frictional() && ft2 > 0 && ft2 >= (1.0 - 1e-9) * p.mu * p.mu * fn.total * fn.total;
}

/// sep = x_i - x_j (the image of j nearest i), m_star the reduced mass (m_i against a wall
/// sphere of infinite mass). Returns false and clears the history when the spheres do not touch.
inline bool evaluate(const PairParams& p, const double sep[3], const Pair& b, double m_star, double dt,
                     TangentialHistory& h, Forces& out) {
  const double rs = b.ri + b.rj;
  const double dist2 = sep[0] * sep[0] + sep[1] * sep[1] + sep[2] * sep[2];
  if (dist2 >= rs * rs) {
    h = TangentialHistory{};  // apart: the spring is gone
    return false;
  }
  const double dist = std::sqrt(dist2), delta = rs - dist;
  const double n[3] = {sep[0] / dist, sep[1] / dist, sep[2] / dist};
  // levers from each centre to the contact point, the overlap shared equally
  const double ai = b.ri - 0.5 * delta, aj = b.rj - 0.5 * delta;
  contact_forces(p, n, delta, ai, aj, b.ri * b.rj / rs, b, m_star, std::min(b.ri, b.rj), dt, h, out);
  return true;
}

/// A sphere against a plane (infinite mass, as the chute's flat wall, contact_kinds.hpp): height
/// the distance of i's centre from the plane, the normal +z (a plane below i) or -z (above);
/// the lever is the height, R* the sphere's radius. b.v is i's velocity against the plane's, b.rj
/// and b.wj are not used. Returns false and clears the history when the sphere does not touch.
inline bool evaluate_plane(const PairParams& p, double height, bool below, const Pair& b, double m, double dt,
                           TangentialHistory& h, Forces& out) {
  if (height >= b.ri) {
    h = TangentialHistory{};
    return false;
  }
  const double n[3] = {0.0, 0.0, below ? 1.0 : -1.0};
  contact_forces(p, n, b.ri - height, height, 0.0, b.ri, b, m, b.ri, dt, h, out);
  return true;
}

}  // namespace basalt::dem::sphere_contact
