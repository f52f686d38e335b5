#pragma once
// Pass 5 of the force loop: the contact forces and torques of a batch onto the particles (the
// reaction onto j for the two-sided flow-flow kind), and the contact records of a sampling step.
#include <cstdint>
#include <vector>

#include "basalt/dem/engine.hpp"
#include "basalt/dem/force_buffers.hpp"

namespace basalt::dem::contact {

/// The accumulators a thread scatters onto: the particles' own, F, for i (always the thread's) and
/// for a partner j in the thread's share [begin, begin + count); its ghosts, G, for a j another
/// thread owns (Engine::facc_).
struct ScatterTarget {
  ForceAccumulator* F;
  ForceAccumulator* G;
  std::uint32_t begin, count;
  ForceAccumulator& partner(std::uint32_t j) const { return j - begin < count ? F[j] : G[j]; }
};

/// F = F_n n + F_t on i, -F on j; torque on a body = -lever n x F_t. `tangential`: the batch has
/// F_t columns (a frictional pair type); otherwise they are stale and F_t = 0. Out of line: its
/// registers are then its own, where inlined into the block loop it costs that loop 3 % of a
/// step without the energy ledger in spills.
template <bool Friction, bool Record, class Kind>
[[gnu::noinline]] void scatter(ContactBatch& b, std::uint32_t nc, bool tangential,
                               const ScatterTarget& target, std::vector<ContactRecord>& rec) {
  ForceAccumulator* const F = target.F;
  using B = ContactBatch;
  const double* __restrict const NX = b.column(B::nx);
  const double* __restrict const NY = b.column(B::ny);
  const double* __restrict const NZ = b.column(B::nz);
  const double* __restrict const AI = b.column(B::ai);
  const double* __restrict const AJ = b.column(B::aj);
  const double* __restrict const FN = b.column(B::fn);
  const double* __restrict const FTX = b.column(B::ftx);
  const double* __restrict const FTY = b.column(B::fty);
  const double* __restrict const FTZ = b.column(B::ftz);
  const std::uint32_t* __restrict const CI = b.i.data();
  const std::uint32_t* __restrict const CJ = b.j.data();
  for (std::uint32_t q = 0; q < nc; ++q) {
    const double n[3] = {NX[q], NY[q], NZ[q]};
    const double ft[3] = {tangential ? FTX[q] : 0.0, tangential ? FTY[q] : 0.0,
                          tangential ? FTZ[q] : 0.0};
    const double f[3] = {FN[q] * n[0] + ft[0], FN[q] * n[1] + ft[1], FN[q] * n[2] + ft[2]};
    ForceAccumulator& fi = F[CI[q]];
    fi.f[0] += f[0]; fi.f[1] += f[1]; fi.f[2] += f[2];
    double nxf[3] = {0, 0, 0};
    if constexpr (Friction) {
      nxf[0] = n[1] * ft[2] - n[2] * ft[1];
      nxf[1] = n[2] * ft[0] - n[0] * ft[2];
      nxf[2] = n[0] * ft[1] - n[1] * ft[0];
      const double ai = AI[q];
      fi.t[0] -= ai * nxf[0]; fi.t[1] -= ai * nxf[1]; fi.t[2] -= ai * nxf[2];
    }
    if constexpr (Kind::two_sided) {
      ForceAccumulator& fj = target.partner(CJ[q]);
      fj.f[0] -= f[0]; fj.f[1] -= f[1]; fj.f[2] -= f[2];
      if constexpr (Friction) {
        const double aj = AJ[q];
        fj.t[0] -= aj * nxf[0]; fj.t[1] -= aj * nxf[1]; fj.t[2] -= aj * nxf[2];
      }
    }
    if constexpr (Record) {
      ContactRecord cr;
      cr.i = CI[q];
      cr.j = CJ[q];
      cr.kind = Kind::kind;
      for (int m = 0; m < 3; ++m) {
        cr.f[m] = f[m];
        cr.branch_i[m] = -AI[q] * n[m];
        cr.branch_j[m] = AJ[q] * n[m];  // the wall's lever aj is 0: no branch
      }
      rec.push_back(cr);
    }
  }
}

}  // namespace basalt::dem::contact
