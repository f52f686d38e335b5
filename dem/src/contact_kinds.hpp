#pragma once
// Contact geometry, one policy per contact kind (docs/dem-contact-laws.md, "Contact laws", and
// docs/dem-force-loop.md, "Integration and neighbour search"): where a flow particle's
// candidates are, whether one touches, and the
// geometry and relative velocity the laws need. The passes of contact_gather.hpp are written
// once over these policies. A policy is a handful of pointers and constants, built by each
// thread as locals of its own: stores through the batch and history arrays then cannot force
// reloads of them.
//
// The distance test (touches) is written for one list entry and, as a template on a batch
// type V (dem/src/simd/lanes.hpp), for the entries k, k + 1, ..., one per lane, with the same
// operations in the same order (lanes_touch). The vector translation units
// (dem/src/simd/select_kernels.cpp) compile only the templates on V of this header and the
// [[gnu::always_inline]] helpers, which leave no out-of-line symbol that another level's code
// could be linked to (contact_law_pass.hpp says why that matters).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "basalt/dem/engine.hpp"
#include "basalt/dem/force_buffers.hpp"

namespace basalt::dem::contact {

/// How the passes load, store and transpose a batch type (contact_law_pass.hpp; xsimd batches:
/// dem/src/simd/lanes.hpp, where the distance test's Row is).
template <class V>
struct Lanes;

/// The list entries of one flow particle's candidates: [begin, end).
struct Candidates {
  std::uint32_t begin, end;
  [[gnu::always_inline]] std::uint32_t count() const { return end - begin; }
};

/// The centre and radius of the flow particle whose candidates are tested.
struct Centre {
  double x, y, z, r;
};
[[gnu::always_inline]] inline Centre centre_of(const PackedParticle& p) { return {p.x, p.y, p.z, p.r}; }

/// Vector from the partner's centre to i's (through the entry's periodic image) and the sum of
/// the radii; for a batch, one entry per lane.
template <class V>
struct SeparationT {
  V dx, dy, dz, rs;
  /// The spheres overlap: |x_i - x_j + s|^2 < (r_i + r_j)^2 (s the image shift); per lane, a mask.
  [[gnu::always_inline]] auto touching() const { return dx * dx + dy * dy + dz * dz < rs * rs; }
};
using Separation = SeparationT<double>;

/// What the laws and the scatter need of one touching contact (docs/dem-contact-laws.md, "Contact laws").
struct ContactGeometry {
  double n[3] = {0, 0, 0};   ///< unit normal, from the partner to i
  double delta = 0;          ///< overlap
  double ai = 0, aj = 0;     ///< levers from the centres to the contact point (aj = 0: wall)
  double R_star = 0, m_star = 0;
  double vn = 0;             ///< normal velocity from the predicted velocities (< 0 approaching)
  double r_min = 0;          ///< the smaller radius, for the overlap bound
  double vt[3] = {0, 0, 0};  ///< tangential velocity of the contact points, mid-step (friction only)
};

/// The part of a relative contact velocity vr tangent to the unit normal n: vr - (vr.n) n.
inline void tangential_part(const double vr[3], const double n[3], double vt[3]) {
  const double vnm = vr[0] * n[0] + vr[1] * n[1] + vr[2] * n[2];
  for (int c = 0; c < 3; ++c) vt[c] = vr[c] - vnm * n[c];
}

/// Largest overlap / (r_min x bound) of the sphere kinds; the division happens only at a new
/// maximum.
inline void track_sphere_overlap(double delta, double r_min, double bound, double& max_ov) {
  const double rmin = r_min * bound;
  if (delta > max_ov * rmin) max_ov = delta / rmin;
}

/// The sphere-sphere part of a contact's geometry: unit normal from the partner to i, overlap
/// and the levers from each centre to the contact point (the middle of the overlap), for radii
/// Ri, Rj at separation s.
[[gnu::always_inline]] inline ContactGeometry sphere_pair_geometry(const Separation& s, double Ri, double Rj) {
  const double r = std::sqrt(s.dx * s.dx + s.dy * s.dy + s.dz * s.dz), inv_r = 1.0 / r;
  ContactGeometry g;
  g.n[0] = s.dx * inv_r; g.n[1] = s.dy * inv_r; g.n[2] = s.dz * inv_r;
  g.delta = s.rs - r;
  g.ai = Ri - 0.5 * g.delta;
  g.aj = Rj - 0.5 * g.delta;
  g.r_min = std::min(Ri, Rj);
  return g;
}

/// Periodic image shifts by image code (Engine::ff_img_): code (sx + 1) + 3 (sy + 1); also as
/// rows (sx L, sy W, 0, 0) for lanes_touch.
struct ImageShifts {
  double x[9], y[9];
  alignas(32) double row[9][4];
};
/// The shifts (sx L, sy W) of a periodic box L x W.
inline ImageShifts image_shifts(double L, double W) {
  ImageShifts s;
  for (int c = 0; c < 9; ++c) {
    s.x[c] = (c % 3 - 1) * L;
    s.y[c] = (c / 3 - 1) * W;
    s.row[c][0] = s.x[c];
    s.row[c][1] = s.y[c];
    s.row[c][2] = s.row[c][3] = 0.0;
  }
  return s;
}

/// The distance test of the entries k, k + 1, ... of a sphere kind's list, one per lane of a
/// batch V, row by row (dem/src/simd/lanes.hpp: Lanes<V>::Row): centre - partner + shift =
/// (x_i, y_i, z_i, -r_i) - (x_j, y_j, z_j, r_j) + (s_x, s_y, 0, 0) = (dx, dy, dz, -(r_i + r_j)),
/// the operations of the scalar separation in its order (adding 0 and the sign change no
/// square), then transposed into lanes. partner(e): the row of entry e's partner.
template <class V, class Kind, class Partner>
[[gnu::always_inline]] inline auto lanes_touch(const Kind& kind, std::uint32_t k, Partner partner) {
  using L = Lanes<V>;
  static_assert(offsetof(PackedParticle, r) == 3 * sizeof(double), "x, y, z, r: a row");
  typename L::Row t[L::width];
  for (std::uint32_t l = 0; l < L::width; ++l) {
    const std::uint32_t e = k + l;
    const typename L::Row centre = L::negate_last(L::row(&kind.P[kind.owner[e]].x));
    t[l] = (centre - partner(e)) + L::row(kind.shift->row[kind.image[e]]);
  }
  SeparationT<V> s;
  V minus_rs;
  L::columns(t, s.dx, s.dy, s.dz, minus_rs);
  s.rs = -minus_rs;
  return s.touching();
}

/// Flow-flow: the half list (each pair once, reaction on j).
struct FlowFlowContacts {
  static constexpr ContactKind kind = ContactKind::flow_flow;
  static constexpr bool two_sided = true;
  const PackedParticle* P;
  const std::uint32_t* start;    // entries of i: [start[i], start[i + 1])
  const std::uint32_t* partner_of;
  const std::uint8_t* image;
  const ImageShifts* shift;
  double overlap_bound;
  const std::uint32_t* owner;  // the flow particle of each entry

