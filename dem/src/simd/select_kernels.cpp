// The distance test's kernels (pass 1 of the force loop) of one vector instruction set: the
// pass of contact_select.hpp instantiated on xsimd's batch of doubles. Compiled once per level
// with that level's compiler flags and -ffp-contract=off, and BASALT_SIMD_SSE2 or
// BASALT_SIMD_AVX2 defined (dem/CMakeLists.txt), as law_kernels.cpp is; nothing else may be
// defined here (law_kernels.cpp says why).
//
// A batch's lanes are consecutive list entries (contact_select.hpp, select_entries) whose rows
// (x, y, z, r) are loaded whole and transposed (dem/src/simd/lanes.hpp): four entries in a
// 256-bit register (AVX2), two in two 128-bit ones (SSE2). The AVX-512 level runs the AVX2
// kernels: eight rows in 512-bit registers need a transposition across the register's 128-bit
// quarters, which xsimd 8.1 does only with permutes and selects; a prototype of it (on each
// particle's list apart, before the kernels ran over runs of entries) took 5.0 ns per flow-flow
// entry of the H/d = 20 lists against 2.3 for the four-lane one. Gathers were slower than the
// scalar test (xsimd 8.1 gathers doubles element by element, and this processor's gather
// instructions were no faster).

#include <xsimd/xsimd.hpp>

#include "../contact_select.hpp"
#include "lanes.hpp"
#include "level.hpp"

namespace basalt::dem::contact {

namespace {
static_assert(kLevel != SimdLevel::avx512, "the avx512 level runs AVX2's distance test");
constexpr SelectKernels kKernels = make_select_kernels<xsimd::batch<double, Arch>>();
}  // namespace

template <>
const SelectKernels& level_select_kernels<kLevel>() {
  return kKernels;
}

}  // namespace basalt::dem::contact
