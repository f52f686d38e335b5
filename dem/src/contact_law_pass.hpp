#pragma once
// Passes 3 and 4 of the force loop: the contact laws of contact_law.hpp (docs/dem-contact-laws.md N1-N3,
// T1-T4) applied to every contact of a batch, column by column, written once for a value type V
// (contact_law.hpp says what V is): `double`, one contact per iteration (the scalar reference,
// instantiated in contact_law_pass.cpp), or an xsimd batch, one contact per lane (instantiated
// per instruction set in dem/src/simd/law_kernels.cpp). Each iteration is independent, so the
// processor overlaps the square roots and divisions of several contacts (or lanes).
//
// Every function of this header that a vector translation unit compiles is a template on V:
// those units are compiled with -mavx2 or -mavx512f, and an inline function that is not
// specific to them (a shared COMDAT symbol) could be linked into the code of every level.
#include <cstdint>

#include "basalt/dem/contact_law.hpp"
#include "basalt/dem/simd.hpp"

namespace basalt::dem::contact {

/// The batch columns (ContactBatch) the laws read and write, as plain pointers, and the list
/// entry of each contact (indexes the history). The vector kernels write the input columns'
/// tails up to the next multiple of their width (ContactBatch::stride leaves room).
struct LawColumns {
  double *nx, *ny, *nz, *delta, *R_star, *m_star, *vn, *vtx, *vty, *vtz;
  double *fn, *sqrt_Rd, *sqrt_Sm, *ftx, *fty, *ftz;
  const std::uint32_t* k;
};

/// How the passes load, store and sum a value type: one contact for double; xsimd batches in
/// dem/src/simd/lanes.hpp.
template <class V>
struct Lanes;

template <>
struct Lanes<double> {
  static constexpr std::uint32_t width = 1;
  static double load(const double* p) { return *p; }
  static void store(double* p, double v) { *p = v; }
  static double sum(double v) { return v; }
  static double seed(double first) { return first; }  ///< first in lane 0, 0 in the others
  // in and out of locals, which can live in registers: stores through the force accumulators
  // could alias the record in place
  static void load_history(const TangentialHistory* H, const std::uint32_t* k, std::uint32_t,
                           double xi[3], double& k_t) {
    const TangentialHistory h = H[*k];
    xi[0] = h.xi[0]; xi[1] = h.xi[1]; xi[2] = h.xi[2];
    k_t = h.k_t;
  }
  static void store_history(TangentialHistory* H, const std::uint32_t* k, std::uint32_t,
                            const double xi[3], double k_t) {
    TangentialHistory h;
    h.xi[0] = xi[0]; h.xi[1] = xi[1]; h.xi[2] = xi[2];
    h.k_t = k_t;
    H[*k] = h;
  }
};

/// Sums of the normal pass over a batch (with Energy only; power only with Power).
struct NormalPassSums {
  double damping = 0;  ///< energy dissipated by the normal damping this step
  double power = 0;    ///< sum of F_n v_n: the normal part of the work rate on i
};

/// Pass 3, the normal law: reads delta, v_n, R*, m*; writes F_n, sqrt(R* delta), sqrt(S_n m*).
template <class V, bool Energy, bool Power>
inline NormalPassSums normal_law_pass(const PairParams& p, const LawColumns& c, std::uint32_t nc,
                                      double dt) {
  using L = Lanes<V>;
  const double* __restrict const DL = c.delta;
  const double* __restrict const RS = c.R_star;
  const double* __restrict const MS = c.m_star;
  const double* __restrict const VN = c.vn;
  double* __restrict const FN = c.fn;
  double* __restrict const SR = c.sqrt_Rd;
  double* __restrict const SM = c.sqrt_Sm;
  V e_n = 0.0, power = 0.0;
  for (std::uint32_t q = 0; q < nc; q += L::width) {
    const V vn = L::load(VN + q);
    const NormalForceT<V> f = hertz_normal(p, L::load(DL + q), vn, L::load(RS + q), L::load(MS + q));
    L::store(FN + q, f.total);
    L::store(SR + q, f.sqrt_Rd);
    L::store(SM + q, f.sqrt_Sm);
    if constexpr (Energy) {
      // Dissipation rate = elastic power - actual power = v_n (F_el - F_n) >= 0 (also when clipped).
      e_n += vn * (f.elastic - f.total) * dt;
      if constexpr (Power) power += f.total * vn;
    }
  }
  return {L::sum(e_n), L::sum(power)};
}

/// Pass 4, the tangential law with its history (H, indexed by list entry): reads n, v_t and the
/// normal pass's columns; writes F_t. With Energy, returns the damping, sliding and stiffness
/// channels, and with Power adds F_t . v_t to `power`.
template <class V, bool Energy, bool Power>
inline TangentialEnergy tangential_law_pass(const PairParams& p, const LawColumns& c,
                                            std::uint32_t nc, TangentialHistory* H, double dt,
                                            double& power) {
  using L = Lanes<V>;
  const double* __restrict const NX = c.nx;
  const double* __restrict const NY = c.ny;
  const double* __restrict const NZ = c.nz;
  const double* __restrict const VTX = c.vtx;
  const double* __restrict const VTY = c.vty;
  const double* __restrict const VTZ = c.vtz;
  const double* __restrict const FN = c.fn;
  const double* __restrict const SR = c.sqrt_Rd;
  const double* __restrict const SM = c.sqrt_Sm;
  double* __restrict const FTX = c.ftx;
  double* __restrict const FTY = c.fty;
  double* __restrict const FTZ = c.ftz;
  const std::uint32_t* __restrict const CK = c.k;
  V e_d = 0.0, e_s = 0.0, e_k = 0.0, pw = L::seed(power);
  for (std::uint32_t q = 0; q < nc; q += L::width) {
    const std::uint32_t lanes = nc - q < L::width ? nc - q : L::width;
    const V n[3] = {L::load(NX + q), L::load(NY + q), L::load(NZ + q)};
    const V vt[3] = {L::load(VTX + q), L::load(VTY + q), L::load(VTZ + q)};
    V xi[3], k_t, ft[3];
    L::load_history(H, CK + q, lanes, xi, k_t);
    TangentialEnergyT<V> te;
    mindlin_tangential<Energy>(p, n, vt, L::load(SR + q), L::load(SM + q), L::load(FN + q), dt,
                               xi, k_t, ft, te);
    L::store_history(H, CK + q, lanes, xi, k_t);
    L::store(FTX + q, ft[0]);
    L::store(FTY + q, ft[1]);
    L::store(FTZ + q, ft[2]);
    if constexpr (Energy) {
      e_d += te.damping;
      e_s += te.sliding;
      e_k += te.stiffness;
      if constexpr (Power) pw += ft[0] * vt[0] + ft[1] * vt[1] + ft[2] * vt[2];
    }
  }
  power = L::sum(pw);
  TangentialEnergy sums;
  sums.damping = L::sum(e_d);
  sums.sliding = L::sum(e_s);
  sums.stiffness = L::sum(e_k);
  return sums;
}

/// The input columns' tails [nc, nc rounded up to the width) set to zero: a zero contact (no
/// overlap, no velocity, a zero history) gives zero forces and adds zero to every sum.
template <class V>
inline void zero_tails(const LawColumns& c, std::uint32_t nc, bool tangential) {
  const std::uint32_t end = (nc + Lanes<V>::width - 1) / Lanes<V>::width * Lanes<V>::width;
  for (std::uint32_t q = nc; q < end; ++q) {
    c.delta[q] = c.R_star[q] = c.m_star[q] = c.vn[q] = 0.0;
    if (tangential) c.nx[q] = c.ny[q] = c.nz[q] = c.vtx[q] = c.vty[q] = c.vtz[q] = 0.0;
  }
}

/// Passes 3 and 4 over one batch of any contact kind. Power: sum F . v, the work rate on the
/// flow particles, which only the one-sided kinds need (base work); without it the tangential
/// loop carries one sum less.
template <class V, bool Friction, bool Energy, bool Power>
LawSums contact_law_passes(const PairParams& p, const LawColumns& c, std::uint32_t nc,
                           TangentialHistory* H, double dt) {
  const PairParams pl = p;  // a local: the history stores cannot alias it, no reload per contact
  const bool tangential = Friction && pl.mu > 0.0;
  if constexpr (Lanes<V>::width > 1) zero_tails<V>(c, nc, tangential);
  const NormalPassSums normal = normal_law_pass<V, Energy, Power>(pl, c, nc, dt);
  LawSums sums;
  sums.normal_damping = normal.damping;
  double power = normal.power;
  if constexpr (Friction) {
    if (tangential) sums.tangential = tangential_law_pass<V, Energy, Power>(pl, c, nc, H, dt, power);
  }
  sums.power = power;
  return sums;
}

/// One level's instances of contact_law_passes, by [Friction][Energy][Power].
using LawPassFn = LawSums (*)(const PairParams&, const LawColumns&, std::uint32_t,
                              TangentialHistory*, double);
struct LawKernels {
  LawPassFn fn[2][2][2];
};

template <class V>
constexpr LawKernels make_law_kernels() {
  return {{{{&contact_law_passes<V, false, false, false>, &contact_law_passes<V, false, false, true>},
            {&contact_law_passes<V, false, true, false>, &contact_law_passes<V, false, true, true>}},
           {{&contact_law_passes<V, true, false, false>, &contact_law_passes<V, true, false, true>},
            {&contact_law_passes<V, true, true, false>, &contact_law_passes<V, true, true, true>}}}};
}

/// The kernels of one level, defined in its own translation unit (scalar: contact_law_pass.cpp;
/// the others: dem/src/simd/law_kernels.cpp compiled once per instruction set).
template <SimdLevel L>
const LawKernels& level_kernels();
template <> const LawKernels& level_kernels<SimdLevel::scalar>();
template <> const LawKernels& level_kernels<SimdLevel::sse2>();
template <> const LawKernels& level_kernels<SimdLevel::avx2>();
template <> const LawKernels& level_kernels<SimdLevel::avx512>();

/// The kernels of a resolved level (not automatic; dem/src/simd/dispatch.cpp).
const LawKernels& law_kernels(SimdLevel level);

/// The columns of a batch.
inline LawColumns law_columns(ContactBatch& b) {
  using B = ContactBatch;
  return {b.column(B::nx), b.column(B::ny), b.column(B::nz), b.column(B::delta),
          b.column(B::R_star), b.column(B::m_star), b.column(B::vn), b.column(B::vtx),
          b.column(B::vty), b.column(B::vtz), b.column(B::fn), b.column(B::sqrt_Rd),
          b.column(B::sqrt_Sm), b.column(B::ftx), b.column(B::fty), b.column(B::ftz),
          b.k.data()};
}

}  // namespace basalt::dem::contact
