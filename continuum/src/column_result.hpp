// The ModelResult of a converged column: profile from the base up, summary, basal-layer
// thickness, energy balances and solver statistics (docs/column-numerics.md, "Output").
#pragma once

#include "column_problem.hpp"

namespace basalt::continuum::column {

// Throws SolveFailure if the state cannot be evaluated. Everything but wall_time_s, which
// the caller's clock owns.
ModelResult assemble_result(ColumnProblem& col);

}  // namespace basalt::continuum::column
