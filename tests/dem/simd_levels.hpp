#pragma once
// The vector levels the SIMD tests run (docs/dem-force-loop.md, "Vector contact laws"), and a fixture for a
// test per level that reports a level this build or CPU lacks as skipped.
#include <gtest/gtest.h>

#include <string>

#include "basalt/dem/simd.hpp"

namespace basalt::dem::test {

inline constexpr SimdLevel kVectorLevels[] = {SimdLevel::sse2, SimdLevel::avx2, SimdLevel::avx512};

/// Instantiate with ::testing::ValuesIn(kVectorLevels) and level_name.
class VectorLevelTest : public ::testing::TestWithParam<SimdLevel> {
 protected:
  void SetUp() override {
    if (!simd_level_compiled(GetParam()))
      GTEST_SKIP() << simd_level_name(GetParam()) << " is not in this build";
    if (!simd_level_supported(GetParam()))
      GTEST_SKIP() << "this CPU does not run " << simd_level_name(GetParam());
  }
};

inline std::string level_name(const ::testing::TestParamInfo<SimdLevel>& level) {
  return simd_level_name(level.param);
}

}  // namespace basalt::dem::test
