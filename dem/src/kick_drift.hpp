#pragma once
// The two halves of a velocity-Verlet step (docs/dem-force-loop.md, "Integration and neighbour
// search") over one thread's share of the particles. The first: the half kick, the drift, the
// predicted velocity and the packed copies the force loop reads (PackedParticle), and what the
// step needs of the new positions: the gravity work, the displacement since the last rebuild per
// layer (its box) and near the base (its largest square), and a sum that is NaN if any position
// is. The second, after the force loop (and the other threads' ghost forces added,
// Engine::reduce_and_kick): each particle's force and torque taken from its accumulator, which
// is left primed with its weight for the next evaluation, and the second half kick.
//
// Written once for a value type V, like the passes of the force loop: `double`, one particle per
// iteration (the reference, kick_drift.cpp), or an xsimd batch, one particle per lane
// (dem/src/simd/drift_kernels.cpp, once per instruction set). Both translation units are compiled
// without contraction of a * b + c (dem/CMakeLists.txt), so that every lane rounds each update as
// the scalar loop does: positions, velocities, spins and packed copies are bitwise the same at
// every level. The sums over particles (the gravity work, the NaN check) run lane by lane and
// differ from the scalar sums in the last bits; the box and the maximum are exact.
#include <cstddef>
#include <cstdint>

#include "basalt/dem/force_buffers.hpp"
#include "basalt/dem/simd.hpp"

