#pragma once
// Passes 3 and 4 of the force loop: the contact laws of contact_law.hpp (docs/dem.md N1-N3,
// T1-T4) applied to every contact of a batch, column by column. Each iteration is independent,
// so the processor overlaps the square roots and divisions of several contacts.
#include <cstdint>

#include "basalt/dem/contact_law.hpp"
#include "basalt/dem/force_buffers.hpp"

namespace basalt::dem::contact {

/// Sums of the normal pass over a batch (with Energy only; power only with Power).
struct NormalPassSums {
  double damping = 0;  ///< energy dissipated by the normal damping this step
  double power = 0;    ///< sum of F_n v_n: the normal part of the work rate on i
};

/// Pass 3, the normal law: reads delta, v_n, R*, m*; writes F_n, sqrt(R* delta), sqrt(S_n m*).
template <bool Energy, bool Power>
inline NormalPassSums normal_law_pass(const PairParams& p, ContactBatch& b, std::uint32_t nc,
                                      double dt) {
  using B = ContactBatch;
  const double* __restrict const DL = b.column(B::delta);
  const double* __restrict const RS = b.column(B::R_star);
  const double* __restrict const MS = b.column(B::m_star);
  const double* __restrict const VN = b.column(B::vn);
  double* __restrict const FN = b.column(B::fn);
  double* __restrict const SR = b.column(B::sqrt_Rd);
  double* __restrict const SM = b.column(B::sqrt_Sm);
  double e_n = 0, power = 0;
  for (std::uint32_t q = 0; q < nc; ++q) {
    const NormalForce f = hertz_normal(p, DL[q], VN[q], RS[q], MS[q]);
    FN[q] = f.total;
    SR[q] = f.sqrt_Rd;
    SM[q] = f.sqrt_Sm;
    if constexpr (Energy) {
      // Dissipation rate = elastic power - actual power = v_n (F_el - F_n) >= 0 (also when clipped).
      e_n += VN[q] * (f.elastic - f.total) * dt;
      if constexpr (Power) power += f.total * VN[q];
    }
  }
  return {e_n, power};
}

/// Pass 4, the tangential law with its history (H, indexed by list entry): reads n, v_t and the
/// normal pass's columns; writes F_t. With Energy, returns the damping, sliding and stiffness
/// channels, and with Power adds F_t . v_t to `power`.
template <bool Energy, bool Power>
inline TangentialEnergy tangential_law_pass(const PairParams& p, ContactBatch& b,
                                            std::uint32_t nc, TangentialHistory* H, double dt,
                                            double& power) {
  using B = ContactBatch;
  const double* __restrict const NX = b.column(B::nx);
  const double* __restrict const NY = b.column(B::ny);
  const double* __restrict const NZ = b.column(B::nz);
  const double* __restrict const VTX = b.column(B::vtx);
  const double* __restrict const VTY = b.column(B::vty);
  const double* __restrict const VTZ = b.column(B::vtz);
  const double* __restrict const FN = b.column(B::fn);
  const double* __restrict const SR = b.column(B::sqrt_Rd);
  const double* __restrict const SM = b.column(B::sqrt_Sm);
  double* __restrict const FTX = b.column(B::ftx);
  double* __restrict const FTY = b.column(B::fty);
  double* __restrict const FTZ = b.column(B::ftz);
  const std::uint32_t* __restrict const CK = b.k.data();
  double e_d = 0, e_s = 0, e_k = 0, pw = power;
  for (std::uint32_t q = 0; q < nc; ++q) {
    const double n[3] = {NX[q], NY[q], NZ[q]};
    const double vt[3] = {VTX[q], VTY[q], VTZ[q]};
    double ft[3];
    TangentialEnergy te;
    // in and out of a local, which can live in registers: stores through the force
    // accumulators could alias the record in place
    TangentialHistory h = H[CK[q]];
    mindlin_tangential(p, n, vt, SR[q], SM[q], FN[q], dt, h, ft, Energy ? &te : nullptr);
    H[CK[q]] = h;
    FTX[q] = ft[0];
    FTY[q] = ft[1];
    FTZ[q] = ft[2];
    if constexpr (Energy) {
      e_d += te.damping;
      e_s += te.sliding;
      e_k += te.stiffness;
      if constexpr (Power) pw += ft[0] * vt[0] + ft[1] * vt[1] + ft[2] * vt[2];
    }
  }
  power = pw;
  TangentialEnergy sums;
  sums.damping = e_d;
  sums.sliding = e_s;
  sums.stiffness = e_k;
  return sums;
}

/// Sums of passes 3 and 4 over a batch (with Energy only).
struct LawSums {
  double normal_damping = 0;
  double power = 0;  ///< sum of F . v over the contacts: the work rate of the contact forces on i
  TangentialEnergy tangential;
};

/// Passes 3 and 4 over one batch of any contact kind (contact_law_pass.cpp). Power: sum F . v,
/// the work rate on the flow particles, which only the one-sided kinds need (base work);
/// without it the tangential loop carries one sum less.
template <bool Friction, bool Energy, bool Power>
LawSums contact_law_passes(const PairParams& p, ContactBatch& b, std::uint32_t nc,
                           TangentialHistory* H, double dt);

}  // namespace basalt::dem::contact
