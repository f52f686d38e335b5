// Adaptive mesh of the column (Sim1D-like): local trapezoid error of each interval, and the
// finer or coarser mesh it calls for, with the state interpolated onto it. Nothing is
// installed here; the caller decides.
#pragma once

#include <optional>
#include <vector>

#include "column_problem.hpp"

namespace basalt::continuum::column {

// e_j = h^3/12 max|F''| of interval j for ln T, Q/Q_ref and u/u_scale (u in ln m, as it is
// integrated); false if the state cannot be evaluated.
bool interval_errors(const ColumnProblem& col, std::vector<double>& e);
// The mesh with the intervals above refine_tolerance split, or none when no interval needs it
// or max_nodes would be exceeded.
std::optional<MeshState> refined_mesh(const ColumnProblem& col);
// The mesh without the nodes a warm start from another scene does not need, or none when
// fewer than a tenth of the nodes could go.
std::optional<MeshState> pruned_mesh(const ColumnProblem& col);

}  // namespace basalt::continuum::column