  [[gnu::always_inline]] Candidates candidates(std::uint32_t i) const { return {start[i], start[i + 1]}; }
  [[gnu::always_inline]] std::uint32_t owner_of(std::uint32_t k) const { return owner[k]; }
  std::uint32_t partner(std::uint32_t k) const { return partner_of[k]; }
  [[gnu::always_inline]] Separation separation(const Centre& c, std::uint32_t k) const {
    const PackedParticle& pj = P[partner_of[k]];
    const unsigned img = image[k];
    return {c.x - pj.x + shift->x[img], c.y - pj.y + shift->y[img], c.z - pj.z, c.r + pj.r};
  }
  [[gnu::always_inline]] bool touches(const Centre& c, std::uint32_t k) const {
    return separation(c, k).touching();
  }
  /// Entries k, k + 1, ..., one per lane of V.
  template <class V>
  [[gnu::always_inline]] auto touches(std::uint32_t k) const {
    return lanes_touch<V>(*this, k, [&](std::uint32_t e) { return Lanes<V>::row(&P[partner_of[e]].x); });
  }

  template <bool Friction>
  ContactGeometry geometry(const PackedParticle& pi, std::uint32_t k) const {
    const PackedParticle& pj = P[partner_of[k]];
    const Separation s = separation(centre_of(pi), k);
    const double Ri = pi.r, Rj = pj.r, mi = pi.m, mj = pj.m, rs = s.rs;
    ContactGeometry g = sphere_pair_geometry(s, Ri, Rj);
    const double* n = g.n;
    // R* = Ri Rj / (Ri + Rj) and m* = mi mj / (mi + mj) with one division
    const double inv_den = 1.0 / (rs * (mi + mj));
    g.vn = (pi.pvx - pj.pvx) * n[0] + (pi.pvy - pj.pvy) * n[1] + (pi.pvz - pj.pvz) * n[2];
    g.R_star = Ri * Rj * (mi + mj) * inv_den;
    g.m_star = mi * mj * rs * inv_den;
    if constexpr (Friction) {
      // v_contact,i - v_contact,j = v_i - v_j - (a_i w_i + a_j w_j) x n, its tangential part
      const double ai = g.ai, aj = g.aj;
      const double sx = ai * pi.wx + aj * pj.wx, sy = ai * pi.wy + aj * pj.wy,
                   sz = ai * pi.wz + aj * pj.wz;
      const double vr[3] = {pi.vx - pj.vx - (sy * n[2] - sz * n[1]),
                            pi.vy - pj.vy - (sz * n[0] - sx * n[2]),
                            pi.vz - pj.vz - (sx * n[1] - sy * n[0])};
      tangential_part(vr, n, g.vt);
    }
    return g;
  }
  void track_overlap(const ContactGeometry& g, double& max_ov) const {
    track_sphere_overlap(g.delta, g.r_min, overlap_bound, max_ov);
  }
};

/// Flow-base: fixed spheres of one radius (infinite mass, no velocity).
struct FlowBaseContacts {
  static constexpr ContactKind kind = ContactKind::flow_base;
  static constexpr bool two_sided = false;
  const std::uint32_t* start;
  const std::uint32_t* partner_of;  // base sphere index
  const std::uint8_t* image;
  const ImageShifts* shift;
  const double *bx, *by, *bz;
  double Rb;
  double overlap_bound;
  const PackedParticle* P;     // the flow particles
  const std::uint32_t* owner;  // the flow particle of each entry

