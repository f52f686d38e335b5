// The two halves of a step (kick_drift.hpp) on one vector instruction set: xsimd's batch of
// doubles, one particle per lane. Compiled once per level with that level's flags and
// -ffp-contract=off, and BASALT_SIMD_SSE2 or BASALT_SIMD_AVX2 defined (dem/CMakeLists.txt), as
// select_kernels.cpp is, and like it nothing but templates on the batch type and
// [[gnu::always_inline]] helpers may be compiled here (law_kernels.cpp says why). The packed
// copies and the force accumulators are written as rows of four doubles transposed from the
// lanes (lanes.hpp, store_rows), the accumulators read as rows transposed into lanes (columns):
// two rows in 128-bit halves (SSE2), one in a 256-bit register (AVX2, which the avx512 level
// runs: eight-lane rows would need the transposition across a register's quarters that
// select_kernels.cpp found slow).
#include <cstddef>

#include <xsimd/xsimd.hpp>

#include "../kick_drift.hpp"
#include "lanes.hpp"
#include "level.hpp"

namespace basalt::dem::kick {

namespace {

using contact::Lanes;
static_assert(contact::kLevel != SimdLevel::avx512, "the avx512 level runs AVX2's kick-drift");

template <class V, bool Rotation>
DriftSums kick_drift_lanes(const DriftArrays& a, const DriftStep& s, std::size_t i0, std::size_t i1,
                           double* box) {
  using L = Lanes<V>;
  constexpr std::size_t W = L::width;
  const V dt(s.dt), hdt(s.hdt), g0(s.g[0]), g1(s.g[1]), g2(s.g[2]), z_reach(s.z_reach), zero(0.0);
  V work(0.0), d2_sum(0.0), max_low2(0.0);
  std::size_t i = i0;
  for (; i + W <= i1; i += W) {
    const V im = L::load(a.inv_mass + i);
    const V fx = L::load(a.fx + i), fy = L::load(a.fy + i), fz = L::load(a.fz + i);
    const V vx = L::load(a.vx + i) + hdt * fx * im;
    const V vy = L::load(a.vy + i) + hdt * fy * im;
    const V vz = L::load(a.vz + i) + hdt * fz * im;
    const V x = L::load(a.x + i) + dt * vx;
    const V y = L::load(a.y + i) + dt * vy;
    const V z = L::load(a.z + i) + dt * vz;
    L::store(a.vx + i, vx); L::store(a.vy + i, vy); L::store(a.vz + i, vz);
    L::store(a.x + i, x); L::store(a.y + i, y); L::store(a.z + i, z);
    const V pvx = vx + hdt * fx * im, pvy = vy + hdt * fy * im, pvz = vz + hdt * fz * im;
    V wx = L::load(a.wx + i), wy = L::load(a.wy + i), wz = L::load(a.wz + i);
    if constexpr (Rotation) {
      const V ii = L::load(a.inv_inertia + i);
      wx = wx + hdt * L::load(a.tx + i) * ii;
      wy = wy + hdt * L::load(a.ty + i) * ii;
      wz = wz + hdt * L::load(a.tz + i) * ii;
      L::store(a.wx + i, wx); L::store(a.wy + i, wy); L::store(a.wz + i, wz);
    }
    const V m = L::load(a.mass + i);
    double* row[4][W];
    for (std::size_t l = 0; l < W; ++l)
      for (int g = 0; g < 4; ++g) row[g][l] = &a.packed[i + l].x + 4 * g;
    L::store_rows(x, y, z, L::load(a.radius + i), row[0]);
    L::store_rows(pvx, pvy, pvz, m, row[1]);
    L::store_rows(vx, vy, vz, zero, row[2]);
    L::store_rows(wx, wy, wz, zero, row[3]);
    work += m * (g0 * vx + g1 * vy + g2 * vz);
    const V ex = x - L::load(a.x_ref + i), ey = y - L::load(a.y_ref + i), ez = z - L::load(a.z_ref + i);
    alignas(64) double e[3][W];
    L::store(e[0], ex); L::store(e[1], ey); L::store(e[2], ez);
    for (std::size_t l = 0; l < W; ++l) widen_layer_box(box, a.layer_of[i + l], e[0][l], e[1][l], e[2][l]);
    const V d2 = ex * ex + ey * ey + ez * ez;
    d2_sum += d2;
    const V low = select(z < z_reach, d2, zero);
    max_low2 = select(max_low2 < low, low, max_low2);
  }
  DriftSums sums;
  for (; i < i1; ++i) kick_drift_one<Rotation>(a, s, i, box, sums);
  sums.work += L::sum(work);
  sums.d2_sum += L::sum(d2_sum);
  alignas(64) double m[W];
  L::store(m, max_low2);
  for (std::size_t l = 0; l < W; ++l) sums.max_low2 = sums.max_low2 < m[l] ? m[l] : sums.max_low2;
  return sums;
}

// ForceAccumulator's two rows, (f_x, f_y, f_z, t_x) and (t_y, t_z, -, -), of particles i .. i + W
// in lanes.
template <class V>
[[gnu::always_inline]] inline void accumulator_columns(const ForceAccumulator* acc, std::size_t i,
                                                       V f[3], V t[3]) {
  using L = Lanes<V>;
  typename L::Row r0[L::width], r1[L::width];
  for (std::uint32_t l = 0; l < L::width; ++l) {
    r0[l] = L::row(acc[i + l].f);
    r1[l] = L::row(acc[i + l].t + 1);
  }
  V unused_a, unused_b;
  L::columns(r0, f[0], f[1], f[2], t[0]);
  L::columns(r1, t[1], t[2], unused_a, unused_b);
}

template <class V, bool Rotation>
void reduce_kick_lanes(const KickArrays& a, const DriftStep& s, std::size_t i0, std::size_t i1,
                       bool kick) {
  using L = Lanes<V>;
  constexpr std::size_t W = L::width;
  static_assert(offsetof(ForceAccumulator, t) == 3 * sizeof(double), "f, t: rows (f, t_x), (t_y, t_z, pad)");
  const V hdt(s.hdt), g0(s.g[0]), g1(s.g[1]), g2(s.g[2]), zero(0.0);
  std::size_t i = i0;
  for (; i + W <= i1; i += W) {
    V f[3], t[3];
    accumulator_columns<V>(a.acc, i, f, t);
    const V m = L::load(a.mass + i);
    double* row[2][W];
    for (std::size_t l = 0; l < W; ++l) {
      row[0][l] = a.acc[i + l].f;
      row[1][l] = a.acc[i + l].t + 1;
    }
    L::store_rows(m * g0, m * g1, m * g2, zero, row[0]);
    L::store_rows(zero, zero, zero, zero, row[1]);
    L::store(a.fx + i, f[0]); L::store(a.fy + i, f[1]); L::store(a.fz + i, f[2]);
    L::store(a.tx + i, t[0]); L::store(a.ty + i, t[1]); L::store(a.tz + i, t[2]);
    if (kick) {
      const V im = L::load(a.inv_mass + i);
      L::store(a.vx + i, L::load(a.vx + i) + hdt * f[0] * im);
      L::store(a.vy + i, L::load(a.vy + i) + hdt * f[1] * im);
      L::store(a.vz + i, L::load(a.vz + i) + hdt * f[2] * im);
      if constexpr (Rotation) {
        const V ii = L::load(a.inv_inertia + i);
        L::store(a.wx + i, L::load(a.wx + i) + hdt * t[0] * ii);
        L::store(a.wy + i, L::load(a.wy + i) + hdt * t[1] * ii);
        L::store(a.wz + i, L::load(a.wz + i) + hdt * t[2] * ii);
      }
    }
  }
  for (; i < i1; ++i) reduce_kick_one<Rotation>(a, s, i, kick);
}

using Batch = xsimd::batch<double, contact::Arch>;
constexpr DriftKernels kKernels = {{&kick_drift_lanes<Batch, false>, &kick_drift_lanes<Batch, true>},
                                   {&reduce_kick_lanes<Batch, false>, &reduce_kick_lanes<Batch, true>}};

}  // namespace

template <>
const DriftKernels& level_drift_kernels<contact::kLevel>() {
  return kKernels;
}

}  // namespace basalt::dem::kick
