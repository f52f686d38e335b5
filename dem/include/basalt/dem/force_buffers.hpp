#pragma once
// The working data of the force loop (dem/src/force_loop.cpp): what it reads per particle, what
// its passes hand each other per contact, and where it accumulates forces. Engine internals,
// in a header of their own because the engine's members hold them.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace basalt::dem {

/// Per-particle data read by the contact passes, packed into two cache lines: geometry,
/// predicted velocity and mass (all a frictionless contact needs), then mid-step velocity and
/// spin. Written by the drift of every step (Engine::refresh_jdata elsewhere).
struct alignas(64) PackedParticle {
  double x, y, z, r, pvx, pvy, pvz, m;
  double vx, vy, vz, pad0, wx, wy, wz, pad1;
};

/// Force and torque on one particle from one thread's contacts: one cache line, so that a
/// contact updates its partner with one line instead of six arrays.
struct alignas(64) ForceAccumulator {
  double f[3] = {0, 0, 0}, t[3] = {0, 0, 0}, pad[2] = {0, 0};
};

/// The touching contacts of one kind in a block of particles, structure of arrays: one column
/// per quantity. The passes of the force loop each read some columns and write others, so that
/// every pass is a short loop with independent iterations.
struct ContactBatch {
  enum Column { nx, ny, nz, delta, ai, aj, R_star, m_star, vn, vtx, vty, vtz, fn, sqrt_Rd,
                sqrt_Sm, ftx, fty, ftz, kColumns };
  /// Lanes of the widest vector kernel of the contact laws: a column has room for its contacts
  /// rounded up to this many, which the kernels fill with zero contacts (dem/src/simd/).
  static constexpr std::size_t kLanes = 8;
  std::size_t cap = 0;             ///< contacts the batch holds
  std::size_t stride = 0;          ///< cap rounded up to kLanes: the length of a column
  std::vector<std::uint32_t> i;  ///< flow particle
  std::vector<std::uint32_t> j;  ///< partner: flow index, base index, 0 for the wall (stride long: the vector gather's tail lanes write it)
  std::vector<std::uint32_t> k;  ///< list entry (the wall: the particle), indexes the history
  std::vector<double> col;       // kColumns x stride
  /// The distance test's outcome (0 or 1) of each candidate of a group, before the touching ones
  /// are written to i and k (the vector levels, dem/src/contact_select.hpp).
  std::vector<std::uint64_t> touch;
  void reserve(std::size_t n) {
    cap = n;
    stride = (n + kLanes - 1) / kLanes * kLanes;
    i.resize(n); j.resize(stride); k.resize(n);
    col.resize(kColumns * stride);
    touch.resize(stride);
  }
  double* column(Column c) { return col.data() + static_cast<std::size_t>(c) * stride; }
};

/// One thread's batches, one per contact kind.
struct ContactBatches {
  ContactBatch ff, fb, wall;
};

}  // namespace basalt::dem
