#pragma once
// Pass 2 of the force loop, written once for every contact kind (contact_kinds.hpp): the
// gathering of the touching contacts' geometry into the batch columns that the contact laws
// read; for the flow-flow kind, most of the contacts, also on a vector type (gather_flow_flow).
// Pass 1, which selects them: contact_select.hpp.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <type_traits>

#include "basalt/dem/contact_law.hpp"
#include "basalt/dem/force_buffers.hpp"
#include "contact_kinds.hpp"

namespace basalt::dem::contact {

/// The batch columns pass 2 writes and the contacts' particle, partner and entry columns, as plain
/// pointers. Held in a local copy, which stores through the columns cannot alias.
struct GatherColumns {
  double *nx, *ny, *nz, *delta, *ai, *aj, *R_star, *m_star, *vn, *vtx, *vty, *vtz;
  const std::uint32_t* i;
  std::uint32_t* j;
  const std::uint32_t* k;
};
[[gnu::always_inline]] inline GatherColumns gather_columns(ContactBatch& b) {
  using B = ContactBatch;
  return {b.column(B::nx), b.column(B::ny), b.column(B::nz), b.column(B::delta), b.column(B::ai),
          b.column(B::aj), b.column(B::R_star), b.column(B::m_star), b.column(B::vn),
          b.column(B::vtx), b.column(B::vty), b.column(B::vtz), b.i.data(), b.j.data(), b.k.data()};
}

/// Pass 2: the geometry and relative velocity of the `nc` selected contacts into the batch
/// columns, and the largest approach speed and overlap / (r_min x bound) seen.
template <bool Friction, class Kind>
[[gnu::always_inline]] inline void gather(const Kind& kind, const PackedParticle* P,
                                          ContactBatch& b, std::uint32_t nc, double& max_approach,
                                          double& max_overlap) {
  const GatherColumns c = gather_columns(b);
  double max_app = max_approach, max_ov = max_overlap;
  for (std::uint32_t q = 0; q < nc; ++q) {
    const std::uint32_t k = c.k[q];
    c.j[q] = kind.partner(k);
    const ContactGeometry g = kind.template geometry<Friction>(P[c.i[q]], k);
    max_app = std::max(max_app, -g.vn);
    kind.track_overlap(g, max_ov);
    c.nx[q] = g.n[0]; c.ny[q] = g.n[1]; c.nz[q] = g.n[2];
    c.delta[q] = g.delta;
    c.ai[q] = g.ai; c.aj[q] = g.aj;
    c.R_star[q] = g.R_star;
    c.m_star[q] = g.m_star;
    c.vn[q] = g.vn;
    if constexpr (Friction) {
      c.vtx[q] = g.vt[0];
      c.vty[q] = g.vt[1];
      c.vtz[q] = g.vt[2];
    }
  }
  max_approach = max_app;
  max_overlap = max_ov;
}

/// The components of rows g of the particles at p[0..width): lane l of the four batches is
/// row g of particle p[l] (PackedParticle's rows: (x, y, z, r), (pvx, pvy, pvz, m),
/// (vx, vy, vz, -), (wx, wy, wz, -)).
template <class V>
[[gnu::always_inline]] inline void particle_columns(const PackedParticle* const p[], int g, V& a,
                                                    V& b, V& c, V& d) {
  using L = Lanes<V>;
  typename L::Row t[L::width];
  for (std::uint32_t l = 0; l < L::width; ++l) t[l] = L::row(&p[l]->x + 4 * g);
  L::columns(t, a, b, c, d);
}

/// Pass 2 for the flow-flow batch. V = double: gather. On a vector type V: `width`
/// consecutive contacts at a time, one per lane; the rows of each lane's two particles are
/// loaded whole and transposed (particle_columns), and every lane computes the operations of
/// FlowFlowContacts::geometry in their order, so that where a * b + c is not contracted (the
/// translation units of passes 1 and 2, dem/CMakeLists.txt) the columns are bitwise the scalar
/// gather's. Lanes past nc repeat the last contact: they leave the maxima as they are, and their
/// columns are the laws' tails (zero_tails), which the batch has room for (ContactBatch::stride).
template <class V, bool Friction>
void gather_flow_flow(const FlowFlowContacts& ff, ContactBatch& b, std::uint32_t nc,
                      double& max_approach, double& max_overlap) {
  if constexpr (std::is_same_v<V, double>) {
    gather<Friction>(ff, ff.P, b, nc, max_approach, max_overlap);
  } else {
    using L = Lanes<V>;
    constexpr std::uint32_t W = L::width;
    const GatherColumns c = gather_columns(b);
    const PackedParticle* const P = ff.P;
    const V bound(ff.overlap_bound), half(0.5), one(1.0);
    V max_app(max_approach), max_ov(max_overlap);
    for (std::uint32_t q = 0; q < nc; q += W) {
      const PackedParticle* pi[W];
      const PackedParticle* pj[W];
      typename L::Row shift[W];
      for (std::uint32_t l = 0; l < W; ++l) {
        const std::uint32_t cq = std::min(q + l, nc - 1), k = c.k[cq], j = ff.partner_of[k];
        c.j[q + l] = j;
        pi[l] = P + c.i[cq];
        pj[l] = P + j;
        shift[l] = L::row(ff.shift->row[ff.image[k]]);
      }
      V sx, sy, unused_z, unused_w;
      L::columns(shift, sx, sy, unused_z, unused_w);
      V xi, yi, zi, Ri, xj, yj, zj, Rj, pvxi, pvyi, pvzi, mi, pvxj, pvyj, pvzj, mj;
      particle_columns<V>(pi, 0, xi, yi, zi, Ri);
      particle_columns<V>(pj, 0, xj, yj, zj, Rj);
      particle_columns<V>(pi, 1, pvxi, pvyi, pvzi, mi);
      particle_columns<V>(pj, 1, pvxj, pvyj, pvzj, mj);
      // separation (FlowFlowContacts::separation) and sphere_pair_geometry
      const V dx = xi - xj + sx, dy = yi - yj + sy, dz = zi - zj, rs = Ri + Rj;
      using std::sqrt;  // (xsimd's by argument-dependent lookup; select likewise)
      const V r = sqrt(dx * dx + dy * dy + dz * dz), inv_r = one / r;
      const V n0 = dx * inv_r, n1 = dy * inv_r, n2 = dz * inv_r;
      const V delta = rs - r;
      const V ai = Ri - half * delta, aj = Rj - half * delta;
      const V r_min = select(Rj < Ri, Rj, Ri);  // std::min(Ri, Rj)
      const V inv_den = one / (rs * (mi + mj));
      const V vn = (pvxi - pvxj) * n0 + (pvyi - pvyj) * n1 + (pvzi - pvzj) * n2;
      L::store(c.nx + q, n0); L::store(c.ny + q, n1); L::store(c.nz + q, n2);
      L::store(c.delta + q, delta);
      L::store(c.ai + q, ai); L::store(c.aj + q, aj);
      L::store(c.R_star + q, Ri * Rj * (mi + mj) * inv_den);
      L::store(c.m_star + q, mi * mj * rs * inv_den);
      L::store(c.vn + q, vn);
      max_app = select(max_app < -vn, -vn, max_app);  // std::max(max_app, -vn)
      const V rmin = r_min * bound;  // track_sphere_overlap
      max_ov = select(delta > max_ov * rmin, delta / rmin, max_ov);
      if constexpr (Friction) {
        V vxi, vyi, vzi, wxi, wyi, wzi, vxj, vyj, vzj, wxj, wyj, wzj, pad;
        particle_columns<V>(pi, 2, vxi, vyi, vzi, pad);
        particle_columns<V>(pj, 2, vxj, vyj, vzj, pad);
        particle_columns<V>(pi, 3, wxi, wyi, wzi, pad);
        particle_columns<V>(pj, 3, wxj, wyj, wzj, pad);
        const V ox = ai * wxi + aj * wxj, oy = ai * wyi + aj * wyj, oz = ai * wzi + aj * wzj;
        const V vr0 = vxi - vxj - (oy * n2 - oz * n1);
        const V vr1 = vyi - vyj - (oz * n0 - ox * n2);
        const V vr2 = vzi - vzj - (ox * n1 - oy * n0);
        const V vnm = vr0 * n0 + vr1 * n1 + vr2 * n2;  // tangential_part
        L::store(c.vtx + q, vr0 - vnm * n0);
        L::store(c.vty + q, vr1 - vnm * n1);
        L::store(c.vtz + q, vr2 - vnm * n2);
      }
    }
    alignas(64) double app[W], ov[W];
    max_app.store_aligned(app);
    max_ov.store_aligned(ov);
    for (std::uint32_t l = 0; l < W; ++l) {
      max_approach = std::max(max_approach, app[l]);
      max_overlap = std::max(max_overlap, ov[l]);
    }
  }
}

}  // namespace basalt::dem::contact
