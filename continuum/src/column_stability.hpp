// The linear stability of a steady column state (docs/column-branches.md, "Branches and their
// stability"), and a stored state loaded into a problem to be evaluated there.
#pragma once

#include <vector>

#include "basalt/continuum/column_branches.hpp"
#include "column_band_jacobian.hpp"
#include "column_problem.hpp"

namespace basalt::continuum::column {

// Eigenvalues of J v = sigma B v at state x of the problem's current scene and mesh. B has rows
// only at the N-1 energy rows, so the finite eigenvalues are sigma = 1/mu for the eigenvalues mu
// of the (N-1) x (N-1) matrix K = B_E J^{-1} E (E: the energy rows' unit vectors).
ColumnStability stability_at(ColumnProblem& col, const std::vector<double>& x, BandJacobian& band,
                             StabilityCapacity cap);

// The scene, mesh and state of s installed in col, steady (lambda 1, no time step).
void load_state(ColumnProblem& col, const ColumnSolution& s);
// Throws std::invalid_argument unless s has m, lnT and Q (and phi, if any) of one length >= 3.
void check_solution(const ColumnSolution& s);

}  // namespace basalt::continuum::column
