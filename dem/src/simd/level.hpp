#pragma once
// The instruction set a vector translation unit is compiled for: dem/CMakeLists.txt compiles
// each of law_kernels.cpp and select_kernels.cpp once per level with that level's flags and
// one of BASALT_SIMD_SSE2, BASALT_SIMD_AVX2 or BASALT_SIMD_AVX512 defined. Included only by
// those units (its names have internal linkage: each unit has its own).
#include <xsimd/xsimd.hpp>

#include "basalt/dem/params.hpp"

namespace basalt::dem::contact {
namespace {
#if defined(BASALT_SIMD_SSE2)
constexpr SimdLevel kLevel = SimdLevel::sse2;
using Arch = xsimd::sse2;
#elif defined(BASALT_SIMD_AVX2)
constexpr SimdLevel kLevel = SimdLevel::avx2;
using Arch = xsimd::fma3<xsimd::avx2>;
#elif defined(BASALT_SIMD_AVX512)
constexpr SimdLevel kLevel = SimdLevel::avx512;
using Arch = xsimd::avx512f;
#else
#error "define BASALT_SIMD_SSE2, BASALT_SIMD_AVX2 or BASALT_SIMD_AVX512"
#endif
static_assert(Arch::supported(), "compiled without the level's -m flags");
}  // namespace
}  // namespace basalt::dem::contact
