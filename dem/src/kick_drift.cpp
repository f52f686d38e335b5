// The two halves of a step (kick_drift.hpp) at the scalar level, particle by particle: the
// reference of the vector kernels (dem/src/simd/drift_kernels.cpp), compiled like them without
// contraction of a * b + c (dem/CMakeLists.txt).
#include "kick_drift.hpp"

namespace basalt::dem::kick {

namespace {

template <bool Rotation>
DriftSums kick_drift_scalar(const DriftArrays& a, const DriftStep& s, std::size_t i0, std::size_t i1,
                            double* box) {
  DriftSums sums;
  for (std::size_t i = i0; i < i1; ++i) kick_drift_one<Rotation>(a, s, i, box, sums);
  return sums;
}

template <bool Rotation>
void reduce_kick_scalar(const KickArrays& a, const DriftStep& s, std::size_t i0, std::size_t i1,
                        bool kick) {
  for (std::size_t i = i0; i < i1; ++i) reduce_kick_one<Rotation>(a, s, i, kick);
}

constexpr DriftKernels kScalarKernels = {{&kick_drift_scalar<false>, &kick_drift_scalar<true>},
                                         {&reduce_kick_scalar<false>, &reduce_kick_scalar<true>}};

}  // namespace

template <>
const DriftKernels& level_drift_kernels<SimdLevel::scalar>() {
  return kScalarKernels;
}

}  // namespace basalt::dem::kick
