// The continuation parameter's admissible range (column_branches.hpp: trace_branches).
#pragma once

#include "basalt/continuum/column_branches.hpp"

namespace basalt::continuum::column {

// Throws std::invalid_argument for a range that is empty, not finite, or outside the
// parameter's domain, and for continuation options out of their bounds.
void check_range(const ContinuumScene& scene, const ColumnOptions& opt, const ContinuationOptions& c);

}  // namespace basalt::continuum::column
