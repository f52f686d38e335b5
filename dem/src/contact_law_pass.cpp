// Passes 3 and 4 of the force loop at the scalar level, compiled apart from it: in a
// translation unit this small GCC inlines the per-contact laws into the passes by its own
// heuristics. In force_loop.cpp, grown by the passes it forces inline, GCC 12 may leave them out
// of line (a step is then 12 % slower), and forced inline there they are partly vectorised at a
// loss (3 %). The vector levels: dem/src/simd/law_kernels.cpp.
#include "contact_law_pass.hpp"

namespace basalt::dem::contact {

namespace {
constexpr LawKernels kScalarKernels = make_law_kernels<double>();
}

template <>
const LawKernels& level_kernels<SimdLevel::scalar>() {
  return kScalarKernels;
}

}  // namespace basalt::dem::contact
