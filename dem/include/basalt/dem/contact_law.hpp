#pragma once
// Contact laws (docs/dem.md, "Contact laws"). One small function per law; all inline because
// they sit in the innermost loop. No state: history lives in TangentialHistory records owned
// by the neighbour lists.
#include <cmath>
#include <numbers>

#include "basalt/dem/params.hpp"

namespace basalt::dem {

/// Contact parameters of one pair type, mixed once at setup (Engine::setup_pair_types).
struct PairParams {
  double E_star = 0;       ///< 1/E* = (1-nu1^2)/E1 + (1-nu2^2)/E2
  double G_star = 0;       ///< 1/G* = 2(2-nu1)(1+nu1)/E1 + 2(2-nu2)(1+nu2)/E2
  double restitution = 1;  ///< target e_n
  double c_n = 0;          ///< normal damping prefactor: gamma_n = c_n sqrt(S_n m*)
  double c_t = 0;          ///< tangential damping prefactor: gamma_t = c_t sqrt(S_t m*)
  double mu = 0;           ///< Coulomb friction coefficient
  double kt_over_Sn = 0;   ///< sqrt(S_t / S_n) = sqrt(4 G*/E*): gamma_t from gamma_n's square root
  bool frictional() const { return mu > 0; }
};

/// beta of Antypov & Elliott 2011 / LIGGGHTS: ln e / sqrt(ln^2 e + pi^2) (<= 0).
inline double restitution_beta(double e) {
  if (e >= 1.0) return 0.0;
  const double le = std::log(e);
  return le / std::sqrt(le * le + std::numbers::pi * std::numbers::pi);
}

/// The closed-form damping prefactor -2 sqrt(5/6) beta (LIGGGHTS hertz/material).
inline double closed_form_damping_prefactor(double e) {
  return -2.0 * std::sqrt(5.0 / 6.0) * restitution_beta(e);
}

/// The damping prefactor c for which the clipped damped Hertz model gives restitution e exactly
/// (continuous time). Solved by bisection on the dimensionless collision ODE
///   x'' = -max(0, x^{3/2} + c sqrt(3/2) x^{1/4} x'),  x(0)=0, x'(0)=1,
/// whose rebound speed is independent of the impact speed (the model is scale free).
double calibrated_damping_prefactor(double e);

/// Restitution of the clipped (clip=true) or unclipped model for a prefactor c, from the
/// dimensionless ODE above. Used by the calibration and documented in docs/dem.md.
double restitution_for_prefactor(double c, bool clip);

/// Hertz contact duration of an elastic collision, t_c = 2.868 (m*^2/(R* E*^2 v))^{1/5}.
inline double hertz_contact_time(double m_star, double R_star, double E_star, double v) {
  return 2.868 * std::pow(m_star * m_star / (R_star * E_star * E_star * v), 0.2);
}

/// Largest overlap of an elastic Hertz collision at impact speed v,
/// delta_max = (15 m* v^2 / (16 E* sqrt(R*)))^{2/5} (energy balance at the turning point).
inline double hertz_peak_overlap(double m_star, double R_star, double E_star, double v) {
  return std::pow(15.0 * m_star * v * v / (16.0 * E_star * std::sqrt(R_star)), 0.4);
}

/// Result of the normal law at one contact.
struct NormalForce {
  double elastic;  ///< k_n delta (>0)
  double total;    ///< elastic - gamma_n v_n, clipped at 0 (no attraction)
  double sqrt_Rd;  ///< sqrt(R* delta), reused by the tangential law
  double sqrt_Sm;  ///< sqrt(S_n m*), reused for gamma_t (saves a square root per contact)
};

/// Hertz with viscoelastic damping (eq. N1-N3 in docs/dem.md):
///   k_n = (4/3) E* sqrt(R* delta), S_n = 2 E* sqrt(R* delta), gamma_n = c_n sqrt(S_n m*)
///   F_n = max(0, k_n delta - gamma_n v_n),  v_n = d(separation)/dt (< 0 while approaching).
inline NormalForce hertz_normal(const PairParams& p, double delta, double v_n, double R_star,
                                double m_star) {
  const double s = std::sqrt(R_star * delta);
  const double elastic = (4.0 / 3.0) * p.E_star * s * delta;
  const double sqrt_Sm = std::sqrt(2.0 * p.E_star * s * m_star);
  const double f = elastic - p.c_n * sqrt_Sm * v_n;
  return {elastic, f > 0.0 ? f : 0.0, s, sqrt_Sm};
}

/// Elastic normal energy of a Hertz contact, U = (8/15) E* sqrt(R*) delta^{5/2} = (2/5) k_n delta^2.
inline double hertz_elastic_energy(const PairParams& p, double delta, double R_star) {
  return (8.0 / 15.0) * p.E_star * std::sqrt(R_star * delta) * delta * delta;
}

/// Per-contact tangential history: the elastic tangential displacement (Mindlin spring).
struct TangentialHistory {
  double xi[3] = {0, 0, 0};
  double k_t = 0;  ///< k_t at the last update: for the stiffness-change energy channel
};

/// Energy channels of the tangential law for one step.
struct TangentialEnergy {
  double damping = 0;  ///< gamma_t |v_t|^2 dt (sticking)
  double sliding = 0;  ///< sliding steps: -F_t . v_t dt - change of spring energy
  /// (1/2) |xi|^2 dk_t: energy the spring gains (>0) or loses when k_t = 8 G* sqrt(R* delta)
  /// changes with the overlap at fixed xi. Not a work of any force: the history model is not
  /// conservative, and this channel makes the balance close (docs/dem.md, energy).
  double stiffness = 0;
};

/// Mindlin spring with history, viscous damping and Coulomb limit (eq. T1-T4 in docs/dem.md).
/// n: unit normal (from j to i); vt: tangential relative velocity of i w.r.t. j at the contact;
/// sqrt_Sm: sqrt(S_n m*) from hertz_normal; h: history, updated in place; f_out: force on i.
inline void mindlin_tangential(const PairParams& p, const double n[3], const double vt[3],
                               double sqrt_Rd, double sqrt_Sm, double f_normal, double dt,
                               TangentialHistory& h, double f_out[3], TangentialEnergy* energy) {
  // Keep the history in the current tangent plane: remove the normal part, keep the length
  // (the contact rotated rigidly; shortening it would dissipate spring energy silently).
  double* xi = h.xi;
  const double old2 = xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2];
  if (old2 > 0.0) {
    const double xn = xi[0] * n[0] + xi[1] * n[1] + xi[2] * n[2];
    for (int k = 0; k < 3; ++k) xi[k] -= xn * n[k];
    const double new2 = xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2];
    if (new2 > 0.0) {
      const double s = std::sqrt(old2 / new2);
      for (int k = 0; k < 3; ++k) xi[k] *= s;
    }
  }
  const double k_t = 8.0 * p.G_star * sqrt_Rd;
  const double xi_old[3] = {xi[0], xi[1], xi[2]};
  const double xi_old2 = xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2];
  if (energy) energy->stiffness += 0.5 * xi_old2 * (k_t - h.k_t);
  h.k_t = k_t;
  for (int k = 0; k < 3; ++k) xi[k] += vt[k] * dt;
  // gamma_t = c_t sqrt(S_t m*), S_t = k_t = 8 G* sqrt(R* delta) = (4 G*/E*) S_n
  const double gamma_t = p.c_t * p.kt_over_Sn * sqrt_Sm;
  double ft2 = 0.0;
  for (int k = 0; k < 3; ++k) {
    f_out[k] = -k_t * xi[k] - gamma_t * vt[k];
    ft2 += f_out[k] * f_out[k];
  }
  const double limit = p.mu * f_normal;
  if (ft2 > limit * limit) {
    // Sliding: scale the force to the Coulomb limit and truncate the spring so that it alone
    // carries that force (no damping while sliding).
    // Energy lost in this step = work taken from the relative motion minus the change of
    // spring energy: -F_t . v_t dt - (k_t/2)(|xi_new|^2 - |xi_old|^2). In steady sliding this
    // is mu F_n |slip|; it also counts the spring energy released when the limit drops.
    const double scale = ft2 > 0.0 ? limit / std::sqrt(ft2) : 0.0;
    double work_in = 0.0, xi_new2 = 0.0;
    for (int k = 0; k < 3; ++k) {
      f_out[k] *= scale;
      work_in -= f_out[k] * (xi[k] - xi_old[k]);
      xi[k] = k_t > 0.0 ? -f_out[k] / k_t : 0.0;
      xi_new2 += xi[k] * xi[k];
    }
    if (energy) energy->sliding += work_in - 0.5 * k_t * (xi_new2 - xi_old2);
  } else if (energy) {
    energy->damping += gamma_t * (vt[0] * vt[0] + vt[1] * vt[1] + vt[2] * vt[2]) * dt;
  }
}

/// Elastic energy of the tangential spring, (1/2) k_t |xi|^2.
inline double tangential_elastic_energy(const PairParams& p, double sqrt_Rd,
                                        const TangentialHistory& h) {
  const double k_t = 8.0 * p.G_star * sqrt_Rd;
  return 0.5 * k_t * (h.xi[0] * h.xi[0] + h.xi[1] * h.xi[1] + h.xi[2] * h.xi[2]);
}

/// Mix the parameters of one pair type (both bodies of the flow material's E and nu).
PairParams mix_pair(const Material& m, double restitution, double mu, DampingModel damping);

}  // namespace basalt::dem
