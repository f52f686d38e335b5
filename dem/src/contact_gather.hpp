#pragma once
// Passes 1 and 2 of the force loop, written once for every contact kind (contact_kinds.hpp):
// the selection of the touching candidates and the gathering of their geometry into the batch
// columns that the contact laws read.
#include <algorithm>
#include <cstdint>

#include "basalt/dem/contact_law.hpp"
#include "basalt/dem/force_buffers.hpp"
#include "contact_kinds.hpp"

namespace basalt::dem::contact {

/// Per list entry of one kind: whether it touched at the last evaluation, and its history.
struct ContactState {
  std::uint8_t* touched;
  TangentialHistory* history;
};

/// Where pass 1 writes one kind's candidates: the batch's particle and entry columns, fixed for
/// a force evaluation (held in locals across the particles of a block).
struct Selection {
  std::uint32_t* i;
  std::uint32_t* k;
  std::uint32_t cap;
  explicit Selection(ContactBatch& b)
      : i(b.i.data()), k(b.k.data()), cap(static_cast<std::uint32_t>(b.cap)) {}
  /// Whether the candidates fit behind the `n` already selected.
  bool fits(std::uint32_t n, Candidates c) const { return n + c.count() <= cap; }
};

/// Pass 1 for particle i: every candidate is written behind the `n` already selected and the
/// count advances over those that touch, without a branch on the outcome (about a third of the
/// flow-flow entries touch). A contact that opened loses its history. Returns the new count.
template <bool Friction, class Kind>
[[gnu::always_inline]] inline std::uint32_t select_touching(const Kind& kind, Candidates range,
                                                            std::uint32_t i, Centre c,
                                                            std::uint32_t* __restrict CI,
                                                            std::uint32_t* __restrict CK,
                                                            std::uint32_t n, ContactState state) {
  for (std::uint32_t k = range.begin; k < range.end; ++k) {
    const bool touch = kind.touches(c, k);
    CI[n] = i;
    CK[n] = k;
    n += touch ? 1u : 0u;
    if constexpr (Friction) {
      // rare: one predictable branch, and the flag byte instead of the 32-byte record
      const unsigned was = state.touched[k];
      state.touched[k] = touch;
      if (was > static_cast<unsigned>(touch)) state.history[k] = TangentialHistory{};
    }
  }
  return n;
}

/// Pass 2: the geometry and relative velocity of the `nc` selected contacts into the batch
/// columns, and the largest approach speed and overlap / (r_min x bound) seen.
template <bool Friction, class Kind>
[[gnu::always_inline]] inline void gather(const Kind& kind, const PackedParticle* P,
                                          ContactBatch& b, std::uint32_t nc, double& max_approach,
                                          double& max_overlap) {
  using B = ContactBatch;
  double* __restrict const NX = b.column(B::nx);
  double* __restrict const NY = b.column(B::ny);
  double* __restrict const NZ = b.column(B::nz);
  double* __restrict const DL = b.column(B::delta);
  double* __restrict const AI = b.column(B::ai);
  double* __restrict const AJ = b.column(B::aj);
  double* __restrict const RS = b.column(B::R_star);
  double* __restrict const MS = b.column(B::m_star);
  double* __restrict const VN = b.column(B::vn);
  double* __restrict const VTX = b.column(B::vtx);
  double* __restrict const VTY = b.column(B::vty);
  double* __restrict const VTZ = b.column(B::vtz);
  const std::uint32_t* __restrict const CI = b.i.data();
  std::uint32_t* __restrict const CJ = b.j.data();
  const std::uint32_t* __restrict const CK = b.k.data();
  double max_app = max_approach, max_ov = max_overlap;
  for (std::uint32_t q = 0; q < nc; ++q) {
    const std::uint32_t k = CK[q];
    CJ[q] = kind.partner(k);
    const ContactGeometry g = kind.template geometry<Friction>(P[CI[q]], k);
    max_app = std::max(max_app, -g.vn);
    kind.track_overlap(g, max_ov);
    NX[q] = g.n[0]; NY[q] = g.n[1]; NZ[q] = g.n[2];
    DL[q] = g.delta;
    AI[q] = g.ai; AJ[q] = g.aj;
    RS[q] = g.R_star;
    MS[q] = g.m_star;
    VN[q] = g.vn;
    if constexpr (Friction) {
      VTX[q] = g.vt[0];
      VTY[q] = g.vt[1];
      VTZ[q] = g.vt[2];
    }
  }
  max_approach = max_app;
  max_overlap = max_ov;
}

}  // namespace basalt::dem::contact
