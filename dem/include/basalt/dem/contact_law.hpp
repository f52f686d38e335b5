#pragma once
// Contact laws (docs/dem-contact-laws.md, "Contact laws"). One small function per law; all inline because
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
/// dimensionless ODE above. Used by the calibration and documented in docs/dem-contact-laws.md.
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

// The laws below are written once for a value type V that is either `double` (one contact:
// the scalar reference) or a SIMD batch of doubles (several contacts in lanes: xsimd's
// `batch<double, Arch>`, dem/src/simd/). What V must offer: + - * /, unary -, comparisons
// giving a mask M, and, found by argument-dependent lookup or here for double, sqrt(V),
// select(M, V, V) (per lane: the first where the mask is set) and any(M). A law's branch is
// written `if (any(mask)) { ...; x = select(mask, new, x); }`: for double it is the branch
// itself (inside it the select is the new value), for a batch every lane computes both sides and
// keeps its own. The operations and their order are those of the equations in docs/dem-contact-laws.md, the
// same for every V, so that a batch gives each lane the result of the scalar law up to the
// contraction of a * b + c into one rounding (FMA) where the instruction set has it.

inline double select(bool mask, double if_set, double otherwise) { return mask ? if_set : otherwise; }
inline bool any(bool mask) { return mask; }

/// Result of the normal law at one contact (or one per lane).
template <class V>
struct NormalForceT {
  V elastic;  ///< k_n delta (>0)
  V total;    ///< elastic - gamma_n v_n, clipped at 0 (no attraction)
  V sqrt_Rd;  ///< sqrt(R* delta), reused by the tangential law
  V sqrt_Sm;  ///< sqrt(S_n m*), reused for gamma_t (saves a square root per contact)
};
using NormalForce = NormalForceT<double>;

/// Hertz with viscoelastic damping (eq. N1-N3 in docs/dem-contact-laws.md):
///   k_n = (4/3) E* sqrt(R* delta), S_n = 2 E* sqrt(R* delta), gamma_n = c_n sqrt(S_n m*)
///   F_n = max(0, k_n delta - gamma_n v_n),  v_n = d(separation)/dt (< 0 while approaching).
template <class V>
inline NormalForceT<V> hertz_normal(const PairParams& p, V delta, V v_n, V R_star, V m_star) {
  using std::sqrt;
  const V s = sqrt(R_star * delta);
  const V elastic = (4.0 / 3.0) * p.E_star * s * delta;
  const V sqrt_Sm = sqrt(2.0 * p.E_star * s * m_star);
  const V f = elastic - p.c_n * sqrt_Sm * v_n;
  return {elastic, select(f > 0.0, f, V(0.0)), s, sqrt_Sm};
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

/// Energy channels of the tangential law (one step of one contact, or running sums per lane).
template <class V>
struct TangentialEnergyT {
  V damping = 0.0;  ///< gamma_t |v_t|^2 dt (sticking)
  V sliding = 0.0;  ///< sliding steps: -F_t . v_t dt - change of spring energy
  /// (1/2) |xi|^2 dk_t: energy the spring gains (>0) or loses when k_t = 8 G* sqrt(R* delta)
  /// changes with the overlap at fixed xi. Not a work of any force: the history model is not
  /// conservative, and this channel makes the balance close (docs/dem-robustness.md, "Energy bookkeeping").
  V stiffness = 0.0;
};
using TangentialEnergy = TangentialEnergyT<double>;

/// Mindlin spring with history, viscous damping and Coulomb limit (eq. T1-T4 in docs/dem-contact-laws.md).
/// n: unit normal (from j to i); vt: tangential relative velocity of i w.r.t. j at the contact;
/// sqrt_Rd, sqrt_Sm: from hertz_normal; xi, k_t_last: the history (TangentialHistory), updated
/// in place; f_out: force on i. With Energy, the step's channels are added to `energy`.
template <bool Energy, class V>
inline void mindlin_tangential(const PairParams& p, const V n[3], const V vt[3], V sqrt_Rd,
                               V sqrt_Sm, V f_normal, double dt, V xi[3], V& k_t_last,
                               V f_out[3], TangentialEnergyT<V>& energy) {
  using std::sqrt;
  // (T2) Keep the history in the current tangent plane: remove the normal part, keep the
  // length (the contact rotated rigidly; shortening it would dissipate spring energy silently).
  // A spring of zero length (a new contact) is left as it is.
  const V old2 = xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2];
  const auto stretched = old2 > 0.0;
  if (any(stretched)) {
    const V xn = xi[0] * n[0] + xi[1] * n[1] + xi[2] * n[2];
    V r[3];
    for (int k = 0; k < 3; ++k) r[k] = xi[k] - xn * n[k];
    const V new2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
    const V s = select(new2 > 0.0, sqrt(old2 / new2), V(1.0));  // (xi along n: left as it is)
    for (int k = 0; k < 3; ++k) xi[k] = select(stretched, r[k] * s, xi[k]);
  }
  // (T1) k_t = 8 G* sqrt(R* delta); the spring energy changes with k_t at fixed xi
  const V k_t = 8.0 * p.G_star * sqrt_Rd;
  const V xi_old[3] = {xi[0], xi[1], xi[2]};
  const V xi_old2 = xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2];
  if constexpr (Energy) energy.stiffness += 0.5 * xi_old2 * (k_t - k_t_last);
  k_t_last = k_t;
  for (int k = 0; k < 3; ++k) xi[k] += vt[k] * dt;
  // (T3) F_t* = -k_t xi - gamma_t v_t, gamma_t = c_t sqrt(S_t m*),
  // S_t = k_t = 8 G* sqrt(R* delta) = (4 G*/E*) S_n
  const V gamma_t = p.c_t * p.kt_over_Sn * sqrt_Sm;
  for (int k = 0; k < 3; ++k) f_out[k] = -k_t * xi[k] - gamma_t * vt[k];
  const V ft2 = f_out[0] * f_out[0] + f_out[1] * f_out[1] + f_out[2] * f_out[2];
  // (T4) Coulomb: |F_t*| > mu F_n slides
  const V limit = p.mu * f_normal;
  const auto sliding = ft2 > limit * limit;
  if (any(sliding)) {
    // Sliding: scale the force to the Coulomb limit and truncate the spring so that it alone
    // carries that force (no damping while sliding).
    // Energy lost in this step = work taken from the relative motion minus the change of
    // spring energy: -F_t . v_t dt - (k_t/2)(|xi_new|^2 - |xi_old|^2). In steady sliding this
    // is mu F_n |slip|; it also counts the spring energy released when the limit drops.
    const V scale = select(ft2 > 0.0, limit / sqrt(ft2), V(0.0));
    const auto stiff = k_t > 0.0;
    V work_in = 0.0, xi_new2 = 0.0;
    for (int k = 0; k < 3; ++k) {
      const V f = f_out[k] * scale;
      work_in -= f * (xi[k] - xi_old[k]);
      const V x = select(stiff, -f / k_t, V(0.0));
      xi_new2 += x * x;
      f_out[k] = select(sliding, f, f_out[k]);
      xi[k] = select(sliding, x, xi[k]);
    }
    if constexpr (Energy)
      energy.sliding += select(sliding, work_in - 0.5 * k_t * (xi_new2 - xi_old2), V(0.0));
  }
  if constexpr (Energy) {
    const auto sticking = !sliding;
    if (any(sticking))
      energy.damping +=
          select(sticking, gamma_t * (vt[0] * vt[0] + vt[1] * vt[1] + vt[2] * vt[2]) * dt, V(0.0));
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
