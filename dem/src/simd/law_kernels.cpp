// The contact laws' kernels of one vector instruction set: the passes of contact_law_pass.hpp
// instantiated on xsimd's batch of doubles. This file is compiled once per level, each time
// with that level's compiler flags and BASALT_SIMD_SSE2, BASALT_SIMD_AVX2 or BASALT_SIMD_AVX512
// defined (dem/CMakeLists.txt); dispatch.cpp calls a level's kernels only on a CPU that runs
// them. Nothing else may be defined here: any code that is not a template on the batch type
// would be compiled with these flags into a symbol the other levels share.
#include <xsimd/xsimd.hpp>

#include "lanes.hpp"
#include "level.hpp"

namespace basalt::dem::contact {

namespace {
using Batch = xsimd::batch<double, Arch>;
static_assert(Lanes<Batch>::width <= ContactBatch::kLanes,
              "ContactBatch's columns leave no room for this width");
constexpr LawKernels kKernels = make_law_kernels<Batch>();
}  // namespace

template <>
const LawKernels& level_kernels<kLevel>() {
  return kKernels;
}

}  // namespace basalt::dem::contact