namespace basalt::dem::kick {

/// The engine's per-particle arrays that the first half of a step reads and writes.
struct DriftArrays {
  double *x, *y, *z, *vx, *vy, *vz, *wx, *wy, *wz;
  const double *fx, *fy, *fz, *tx, *ty, *tz;
  const double *radius, *mass, *inv_mass, *inv_inertia;
  const double *x_ref, *y_ref, *z_ref;  ///< positions at the last rebuild
  const std::uint16_t* layer_of;        ///< each particle's layer (Engine::assign_layers)
  PackedParticle* packed;
};

/// The step's constants.
struct DriftStep {
  double dt, hdt;   ///< time step and its half
  double g[3];      ///< gravity
  double z_reach;   ///< a centre below this may touch a base sphere (Engine::z_base_reach_)
};

/// What one thread's share gives the step.
struct DriftSums {
  double work = 0;      ///< sum of m g . v_{n+1/2} (times dt: the step's gravity work)
  double max_low2 = 0;  ///< largest squared displacement since the rebuild below z_reach
  double d2_sum = 0;    ///< sum of the squared displacements: NaN if a position is
};

/// A particle of `layer` displaced by (ex, ey, ez) since the last rebuild widens that layer's box:
/// six running minima, (ex, ey, ez, -ex, -ey, -ez), exact in any order.
[[gnu::always_inline]] inline void widen_layer_box(double* box, std::uint16_t layer, double ex,
                                                   double ey, double ez) {
  double* b = box + 6 * static_cast<std::size_t>(layer);
  const double e[6] = {ex, ey, ez, -ex, -ey, -ez};
  for (int c = 0; c < 6; ++c) b[c] = e[c] < b[c] ? e[c] : b[c];  // std::min(b[c], e[c])
}

/// One particle's update, the scalar reference; the vector kernel computes these operations in
/// this order in every lane. box: six running minima per layer, (dx, dy, dz, -dx, -dy, -dz).
template <bool Rotation>
[[gnu::always_inline]] inline void kick_drift_one(const DriftArrays& a, const DriftStep& s,
                                                  std::size_t i, double* box, DriftSums& sums) {
  const double dt = s.dt, hdt = s.hdt;
  const double im = a.inv_mass[i];
  a.vx[i] += hdt * a.fx[i] * im;
  a.vy[i] += hdt * a.fy[i] * im;
  a.vz[i] += hdt * a.fz[i] * im;
  a.x[i] += dt * a.vx[i];
  a.y[i] += dt * a.vy[i];
  a.z[i] += dt * a.vz[i];
  // v_{n+1} predicted as v_{n+1/2} + dt/2 a_n: the damping and friction laws then see a
  // second-order velocity (with v_{n+1/2} the restitution error is first order in dt).
  const double pvx = a.vx[i] + hdt * a.fx[i] * im;
  const double pvy = a.vy[i] + hdt * a.fy[i] * im;
  const double pvz = a.vz[i] + hdt * a.fz[i] * im;
  if constexpr (Rotation) {
    const double ii = a.inv_inertia[i];
    a.wx[i] += hdt * a.tx[i] * ii;
    a.wy[i] += hdt * a.ty[i] * ii;
    a.wz[i] += hdt * a.tz[i] * ii;
  }
  a.packed[i] = PackedParticle{a.x[i], a.y[i], a.z[i], a.radius[i], pvx, pvy, pvz, a.mass[i],
                               a.vx[i], a.vy[i], a.vz[i], 0.0, a.wx[i], a.wy[i], a.wz[i], 0.0};
  sums.work += a.mass[i] * (s.g[0] * a.vx[i] + s.g[1] * a.vy[i] + s.g[2] * a.vz[i]);
  // displacement since the last rebuild: layer boxes and the base test (lists_need_rebuild)
  const double ex = a.x[i] - a.x_ref[i], ey = a.y[i] - a.y_ref[i], ez = a.z[i] - a.z_ref[i];
  widen_layer_box(box, a.layer_of[i], ex, ey, ez);
  const double d2 = ex * ex + ey * ey + ez * ez;
  sums.d2_sum += d2;
  const double low = a.z[i] < s.z_reach ? d2 : 0.0;
  sums.max_low2 = sums.max_low2 < low ? low : sums.max_low2;  // std::max
}

/// The arrays of the second half: the particles' force accumulators (the other threads' ghosts
/// already added, Engine::reduce_and_kick), and what the kick reads and updates.
struct KickArrays {
  ForceAccumulator* acc;
  double *fx, *fy, *fz, *tx, *ty, *tz, *vx, *vy, *vz, *wx, *wy, *wz;
  const double *mass, *inv_mass, *inv_inertia;
};

/// Particle i's second half, the scalar reference (the vector kernel computes these operations in
/// this order in every lane): its force and torque taken, its accumulator primed with its weight,
/// then, with `kick`, the half kick.
template <bool Rotation>
[[gnu::always_inline]] inline void reduce_kick_one(const KickArrays& a, const DriftStep& s,
                                                   std::size_t i, bool kick) {
  const ForceAccumulator f = a.acc[i];
  const double m = a.mass[i];
  a.acc[i] = ForceAccumulator{{m * s.g[0], m * s.g[1], m * s.g[2]}, {0, 0, 0}, {0, 0}};
  a.fx[i] = f.f[0]; a.fy[i] = f.f[1]; a.fz[i] = f.f[2];
  a.tx[i] = f.t[0]; a.ty[i] = f.t[1]; a.tz[i] = f.t[2];
  if (kick) {
    const double im = a.inv_mass[i];
    a.vx[i] += s.hdt * a.fx[i] * im;
    a.vy[i] += s.hdt * a.fy[i] * im;
    a.vz[i] += s.hdt * a.fz[i] * im;
    if constexpr (Rotation) {
      const double ii = a.inv_inertia[i];
      a.wx[i] += s.hdt * a.tx[i] * ii;
      a.wy[i] += s.hdt * a.ty[i] * ii;
      a.wz[i] += s.hdt * a.tz[i] * ii;
    }
  }
}

/// One level's kernels for the particles [i0, i1): the first half of the step and the second,
/// by [Rotation].
using KickDriftFn = DriftSums (*)(const DriftArrays&, const DriftStep&, std::size_t, std::size_t,
                                  double*);
using ReduceKickFn = void (*)(const KickArrays&, const DriftStep&, std::size_t, std::size_t, bool);
struct DriftKernels {
  KickDriftFn kick_drift[2];
  ReduceKickFn reduce_kick[2];
};

/// The kernels of one level (scalar: kick_drift.cpp; sse2 and avx2: dem/src/simd/drift_kernels.cpp;
/// avx512 runs avx2's, whose rows of four doubles are one register).
template <SimdLevel L>
const DriftKernels& level_drift_kernels();
template <> const DriftKernels& level_drift_kernels<SimdLevel::scalar>();
template <> const DriftKernels& level_drift_kernels<SimdLevel::sse2>();
template <> const DriftKernels& level_drift_kernels<SimdLevel::avx2>();

/// The kernels of a resolved level (dem/src/simd/dispatch.cpp).
const DriftKernels& drift_kernels(SimdLevel level);

}  // namespace basalt::dem::kick