  [[gnu::always_inline]] Candidates candidates(std::uint32_t i) const { return {start[i], start[i + 1]}; }
  [[gnu::always_inline]] std::uint32_t owner_of(std::uint32_t k) const { return owner[k]; }
  std::uint32_t partner(std::uint32_t k) const { return partner_of[k]; }
  [[gnu::always_inline]] Separation separation(const Centre& c, std::uint32_t k) const {
    const std::uint32_t b = partner_of[k];
    const unsigned img = image[k];
    return {c.x - bx[b] + shift->x[img], c.y - by[b] + shift->y[img], c.z - bz[b], c.r + Rb};
  }
  [[gnu::always_inline]] bool touches(const Centre& c, std::uint32_t k) const {
    return separation(c, k).touching();
  }
  /// Entries k, k + 1, ..., one per lane of V.
  template <class V>
  [[gnu::always_inline]] auto touches(std::uint32_t k) const {
    return lanes_touch<V>(*this, k, [&](std::uint32_t e) {
      const std::uint32_t b = partner_of[e];
      return Lanes<V>::row(bx[b], by[b], bz[b], Rb);
    });
  }

  template <bool Friction>
  ContactGeometry geometry(const PackedParticle& pi, std::uint32_t k) const {
    const Separation s = separation(centre_of(pi), k);
    const double Ri = pi.r, rs = s.rs;
    ContactGeometry g = sphere_pair_geometry(s, Ri, Rb);
    const double* n = g.n;
    g.vn = pi.pvx * n[0] + pi.pvy * n[1] + pi.pvz * n[2];
    g.R_star = Ri * Rb / rs;
    g.m_star = pi.m;
    if constexpr (Friction) {
      const double ai = g.ai;
      const double vr[3] = {pi.vx - ai * (pi.wy * n[2] - pi.wz * n[1]),
                            pi.vy - ai * (pi.wz * n[0] - pi.wx * n[2]),
                            pi.vz - ai * (pi.wx * n[1] - pi.wy * n[0])};
      tangential_part(vr, n, g.vt);
    }
    return g;
  }
  void track_overlap(const ContactGeometry& g, double& max_ov) const {
    track_sphere_overlap(g.delta, g.r_min, overlap_bound, max_ov);
  }
};

/// The plane z = wall_z: one analytic candidate per particle (list entry = the particle).
struct FlatWallContacts {
  static constexpr ContactKind kind = ContactKind::flow_wall;
  static constexpr bool two_sided = false;
  double wall_z;
  double overlap_bound;
  const PackedParticle* P;  // the flow particles

  [[gnu::always_inline]] Candidates candidates(std::uint32_t i) const { return {i, i + 1}; }
  [[gnu::always_inline]] std::uint32_t owner_of(std::uint32_t k) const { return k; }
  std::uint32_t partner(std::uint32_t) const { return 0; }
  template <class V>
  [[gnu::always_inline]] static V overlap(V r, V height) { return r - height; }
  [[gnu::always_inline]] bool touches(const Centre& c, std::uint32_t) const {
    return overlap(c.r, c.z - wall_z) > 0.0;
  }
  /// The candidates of particles k, k + 1, ..., one per lane of V.
  template <class V>
  [[gnu::always_inline]] auto touches(std::uint32_t k) const {
    using L = Lanes<V>;
    typename L::Row p[L::width];
    for (std::uint32_t l = 0; l < L::width; ++l) p[l] = L::row(&P[k + l].x);
    V x, y, z, r;
    L::columns(p, x, y, z, r);
    return overlap(r, z - V(wall_z)) > V(0.0);
  }

  template <bool Friction>
  ContactGeometry geometry(const PackedParticle& pi, std::uint32_t) const {
    const double Ri = pi.r, zi = pi.z - wall_z;  // height above the plane
    ContactGeometry g;
    g.n[2] = 1.0;
    g.delta = overlap(Ri, zi);
    g.ai = zi;  // lever from the centre to the contact point on the plane
    g.R_star = Ri;
    g.m_star = pi.m;
    g.vn = pi.pvz;
    g.r_min = Ri;
    if constexpr (Friction) {
      // v_contact = v - a (w x n), w x e_z = (wy, -wx, 0): already tangential
      g.vt[0] = pi.vx - g.ai * pi.wy;
      g.vt[1] = pi.vy + g.ai * pi.wx;
      g.vt[2] = pi.vz - pi.vz;
    }
    return g;
  }
  // (max x r) x bound here, max x (r x bound) for the spheres: in the last bit the diagnostic
  // of the two may differ.
  void track_overlap(const ContactGeometry& g, double& max_ov) const {
    if (g.delta > max_ov * g.r_min * overlap_bound) max_ov = g.delta / (g.r_min * overlap_bound);
  }
};

}  // namespace basalt::dem::contact
