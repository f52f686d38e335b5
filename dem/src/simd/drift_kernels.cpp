// The first half of a step (kick_drift.hpp) on one vector instruction set: xsimd's batch of
// doubles, one particle per lane. Compiled once per level with that level's flags and
// -ffp-contract=off, and BASALT_SIMD_SSE2 or BASALT_SIMD_AVX2 defined (dem/CMakeLists.txt), as
// select_kernels.cpp is, and like it nothing but templates on the batch type and
// [[gnu::always_inline]] helpers may be compiled here (law_kernels.cpp says why). The packed
// copies are written as rows of four doubles transposed from the lanes (lanes.hpp, store_rows):
// two rows in 128-bit halves (SSE2), one in a 256-bit register (AVX2, which the avx512 level
// runs: eight-lane rows would need the transposition across a register's quarters that
// select_kernels.cpp found slow).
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
    for (std::size_t l = 0; l < W; ++l) {  // the layers' boxes: exact minima, in any order
      double* b = box + 6 * static_cast<std::size_t>(a.layer_of[i + l]);
      const double el[6] = {e[0][l], e[1][l], e[2][l], -e[0][l], -e[1][l], -e[2][l]};
      for (int c = 0; c < 6; ++c) b[c] = el[c] < b[c] ? el[c] : b[c];
    }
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

using Batch = xsimd::batch<double, contact::Arch>;
constexpr DriftKernels kKernels = {{&kick_drift_lanes<Batch, false>, &kick_drift_lanes<Batch, true>}};

}  // namespace

template <>
const DriftKernels& level_drift_kernels<contact::kLevel>() {
  return kKernels;
}

}  // namespace basalt::dem::kick
