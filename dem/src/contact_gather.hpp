#pragma once
// Pass 2 of the force loop, written once for every contact kind (contact_kinds.hpp): the
// gathering of the touching contacts' geometry into the batch columns that the contact laws
// read. Pass 1, which selects them: contact_select.hpp.
#include <algorithm>
#include <cstdint>

#include "basalt/dem/contact_law.hpp"
#include "basalt/dem/force_buffers.hpp"
#include "contact_kinds.hpp"

namespace basalt::dem::contact {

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
